"""What an experiment's report reads a run by (pmfsm/report): its eval JSONs pooled over
scenario seeds, strictly (a damaged or diagnostic file is an error naming it); the IQM and
bootstrap interval (torchrl), the probability of improvement, the exact permutation p."""
import json

import pytest
import torch
from torchrl.collectors import bootstrap_estimate

from pmfsm.errors import UserError
from pmfsm.report import aggregate, stats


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


def test_exact_permutation_p_of_an_ordering():
    # 5 vs 5 fully separated: 1 of the C(10, 5) = 252 relabellings is as extreme
    assert stats.permutation_test([6, 7, 8, 9, 10], [1, 2, 3, 4, 5], False) == {
        "perm_p": pytest.approx(1 / 252), "perm_exact": True}
    assert stats.permutation_test([1, 2, 3, 4, 5], [6, 7, 8, 9, 10], True)["perm_p"] == pytest.approx(1 / 252)
    # the wrong direction is never significant; identical groups are p > 0.5
    assert stats.permutation_test([1, 2, 3, 4, 5], [6, 7, 8, 9, 10], False)["perm_p"] == 1.0
    assert stats.permutation_test([1, 2, 3], [1, 2, 3], False)["perm_p"] > 0.5


def _eval(path, value=4.0, falls=1, **more):
    path.write_text(json.dumps({"episodes": [{}] * 20, "summary": {
        "metric": "D", "value": value, "falls": falls, "stalls": 0,
        "success_rate": (20 - falls) / 20, "distance_mean": value,
        "velocity_error_mean": 0.1}, **more}))
    return path


def test_runs_pool_their_scenario_seeds(tmp_path):
    """Two scenario seeds of one run: episode-weighted value, falls and stalls summed."""
    paths = []
    for seed, (value, falls, stalls) in enumerate([(4.0, 2, 5), (6.0, 4, 3)]):
        path = tmp_path / f"str{seed}.json"
        path.write_text(json.dumps({"episodes": [{}] * 20, "summary": {
            "metric": "D", "value": value, "falls": falls, "stalls": stalls,
            "success_rate": (20 - falls - stalls) / 20, "distance_mean": value,
            "velocity_error_mean": 0.1}}))
        paths.append(path)
    s = aggregate.pooled_summary(paths)
    assert s["value"] == pytest.approx(5.0) and s["episodes"] == 40
    assert (s["falls"], s["stalls"]) == (6, 8) and s["success_rate"] == pytest.approx(26 / 40)


def test_a_run_recounts_stalls_from_its_episodes_where_an_old_summary_counted_overshoots(tmp_path):
    """An older eval JSON's summary.stalls counted every non-success alive at the end; the
    pooled summary recounts from the episodes: short of the target is a stall, past it an
    overshoot."""
    ep = lambda d, fell=False, ok=False: {"distance": d, "target_distance": 10.0,  # noqa: E731
                                          "fell": fell, "reached_end": ok}
    episodes = [ep(12.0), ep(4.0), ep(5.0), ep(9.9, ok=True), ep(2.0, fell=True)]
    path = tmp_path / "str.json"
    path.write_text(json.dumps({"episodes": episodes, "summary": {
        "metric": "D", "value": 6.0, "falls": 1, "stalls": 3, "success_rate": 0.2,
        "distance_mean": 6.6, "velocity_error_mean": 0.1}}))
    s = aggregate.pooled_summary([path])
    assert (s["falls"], s["stalls"], s["overshoots"]) == (1, 2, 1)


@pytest.mark.parametrize("damage", ['{"summary": {"value": 1', '{"summary": {"value": 1}}', "[]",
                                    '{"summary": {"metric": "D", "value": NaN}}'])
def test_a_damaged_eval_json_is_an_error_naming_the_file(tmp_path, damage):
    good, bad = _eval(tmp_path / "str-s0.json"), tmp_path / "str-s1.json"
    bad.write_text(damage)
    with pytest.raises(UserError) as info:
        aggregate.pooled_summary([good, bad])
    assert str(bad) in info.value.message and "--stage eval" in info.value.hint


@pytest.mark.parametrize("diagnostic", [{"policy": "stochastic"}, {"reflexes_swapped": True}])
def test_a_diagnostic_eval_is_refused_as_a_runs_score(tmp_path, diagnostic):
    """An eval of another policy (--stochastic) or prior (--reflex, --no-reflexes) is an
    error naming the file, never pooled into the run's score."""
    bad = _eval(tmp_path / "str-s0.json", **diagnostic)
    with pytest.raises(UserError, match=f"{bad} is a diagnostic eval"):
        aggregate.pooled_summary([bad])
