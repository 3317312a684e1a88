"""`pmfsm experiment run` and `report` for real, on a fresh clone of this checkout's HEAD:
two arms, two seeds, smoke-sized trainings on Ray, evaluations (a plain test and a riser
ladder), each arm's prior, then the report with its claim; a second run does nothing."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SMOKE = """\
name: smoke
train: {seeds: 0-1, config: smoke, frames: 256}
arms:
  tg: {agent: pmtg, train_on: [train-stairs]}
  fsm: {agent: pmfsm, gait: trot_level, train_on: [train-stairs]}
tests:
  str: {task: str, trained_on: train-stairs, episodes: 2, scenario_seeds: [3]}
  risers: {task: str, trained_on: train-stairs, episodes: 2, scenario_seeds: [3],
           ladder: {kind: riser, rises: [0.1]}}
priors: {levels: 2, episodes: 2, scenario_seeds: [900]}
claims:
  - {id: fsm-further, says: fsm > tg, test: str, kind: confirmatory}
  - {id: fsm-tall, says: fsm > tg, test: risers, rises_from: 0.1, kind: exploratory}
"""


def pmfsm(repo: Path, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(repo), "PMFSM_SIM_THREADS": "1"}
    return subprocess.run([sys.executable, "-m", "pmfsm", *args], cwd=repo, env=env,
                          capture_output=True, text=True, timeout=1800)


@pytest.mark.slow  # minutes: 4 trainings, 8 evaluations, 2 prior grids and 4 prior scores on Ray
def test_an_experiment_runs_resumes_and_reports(tmp_path):
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True,
                          text=True, check=True).stdout.strip()
    repo = tmp_path / "clone"
    subprocess.run(["git", "clone", "--quiet", "--shared", str(ROOT), str(repo)], check=True)
    (repo / "experiments" / "smoke.yaml").write_text(SMOKE)  # untracked: the tree stays clean
    done = pmfsm(repo, "experiment", "run", "experiments/smoke.yaml")
    assert done.returncode == 0, done.stderr[-3000:]
    root = repo / "results" / "experiments" / "smoke"
    for arm in ("tg", "fsm"):
        for seed in (0, 1):
            run = root / "runs" / arm / "train-stairs" / f"s{seed}"
            assert (run / "latest.pt").is_file()
            evals = json.loads((run / "evals.json").read_text())
            assert set(evals) == {"str-s3", "risers-rise10-s3"}
            assert evals["str-s3"]["provenance"]["commit"] == head
        assert (root / "priors" / arm / "risers-rise10.json").is_file()
    assert json.loads((root / "experiment.json").read_text())["eval_code"] == head
    again = pmfsm(repo, "experiment", "run", "experiments/smoke.yaml")
    assert again.returncode == 0 and "every training run is done" in again.stderr
    status = pmfsm(repo, "experiment", "status", "experiments/smoke.yaml")
    assert status.returncode == 0 and "4 trained" in status.stdout
    rep = pmfsm(repo, "experiment", "report", "experiments/smoke.yaml")
    assert rep.returncode == 0, rep.stderr[-2000:]
    report = json.loads((root / "report.json").read_text())
    claim = {c["id"]: c for c in report["claims"]}["fsm-further"]
    assert claim["n_x"] == claim["n_y"] == 2 and 0 < claim["perm_p"] <= 1
    assert claim["holm_p"] == claim["perm_p"]  # one confirmatory claim: Holm changes nothing
    assert (root / "risers.png").stat().st_size > 1000
    assert "| fsm-further (confirmatory) |" in (root / "report.md").read_text()
