"""`pmfsm demo` and `pmfsm bench` run, and bad input gets a message, not a traceback."""
from __future__ import annotations

from pmfsm.cli import main
from pmfsm import assets


def test_demo_reports_distance_falls_and_states(capsys):
    assert main(["demo", "--seconds", "2"]) == 0
    out = capsys.readouterr().out
    assert "robot 0: distance" in out and "falls 0" in out
    for state in ("0.extension", "0.retraction", "1.extension", "1.retraction"):
        assert state in out


def test_demo_bad_task_file(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text((assets.folder("task") / "vel.yaml").read_text().replace("episode_seconds", "episode_secs"))
    assert main(["demo", "--task", str(bad)]) == 1
    err = capsys.readouterr().err
    assert f"{bad}:8:1: error[E003 unknown-key]: unknown key 'episode_secs'" in err
    assert "Traceback" not in err


def test_demo_missing_gait(capsys):
    assert main(["demo", "--gait", "no/such.fsm"]) == 1
    assert "gait spec file not found" in capsys.readouterr().err


def test_bench_runs_without_raw_physics(capsys):
    assert main(["bench", "--num-envs", "2", "--terrains", "flat", "--steps", "2", "--no-raw"]) == 0
    out = capsys.readouterr().out
    assert "flat" in out and "env/raw" in out
