"""A run's id is the sha256 of what makes it (pmfsm.experiment.runs): the committed runs of
confirm.yaml keep the ids their run.yaml recorded, so no change to how a spec file is hashed
or an override is set (pmfsm.experiment.values) can silently make a finished run new."""
from __future__ import annotations

from pathlib import Path

import yaml

from pmfsm.experiment import runs as R
from pmfsm.experiment.spec import load

ROOT = Path(__file__).resolve().parents[2]


def test_the_committed_runs_keep_their_ids():
    exp = load(ROOT / "experiments" / "confirm.yaml")
    root = R.results_root(exp)
    checked = 0
    for run in R.plan_runs(exp, exp.code):
        record = R.run_folder(root, run) / R.RUN_FILE
        if record.is_file():
            assert yaml.safe_load(record.read_text())["id"] == run.id, run.name
            checked += 1
    assert checked >= 45  # the runs committed with the file's first results
