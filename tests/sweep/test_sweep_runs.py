"""Run folders: params.json decides what a folder holds; a folder of another run is refused."""
import json
import subprocess
import sys
from pathlib import Path

from pmfsm.sweep.runs import PARAMS, plan, prepare_folder
from pmfsm.sweep.spec import grid, load_spec

REPO = Path(__file__).resolve().parents[2]
SMOKE = str(REPO / "configs" / "smoke.yaml")


def _spec(**extra):
    return load_spec(None, {"agents": ["pmfsm"], "tasks": ["train-flat"], "seeds": "0",
                            "frames": 1024, "config": SMOKE, **extra})


def test_params_record_the_run_and_its_overrides(tmp_path):
    spec = _spec(set={"learning_rate": [1e-4], "num_envs": [8]})
    (run,) = grid(spec)
    p = plan(tmp_path, spec, run, ("vel",))
    assert p.todo == "train" and p.folder == tmp_path / run.name
    assert p.params["config"]["learning_rate"] == 1e-4 and p.params["config"]["num_envs"] == 8
    assert p.params["frames"] == p.params["config"]["frames"] == 1024
    assert p.params["overrides"] == {"learning_rate": 1e-4, "num_envs": 8}
    prepare_folder(p)
    assert json.loads((p.folder / PARAMS).read_text()) == p.params
    assert "learning_rate: 0.0001" in (p.folder / "config.yaml").read_text()


def test_gait_and_reflex_files_are_hashed(tmp_path):
    gait = REPO / "gaits" / "trot.fsm"
    spec = _spec(agents=["pmfsm-reflex"], set={"gait.file": [str(gait)]})
    p = plan(tmp_path, spec, grid(spec)[0], ("vel",))
    import hashlib

    assert p.params["gait"] == {"path": str(gait),
                                "sha256": hashlib.sha256(gait.read_bytes()).hexdigest()}


def test_a_folder_with_other_params_is_refused_and_left_alone(tmp_path):
    spec = _spec()
    (run,) = grid(spec)
    folder = tmp_path / run.name
    folder.mkdir(parents=True)
    other = {**plan(tmp_path, spec, run, ("vel",)).params, "frames": 999}
    (folder / PARAMS).write_text(json.dumps(other))
    p = plan(tmp_path, spec, run, ("vel",))
    assert p.todo == "refused" and "(differs in: frames)" in p.reason
    # end to end: the sweep reports it, exits 1, touches nothing (and starts no Ray)
    r = subprocess.run([sys.executable, "-m", "pmfsm", "sweep", "--agents", "pmfsm", "--tasks",
                        "train-flat", "--seeds", "0", "--frames", "1024", "--config", SMOKE,
                        "--out", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "[     failed] train-flat/pmfsm/s0" in r.stdout and "other parameters" in r.stdout
    assert json.loads((folder / PARAMS).read_text()) == other
    assert sorted(q.name for q in folder.iterdir()) == [PARAMS]


def test_a_folder_with_files_but_no_params_is_refused(tmp_path):
    spec = _spec()
    (run,) = grid(spec)
    (tmp_path / run.name).mkdir(parents=True)
    (tmp_path / run.name / "latest.pt").write_bytes(b"x")
    assert plan(tmp_path, spec, run, ("vel",)).todo == "refused"
