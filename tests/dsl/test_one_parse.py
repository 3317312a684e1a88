"""A `.fsm` expression is parsed once, with its file: lark's subtree of it travels in the IR
(`ir.Expression.tree`) and `pmfsm.dsl.expr` folds that subtree; only YAML values and the
default poses are parsed from text. Folding the kept subtree gives the same AST and the
same diagnostics, at the same file positions, as parsing the text again would."""
from __future__ import annotations

import pytest

from pmfsm.dsl import compile_checked, expr, ir, loader

SPEC = """\
gait probe
legs FL FR RL RR
matrix {
    T S S T
    S T T S
}
const k = 0.25 * (1 + 2)
const j = k / 3
pose extension: hip = hip_nom - j*A - 0.1*pitch, lift = max(h, 0.03)
pose support for front: hip = hip_nom + k*A, knee = -1.8 + 0.05*side
pose retraction: hip = 0.9 - 0.5 * A, lift = -0.02 + h / 4
"""


def _texts_parsed(monkeypatch) -> list[str]:
    parsed: list[str] = []
    real = expr._expression_tree
    monkeypatch.setattr(expr, "_expression_tree", lambda text: parsed.append(text) or real(text))
    return parsed


def test_fsm_expressions_are_not_parsed_again(monkeypatch):
    parsed = _texts_parsed(monkeypatch)
    checked = loader.check_text(SPEC, ".fsm", "probe.fsm")
    assert checked.ok, checked.diagnostics
    fsm = compile_checked(checked, "probe.fsm")
    defaults = {text for pose in ir.DEFAULT_POSES.values() for text in pose.values()}
    assert parsed and set(parsed) <= defaults  # the default poses only: they are text
    assert fsm.poses["FL"]["support"].knee == ["num", -1.8 + 0.05]  # side = +1 on FL
    assert fsm.poses["RL"]["extension"].lift == ["call", "max", [["var", "h"], ["num", 0.03]]]


def test_yaml_expressions_are_parsed_from_their_text(monkeypatch):
    parsed = _texts_parsed(monkeypatch)
    text = ("gait: probe\nlegs: [FL, FR]\nmatrix: [T S, S T]\nconstants: {k: 2 * 0.5}\n"
            "poses: {extension: {hip: 0.9 - k*A, lift: h}}\n")
    checked = loader.check_text(text, ".yaml", "probe.yaml")
    assert checked.ok, checked.diagnostics
    assert "2 * 0.5" in parsed and "0.9 - k*A" in parsed


@pytest.mark.parametrize("line, expected", [
    ("pose extension for RR: hip = hip_nom - 1.5*Q, lift = h", "E009"),
    ("pose extension for RR: hip = hip_nom - sqrtt(A), lift = h", "E124"),
    ("pose extension for RR: hip = hip_nom - 1e39*A, lift = h", "E012"),
    ("pose extension for RR: hip = hip_nom - 1/(A-A), lift = h", "E125"),
    ("const c = roll * 2", "E123"),
    ("const c = 1 / 0", "E010"),
    ("pose support for FL: hip = 0.9 + clip(A), knee = -1.8", "E124"),
])
def test_kept_subtree_and_reparsed_text_report_the_same(line, expected):
    """The same spans from the kept subtree (positions in the file) as from the text
    parsed on its own (positions mapped back into the file)."""
    text = SPEC + line + "\n"
    kept = loader.check_text(text, ".fsm", "probe.fsm").diagnostics
    spec = loader.parse_text(text, "probe.fsm", ".fsm")[0]
    exprs = [c.expr for c in spec.constants] + [
        getattr(p, f) for p in [*spec.poses.values(), *(o.pose for o in spec.overrides)]
        for f in ir.POSE_FIELDS if getattr(p, f) is not None]
    assert all(e.tree is not None for e in exprs)
    for e in exprs:
        e.tree = None  # as if it came from YAML: parsed from its text
    from pmfsm.dsl import validate

    again = validate.check_gait(spec, "probe.fsm")
    shown = lambda diags: [(d.code, d.message, d.span, d.hint) for d in diags]  # noqa: E731
    assert expected in [d.code for d in kept]
    assert shown(kept) == shown(again)
    bad = next(d for d in kept if d.code == expected)
    assert bad.span.line == text.count("\n") and bad.span.column > 1
