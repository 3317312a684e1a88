"""Arms of Table I: runs trained with other gait or reflex files get their own cells,
claims and prior, never pooled with the stock agent's seeds (hand-made results)."""
import json
import re

import pytest

from pmfsm.report import arms
from pmfsm.report.render import load_priors, render_table
from pmfsm.report.table import aggregate, find_runs_in, run_summaries

LEVEL = {"path": "/frozen/gaits/trot_level.fsm", "sha256": "ab"}
UR = [{"path": "/frozen/reflexes/upstairs.fsm", "sha256": "cd"}]


def _run(sweep, agent, seed, d, **specs):
    f = sweep / "train-stairs" / agent / f"s{seed}"
    (f / "eval").mkdir(parents=True)
    (f / "params.json").write_text(json.dumps(
        {"agent": agent, "train_task": "train-stairs", "seed": seed, "frames": 100, **specs}))
    (f / "summary.json").write_text(json.dumps({"frames": 100}))
    (f / "latest.pt").write_bytes(b"")
    (f / "progress.csv").write_text("frames,reward_per_step\n50,0.1\n100,0.2\n")
    (f / "eval" / "str.json").write_text(json.dumps({"summary": {
        "metric": "D", "value": d, "falls": 1, "success_rate": 0.25, "distance_mean": d,
        "velocity_error_mean": 0.1}}))


def _prior(path, agent, value, command):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"agent": agent, "task": "str", "command": command, "best": {
        "metric": "D", "value": value, "falls": 2, "stalls": 1, "overshoots": 0,
        "success_rate": 0.0, "episodes": 40, "rho_raw": [0.0, 0.0, 0.0]}}))


def test_an_arm_is_named_by_the_files_it_ran():
    assert arms.of_params({"agent": "pmfsm"}) == "pmfsm"
    arm = arms.of_params({"agent": "pmfsm-reflex", "gait": LEVEL, "reflexes": UR})
    assert arm == "pmfsm-reflex@trot_level+upstairs"
    assert arms.parts(arm) == ("pmfsm-reflex", "trot_level", ["upstairs"])
    assert arms.label(arm) == "PM-FSM-reflex on trot_level, reflexes upstairs"
    assert arms.of_params({"agent": "pmfsm-reflex", "reflexes": UR}) == "pmfsm-reflex@*+upstairs"
    assert arms.label("pmfsm-reflex@*+upstairs") == \
        "PM-FSM-reflex on its stock gait, reflexes upstairs"
    # a gait file named stock is a file like any other, not the stock gait
    assert arms.label(arms.of_params({"agent": "pmfsm", "gait": {"path": "g/stock.fsm"}})) == \
        "PM-FSM on stock"
    # a prior is the arm its command ran, wherever its file lies
    assert arms.of_prior("pmfsm-reflex", {"command": "pmfsm prior --agent pmfsm-reflex --task str "
                         "--gait gaits/trot_level.fsm --reflex reflexes/upstairs.fsm"}) == arm
    assert arms.of_prior("pmtg", {"command": "pmfsm prior --agent pmtg --task str"}) == "pmtg"
    assert arms.of_prior("pmfsm", {"command": "pmfsm prior --agent=pmfsm --gait=g/trot_level.fsm"}) \
        == "pmfsm@trot_level"
    # files written since record their spec files, as params.json does; the command is not read
    assert arms.of_prior("pmfsm", {"gait": {"path": "g/trot level.fsm".replace(" ", "_")},
                                   "reflexes": [], "command": "pmfsm prior --gait x"}) == \
        "pmfsm@trot_level"
    assert arms.ordered([arm, "pmfsm@trot_level", "pmfsm-reflex", "pmtg"]) == \
        ["pmtg", "pmfsm-reflex", "pmfsm@trot_level", arm]


@pytest.fixture
def table(tmp_path):
    stock, level = tmp_path / "stock", tmp_path / "level"
    for seed in range(3):
        _run(stock, "pmtg", seed, 5.0 + seed / 10)
        _run(stock, "pmfsm-reflex", seed, 3.0 + seed / 10)
        # the same agent and seeds in another folder: another arm, not a duplicate run
        _run(level, "pmfsm-reflex", seed, 8.0 + seed / 10, gait=LEVEL, reflexes=UR)
        _run(level, "pmfsm", seed, 7.0 + seed / 10, gait=LEVEL)
    return tmp_path, find_runs_in([stock, level])


def test_an_arms_seeds_are_its_own_cell_beside_the_stock_agent(table):
    _, runs = table
    cells = aggregate(run_summaries(runs), None)["cells"]
    assert cells["str/pmfsm-reflex"]["values"] == [3.0, 3.1, 3.2]
    assert cells["str/pmfsm-reflex@trot_level+upstairs"]["values"] == [8.0, 8.1, 8.2]
    assert cells["str/pmfsm@trot_level"]["n"] == 3


def test_an_arm_gets_its_rows_its_claims_and_its_own_prior(table):
    tmp_path, runs = table
    priors = tmp_path / "priors"
    _prior(priors / "pmfsm-reflex-str.json", "pmfsm-reflex", 2.5,
           "pmfsm prior --agent pmfsm-reflex --task str --rho 1,0,0")
    _prior(priors / "trot_level" / "pmfsm-reflex-str.json", "pmfsm-reflex", 7.5,
           "pmfsm prior --agent pmfsm-reflex --gait gaits/trot_level.fsm "
           "--reflex reflexes/upstairs.fsm --task str --rho 0,0,0")
    _prior(priors / "trot_level" / "pmfsm-str.json", "pmfsm", 9.0,
           "pmfsm prior --agent pmfsm --gait gaits/trot_level.fsm --task str --rho 0,0,0")
    loaded = load_priors(priors)
    assert loaded[("pmfsm-reflex@trot_level+upstairs", "str")]["best"]["value"] == 7.5
    assert loaded[("pmfsm-reflex", "str")]["best"]["value"] == 2.5
    text = render_table(aggregate(run_summaries(runs), None), 10, "s", "pmfsm table", None,
                        loaded)
    lines = text.splitlines()
    row = next(x for x in lines if x.startswith("| PM-FSM-reflex on trot_level, reflexes upstairs |"))
    assert "8.10 [" in row and row.endswith("| — |")  # no paper value for an arm
    assert any(x.startswith("| PM-FSM-reflex on trot_level, reflexes upstairs's best open-loop "
                            "prior | — |") and "7.50 (falls 2/40" in x for x in lines)
    start = lines.index("## The arms trained with other gait or reflex specs")
    arm_rows = lines[start:lines.index("## Each trained agent against its own open-loop prior")]
    claims = [x.split(" | ")[1] for x in arm_rows if x.startswith("| str |")]
    assert claims == ["PM-FSM on trot_level > PMTG", "PM-FSM on trot_level > PM-FSM-reflex",
                      "PM-FSM-reflex on trot_level, reflexes upstairs > PMTG",
                      "PM-FSM-reflex on trot_level, reflexes upstairs > PM-FSM-reflex",
                      "PM-FSM-reflex on trot_level, reflexes upstairs > PM-FSM on trot_level"]
    # each arm against its own prior: 8.0-8.2 beat 7.5; PM-FSM's 7.0-7.2 do not beat 9.0
    assert "| str | PM-FSM-reflex on trot_level, reflexes upstairs | 7.500 | 8.100 | 3/3 | 0.125 |" in text
    assert "| str | PM-FSM on trot_level | 9.000 | 7.100 | 0/3 | 1.000 |" in text


def test_two_priors_of_one_arm_are_an_error(tmp_path):
    from pmfsm.errors import UsageError

    command = "pmfsm prior --agent pmfsm --gait gaits/trot_level.fsm --task str"
    _prior(tmp_path / "a" / "pmfsm-str.json", "pmfsm", 1.0, command)
    _prior(tmp_path / "b" / "pmfsm-str.json", "pmfsm", 2.0, command)
    with pytest.raises(UsageError, match="are both the str prior of PM-FSM on trot_level"):
        load_priors(tmp_path)


@pytest.mark.parametrize("damage, message", [
    ("{not json", "not a readable JSON file"),
    ('{"command": 5, "best": {}}', "its command is a int, not a command line"),
    ('{"command": "pmfsm prior --gait \'x", "best": {}}', "No closing quotation"),
    ('{"command": "pmfsm prior --agent pmfsm"}', "a prior JSON without best.metric"),
    ('{"best": {"metric": "D", "value": 1}}', "without best.falls, best.stalls"),
    ('{"best": {"metric": "D", "value": "7.5", "falls": 0, "stalls": 0, "success_rate": 0, '
     '"rho_raw": [0, 0, 0]}}', "best.value = '7.5' (expected finite numbers"),
    ('{"best": {"metric": "D", "value": NaN, "falls": 0, "stalls": 0, "success_rate": 0, '
     '"rho_raw": [0, 0, 0]}}', "best.value = nan"),
    ('{"best": {"metric": "D", "value": 1, "falls": 0, "stalls": 0, "success_rate": 0, '
     '"rho_raw": "abc"}}', "best.rho_raw = abc"),
    ('{"agent": "pmtg", "best": {}}', "it holds a prior of 'pmtg', not pmfsm"),
    ('{"task": "vel", "best": {}}', "it holds a prior on 'vel', not str"),
])
def test_a_damaged_prior_is_named_with_no_traceback_and_no_table(table, capsys, damage, message):
    from pmfsm.cli import main

    tmp_path, _ = table
    bad = tmp_path / "priors" / "trot_level" / "pmfsm-str.json"
    bad.parent.mkdir(parents=True)
    bad.write_text(damage)
    out = tmp_path / "out"
    code = main(["table", "--sweep", str(tmp_path / "stock"), str(tmp_path / "level"),
                 "--priors", str(tmp_path / "priors"), "--out", str(out)])
    err = capsys.readouterr().err
    assert code != 0 and str(bad) in err and message in err, err
    assert "Traceback" not in err and not (out / "table1.md").exists()


@pytest.mark.parametrize("command, message", [
    ("pmfsm prior --agent pmfsm --gait", "gives --gait no value"),
    ("pmfsm prior --agent pmfsm --gait --reflex r.fsm", "gives --gait no value"),
    ("pmfsm prior --agent pmfsm --ga g/trot_level.fsm", "abbreviates an option (--ga)"),
    ("pmfsm prior --agent pmtg --task str", "scored --agent pmtg, not pmfsm"),
    ("pmfsm eval x.pt", "is not a `pmfsm prior` command"),
    ("pmfsm prior --agent pmfsm --gait 'g/a b.fsm'", "cannot name an arm"),
])
def test_a_prior_command_that_names_no_arm_is_an_error(command, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        arms.of_prior("pmfsm", {"command": command})


@pytest.mark.parametrize("params, message", [
    ({"gait": "/g/trot_level.fsm"}, "its gait is str"),
    ({"gait": [LEVEL]}, "its gait is list"),
    ({"gait": {"path": 5}}, "its gait file is 5, not a path"),
    ({"gait": {"path": ""}}, "its gait file is '', not a path"),
    ({"reflexes": "/r/upstairs.fsm"}, "its reflexes are"),
    ({"reflexes": ["/r/upstairs.fsm"]}, "its reflexes are"),
    ({"gait": {"path": "/g/trot+upstairs.fsm"}}, "cannot name an arm"),
    ({"gait": {"path": "/g/a|b.fsm"}}, "cannot name an arm"),
    ({"gait": {"path": "/"}}, "cannot name an arm"),
])
def test_a_damaged_spec_entry_in_params_is_an_error_naming_the_file(tmp_path, capsys, params,
                                                                    message):
    """Never read as the stock agent (its seeds pooled with the stock runs) nor as a
    misread arm name."""
    from pmfsm.cli import main

    _run(tmp_path / "s", "pmfsm", 0, 5.0, **params)
    assert main(["table", "--sweep", str(tmp_path / "s"), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert "params.json: " in err and message in err and "Traceback" not in err, err
    assert not (tmp_path / "out").exists()


def test_two_spec_files_of_one_name_are_not_one_arm(tmp_path, capsys):
    from pmfsm.cli import main

    _run(tmp_path / "a", "pmfsm", 0, 5.0, gait={"path": "/x/trot_level.fsm", "sha256": "11"})
    _run(tmp_path / "b", "pmfsm", 1, 6.0, gait={"path": "/y/trot_level.fsm", "sha256": "22"})
    assert main(["table", "--sweep", str(tmp_path / "a"), str(tmp_path / "b"),
                 "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "ran two different spec files named trot_level" in err and "Traceback" not in err


def test_damaged_numbers_and_logs_stop_the_table_before_anything_is_written(table, capsys):
    from pmfsm.cli import main

    tmp_path, _ = table
    sweeps = [str(tmp_path / "stock"), str(tmp_path / "level")]
    run = tmp_path / "level" / "train-stairs" / "pmfsm" / "s1"
    good = (run / "eval" / "str.json").read_text()
    (run / "eval" / "str.json").write_text(good.replace('"value": 7.1', '"value": NaN'))
    assert main(["table", "--sweep", *sweeps, "--out", str(tmp_path / "o1")]) == 1
    err = capsys.readouterr().err
    assert "str.json: summary.value = nan (expected a finite number)" in err, err
    (run / "eval" / "str.json").write_text(good)
    (run / "progress.csv").write_text("iteration,reward_per_step\n1,0.1\n")
    assert main(["table", "--sweep", *sweeps, "--out", str(tmp_path / "o2")]) == 1
    err = capsys.readouterr().err
    assert "progress.csv: not a readable training log (KeyError" in err and "Traceback" not in err
    assert not (tmp_path / "o1").exists() and not (tmp_path / "o2" / "table1.md").exists()
    assert main(["table", "--sweep", *sweeps, "--priors", str(tmp_path / "nope"),
                 "--out", str(tmp_path / "o3")]) == 2
    assert "--priors" in capsys.readouterr().err and not (tmp_path / "o3").exists()


def test_a_shared_mark_in_a_prior_file_is_ignored(tmp_path):
    (tmp_path / "pmtg-str.json").write_text(json.dumps({"shared_from": "pmfsm", "best": {
        "metric": "D", "value": 1.0, "falls": 0, "stalls": 0, "success_rate": 0.0,
        "rho_raw": [0, 0, 0]}}))
    priors = load_priors(tmp_path)
    assert "shared_from" not in priors[("pmtg", "str")]
    assert priors[("pmtg-contact", "str")]["shared_from"] == "pmtg"
