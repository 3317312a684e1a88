"""Property tests (hypothesis): the successive-transfer rule, and fuzzed spec text."""
from __future__ import annotations

import os
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pmfsm.dsl import ir
from pmfsm.dsl.compile import compile_gait
from pmfsm.dsl.diagnostics import CODES, Diagnostic, render_all
from pmfsm.dsl.loader import check_text

REPO = Path(__file__).resolve().parents[2]
# PMFSM_FUZZ_EXAMPLES=5000 for a long fuzzing run; the default keeps tests/dsl fast
EXAMPLES = int(os.environ.get("PMFSM_FUZZ_EXAMPLES", "200"))
FAST = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])

matrices = st.integers(1, 6).flatmap(
    lambda legs: st.lists(st.lists(st.sampled_from("ST"), min_size=legs, max_size=legs),
                          min_size=1, max_size=6))


def cyclic_successive_transfer(rows: list[list[str]]) -> bool:
    n = len(rows)
    return any(rows[i][j] == "T" and rows[(i + 1) % n][j] == "T"
               for i in range(n) for j in range(len(rows[0])))


def as_fsm(rows) -> str:
    legs = " ".join(f"L{j}" for j in range(len(rows[0])))
    body = "\n".join("    " + " ".join(r) for r in rows)
    return f"gait g\nlegs {legs}\nmatrix {{\n{body}\n}}\n"


def as_yaml(rows) -> str:
    legs = ", ".join(f"L{j}" for j in range(len(rows[0])))
    body = "\n".join("  - " + " ".join(r) for r in rows)
    return f"gait: g\nlegs: [{legs}]\nmatrix:\n{body}\n"


@FAST
@given(rows=matrices, yaml=st.booleans())
def test_matrix_accepted_exactly_without_cyclic_successive_transfers(rows, yaml):
    text, suffix = (as_yaml(rows), ".yaml") if yaml else (as_fsm(rows), ".fsm")
    checked = check_text(text, suffix)
    errors = [d.code for d in checked.diagnostics if d.severity == "error"]
    if cyclic_successive_transfer(rows):
        assert errors and set(errors) == {"E103"}
    else:
        assert errors == []
        fsm = compile_gait(checked.spec)
        assert len(fsm.states) == 2 * len(rows)


def only_our_diagnostics(text: str, suffix: str) -> None:
    """Whatever the text, checking yields Diagnostics (never a traceback); a clean spec
    compiles; every diagnostic renders."""
    checked = check_text(text, suffix, file="fuzz" + suffix)
    for diag in checked.diagnostics:
        assert isinstance(diag, Diagnostic) and diag.code in CODES
        assert diag.line >= 1 and diag.column >= 1
    render_all(checked.diagnostics, checked.sources)
    if checked.ok and isinstance(checked.spec, ir.GaitSpec):
        compile_gait(checked.spec)


SEEDS = [(p.read_text(), p.suffix) for p in sorted([*REPO.glob("gaits/*.fsm"),
         *REPO.glob("gaits/*.yaml"), *REPO.glob("reflexes/*")]) if p.suffix in (".fsm", ".yaml")]
ALPHABET = st.sampled_from(list("ST {}[]:=,.#-+*/^()\"'\n\t 0123456789AfhxFLRgait&*!|>"))


@st.composite
def mutated(draw):
    text, suffix = draw(st.sampled_from(SEEDS))
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(text)))
        j = min(len(text), i + draw(st.integers(0, 12)))
        text = text[:i] + "".join(draw(st.lists(ALPHABET, max_size=6))) + text[j:]
    return text, suffix


@FAST
@given(case=mutated())
def test_mutated_specs_only_yield_diagnostics(case):
    only_our_diagnostics(*case)


@FAST
@given(text=st.text(max_size=200), suffix=st.sampled_from([".fsm", ".yaml"]))
def test_random_text_only_yields_diagnostics(text, suffix):
    only_our_diagnostics(text, suffix)


@FAST
@given(text=st.lists(st.sampled_from(
    ["gait g", "legs FL FR", "matrix {", "}", "T S", "S T", "pose support: hip = A",
     "step {", "until contact", "on contact during extension", "reflex R", "resume next",
     "lift self by 0.1", "durations extension = 0.3", "modulation {", "f in [1, 2] Hz",
     "const c = 1/0", "group g: FL", "code 0", "x"]), max_size=12).map("\n".join),
    )
def test_statement_soup_only_yields_diagnostics(text):
    only_our_diagnostics(text, ".fsm")
