"""The one aggregator's parts (pmfsm/report): both eval JSON layouts a sweep reads, the IQM
and bootstrap interval per cell (torchrl), the probability of improvement; and that a cell
has the columns its caller names, in order."""
import pytest
import torch
from torchrl.collectors import bootstrap_estimate

from pmfsm.report import aggregate, stats


def test_headline_reads_the_summary_contract_and_the_older_layout():
    new = {"task": "per", "episodes": [{"distance": 3.0}, {"distance": 5.0}],
           "summary": {"metric": "D", "value": 4.0, "falls": 1, "success_rate": 0.5}, "mean": 9.0,
           "scenario_scheme": 2}
    old = {"task": "vel", "metric": "E_v", "mean": 0.2, "falls": 2, "episodes": 10}
    assert aggregate.headline(new) == {"metric": "D", "value": 4.0, "falls": 1,
                                       "success_rate": 0.5, "episodes": 2, "scenario_scheme": 2}
    assert aggregate.headline(old) == {"metric": "E_v", "value": 0.2, "falls": 2,  # scheme 1
                                       "success_rate": None, "episodes": 10, "scenario_scheme": 1}


def test_estimate_is_torchrls_iqm_bootstrap():
    values = [1.0, 2.0, 3.0, 4.0, 100.0]
    got = stats.estimate(values)
    assert got["iqm"] == pytest.approx(3.0)  # the 100 is trimmed
    ref = bootstrap_estimate(torch.tensor(values, dtype=torch.float64), statistic="iqm",
                             num_resamples=stats.RESAMPLES,
                             generator=torch.Generator().manual_seed(stats.SEED))
    assert got["ci_low"] == pytest.approx(float(ref["ci_low"]))
    assert got["ci_high"] == pytest.approx(float(ref["ci_high"]))
    assert got["ci_low"] <= got["iqm"] <= got["ci_high"]


def test_probability_of_improvement():
    better = stats.probability_of_improvement([5, 6, 7], [1, 2, 3], lower_is_better=False)
    assert better["p"] == 1.0 and better["ci_low"] == 1.0
    assert stats.probability_of_improvement([5, 6, 7], [1, 2, 3], True)["p"] == 0.0
    # x = [1, 3] against y = [2, 2]: x wins 2 of 4 pairs -> 0.5; ties count half
    assert stats.probability_of_improvement([1, 3], [2, 2], False)["p"] == 0.5
    assert stats.probability_of_improvement([2], [2], False)["p"] == 0.5
    mixed = stats.probability_of_improvement([1, 4, 6], [2, 3, 5], False)
    assert mixed["p"] == pytest.approx(5 / 9)
    assert 0 <= mixed["ci_low"] <= mixed["p"] <= mixed["ci_high"] <= 1


def test_cells_group_records_and_keep_the_callers_columns_in_order():
    records = [{"agent": a, "test": "per", "seed": s, "metric": "D", "value": v, "falls": f,
                "success_rate": None, "note": a.upper()}
               for a, s, v, f in [("x", 0, 3.0, 1), ("y", 0, 1.0, 0), ("x", 1, 5.0, 3)]]
    cells = aggregate.cells(records, ("agent", "test"),
                            ("note", "agent", "test", "n", "values", aggregate.ESTIMATE,
                             "mean_falls", "success_rate", "lower_is_better"))
    assert [c["agent"] for c in cells] == ["x", "y"]  # first appearance
    x = cells[0]
    assert list(x) == ["note", "agent", "test", "n", "values", "iqm", "ci_low", "ci_high", "mean_falls",
                       "success_rate", "lower_is_better"]
    assert (x["note"], x["n"], x["values"], x["mean_falls"]) == ("X", 2, [3.0, 5.0], 2.0)
    assert x["success_rate"] is None and x["lower_is_better"] is False
    for c in cells:
        c["metric"] = "D"  # higher is better
    (xy, yx) = aggregate.improvement(cells, ("test",), ("test",))
    assert (xy["test"], xy["x"], xy["y"], xy["p"]) == ("per", "x", "y", 1.0)
    assert list(xy)[:3] == ["test", "x", "y"] and yx["p"] == 0.0
