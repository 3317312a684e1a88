"""The experiment file: typed, unknown keys refused, cross references checked, every problem
located (file:line:col, a caret) and exit 1 with no traceback; the stock files load."""
from __future__ import annotations

from pathlib import Path

import pytest

from pmfsm.cli import main
from pmfsm.experiment.spec import load
from pmfsm.typed_yaml import TypedYAMLError

ROOT = Path(__file__).resolve().parents[2]
GOOD = """\
name: mine
train: {seeds: 0-2}
arms:
  stock: {agent: pmfsm, train_on: [train-stairs]}
  mine: {agent: pmfsm, gait: trot_level, train_on: [train-stairs]}
tests:
  str: {task: str, trained_on: train-stairs, episodes: 4, scenario_seeds: [7]}
claims:
  - {id: mine-walks-further, says: mine > stock, test: str, kind: confirmatory}
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "exp.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("name", ["confirm", "table1"])
def test_the_committed_experiments_load(name):
    exp = load(ROOT / "experiments" / f"{name}.yaml")
    assert exp.claims and exp.arms


def test_a_ten_line_file_is_enough(tmp_path):
    exp = load(write(tmp_path, GOOD))
    assert exp.train.seeds == (0, 1, 2)
    assert exp.claims[0].sides == ("mine", ">", "stock")
    assert exp.arms_on("train-stairs") == ["stock", "mine"]


CASES = {  # what is wrong -> (the replacement, the message, the line it points at)
    "unknown key": (("  str: {task: str,", "  str: {tsk: str, task: str,"), "tsk", 7),
    "unknown arm in a claim": (("says: mine > stock", "says: mine > stok"), "unknown arm 'stok'", 9),
    "unknown test in a claim": (("test: str, kind", "test: vel, kind"), "unknown test 'vel'", 9),
    "test of an untrained task": (("trained_on: train-stairs, episodes", "trained_on: train-flat, episodes"),
                                  "no arm trains on 'train-flat'", 7),
    "bad claim syntax": (("says: mine > stock", "says: mine beats stock"), "ARM > ARM", 9),
    "bad seeds": (("seeds: 0-2", "seeds: 5-2"), "bad seed", 2),
    "reflexes without the reflex agent": (("gait: trot_level,", "gait: trot_level, reflexes: [upstairs],"),
                                          "reflexes are for the pmfsm-reflex agent", 5),
    "unknown config key": (("{agent: pmfsm, train_on", "{agent: pmfsm, overrides: {learning_rat: 1}, train_on"),
                           "learning_rate", 4),
    "bad kind": (("kind: confirmatory", "kind: sure"), "confirmatory", 9),
}


@pytest.mark.parametrize("case", CASES)
def test_each_problem_is_located(tmp_path, case, capsys):
    (old, new), message, line = CASES[case]
    assert old in GOOD
    path = write(tmp_path, GOOD.replace(old, new))
    with pytest.raises(TypedYAMLError) as err:
        load(path)
    located = [(ln, msg) for ln, _, msg in err.value.problems]
    assert any(ln == line and message in msg for ln, msg in located), located
    assert main(["experiment", "status", str(path)]) == 1
    shown = capsys.readouterr().err
    assert f"{path}:{line}:" in shown and "^" in shown and "Traceback" not in shown


def test_a_missing_or_foreign_file_is_refused(tmp_path, capsys):
    assert main(["experiment", "status", str(tmp_path / "none.yaml")]) == 1
    assert "not found" in capsys.readouterr().err
    secret = tmp_path / "secret.txt"
    secret.write_text("root:$6$hash-that-must-not-leak\n")
    assert main(["experiment", "status", str(secret)]) == 1
    assert "hash-that-must-not-leak" not in capsys.readouterr().err


def test_the_schema_describes_the_file(capsys):
    assert main(["schema", "--kind", "experiment"]) == 0
    out = capsys.readouterr().out
    assert '"claims"' in out and '"arms"' in out


@pytest.mark.parametrize("old, new, line, message", [
    ("gait: trot_level,", "gait: nothere.fsm,", 5, "gait spec file not found"),
    ("mine: {agent: pmfsm, gait", "mine: {agent: pmfsm-reflex, reflexes: [upstair], gait", 5,
     "unknown reflex spec 'upstair'"),
])
def test_a_file_an_arm_names_is_located_where_it_is_named(tmp_path, old, new, line, message):
    """Resolving an arm's files happens after loading; a missing one still points at its key,
    with paths relative to the experiment file (not the working folder)."""
    from pmfsm.experiment.runs import plan_runs

    exp = load(write(tmp_path, GOOD.replace(old, new)))
    with pytest.raises(TypedYAMLError) as err:
        plan_runs(exp, "0" * 40)
    (ln, _, msg), = err.value.problems
    assert ln == line and message in msg
    assert "working directory" not in err.value.render()
