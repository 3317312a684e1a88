"""One bad spec per diagnostic code: the code, and where it points (line, column)."""
from __future__ import annotations

import pytest

from pmfsm.dsl.diagnostics import CODES

GAIT_HEAD = "gait g\nlegs FL FR RL RR\nmatrix {\n    T S S T\n    S T T S\n}\n"
REFLEX_OK = """\
reflex X
on contact during extension before targets
step 1 {
    lift self by 0.04
    until targets_reached
}
resume retry
"""

# nested aliases: 9^6 values once expanded; an alias on line 5 crosses the limit
LAUGHS = "".join(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}" if i else "x"] * 9) + "]\n"
                 for i in range(7)) + "gait: g\n"

# (code, file name, spec text, line, column); the text is the whole spec
CASES = [
    ("E001", "s.fsm", "gait g\nlegs FL FR\nmatrix {\n    T S\n    S T\n", 5, 8),
    ("E001", "s.fsm", "gait g\npose extension: hip = 1 +\nlegs FL\n", 2, 26),
    ("E001", "s.fsm", "gait g\nlegs FL $ FR\n", 2, 9),
    ("E002", "s.yaml", "gait: g\nlegs: [FL, FR\nmatrix: []\n", 2, 14),  # where ] belongs
    ("E002", "s.yaml", "gait: g\n  legs: x\n", 2, 7),
    ("E003", "s.fsm", GAIT_HEAD + "tolerence 0.1\n", 7, 1),
    ("E003", "s.yaml", "gait: g\nlegs: [FL, FR]\nmatrix: [T S, S T]\nmatirx: []\n", 4, 1),
    ("E003", "s.fsm", "gait g\nlegs FL FR\nmatrx {\n}\n", 3, 1),
    ("E004", "s.yaml", "gait: g\nmatrix: [T S, S T]\n", 1, 1),
    ("E004", "s.fsm", "legs FL FR\nmatrix {\n T S\n S T\n}\n", 1, 1),
    ("E005", "s.yaml", "gait: g\nlegs: [FL, FR]\nmatrix: [T S, S T]\ntolerance: small\n", 4, 12),
    ("E006", "s.fsm", GAIT_HEAD + "reflexes nowhere\n", 7, 10),
    ("E007", "s.fsm", GAIT_HEAD + "tolerance 0.1\ntolerance 0.2\n", 8, 1),
    ("E001", "s.fsm", GAIT_HEAD + "pose support: hip = (1 + A\n", 7, 27),  # .fsm: grammar
    ("E007", "s.fsm", GAIT_HEAD + "pose support: hip = 1\npose support: lift = 0\n", 8, 6),
    ("E007", "s.yaml", "gait: g\nlegs: [FL, FR]\nmatrix: [T S, S T]\nlegs: [FL]\n", 4, 1),
    ("E008", "s.yaml", "gait: g\nlegs: [FL, FR]\nmatrix: [T S, S T]\n"
     "poses: {support: {hip: '0.9 +* A'}}\n", 4, 30),
    ("E009", "s.fsm", GAIT_HEAD + "pose support: hip = hip_nm + A\n", 7, 21),
    ("E010", "s.fsm", REFLEX_OK.replace("resume retry", "resume again"), 7, 8),
    ("E010", "s.fsm", REFLEX_OK.replace("before targets", ", within 0.02 rad"), 2, 38),  # no when
    ("E011", "s.fsm", "gait g\nreflex R\n", 2, 1),
    ("E012", "s.fsm", GAIT_HEAD + "tolerance 1e309 rad\n", 7, 11),
    ("E012", "s.yaml", "gait: g\nlegs: [FL, FR]\nmatrix: [T S, S T]\ntimeout: 1e-320\n", 4, 10),
    ("E012", "s.fsm", GAIT_HEAD + "const big = 10^10^10\n", 7, 13),
    ("E012", "s.fsm", GAIT_HEAD + "pose support: hip = 1e308\n", 7, 21),
    ("E013", "s.fsm", GAIT_HEAD + "pose support: hip = " + "-" * 101 + "A\n", 7, 121),
    ("E013", "s.yaml", "gait: g\nlegs: " + "[" * 101 + "]" * 101 + "\n", 2, 106),  # the root mapping is level 1
    ("E014", "s.yaml", LAUGHS, 5, 35),
    ("E101", "s.fsm", "gait g\nlegs FL FR RL RR\nmatrix {\n    T S S T\n    S T T\n}\n", 5, 5),
    ("E102", "s.fsm", "gait g\nlegs FL FR RL RR\nmatrix {\n    T S S T\n    S T X S\n}\n", 5, 9),
    ("E102", "s.yaml", "gait: g\nlegs: [FL, FR]\nmatrix:\n  - T S\n  - S 1\n", 5, 7),
    ("E103", "s.fsm", "gait g\nlegs FL FR RL RR\nmatrix {\n    T S S T\n    S T T S\n"
     "    S T S S\n}\n", 6, 7),
    ("E104", "s.fsm", "gait g\nlegs FL FR FL\nmatrix {\n    T S S\n    S T T\n}\n", 2, 12),
    ("E105", "s.fsm", "gait g\nlegs FL FR\nmatrix {\n}\n", 3, 1),
    ("E106", "s.yaml", "gait: g\nlegs: []\nmatrix: [T]\n", 2, 1),
    ("E110", "s.fsm", GAIT_HEAD + "durations extension = 0.5, retraction = 0, support = 0.5\n",
     7, 41),
    ("E111", "s.fsm", GAIT_HEAD + "durations extension = 0.3, retraction = 0.2, support = 0.6\n",
     7, 11),
    ("E112", "s.fsm", GAIT_HEAD + "modulation {\n    f in [3.0, 1.0] Hz\n}\n", 8, 10),
    ("E113", "s.fsm", GAIT_HEAD + "tolerance -0.1 rad\n", 7, 11),
    ("E113", "s.fsm", GAIT_HEAD + "modulation {\n    f in [0.0, 1.0] Hz\n}\n", 8, 10),
    ("E114", "s.fsm", GAIT_HEAD + "tolerance 0.1 m\n", 7, 15),
    ("E120", "s.fsm", GAIT_HEAD + "pose support: hip = 1, knee = -1.8, lift = 0\n", 7, 37),
    ("E121", "s.fsm", GAIT_HEAD + "pose support for hind: hip = 1\n", 7, 18),
    ("E122", "s.fsm", GAIT_HEAD + "group diag: FL RX\n", 7, 16),
    ("E123", "s.fsm", GAIT_HEAD + "const k = 2*h\n", 7, 13),
    ("E124", "s.fsm", GAIT_HEAD + "pose support: hip = clip(A, 0)\n", 7, 21),
    ("E125", "s.fsm", GAIT_HEAD + "pose support: hip = 1/(A-A)\n", 7, 21),
    ("E302", "r.fsm", REFLEX_OK.replace("during extension", "during swinging"), 2, 19),
    ("E303", "r.fsm", REFLEX_OK.replace("lift self", "lfit self"), 4, 5),
    ("E306", "r.yaml", "reflex: X\ntrigger: {event: contact, state: extension}\nsteps: []\n"
     "resume: retry\n", 3, 8),
    ("E307", "r.fsm", REFLEX_OK.replace("lift self by 0.04", "lift self"), 4, 5),
    ("E307", "r.fsm", REFLEX_OK.replace("lift self by 0.04", "retract self by 0.04"), 4, 21),
    ("E308", "r.fsm", REFLEX_OK.replace("until targets_reached", "until steps"), 5, 11),
    ("E309", "r.fsm", REFLEX_OK.replace("step 1", "step 2"), 3, 6),
    ("W201", "s.fsm", "gait g\nlegs FL FR RL RR\nmatrix {\n    T S S S\n    S T T S\n}\n", 2, 15),
    ("W202", "s.fsm", "gait g\nlegs FL FR\nmatrix {\n    T S\n    S T\n    S S\n}\n"
     "durations extension = 0.2, retraction = 0.13, support = 0.67\n", 6, 5),
    ("W203", "s.fsm", "gait g\nlegs FL FR\nmatrix {\n    T T\n    S S\n}\n", 4, 5),
    ("W204", "s.fsm", "gait g\nlegs FL FR RL RR\nmatrix {\n    S S T S\n    T S S S\n"
     "    S S S T\n    S T S S\n}\n", 1, 1),
    ("W204", "s.fsm", "gait g\nlegs FL FR RL RR\nmatrix {\n    S S T S\n    T S S S\n"
     "    S S S T\n    S T S S\n}\ndurations extension = 0.4, retraction = 0.1, support = 0.5\n",
     9, 56),
]


@pytest.mark.parametrize("code,name,text,line,column", CASES,
                         ids=[f"{c[0]}-{i}" for i, c in enumerate(CASES)])
def test_each_code_points_at_its_cause(diagnose, code, name, text, line, column):
    found = diagnose(text, name)
    matching = [d for d in found if d.code == code]
    assert matching, f"expected {code}, got {[(d.code, d.message) for d in found]}"
    assert (matching[0].line, matching[0].column) == (line, column), matching[0].message
    assert matching[0].severity == ("warning" if code[0] == "W" else "error")


def test_every_code_has_a_case_and_a_doc():
    tested = {c[0] for c in CASES} | {"E301", "E304", "E305"}  # these three: below
    tested |= {"E015"}  # a file's bytes: tests/dsl/test_hostile.py
    # the model checker's, each with its violating spec: tests/dsl/test_modelcheck.py
    tested |= {"E401", "E402", "E403", "E404", "W401", "W402"}
    tested |= {"E501"}  # a gait bound to a robot: tests/envs/test_robots.py
    assert tested == set(CODES)
    doc = (__import__("pathlib").Path(__file__).parents[2] / "docs/spec-language.md").read_text()
    for code, name in CODES.items():
        assert f"`{code}`" in doc and name in doc, code


def test_reflex_names_unknown_leg_of_the_gait(spec, diagnose):
    spec(REFLEX_OK.replace("lift self", "lift FX"), "r.fsm")
    found = diagnose(GAIT_HEAD + 'reflexes "r.fsm"\n', "g.fsm")
    (diag,) = [d for d in found if d.code == "E301"]
    assert diag.file.endswith("r.fsm") and (diag.line, diag.column) == (4, 10)
    assert "FR" in diag.hint  # did you mean


def test_duplicate_reflex_ids_and_codes(spec, diagnose):
    spec(REFLEX_OK.replace("reflex X", "reflex X\ncode 3"), "a.fsm")
    spec(REFLEX_OK.replace("reflex X", "reflex X\ncode 3"), "b.fsm")
    found = diagnose(GAIT_HEAD + 'reflexes "a.fsm" "b.fsm"\n', "g.fsm")
    dup_id = [d for d in found if d.code == "E304"]
    dup_code = [d for d in found if d.code == "E305"]
    assert len(dup_id) == 1 and dup_id[0].file.endswith("b.fsm") and dup_id[0].line == 1
    assert len(dup_code) == 1 and (dup_code[0].line, dup_code[0].column) == (2, 6)


def test_all_errors_reported_at_once(diagnose):
    text = ("gait g\nlegs FL FR FL\nmatrix {\n    T S\n    X T T\n}\n"
            "durations extension = 0.5, retraction = 0.5, support = 0.5\ntimeout 0\n")
    codes = sorted(d.code for d in diagnose(text))
    assert codes == ["E101", "E102", "E104", "E111", "E113"]


def test_successive_transfer_names_leg_rows_and_both_cells(diagnose):
    text = "gait g\nlegs FL FR\nmatrix {\n    S T\n    T S\n    S T\n}\n"
    (diag,) = [d for d in diagnose(text) if d.code == "E103"]
    assert "FR" in diag.message and "rows 3 and 1" in diag.message
    assert (diag.line, diag.column) == (4, 7)  # row 1's cell; row 3's is in `also`
    assert [(s.line, s.column) for s in diag.also] == [(6, 7)]


def test_rendering_shows_line_and_caret(spec):
    from pmfsm.dsl import SpecError, compile_file

    path = spec("gait g\nlegs FL FR\nmatrix {\n    T S\n    S X\n}\n")
    with pytest.raises(SpecError) as err:
        compile_file(path)
    text = err.value.render()
    assert f"{path}:5:7: error[E102 bad-symbol]" in text or ":5:7: error[E102 bad-symbol]" in text
    assert " 5 |     S X\n   |       ^" in text
    assert "hint: write S (support) or T (transfer)" in text


def test_load_spec_gives_ir_and_parse_diagnostics(spec):
    from pmfsm.dsl import load_spec

    ir_, diags = load_spec(spec("gait g\nlegs FL FR\nmatrix {\n    T S\n    S T\n}\nfoo 1\n"))
    assert ir_.gait == "g" and [leg.value for leg in ir_.legs] == ["FL", "FR"]
    assert [(d.code, d.line) for d in diags] == [("E003", 7)]


def test_a_group_override_reports_its_error_once_not_once_per_leg(diagnose):
    diags = diagnose(GAIT_HEAD + "pose extension for front: hip = hip_nomm + A\n", "s.fsm")
    assert [(d.code, d.line) for d in diags if d.severity == "error"] == [("E009", 7)]
