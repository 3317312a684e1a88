"""`pmfsm fmt`: canonical, idempotent, comments kept, meaning unchanged."""
from __future__ import annotations

import random
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st

from pmfsm.dsl.fmt import format_text
from pmfsm.dsl.loader import check_text

REPO = Path(__file__).resolve().parents[2]
STOCK = sorted([*REPO.glob("gaits/*.fsm"), *REPO.glob("reflexes/*.fsm")])

MESSY = """\
# a gait
gait   g        # its name


legs FL FR  RL RR
matrix {   # G
  T S S T
        S T T S   # second row
   # the end of the matrix
}
pose support:hip=hip_nom+0.5*(A - 0.1),lift=-0.02
const   c=2*3
step 1{
lift self by 0.04 m
until targets_reached timeout 9
}
# trailing comment
"""

CANONICAL = """\
# a gait
gait g  # its name

legs FL FR RL RR
matrix {  # G
    T S S T
    S T T S  # second row
    # the end of the matrix
}
pose support: hip = hip_nom + 0.5*(A - 0.1), lift = -0.02
const c = 2*3
step 1 {
    lift self by 0.04 m
    until targets_reached timeout 9
}
# trailing comment
"""


def test_messy_text_becomes_canonical():
    formatted, diagnostics = format_text(MESSY)
    assert diagnostics == [] and formatted == CANONICAL
    assert format_text(CANONICAL)[0] == CANONICAL


def test_syntax_error_is_reported_not_formatted():
    formatted, diagnostics = format_text("gait g\nmatrix {\n")
    assert formatted is None and diagnostics[0].code == "E001"


def perturb(text: str, rng: random.Random) -> str:
    """Same tokens and comments, different spacing, indentation and blank lines."""
    out = []
    for line in text.splitlines():
        code, hash_, comment = line.partition("#")
        if '"' in code:  # keep strings' inner spaces as they are
            words = [code.strip()]
        else:
            words = code.split()
        new = " " * rng.randint(0, 6) + "".join(w + " " * rng.randint(1, 3) for w in words)
        new = new.rstrip() if not hash_ else new + " " * rng.randint(0, 4) + "#" + comment
        out.append(new if words or hash_ else "")
        if not line.strip() and rng.random() < 0.5:
            out.append(" " * rng.randint(0, 3))
    return "\n".join(out) + "\n"


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10**6), index=st.integers(0, len(STOCK) - 1))
def test_respacing_a_stock_spec_formats_back_to_it(seed, index):
    text = STOCK[index].read_text()
    messy = perturb(text, random.Random(seed))
    formatted, _ = format_text(messy)
    assert formatted == text


def test_formatting_keeps_every_comment_and_the_meaning():
    for path in STOCK:
        text = path.read_text()
        formatted, _ = format_text(text)
        comments = [ln.split("#", 1)[1].strip() for ln in text.splitlines() if "#" in ln]
        for comment in comments:
            assert comment in formatted
        before, after = check_text(text), check_text(formatted)
        assert before.spec.model_dump(exclude={"source"}) == after.spec.model_dump(exclude={"source"})
