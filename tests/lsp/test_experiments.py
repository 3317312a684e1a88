"""Experiment files (docs/experiments.md) get the diagnostics of `pmfsm experiment`:
`pmfsm.experiment.spec.parse`'s located errors, each at its line and column with its
message and hint, for the text as the editor holds it; the stock experiments are clean."""
from __future__ import annotations

import shutil

import pytest

from lsp_helpers import REPO

VALID = """\
name: demo
train:
  seeds: 0-1
arms:
  a: {agent: pmfsm, train_on: [train-flat]}
  b: {agent: pmtg, train_on: [train-flat]}
tests:
  vel: {task: vel, trained_on: train-flat}
claims:
  - {id: c1, says: "a > b", test: vel, kind: confirmatory}
"""


def _one(diags):
    assert len(diags) == 1, [d.message for d in diags]
    return diags[0]


def _start(d):
    return d.range.start.line + 1, d.range.start.character + 1


def test_a_valid_experiment_has_no_diagnostics(client, workdir):
    (workdir / "exp").mkdir(exist_ok=True)
    (workdir / "exp/valid.yaml").write_text(VALID)
    assert list(client.diagnostics(client.open("exp/valid.yaml"))) == []


def test_the_stock_experiments_are_clean(client, workdir):
    shutil.copytree(REPO / "experiments", workdir / "experiments", dirs_exist_ok=True)
    for path in sorted((workdir / "experiments").glob("*.yaml")):
        uri = client.open(f"experiments/{path.name}")
        assert list(client.diagnostics(uri)) == [], path.name


@pytest.mark.parametrize("name, text, where, says", [
    ("key", VALID.replace("  seeds: 0-1\n", "  seeds: 0-1\n  sedes: 3\n"), (4, 3), "unknown key 'sedes'"),
    ("arm", VALID.replace('says: "a > b"', 'says: "a > zz"'), (10, 20), "unknown arm 'zz'"),
    ("yaml", VALID.replace("tests:\n", "tests:\n  - [\n"), None, "invalid YAML"),
])
def test_each_error_is_one_located_diagnostic_as_the_command_says(client, workdir, name,
                                                                 text, where, says):
    from pmfsm.experiment import spec
    from pmfsm.typed_yaml import TypedYAMLError

    (workdir / "exp").mkdir(exist_ok=True)
    path = workdir / f"exp/bad-{name}.yaml"
    path.write_text(text)
    with pytest.raises(TypedYAMLError) as err:  # the command's own reading of the file
        spec.load(path)
    (line, col, message), = err.value.problems
    uri = client.open(f"exp/bad-{name}.yaml", text)  # unsaved text: the same as the file here
    d = _one(client.diagnostics(uri))
    assert says in d.message and d.message.startswith(message)
    assert _start(d) == (line, col) and (where is None or where == (line, col))
    assert "hint: " in d.message and d.source == "pmfsm" and d.code
    client.close_document(uri)


def test_unsaved_text_is_checked_not_the_file(client, workdir):
    (workdir / "exp").mkdir(exist_ok=True)
    (workdir / "exp/edited.yaml").write_text(VALID)
    uri = client.open("exp/edited.yaml")
    assert list(client.diagnostics(uri)) == []
    client.change(uri, VALID.replace("test: vel", "test: nope"))
    d = _one(client.diagnostics(uri))
    assert "unknown test 'nope'" in d.message and _start(d) == (10, 35)
    client.change(uri, VALID)
    assert list(client.diagnostics(uri)) == []


def test_a_foreign_files_contents_are_never_echoed(client, workdir):
    (workdir / "exp").mkdir(exist_ok=True)
    secret = "TOP-SECRET-LINE hunter2"
    (workdir / "exp/secret.txt").write_text(f"{secret}\n{secret}: x\n")
    text = VALID.replace("agent: pmfsm,", "agent: pmfsm, gait: secret.txt, bogus: 1,") \
        .replace("seeds: 0-1", "seeds: 0-1\n  config: secret.txt")
    (workdir / "exp/foreign.yaml").write_text(text)
    diags = client.diagnostics(client.open("exp/foreign.yaml"))
    assert diags and all(secret not in d.message and "hunter2" not in str(d) for d in diags)


def test_other_yaml_gets_no_diagnostics(client, workdir):
    (workdir / "exp").mkdir(exist_ok=True)
    (workdir / "exp/task.yaml").write_text("arms: 3\nsomething: [\n")  # no tests/claims
    assert list(client.diagnostics(client.open("exp/task.yaml"))) == []
