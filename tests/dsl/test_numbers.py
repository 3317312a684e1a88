"""Non-finite and float32-unrepresentable numbers: refused, located, wherever they are written.

A number that is inf, NaN, beyond float32 or a nonzero below its normal range would reach
the physics as inf/NaN/0; a pose that is not finite somewhere in the modulation box too.
"""
from __future__ import annotations

from pathlib import Path

import pytest

from pmfsm.typed_yaml import TypedYAMLError

REPO = Path(__file__).resolve().parents[2]

GAIT = "gait g\nlegs FL FR\nmatrix {\n    T S\n    S T\n}\n"
GAIT_YAML = "gait: g\nlegs: [FL, FR]\nmatrix: [T S, S T]\n"


@pytest.mark.parametrize("line,code,column", [
    ("modulation {\n    f in [1.0, 1e309] Hz\n}", "E012", 16),
    ("modulation {\n    A in [-1e39, 0.5] rad\n}", "E012", 11),
    ("feedback_scale 1e309 rad", "E012", 16),
    ("tolerance 1e309 rad", "E012", 11),
    ("timeout 1e-320", "E012", 9),
    ("durations extension = 1e-40, retraction = 0.16, support = 0.5", "E012", 23),
    ("pose support: hip = 1e308", "E012", 21),
    ("pose support: hip = A * 1e39", "E012", 25),
    ("const big = 10^10^10", "E012", 13),
    ("const big = 1e30 * 1e30", "E012", 13),
    ("const z = 1/(2-2)", "E010", 11),
    ("pose support: hip = 1/(A-A)", "E125", 21),
    ("pose support: hip = 1/(A - 0.25)", "E125", 21),  # only at the box's centre
    ("pose support: hip = sqrt(A - 0.3)", "E125", 21),  # only at some corners
    ("pose support: lift = log(h)", "E124", 22),
    ("pose extension for front: hip = (-1)^A", "E125", 33),
])
def test_bad_numbers_in_fsm_are_located(diagnose, line, code, column):
    found = [d for d in diagnose(GAIT + line + "\n") if d.severity == "error"]
    assert [d.code for d in found] == [code], [d.message for d in found]
    assert (found[0].line, found[0].column) == (7 + line.count("\n") - (1 if "{" in line else 0),
                                                column)
    assert "(34," not in found[0].message and "Numerical result" not in found[0].message


@pytest.mark.parametrize("text,code,line", [
    ("modulation: {f: [1.0, 1e309]}", "E012", 4),
    ("tolerance: .inf", "E012", 4),
    ("timeout: .nan", "E012", 4),
    ("feedback_scale: 1e-320", "E012", 4),
    ("poses: {support: {hip: 1e308}}", "E012", 4),
    ("poses: {support: {hip: '1/(A-A)'}}", "E125", 4),
])
def test_bad_numbers_in_yaml_are_located(diagnose, text, code, line):
    found = [d for d in diagnose(GAIT_YAML + text + "\n", "s.yaml") if d.severity == "error"]
    assert [(d.code, d.line) for d in found] == [(code, line)], [d.message for d in found]


def test_reflex_amounts_and_counts_too(diagnose):
    reflex = ("reflex X\non contact during extension\nstep 1 {\n    lift self by 1e309 m\n"
              "    until steps 99999999999999999999999999999999999999999\n}\nresume retry\n")
    found = {(d.code, d.line) for d in diagnose(reflex, "r.fsm") if d.severity == "error"}
    assert {("E012", 4), ("E012", 5)} <= found


def test_a_finite_pose_over_a_wide_box_passes(diagnose):
    text = GAIT + "modulation {\n    A in [0.0, 1e30] rad\n}\npose support: hip = 0.9 + 0.5*A\n"
    assert [d for d in diagnose(text) if d.severity == "error"] == []


# ---- task, TG and config files ---------------------------------------------------------------
def _load(kind: str, path):
    from pmfsm.envs.task import load_task
    from pmfsm.runtime.tg_spec import load_tg_spec
    from pmfsm.train.config import load_config

    return {"task": load_task, "tg": load_tg_spec, "config": load_config}[kind](path)


@pytest.mark.parametrize("kind,key,stock", [
    ("task", "episode_seconds", "envs/train-flat.yaml"),
    ("config", "learning_rate", "configs/ppo.yaml"),
])
@pytest.mark.parametrize("value", ["1e309", ".nan", "-.inf", "'1e309'", "1e39", "1.0e-320"])
def test_typed_files_refuse_bad_numbers(tmp_path, kind, key, stock, value):
    text = (REPO / stock).read_text()
    lines = text.splitlines()
    (index,) = [i for i, ln in enumerate(lines) if ln.startswith(f"{key}:")]
    lines[index] = f"{key}: {value}"
    path = tmp_path / "copy.yaml"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(TypedYAMLError) as err:
        _load(kind, path)
    (diag,) = err.value.diagnostics
    assert (diag.code, diag.line, diag.column) == ("E012", index + 1, len(key) + 3)


def test_typed_files_refuse_bad_numbers_in_mappings(tmp_path):
    text = (REPO / "gaits/tg/trot.yaml").read_text()
    path = tmp_path / "tg.yaml"
    path.write_text(text.replace("FR: 0.5,", "FR: .nan,").replace("max: 3.0}", "max: 1e40}"))
    with pytest.raises(TypedYAMLError) as err:
        _load("tg", path)
    assert sorted((d.code, d.line) for d in err.value.diagnostics) == [("E012", 5), ("E012", 15)]
