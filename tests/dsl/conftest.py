"""Helpers for the spec-language tests: write a spec to a temp file and check it."""
from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from pmfsm.dsl import check_files

REPO = Path(__file__).resolve().parents[2]

TROT_FSM = """\
gait trot
legs FL FR RL RR
matrix {
    T S S T
    S T T S
}
"""


@pytest.fixture
def spec(tmp_path):
    """spec(text, name) -> path of a file holding the dedented text."""

    def write(text: str, name: str = "spec.fsm") -> Path:
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text))
        return path

    return write


@pytest.fixture
def diagnose(spec):
    """diagnose(text, name, reflexes=()) -> the diagnostics of that spec."""

    def run(text: str, name: str = "spec.fsm", reflexes=()):
        return check_files([spec(text, name)], reflexes=reflexes)

    return run
