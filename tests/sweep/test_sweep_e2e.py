"""`pmfsm sweep` end to end on a local Ray, the real trainer and evaluator, tiny budgets:
2 agents x 2 seeds; Ctrl-C after the first run -> the next run checkpoints, exit 130; the
same command again -> only the other runs train (the interrupted one resumes); once more
-> nothing trains. One scenario in order (each step needs the folder the last one left)."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

REPO = Path(__file__).resolve().parents[2]
FRAMES = 2048  # 16 batches of 4 robots x 32 steps (configs/smoke.yaml)
RUNS = ["train-flat/pmfsm/s0", "train-flat/pmtg/s0", "train-flat/pmfsm/s1", "train-flat/pmtg/s1"]  # seeds outermost


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sweep")
    # the smoke budget, with a checkpoint every 2 batches so a run can be caught mid-way
    config = tmp / "smoke.yaml"
    lines = (REPO / "configs" / "smoke.yaml").read_text().splitlines()
    config.write_text("\n".join(l for l in lines if not l.startswith("checkpoint_every"))
                      + "\ncheckpoint_every: 256\n")
    spec = tmp / "sweep.yaml"  # one test task, one episode: the evaluations stay short
    spec.write_text("tests: {train-flat: [vel]}\nepisodes: 1\n")
    out = tmp / "out"
    args = [sys.executable, "-m", "pmfsm", "sweep", str(spec), "--agents", "pmfsm,pmtg",
            "--tasks", "train-flat", "--seeds", "0,1", "--frames", str(FRAMES),
            "--config", str(config), "--out", str(out),
            "--cpus-per-run", str(os.cpu_count())]  # one run at a time on any machine
    return args, out, tmp


def _wait_for(predicate, proc, timeout=240):
    deadline = time.monotonic() + timeout
    while not predicate():
        assert proc.poll() is None, "the sweep ended early"
        assert time.monotonic() < deadline, "timed out waiting"
        time.sleep(0.2)


def _frames(folder: Path) -> int:
    return json.loads((folder / "summary.json").read_text())["frames"]


@pytest.fixture(scope="module")
def interrupted(sweep):
    args, out, tmp = sweep
    log = tmp / "first.log"
    with log.open("w") as f:
        proc = subprocess.Popen(args, stdout=f, stderr=subprocess.STDOUT, cwd=REPO)
        second = out / RUNS[1]
        _wait_for(lambda: (second / "latest.pt").exists(), proc)
        proc.send_signal(signal.SIGINT)
        rc = proc.wait(timeout=240)
    frames = _frames(second) if (second / "summary.json").exists() else None
    return rc, log.read_text(), frames


def test_ctrl_c_checkpoints_the_running_training_and_exits_130(interrupted, sweep):
    rc, text, frames = interrupted
    _, out, _ = sweep
    assert rc == 130, text
    assert f"[       done] {RUNS[0]}" in text
    assert "stopping: running trainings checkpoint" in text
    assert f"[interrupted] {RUNS[1]}" in text, text
    assert all(f"[   training] {name}" not in text for name in RUNS[2:])
    ckpt = torch.load(out / RUNS[1] / "latest.pt", weights_only=True)  # whole, loadable
    assert ckpt["frames"] == frames
    agg = json.loads((out / "aggregate.json").read_text())
    assert [r["name"] for r in agg["runs"] if r["finished"]] == [RUNS[0]]
    assert not list(out.rglob("*.tmp*"))  # nothing half-written


@pytest.fixture(scope="module")
def resumed(interrupted, sweep):
    args, out, _ = sweep
    before = (out / RUNS[0] / "latest.pt").stat().st_mtime_ns
    r = subprocess.run(args, capture_output=True, text=True, cwd=REPO, timeout=600)
    return r, before


def test_rerun_trains_only_the_rest_and_resumes_the_interrupted(resumed, interrupted, sweep):
    r, first_mtime = resumed
    _, _, frames_at_stop = interrupted
    _, out, _ = sweep
    assert r.returncode == 0, r.stdout + r.stderr
    assert f"[    skipped] {RUNS[0]}" in r.stdout
    assert f"[   training] {RUNS[0]}" not in r.stdout
    assert (out / RUNS[0] / "latest.pt").stat().st_mtime_ns == first_mtime
    for name in RUNS[2:]:
        assert f"[       done] {name}" in r.stdout
    train_log = (out / RUNS[1] / "train.log").read_text()
    if frames_at_stop is not None and frames_at_stop < FRAMES:  # stopped mid-way: resumed
        assert "resumes its checkpoint" in r.stdout
        commands = [line for line in train_log.splitlines() if line.startswith("$ ")]
        assert len(commands) == 2 and commands[-1].endswith(" --resume")
    for name in RUNS:
        folder = out / name
        assert _frames(folder) >= FRAMES and (folder / "latest.pt").is_file()
        result = json.loads((folder / "eval" / "vel.json").read_text())
        assert result["task"] == "vel"
        assert json.loads((folder / "params.json").read_text())["seed"] == int(name[-1])
    agg = json.loads((out / "aggregate.json").read_text())
    assert all(run["finished"] for run in agg["runs"])
    cells = {c["agent"]: c for c in agg["cells"]}
    assert set(cells) == {"pmfsm", "pmtg"} and all(c["n"] == 2 for c in cells.values())
    assert "| pmfsm | " in (out / "aggregate.md").read_text()


def test_third_run_trains_nothing(resumed, sweep):
    args, out, _ = sweep
    mtimes = {n: (out / n / "latest.pt").stat().st_mtime_ns for n in RUNS}
    r = subprocess.run(args, capture_output=True, text=True, cwd=REPO, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.count("[    skipped]") == 4
    assert "[     queued]" not in r.stdout and "[   training]" not in r.stdout
    assert "sweep: 4/4 done (4 already)" in r.stdout
    assert mtimes == {n: (out / n / "latest.pt").stat().st_mtime_ns for n in RUNS}
