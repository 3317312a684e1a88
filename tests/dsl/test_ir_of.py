"""The front end builds IR nodes with `Node.of` (pydantic's `model_construct`: no second
validation, so `compile --check` never builds the IR's validators). Pinned here: every node
it builds, from the stock specs and from specs full of mistakes, is exactly what the
validating constructor makes of the same fields (no unknown field, no value of a wrong
type, the same defaults)."""
from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from pmfsm.dsl import ir, loader

REPO = Path(__file__).resolve().parents[2]
STOCK = sorted([*REPO.glob("gaits/*.fsm"), *REPO.glob("gaits/*.yaml"),
                *REPO.glob("reflexes/*.fsm"), *REPO.glob("reflexes/*.yaml")])
# specs with mistakes of every kind the builder reports and replaces by a default
BAD = {
    ".fsm": [
        """\
        gait "3x"
        legs FL FR "7 x" RR
        matrix {
            T S S T
            S T 2 S
        }
        durations extension = x, retraction = 0.16, support = 0.5
        modulation {
            f in [2.0, 4.0] rad
            A in [0.5, 0.1] rad
            q in [0.0, 1.0]
        }
        tolerance 0.1 m
        timeout "long"
        const k = 0.1
        pose extension: hip = 0.9 - k*A, lift = h
        pose support for FL: hip = 0.9, knee = -1.8
        group front: FL FR
        """,
        """\
        reflex UR
        code 1.5
        on contact during extension before targets, airborne 0.05 s, dwell 2.5 steps, within 0.02 rad
        step {
            lift self by 0.04 m
            retract swing
            until targets_reached timeout 3
        }
        step 2 {
            swing self by -0.1 rad
            hold stance
            until steps 4
        }
        resume retry
        """,
    ],
    ".yaml": [
        """\
        gait: trot
        legs: FL FR RL RR
        matrix: [T S S T, [S, T, T, ~]]
        durations: {extension: 0.34, sideways: 1}
        modulation: {f: [2.0, 4.0], A: 0.5}
        feedback_scale: true
        constants: {a: 1, b: [1]}
        poses: {extension: {hip: 0.9, lift: h}, support: 3}
        pose_overrides: {FL: {support: {hip: 1.0, knee: -1.7}}}
        groups: {rear: [RL, RR], bad: [1]}
        reflexes: [upstairs, 3]
        """,
        """\
        reflex: DR
        code: two
        trigger: {event: no_contact, state: retraction, when: at_targets, dwell: 1.5}
        steps:
          - actions: [{do: extend, legs: self, by: 0.05}, {do: lower_torso, legs: [RL], by: x}]
            exit: contact
            timeout: 10
          - not a step
        resume: next
        """,
    ],
}


def _checked_of(cls, **fields):
    built = cls.model_construct(**fields)
    validated = cls(**fields)  # raises on an unknown field or a value of a wrong type
    assert validated == built, cls.__name__
    for name in cls.model_fields:
        assert type(getattr(validated, name)) is type(getattr(built, name)), (cls.__name__, name)
    return built


@pytest.fixture(autouse=True)
def validate_every_node(monkeypatch):
    monkeypatch.setattr(ir.Node, "of", classmethod(_checked_of))


@pytest.mark.parametrize("path", STOCK, ids=lambda p: p.name)
def test_stock_specs_build_nodes_the_validator_accepts(path):
    checked = loader.check(path)
    assert checked.spec is not None and checked.ok


@pytest.mark.parametrize("suffix,text", [(s, t) for s, texts in BAD.items() for t in texts])
def test_specs_with_mistakes_build_nodes_the_validator_accepts(suffix, text):
    checked = loader.check_text(textwrap.dedent(text), suffix)
    assert checked.spec is not None
    assert not checked.ok  # the mistakes are reported, the rest still built


def test_of_skips_validation_but_the_constructor_still_validates():
    assert ir.Name.model_construct(value=3).value == 3  # what `of` does: trust the builder
    with pytest.raises(ValueError):
        ir.Name(value=3)
    with pytest.raises(ValueError):
        ir.GaitSpec(gait="trot", legs=[], matrix=[], bogus=1)


def test_compile_check_builds_no_validator_and_not_the_compiled_table():
    """What keeps `pmfsm compile --check` quick (benchmarks/bench_compile.py): no pydantic
    validator built (their build also loads pydantic's plugin machinery). (The check now
    compiles the table: the model checker explores the CompiledFSM the runtime runs.)"""
    import subprocess
    import sys

    code = ("import sys; from pmfsm.cli import main; from pmfsm.dsl import ir; "
            "rc = main(['compile', '--check', 'gaits/trot.fsm', '--reflex', 'upstairs']); "
            "built = [c.__name__ for c in vars(ir).values() if isinstance(c, type) and "
            "issubclass(c, ir.Node) and c.__pydantic_complete__]; "
            "print(rc, built, [m for m in ('pydantic.plugin._loader', 'torch') "
            "if m in sys.modules])")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO)
    assert run.stdout.strip() == "0 [] []", run.stderr
