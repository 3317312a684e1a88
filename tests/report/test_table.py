"""Table I from a sweep folder of stored evaluations (hand-made results, no training)."""
import json

import pytest

from pmfsm.report.render import render_table
from pmfsm.report.table import aggregate, find_runs, run_summaries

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
            (f / "progress.csv").write_text("frames,reward_per_step,falls,episode_length\n"
                                            "50,0.1,3,10\n100,0.2,1,12\n")
    (tmp_path / "train-stairs" / "pmtg" / "s9").mkdir()  # a run without params: ignored
    return find_runs(tmp_path)


def test_cells_hold_the_iqm_interval_falls_and_success(tmp_path):
    runs = _sweep(tmp_path)
    assert len(runs) == 12
    agg = aggregate(run_summaries(runs), None)
    c = agg["cells"]["str/pmfsm-reflex"]
    assert c["n"] == 3 and c["values"] == [6.0, 5.0, 7.0] and c["seeds"] == [0, 1, 2]
    assert c["ci_low"] <= c["iqm"] <= c["ci_high"] and c["iqm"] == pytest.approx(6.0)
    assert c["falls_per_run"] == [0, 1, 2] and c["success_rate"] == 0.5


def test_probability_of_improvement_of_the_reflex_agent_on_str(tmp_path):
    agg = aggregate(run_summaries(_sweep(tmp_path)), {"pmfsm": [0.2, 0.3], "pmtg": [0.5, 0.6]})
    by = {(p["test"], p["x"], p["y"]): p for p in agg["improvement"]}
    assert by["str", "pmfsm-reflex", "pmtg"]["p"] == 1.0  # every seed beats every seed
    assert by["str", "pmtg", "pmfsm-reflex"]["p"] == 0.0
    # ties count half: pmfsm [3, 2, 2.5] vs pmtg-contact [2, 2.5, 1]
    assert by["str", "pmfsm", "pmtg-contact"]["p"] == pytest.approx((3 + 1.5 + 2.5) / 9)
    # the push ladder: a lower fall rate is better
    assert by["per-ladder", "pmfsm", "pmtg"]["p"] == 1.0


def test_markdown_shows_every_agent_and_the_papers_values(tmp_path):
    agg = aggregate(run_summaries(_sweep(tmp_path)), None)
    text = render_table(agg, 10, "SWEEP", "pmfsm table", None)
    row = next(line for line in text.splitlines() if line.startswith("| PM-FSM-reflex |"))
    assert "6.00 [" in row and "(n=3, falls 1.0, success 50%) | 5.34" in row
    # every seed better, but 3 vs 3 runs cannot give an exact permutation p below 1/20
    claim = next(line for line in text.splitlines() if line.startswith("| str | PM-FSM-reflex > PMTG |"))
    assert "| 1.00 |" in claim and "| 0.050 |" in claim and claim.endswith("| no ordering |")
    assert "— | 0.064" in row  # no VEL runs in this sweep


@pytest.mark.parametrize("damage", ['{"summary": {"value": 1', '{"summary": {"value": 1}}', "[]"])
def test_a_damaged_eval_json_is_an_error_naming_the_file(tmp_path, damage):
    from pmfsm.errors import UserError

    runs = _sweep(tmp_path)
    bad = tmp_path / "train-stairs" / "pmfsm" / "s1" / "eval" / "str.json"
    bad.write_text(damage)
    with pytest.raises(UserError) as info:
        run_summaries(runs)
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


def test_exact_permutation_p_of_an_ordering():
    from pmfsm.report.stats import permutation_test

    # 5 vs 5 fully separated: 1 of the C(10, 5) = 252 relabellings is as extreme
    assert permutation_test([6, 7, 8, 9, 10], [1, 2, 3, 4, 5], False) == {
        "perm_p": pytest.approx(1 / 252), "perm_exact": True}
    assert permutation_test([1, 2, 3, 4, 5], [6, 7, 8, 9, 10], True)["perm_p"] == pytest.approx(1 / 252)
    # the wrong direction is never significant; identical groups are p > 0.5
    assert permutation_test([1, 2, 3, 4, 5], [6, 7, 8, 9, 10], False)["perm_p"] == 1.0
    assert permutation_test([1, 2, 3], [1, 2, 3], False)["perm_p"] > 0.5


def test_runs_pool_their_scenario_seeds(tmp_path):
    """Two scenario seeds of one run: episode-weighted value, falls and stalls summed."""
    import json as _json

    from pmfsm.report.aggregate import pooled_summary

    paths = []
    for seed, (value, falls, stalls) in enumerate([(4.0, 2, 5), (6.0, 4, 3)]):
        path = tmp_path / f"str{seed}.json"
        path.write_text(_json.dumps({"episodes": [{}] * 20, "summary": {
            "metric": "D", "value": value, "falls": falls, "stalls": stalls,
            "success_rate": (20 - falls - stalls) / 20, "distance_mean": value,
            "velocity_error_mean": 0.1}}))
        paths.append(path)
    s = pooled_summary(paths)
    assert s["value"] == pytest.approx(5.0) and s["episodes"] == 40
    assert (s["falls"], s["stalls"]) == (6, 8) and s["success_rate"] == pytest.approx(26 / 40)


def test_a_run_recounts_stalls_from_its_episodes_where_an_old_summary_counted_overshoots(tmp_path):
    """An older eval JSON's summary.stalls counted every non-success alive at the end; the
    table recounts from the episodes: short of the target is a stall, past it an overshoot."""
    import json as _json

    from pmfsm.report.aggregate import pooled_summary

    ep = lambda d, fell=False, ok=False: {"distance": d, "target_distance": 10.0,  # noqa: E731
                                          "fell": fell, "reached_end": ok}
    episodes = [ep(12.0), ep(4.0), ep(5.0), ep(9.9, ok=True), ep(2.0, fell=True)]
    path = tmp_path / "str.json"
    path.write_text(_json.dumps({"episodes": episodes, "summary": {
        "metric": "D", "value": 6.0, "falls": 1, "stalls": 3, "success_rate": 0.2,
        "distance_mean": 6.6, "velocity_error_mean": 0.1}}))
    s = pooled_summary([path])
    assert (s["falls"], s["stalls"], s["overshoots"]) == (1, 2, 1)


def test_a_missing_eval_json_is_an_error_not_a_silent_evaluation(tmp_path, capsys):
    """`pmfsm table` never scores a checkpoint with this checkout's code unasked: a missing
    scenario seed's eval JSON is named, with the frozen-commit script and the flag as the
    hint, and nothing is written, neither into the runs nor to --out."""
    from pmfsm.cli import main

    _sweep(tmp_path / "sweep")
    before = sorted(p for p in (tmp_path / "sweep").rglob("*"))
    code = main(["table", "--sweep", str(tmp_path / "sweep"), "--scenario-seeds", "0,1",
                 "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and "12 eval JSON(s) missing" in err and "str.seed1.json" in err
    assert "pmfsm eval CKPT --task T --scenario-seed S" in err and "--evaluate-missing" in err and "Traceback" not in err
    assert sorted(p for p in (tmp_path / "sweep").rglob("*")) == before
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("diagnostic", [{"policy": "stochastic"}, {"reflexes_swapped": True}])
def test_a_diagnostic_eval_in_a_run_folder_is_refused(tmp_path, capsys, diagnostic):
    """An eval of another policy (--stochastic) or prior (--reflex, --no-reflexes) written
    where Table I reads the run's score is an error naming the file, not a cell."""
    from pmfsm.cli import main

    _sweep(tmp_path / "sweep")
    bad = tmp_path / "sweep" / "train-stairs" / "pmfsm" / "s1" / "eval" / "str.json"
    bad.write_text(json.dumps({**json.loads(bad.read_text()), **diagnostic}))
    assert main(["table", "--sweep", str(tmp_path / "sweep"), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert f"{bad} is a diagnostic eval" in err and "Traceback" not in err
    assert not (tmp_path / "out" / "table1.md").exists()


def test_a_table_over_a_stairs_and_a_flat_sweep(tmp_path, capsys):
    """Several --sweep folders make one table (STR from one, VEL and PER from the other);
    a run found in two folders is an error, never a cell counted twice."""
    from pmfsm.cli import main

    _sweep(tmp_path / "stairs")
    flat = tmp_path / "flat" / "train-flat" / "pmtg" / "s0"
    (flat / "eval").mkdir(parents=True)
    for name in ("params.json", "summary.json", "latest.pt", "progress.csv"):
        (flat / name).write_bytes((tmp_path / "stairs" / "train-stairs" / "pmtg" / "s0" / name)
                                  .read_bytes().replace(b"train-stairs", b"train-flat"))
    for test, metric, value in (("vel", "E_v", 0.0421), ("per", "D", 10.44)):
        (flat / "eval" / f"{test}.json").write_text(json.dumps({"summary": {
            "metric": metric, "value": value, "falls": 0, "success_rate": 1.0,
            "distance_mean": 10.0, "velocity_error_mean": 0.05}}))
    out = tmp_path / "out"
    assert main(["table", "--sweep", str(tmp_path / "stairs"), str(tmp_path / "flat"),
                 "--out", str(out)]) == 0
    row = next(x for x in (out / "table1.md").read_text().splitlines() if x.startswith("| PMTG |"))
    assert "0.042 [" in row and "10.44 [" in row and "1.50 [" in row  # VEL, PER and STR
    capsys.readouterr()
    twice = main(["table", "--sweep", str(tmp_path / "stairs"), str(tmp_path / "stairs"),
                  "--out", str(tmp_path / "out2")])
    err = capsys.readouterr().err
    assert twice == 2 and "run train-stairs/pmfsm/s0 is in both" in err
    assert not (tmp_path / "out2").exists()


def test_each_agent_stands_beside_its_own_open_loop_prior(tmp_path):
    """--priors: PMTG-contact runs PMTG's prior (open-loop, no policy reads its contacts),
    so it is compared with PMTG's file; the reflex agent runs another prior than PM-FSM and
    gets no row from PM-FSM's file."""
    from pmfsm.report.render import load_priors

    runs = _sweep(tmp_path / "sweep")
    for agent, value in (("pmtg", 1.8), ("pmfsm", 2.2)):
        (tmp_path / f"{agent}-str.json").write_text(json.dumps({"best": {
            "metric": "D", "value": value, "falls": 3, "stalls": 1, "overshoots": 0,
            "success_rate": 0.0, "episodes": 40, "rho_raw": [1.0, 0.0, -1.0]}}))
    priors = load_priors(tmp_path)
    assert priors[("pmtg-contact", "str")]["shared_from"] == "pmtg"
    assert ("pmfsm-reflex", "str") not in priors
    text = render_table(aggregate(run_summaries(runs), None), 10, "s", "pmfsm table", None, priors)
    assert "| PMTG's best open-loop prior (also PMTG-contact's: the same prior) |" in text
    assert "| PMTG-contact's best open-loop prior" not in text
    rows = [x for x in text.splitlines() if x.startswith("| str | PMTG-contact | 1.800 |")]
    assert rows == ["| str | PMTG-contact | 1.800 | 1.833 | 2/3 | 0.500 |"]  # 2.0, 2.5 beat 1.8
    assert "| str | PM-FSM | 2.200 |" in text and "| str | PM-FSM-reflex |" not in text
    assert "| str | PM-FSM-reflex > PM-FSM |" in text


def test_the_half_impulse_is_none_beyond_the_ladder():
    """A logistic fit that crosses 50 % past the ladder's largest impulse is an
    extrapolation: reported as beyond the ladder (None), not as a number."""
    import torch

    from pmfsm.evaluate.robustness import fit_half_impulse

    impulse = torch.tensor([0.0, 10.0, 30.0, 60.0, 90.0] * 4)
    inside = torch.tensor([0, 0, 0, 1, 1] * 4, dtype=torch.bool)
    assert 30.0 < fit_half_impulse(impulse, inside) < 60.0
    rare = torch.zeros(20, dtype=torch.bool)
    rare[4] = True  # one fall at 90 N·s in 20 pushes: the fit crosses far beyond 90
    assert fit_half_impulse(impulse, rare) is None
