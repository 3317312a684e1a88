"""Poses that read the body (roll, pitch) and the per-leg constants (side, fore): parsed in
both syntaxes, side/fore folded per leg from the groups, checked (E009, E010, E123, E125
over the modulation box and the body ranges), and nothing changes for specs without them."""
from __future__ import annotations

import math

from pmfsm.dsl import compile_file
from pmfsm.dsl.expr import evaluate

from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

HEAD = "gait g\nlegs FL FR RL RR\nmatrix {\n    T S S T\n    S T T S\n}\n"
LEVEL = HEAD + "pose support: lift = 0.1*side*roll - 0.2*fore*pitch\n"


def _lift(fsm, leg, state, **values):
    point = {"f": 2.0, "A": 0.3, "h": 0.05, "roll": 0.0, "pitch": 0.0, **values}
    return evaluate(fsm.poses[leg][state].lift, point)


def test_side_and_fore_fold_per_leg_from_the_derived_groups(spec):
    fsm = compile_file(spec(LEVEL))
    # roll > 0 (left side up): the left legs shorten, the right ones lengthen
    assert _lift(fsm, "FL", "support", roll=0.1) == 0.1 * 0.1
    assert _lift(fsm, "RR", "support", roll=0.1) == -0.1 * 0.1
    # pitch > 0 (nose down): the front legs lengthen, the rear ones shorten
    assert math.isclose(_lift(fsm, "FR", "support", pitch=0.1), -0.02)
    assert math.isclose(_lift(fsm, "RL", "support", pitch=0.1), 0.02)
    # folded: the table holds only the body variables, no side / fore
    text = fsm.to_json()
    assert '"side"' not in text and '"fore"' not in text and '"roll"' in text


def test_declared_groups_give_the_values_and_a_leg_in_neither_gets_zero(spec):
    fsm = compile_file(REPO / "gaits" / "hexapod_tripod.fsm")
    assert fsm.groups["middle"] == ("L2", "R2")
    text = (REPO / "gaits" / "hexapod_tripod.fsm").read_text()
    text = text.replace("pose support: hip = hip_nom + 0.5*A, lift = 0",
                        "pose support: lift = 0.1*fore + 0.01*side")
    fsm = compile_file(spec(text))
    values = {leg: round(_lift(fsm, leg, "support"), 12) for leg in fsm.legs}
    assert values == {"L1": 0.11, "L2": 0.01, "L3": -0.09, "R1": 0.09, "R2": -0.01,
                      "R3": -0.11}


def test_the_yaml_form_reads_the_same(spec):
    yaml = ("gait: g\nlegs: [FL, FR, RL, RR]\nmatrix: [T S S T, S T T S]\n"
            "poses: {support: {lift: '0.1*side*roll - 0.2*fore*pitch'}}\n")
    a = compile_file(spec(LEVEL, "a.fsm")).to_dict()
    b = compile_file(spec(yaml, "b.yaml")).to_dict()
    a.pop("source"), b.pop("source")
    assert a == b


def test_stock_gait_files_read_no_body_input():
    for path in sorted((REPO / "gaits").glob("*.fsm")):
        if path.stem == "trot_level":
            continue
        assert '"roll"' not in compile_file(path).to_json(), path


def test_side_without_left_and_right_groups_is_e009(diagnose):
    diags = diagnose(HEAD.replace("FL FR RL RR", "A B C D") + "pose support: lift = 0.01*side\n")
    [d] = [d for d in diags if d.severity == "error"]
    assert (d.code, d.line, d.column) == ("E009", 7, 22)
    assert "the gait has no groups left and right" in d.message
    assert "declare the groups" in d.hint


def test_a_misspelt_body_input_suggests_it_and_keeps_the_old_hints(diagnose):
    [d] = diagnose(HEAD + "pose support: lift = 0.1*rol\n")
    assert d.code == "E009" and d.hint == "did you mean 'roll'?"
    [d] = diagnose(HEAD + "pose support: hip = hip_nm + A\n")
    assert d.hint == "did you mean 'hip_nom'?"
    [d] = diagnose(HEAD + "pose support: hip = zzz\n")
    assert d.hint == "known names: f, A, h, hip_nom, knee_nom"


def test_constants_cannot_read_or_hide_the_body_inputs(diagnose):
    [d] = diagnose(HEAD + "const k = 0.1*roll\n")
    assert (d.code, d.line, d.column) == ("E123", 7, 15)
    assert "body input roll" in d.message
    [d] = diagnose(HEAD + "const side = 1\n")
    assert (d.code, d.line, d.column) == ("E010", 7, 7)
    assert "per-leg constant side" in d.message


def test_finiteness_is_checked_over_the_body_ranges_too(diagnose):
    [d] = diagnose(HEAD + "pose support: lift = sqrt(roll)\n")
    assert (d.code, d.line, d.column) == ("E125", 7, 22)
    assert "roll = -3.14159" in d.message and "pitch in [-pi/2, pi/2]" in d.hint
    # finite over the modulation box alone, infinite at the body's pitch limit
    [d] = diagnose(HEAD + "pose support: lift = h/(pitch - 1.5707963267948966)\n")
    assert d.code == "E125" and "pitch = 1.5708" in d.message


def test_finiteness_is_checked_per_leg_once_side_is_known(diagnose):
    [d] = diagnose(HEAD + "pose support: lift = 0.01/(side - 1)\n")
    assert (d.code, d.line) == ("E125", 7)
    assert "of leg FL" in d.message  # left legs divide by zero; right ones do not
