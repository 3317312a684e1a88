"""Table I from a sweep folder of stored evaluations (hand-made results, no training)."""
import json

import pytest

from pmfsm.train.table import aggregate, cell_values, find_runs
from pmfsm.train.table_render import render

VALUES = {  # agent -> STR D per seed: the reflex agent better on every seed
    "pmtg": [1.0, 2.0, 1.5], "pmtg-contact": [2.0, 2.5, 1.0],
    "pmfsm": [3.0, 2.0, 2.5], "pmfsm-reflex": [6.0, 5.0, 7.0],
}


def _sweep(tmp_path, values=VALUES):
    for agent, ds in values.items():
        for seed, d in enumerate(ds):
            f = tmp_path / "train-stairs" / agent / f"s{seed}"
            (f / "eval").mkdir(parents=True)
            (f / "params.json").write_text(json.dumps(
                {"agent": agent, "train_task": "train-stairs", "seed": seed, "frames": 100}))
            (f / "summary.json").write_text(json.dumps({"frames": 100}))
            (f / "latest.pt").write_bytes(b"")
            (f / "eval" / "str.json").write_text(json.dumps({"summary": {
                "metric": "D", "value": d, "falls": seed, "success_rate": 0.5,
                "distance_mean": d + 1, "velocity_error_mean": 0.1}}))
    (tmp_path / "train-stairs" / "pmtg" / "s9").mkdir()  # a run without params: ignored
    return find_runs(tmp_path)


def test_cells_hold_the_iqm_interval_falls_and_success(tmp_path):
    runs = _sweep(tmp_path)
    assert len(runs) == 12
    agg = aggregate(cell_values(runs), None)
    c = agg["cells"]["str/pmfsm-reflex"]
    assert c["n"] == 3 and c["values"] == [6.0, 5.0, 7.0] and c["seeds"] == [0, 1, 2]
    assert c["ci_low"] <= c["iqm"] <= c["ci_high"] and c["iqm"] == pytest.approx(6.0)
    assert c["falls_per_run"] == [0, 1, 2] and c["success_rate"] == 0.5


def test_probability_of_improvement_of_the_reflex_agent_on_str(tmp_path):
    agg = aggregate(cell_values(_sweep(tmp_path)), {"pmfsm": [0.2, 0.3], "pmtg": [0.5, 0.6]})
    by = {(p["test"], p["x"], p["y"]): p for p in agg["improvement"]}
    assert by["str", "pmfsm-reflex", "pmtg"]["p"] == 1.0  # every seed beats every seed
    assert by["str", "pmtg", "pmfsm-reflex"]["p"] == 0.0
    # ties count half: pmfsm [3, 2, 2.5] vs pmtg-contact [2, 2.5, 1]
    assert by["str", "pmfsm", "pmtg-contact"]["p"] == pytest.approx((3 + 1.5 + 2.5) / 9)
    # the push ladder: a lower fall rate is better
    assert by["per-ladder", "pmfsm", "pmtg"]["p"] == 1.0


def test_markdown_shows_every_agent_and_the_papers_values(tmp_path):
    agg = aggregate(cell_values(_sweep(tmp_path)), None)
    text = render(agg, 10, "SWEEP", "pmfsm table", None)
    row = next(line for line in text.splitlines() if line.startswith("| PM-FSM-reflex |"))
    assert "6.00 [" in row and "(n=3, falls 1.0, success 50%) | 5.34" in row
    assert "| str | PM-FSM-reflex | PMTG | 1.00 |" in text
    assert "— | 0.064" in row  # no VEL runs in this sweep


@pytest.mark.parametrize("damage", ['{"summary": {"value": 1', '{"summary": {"value": 1}}', "[]"])
def test_a_damaged_eval_json_is_an_error_naming_the_file(tmp_path, damage):
    from pmfsm.errors import UserError

    runs = _sweep(tmp_path)
    bad = tmp_path / "train-stairs" / "pmfsm" / "s1" / "eval" / "str.json"
    bad.write_text(damage)
    with pytest.raises(UserError) as info:
        cell_values(runs)
    assert str(bad) in str(info.value) and "--reevaluate" in info.value.hint


def test_a_half_written_run_is_skipped_and_a_damaged_one_named(tmp_path):
    from pmfsm.errors import UserError

    assert len(_sweep(tmp_path)) == 12
    (tmp_path / "train-stairs" / "pmfsm" / "s0" / "summary.json").unlink()  # still training
    assert len(find_runs(tmp_path)) == 11
    params = tmp_path / "train-stairs" / "pmfsm" / "s1" / "params.json"
    params.write_text('{"agent": "pmfsm", ')
    with pytest.raises(UserError, match="params.json: not a readable JSON file"):
        find_runs(tmp_path)
