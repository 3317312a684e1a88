"""A checkpoint trained on a published model (the Go2, `pmfsm robot init`'s file) is scored
by `pmfsm eval` from another, empty folder after the model's files are gone, and the eval
reads nothing in the folder it runs in: decoy robot, model and spec files there are never
opened (an audit hook in the eval process records every file and folder it opens)."""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from pmfsm.cli import main

DATA = Path(__file__).parent / "data" / "unitree_go2"
# the eval process: every open / listdir / scandir of a path inside its working folder is
# written to $PMFSM_TEST_SEEN (-P: the folder is not on sys.path either)
EVAL = """
import os, sys
here, seen = os.getcwd(), []
def hook(event, args):
    if event in ("open", "os.listdir", "os.scandir") and args and isinstance(args[0], (str, bytes, os.PathLike)):
        path = os.path.abspath(os.fsdecode(args[0]))
        # (a path that does not exist holds nothing to read: the editable install's
        # import hook names a relative non-file on sys.path)
        if (path == here or path.startswith(here + os.sep)) and os.path.lexists(path):
            seen.append(path)
sys.addaudithook(hook)
from pmfsm.cli import main
code = main(sys.argv[1:])
with open(os.environ["PMFSM_TEST_SEEN"], "w") as out:
    out.write("\\n".join(seen))
sys.exit(code)
"""
DECOYS = {  # what a careless loader would pick up in the working folder
    "scene_mjx.xml": "<mujoco><worldbody><geom name='decoy' size='1'/></worldbody></mujoco>",
    "go2_mjx.xml": "<mujoco model='decoy'/>",
    "go2.yaml": "name: decoy\nmjcf: scene_mjx.xml\n",
    "trot.fsm": "gait decoy\n",
    "vel.yaml": "name: decoy\n",
}


def _run(args: list[str], cwd: Path, env: dict | None = None) -> subprocess.CompletedProcess:
    import os

    return subprocess.run(args, cwd=cwd, capture_output=True, text=True, timeout=300,
                          env={**os.environ, **(env or {})})


def _snapshot(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}


@pytest.mark.slow  # ~45 s on 2 busy cores: a training and an eval process, each importing torch
def test_a_go2_checkpoint_evaluates_from_an_empty_folder_reading_nothing_there(tmp_path):
    models = tmp_path / "models"
    shutil.copytree(DATA, models / "unitree_go2")
    robot = models / "go2.yaml"
    assert main(["robot", "init", str(models / "unitree_go2" / "scene_mjx.xml"),
                 "--out", str(robot)]) == 0
    run = tmp_path / "run"
    trained = _run([sys.executable, "-m", "pmfsm", "train", "--agent", "pmfsm", "--task",
                    "train-flat", "--config", "smoke", "--robot", str(robot), "--out", str(run),
                    "--no-progress"], cwd=tmp_path)
    assert trained.returncode == 0, trained.stderr[-2000:]
    shutil.rmtree(models)  # the model's files are gone: only the checkpoint holds them
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    for name, text in DECOYS.items():
        (elsewhere / name).write_text(text)
    before = _snapshot(elsewhere)
    seen_file, result = tmp_path / "seen.txt", tmp_path / "eval.json"
    task = tmp_path / "vel_short.yaml"  # the stock vel task, 4 s episodes
    vel = (Path(__file__).parents[2] / "envs" / "vel.yaml").read_text()
    task.write_text(vel.replace("episode_seconds: 25", "episode_seconds: 4"))
    scored = _run([sys.executable, "-P", "-c", EVAL, "eval", str(run / "latest.pt"), "--task",
                   str(task), "--episodes", "1", "--json", str(result), "--no-progress"],
                  cwd=elsewhere, env={"PMFSM_TEST_SEEN": str(seen_file)})
    assert scored.returncode == 0, scored.stderr[-2000:]
    assert seen_file.read_text() == ""  # nothing in the working folder was opened or listed
    assert _snapshot(elsewhere) == before  # nor written (no MUJOCO_LOG.TXT, no runs/)
    record = json.loads(result.read_text())
    assert record["physics"]["timestep"]["used"] == 0.005  # the run's physics, recorded
    assert "go2" in json.dumps(record)  # scored on the checkpoint's own robot
