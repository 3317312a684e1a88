"""A spec is validated once: `validate.validate_gait` returns what it resolved (constants,
groups, every leg's poses: `resolve.Resolved`, kept as `loader.Checked.resolved`) and
`compile_gait` builds the table from that, without parsing, folding or checking again.
The scalar gait keys are declared once (`schema.GAIT_SCALARS`)."""
from __future__ import annotations

import dataclasses

import pytest

from pmfsm.dsl import compile_checked, ir, loader, resolve, schema, validate
from pmfsm.dsl.compile import compile_gait
from pmfsm.dsl.compiled import CompiledFSM


@pytest.fixture(scope="module")
def checked():
    return loader.check("gaits/trot.fsm", ("reflexes/upstairs.fsm",))


def test_validation_returns_what_compilation_needs(checked):
    res = checked.resolved
    assert isinstance(res, resolve.Resolved) and checked.ok
    assert res.constants["hip_nom"] == 0.9 and res.groups["front"] == ("FL", "FR")
    assert set(res.poses) == {"FL", "FR", "RL", "RR"}
    assert res.poses["FL"]["retraction"]["lift"] == ["num", -0.05]


def test_compiling_checks_and_folds_nothing_again(checked, monkeypatch):
    calls = []
    for module, name in [(resolve, "parse_expression"), (resolve, "leg_poses"),
                         (resolve, "constants"), (resolve, "groups"),
                         (validate, "validate_gait"), (validate, "leg_poses")]:
        real = getattr(module, name)
        monkeypatch.setattr(module, name, lambda *a, _n=name, _r=real, **k:
                            calls.append(_n) or _r(*a, **k))
    fsm = compile_checked(checked, "gaits/trot.fsm")
    assert calls == [] and fsm.poses["FL"]["retraction"].lift == ["num", -0.05]


def test_an_ir_built_without_the_loader_compiles_to_the_same_table(checked):
    """compile_gait without `resolved` (an IR made in Python) validates it first."""
    assert compile_gait(checked.spec, checked.reflexes).to_json() == \
        compile_gait(checked.spec, checked.reflexes, checked.resolved).to_json()


def test_check_text_keeps_the_resolution_too():
    text = "gait g\nlegs FL FR\nmatrix {\n T S\n S T\n}\nconst k = 2 * 0.25\n"
    got = loader.check_text(text)
    assert got.ok and got.resolved.constants["k"] == 0.5
    assert compile_checked(got, "g.fsm").legs == ("FL", "FR")


def test_each_scalar_gait_key_is_declared_once_and_reaches_the_table():
    gait = {f.name: f for f in dataclasses.fields(CompiledFSM)}
    text = "gait g\nlegs FL FR\nmatrix {\n T S\n S T\n}\n"
    for i, name in enumerate(schema.GAIT_SCALARS, start=1):
        assert name in ir.GaitSpec.model_fields and name in gait
        assert name in schema.KEYS["gait"][0] and name in schema.GAIT["properties"]
        text += f"{name} {0.5 + i}\n"
    fsm = compile_checked(loader.check_text(text), "g.fsm")
    assert [getattr(fsm, n) for n in schema.GAIT_SCALARS] == \
        [0.5 + i for i in range(1, len(schema.GAIT_SCALARS) + 1)]


def test_scalar_bounds_come_from_the_declaration():
    text = "gait g\nlegs FL FR\nmatrix {\n T S\n S T\n}\n"
    text += "".join(f"{name} {0 if key.strict else -1}\n"
                    for name, key in schema.GAIT_SCALARS.items())
    bad = loader.check_text(text).diagnostics
    assert sorted(d.message for d in bad) == sorted(
        f"{name} is {0 if key.strict else -1:g}; it must be {'> 0' if key.strict else '>= 0'}"
        for name, key in schema.GAIT_SCALARS.items())
    assert {d.code for d in bad} == {"E113"}
