"""The Ray path of `pmfsm experiment run`, for real and cheaply (a whole experiment is
test_experiment_run.py, slow): jobs run as tasks on a local Ray through pmfsm.cli.child,
each state change is printed, a failed job shows why with its log's tail; a dead cluster
address or a missing ray is refused in seconds, before anything is written."""
from __future__ import annotations

import sys
import time
from pathlib import Path

from pmfsm.cli import main
from pmfsm.experiment.driver import job, run_jobs
from pmfsm.experiment.engine import stop_file

REPO = Path(__file__).resolve().parents[2]
EXPERIMENT = """\
name: mine
train: {seeds: 0}
arms:
  stock: {agent: pmfsm, train_on: [train-stairs]}
tests:
  str: {task: str, trained_on: train-stairs, episodes: 2}
"""


def test_jobs_run_as_ray_tasks_and_a_failure_says_why(tmp_path, capsys):
    stop = stop_file(tmp_path)
    check = ["-m", "pmfsm", "compile", str(REPO / "gaits" / "trot.fsm"), "--check"]
    broken = ["-m", "pmfsm", "compile", str(tmp_path / "missing.fsm"), "--check"]
    specs = [job(name, tmp_path / name, "eval", [], {"check": cmd}, REPO, stop)
             for name, cmd in (("good", check), ("bad", broken))]
    assert run_jobs(specs, None, stop) == 1  # one job failed
    err = capsys.readouterr().err
    assert "[ evaluating] good" in err and "[       done] good" in err
    assert "[     failed] bad  `pmfsm compile` exited with code 2" in err
    assert "\n  | " in err and "missing.fsm:1:1: error[E006 file-not-found]" in err  # its log's tail
    log = (tmp_path / "good" / "eval" / "check.log").read_text()
    assert log.startswith(f"$ {sys.executable} -m pmfsm compile")
    assert not stop.exists()  # the driver's stop file goes with it


def _run(tmp_path, *flags) -> int:
    path = tmp_path / "mine.yaml"
    path.write_text(EXPERIMENT)
    return main(["experiment", "run", str(path), *flags])


def test_a_dead_cluster_address_fails_in_seconds_and_writes_nothing(tmp_path, capsys,
                                                                     monkeypatch):
    import socket

    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        address = f"127.0.0.1:{s.getsockname()[1]}"
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    t0 = time.monotonic()
    assert _run(tmp_path, "--address", address) == 1
    assert time.monotonic() - t0 < 20
    err = capsys.readouterr().err
    assert f"cannot reach the Ray cluster at {address}" in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.yaml"]


def test_without_ray_the_run_fails_before_writing_anything(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # as if the `cluster` extra were absent
    assert _run(tmp_path) == 1
    err = capsys.readouterr().err
    assert "needs ray, which is not installed" in err and "[cluster]" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.yaml"]
