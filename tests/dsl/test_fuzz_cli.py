"""Fuzzing `pmfsm compile/graph/fmt/schema` in process: any bytes, any text, any exit code in
{0, 1, 2}, never a traceback, each input within a generous deadline (a hang, an alias bomb or
a deep recursion would blow it). PMFSM_FUZZ_EXAMPLES=5000 for a long run."""
from __future__ import annotations

import os
import tempfile
from datetime import timedelta
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pmfsm.cli import main

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = int(os.environ.get("PMFSM_FUZZ_EXAMPLES", "60"))
FUZZ = settings(max_examples=EXAMPLES, deadline=timedelta(seconds=20),
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])
STOCK = [p.read_text() for p in [*REPO.glob("gaits/*.fsm"), *REPO.glob("gaits/*.yaml"),
                                 *REPO.glob("reflexes/*.fsm"), *REPO.glob("reflexes/*.yaml")]]
# pieces of both syntaxes, and of what breaks parsers: nesting, aliases, huge numbers
WORDS = ["gait", "reflex", "legs", "matrix", "modulation", "durations", "pose", "const",
         "group", "on", "step", "until", "steps", "timeout", "resume", "reflexes", "by",
         "tolerance", "feedback_scale", "support", "extension", "retraction", "hip", "lift",
         "knee", "f", "A", "h", "FL", "FR", "RL", "RR", "S", "T", "{", "}", "[", "]", "(", ")",
         "=", ",", ":", "+", "-", "*", "/", "^", "**", "1e309", "1e-320", "-0", ".nan",
         ".inf", "0", "1", "0.5", "10^10^10", "&a", "*a", "- ", "\n", "\n    ", "#", '"',
         "'", "sqrt", "min(", "\t", "\r\n", "é", "\x00", "\ufeff", "---", "? ", "!!python",
         # YAML 1.1's surprises and numbers past Python's 4300-digit int() limit (issue 22)
         "1:30", "8:32.5", "010", "0x1F", "0b101", "1_000", "9" * 4400, "-" + "9" * 5000,
         "0." + "9" * 5000, "yes", "off", "~", "2024-01-01"]
texts = st.one_of(
    st.text(max_size=300),
    st.lists(st.sampled_from(WORDS), max_size=80).map(" ".join),
    st.builds(lambda text, i, j, piece: text[:i] + piece + text[j:],
              st.sampled_from(STOCK), st.integers(0, 3000), st.integers(0, 3000),
              st.sampled_from(WORDS)),
    st.integers(90, 700).map(lambda n: "gait: g\nlegs: " + "[" * n + "]" * n + "\n"),
    st.integers(90, 3000).map(lambda n: "gait g\npose support: hip = " + "(" * n + "A"
                              + ")" * n + "\n"),
    st.integers(3, 12).map(lambda n: "".join(
        f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}" if i else "x"] * 9) + "]\n"
        for i in range(n))),
)


def run_cli(capsys, argv: list[str]) -> tuple[int, str]:
    try:
        code = main(argv)
    except SystemExit as exit_:  # argparse
        code = exit_.code
    err = capsys.readouterr().err
    assert code in (0, 1, 2), (argv, code, err[-2000:])
    assert "Traceback" not in err, err[-4000:]
    return code, err


def check_all_commands(capsys, data: bytes, suffix: str) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"spec{suffix}"
        path.write_bytes(data)
        run_cli(capsys, ["compile", "--check", str(path)])
        run_cli(capsys, ["compile", "--check", "--format", "json", str(path), str(path)])
        run_cli(capsys, ["compile", str(path), "-o", str(Path(folder) / "out.json")])
        run_cli(capsys, ["graph", str(path)])
        run_cli(capsys, ["graph", "--format", "dot", str(REPO / "gaits/trot.fsm"),
                         "--reflex", str(path)])
        if suffix == ".fsm":
            run_cli(capsys, ["fmt", "--check", str(path)])
            code, _ = run_cli(capsys, ["fmt", str(path)])
            if code == 0:  # formatted: formatting again changes nothing
                assert run_cli(capsys, ["fmt", "--check", str(path)])[0] == 0


@FUZZ
@given(text=texts, suffix=st.sampled_from([".fsm", ".yaml"]))
def test_any_text_spec_gets_an_exit_code_not_a_traceback(capsys, text, suffix):
    check_all_commands(capsys, text.encode("utf-8", "surrogatepass"), suffix)


@FUZZ
@given(data=st.binary(max_size=300), suffix=st.sampled_from([".fsm", ".yaml", ".yml"]))
def test_any_bytes_spec_gets_an_exit_code_not_a_traceback(capsys, data, suffix):
    check_all_commands(capsys, data, suffix)


def test_schema_never_fails(capsys):
    for kind in ("any", "gait", "reflex"):
        assert run_cli(capsys, ["schema", "--kind", kind])[0] == 0
