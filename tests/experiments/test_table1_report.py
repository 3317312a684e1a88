"""`pmfsm experiment report experiments/table1.yaml` rebuilds Table I from the committed runs,
cell for cell: every trained cell equals the one the former table command wrote before the
runs moved into the experiment's layout (results/experiments/table1/reference-table1.json)."""
from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FILE = ROOT / "experiments" / "table1.yaml"
REFERENCE = ROOT / "results" / "experiments" / "table1" / "reference-table1.json"
# the reference table's arm ids (<agent>[@<gait stem>[+<reflex stem>...]]) -> the experiment's arm names
ARMS = {"pmtg": "pmtg", "pmtg-contact": "pmtg-contact", "pmfsm": "pmfsm",
        "pmfsm-reflex": "pmfsm-reflex", "pmtg@tg-trot-a0.3": "pmtg-a0.3",
        "pmfsm@trot_level": "pmfsm-level",
        "pmfsm-reflex@trot_level+upstairs": "pmfsm-reflex-level"}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    from pmfsm.cli import main

    out = tmp_path_factory.mktemp("report")
    assert main(["experiment", "report", str(FILE), "--out", str(out)]) == 0
    return json.loads((out / "report.json").read_text()), (out / "report.md").read_text()


def test_every_cell_of_the_committed_table_is_rebuilt(report):
    rep, _ = report
    reference = json.loads(REFERENCE.read_text())["cells"]
    assert len(reference) == 19
    for key, ref in reference.items():
        test, arm_id = key.split("/", 1)
        cell = rep["tests"][test][ARMS[arm_id]][""]
        assert cell["seeds"] == ref["seeds"], key
        assert cell["values"] == pytest.approx(ref["values"], rel=0, abs=0), key
        for k in ("iqm", "ci_low", "ci_high"):  # torch's float64 bootstrap: a tolerance
            assert cell[k] == pytest.approx(ref[k], rel=1e-9, abs=1e-12), (key, k)
        n = ref["n"]
        assert cell["n"] == n
        assert cell["falls"] == pytest.approx(sum(ref["falls_per_run"]) / n), key
        assert cell["stalls"] == pytest.approx(sum(ref["stalls_per_run"]) / n), key
        assert cell["success_rate"] == pytest.approx(ref["success_rate"]), key
        assert cell["episodes"] == ref["episodes_per_run"][0] == 40


def test_claims_match_the_committed_p_values(report):
    """The exact permutation p of each claim the two tables share is the same number."""
    rep, _ = report
    reference = {(r["test"], r["x"], r["y"]): r for r in
                 json.loads(REFERENCE.read_text())["improvement"]}
    back = {v: k for k, v in ARMS.items()}
    checked = 0
    for claim in rep["claims"]:
        x, _, y = claim["says"].split()
        ref = reference.get((claim["test"], back[x], back[y]))
        if ref is not None:
            assert claim["perm_p"] == pytest.approx(ref["perm_p"]), claim["id"]
            assert claim["p"] == pytest.approx(ref["p"]), claim["id"]
            checked += 1
    assert checked == len(rep["claims"]) == 5


def test_the_report_names_what_is_not_clean(report):
    """The ported study's evals came from several commits: the report says so per test,
    and no verdict is claimed for an exploratory claim."""
    rep, md = report
    assert "Evaluated by more than one code commit" in md
    assert all(not math.isnan(c["perm_p"]) for c in rep["claims"])
    assert {c["kind"] for c in rep["claims"]} == {"exploratory"}
    assert all(c["verdict"].startswith("exploratory") for c in rep["claims"])
