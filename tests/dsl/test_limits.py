"""Hostile input, held to the limits of pmfsm.dsl.limits: alias bombs, depth, size, numbers.

Every YAML the project reads goes through the same loader, so each class is driven
through specs and through the typed loader of tasks, TG specs and configs.
"""
from __future__ import annotations

import math
from pathlib import Path

import pytest

from pmfsm.cli import main
from pmfsm.dsl import compile_file
from pmfsm.dsl.diagnostics import SpecError
from pmfsm.dsl.expr import evaluate
from pmfsm.dsl.fmt import format_text
from pmfsm.dsl.limits import MAX_FILE_BYTES
from pmfsm.errors import UserError
from pmfsm.typed_yaml import TypedYAMLError

REPO = Path(__file__).resolve().parents[2]
GAIT = "gait g\nlegs FL FR\nmatrix {\n    T S\n    S T\n}\n"
GAIT_YAML = "gait: g\nlegs: [FL, FR]\nmatrix: [T S, S T]\n"


def bomb(levels: int, width: int = 9, key: str = "a") -> str:
    """Nested aliases: width**levels values once expanded, a few hundred bytes written."""
    lines = [f"{key}0: &{key}0 [" + ", ".join(["lol"] * width) + "]"]
    lines += [f"{key}{i}: &{key}{i} [" + ", ".join([f"*{key}{i - 1}"] * width) + "]"
              for i in range(1, levels)]
    return "\n".join(lines) + "\n"


def typed_loaders():
    """(name, load(path)) for every typed YAML file kind: task, TG spec, config."""
    from pmfsm.envs.task import load_task
    from pmfsm.runtime.tg_spec import load_tg_spec
    from pmfsm.train.config import load_config

    return [("task", load_task), ("tg", load_tg_spec), ("config", load_config)]


def diagnostics_of(path: Path):
    with pytest.raises(SpecError) as err:
        compile_file(path)
    return err.value.diagnostics


# ---- aliases, size, depth: specs -------------------------------------------------------------
@pytest.mark.parametrize("levels,width", [(9, 9), (30, 2), (7, 50)])
def test_alias_bombs_in_a_spec_are_refused_at_the_alias(tmp_path, levels, width):
    path = tmp_path / "bomb.yaml"
    path.write_text(GAIT_YAML + bomb(levels, width))
    (diag,) = diagnostics_of(path)
    assert diag.code == "E014" and diag.line > 3  # an alias line, not the file's start
    assert path.read_text().splitlines()[diag.line - 1][diag.column - 1] == "*"


def test_aliases_that_stay_small_are_fine(tmp_path):
    path = tmp_path / "ok.yaml"
    path.write_text("gait: g\nlegs: &legs [FL, FR]\nmatrix: [T S, S T]\ngroups: {all2: *legs}\n")
    assert compile_file(path).groups["all2"] == ("FL", "FR")


def test_recursive_alias_is_a_located_yaml_error(tmp_path):
    path = tmp_path / "cycle.yaml"
    path.write_text(GAIT_YAML + "groups: &g {x: [*g]}\n")
    (diag,) = diagnostics_of(path)
    assert (diag.code, diag.line) == ("E002", 4) and "recursive" in diag.message


@pytest.mark.parametrize("depth", [101, 600, 5000])
def test_deep_yaml_is_refused_not_a_recursion_error(tmp_path, depth):
    path = tmp_path / "deep.yaml"
    path.write_text(GAIT_YAML + "poses: " + "[" * depth + "]" * depth + "\n")
    (diag,) = diagnostics_of(path)
    assert diag.code == "E013" and diag.line == 4


def test_yaml_at_the_depth_limit_is_read(tmp_path):
    path = tmp_path / "ok.yaml"  # the root mapping is level 1, so 99 lists fit
    path.write_text(GAIT_YAML + "description: " + "[" * 99 + "]" * 99 + "\n")
    codes = {d.code for d in diagnostics_of(path)}
    assert codes == {"E005"}  # a description must be a string: read, not refused


@pytest.mark.parametrize("suffix", [".fsm", ".yaml"])
def test_oversized_spec_is_refused(tmp_path, capsys, suffix):
    path = tmp_path / f"big{suffix}"
    path.write_text("# " + "x" * MAX_FILE_BYTES + "\n")
    assert main(["compile", "--check", str(path)]) == 1
    err = capsys.readouterr().err
    assert ":1:1: error[E014 too-large]" in err and "Traceback" not in err


# ---- aliases, size, depth: task, TG and config files ---------------------------------------
@pytest.mark.parametrize("kind", ["task", "tg", "config"])
@pytest.mark.parametrize("hostile,code", [
    (bomb(9), "E014"), ("x: " + "[" * 600 + "]" * 600 + "\n", "E013"),
    ("x: &x [*x]\n", "E002")])
def test_typed_files_hold_the_same_limits(tmp_path, kind, hostile, code):
    load = dict(typed_loaders())[kind]
    path = tmp_path / f"{kind}.yaml"
    path.write_text(hostile)
    with pytest.raises(TypedYAMLError) as err:
        load(path)
    (diag,) = err.value.diagnostics
    assert diag.code == code
    blamed = hostile.splitlines()[diag.line - 1][diag.column - 1]
    assert blamed == {"E014": "*", "E013": "[", "E002": "*"}[code]


@pytest.mark.parametrize("kind", ["task", "tg", "config"])
def test_oversized_typed_file_is_refused(tmp_path, kind):
    load = dict(typed_loaders())[kind]
    path = tmp_path / f"{kind}.yaml"
    path.write_text("# " + "x" * MAX_FILE_BYTES + "\n")
    with pytest.raises(UserError, match="limited to"):
        load(path)


# ---- expression depth ----------------------------------------------------------------------
@pytest.mark.parametrize("terms", [1, 2, 31, 32, 33, 1000, 5000])
def test_long_flat_sums_compile_and_keep_their_value(spec, terms):
    text = "h - " + " + ".join(["A"] * terms) + " - 0.5*f"  # h + (terms - 2) A - f/2
    fsm = compile_file(spec(GAIT + f"pose support: hip = {text}\n"))
    value = evaluate(fsm.poses["FL"]["support"].hip, {"f": 2.0, "A": 0.25, "h": 0.05})
    assert math.isclose(value, 0.05 + 0.25 * (terms - 2) - 1.0, abs_tol=1e-9)
    assert format_text(GAIT + f"pose support: hip = {text}\n")[0] is not None
    fsm.to_json()  # the compiled AST stays shallow enough to serialize


def test_long_products_and_quotients_keep_their_value(spec):
    text = "2" + " * A / A" * 600 + " / A * A / A"  # 2 / A
    fsm = compile_file(spec(GAIT + f"pose support: hip = {text}\n"
                            "modulation {\n    A in [0.5, 2.0] rad\n}\n"))
    assert math.isclose(evaluate(fsm.poses["FL"]["support"].hip, {"f": 1, "A": 1.5, "h": 0}),
                        2.0 / 1.5, rel_tol=1e-9)


@pytest.mark.parametrize("expression", [
    "(" * 1000 + "A" + ")" * 1000, "-" * 1000 + "A", "A^" * 1000 + "A",
    "sin(" * 1000 + "A" + ")" * 1000, "(" * 101 + "A" + ")" * 101])
@pytest.mark.parametrize("syntax", ["fsm", "yaml"])
def test_deep_nesting_is_refused_in_compile_and_fmt(spec, capsys, expression, syntax):
    if syntax == "fsm":
        path = spec(GAIT + f"pose support: hip = {expression}\n")
    else:
        path = spec(GAIT_YAML + f"poses: {{support: {{hip: '{expression}'}}}}\n", "s.yaml")
    (diag,) = diagnostics_of(path)
    assert diag.code == "E013" and diag.line == (7 if syntax == "fsm" else 4)
    if syntax == "fsm":
        assert main(["fmt", "--check", str(path)]) == 1
        assert "E013" in capsys.readouterr().err


def test_nesting_at_the_limit_compiles(spec):
    fsm = compile_file(spec(GAIT + "pose support: hip = " + "(" * 100 + "A" + ")" * 100 + "\n"))
    assert fsm.poses["FL"]["support"].hip == ["var", "A"]


def test_the_runtime_evaluates_a_long_sum():
    torch = pytest.importorskip("torch")
    from pmfsm.runtime.expr import ExprBank

    ast = compile_file_text(GAIT + "pose support: hip = " + " + ".join(["sin(A)"] * 3000) + "\n")
    bank = ExprBank([ast])
    rho = torch.tensor([[1.0, 0.3, 0.05]])
    assert torch.allclose(bank(rho), torch.tensor([[3000 * math.sin(0.3)]]), rtol=1e-4)


def compile_file_text(text: str):
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "s.fsm"
        path.write_text(text)
        return compile_file(path).poses["FL"]["support"].hip
