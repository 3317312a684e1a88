"""Files that cannot be read, messages that used to mislead, the schema, and fmt's writes."""
from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import jsonschema
import pytest
import yaml

from pmfsm.cli import main
from pmfsm.dsl.schema import json_schema

REPO = Path(__file__).resolve().parents[2]
TROT = str(REPO / "gaits/trot.fsm")
GAIT = "gait g\nlegs FL FR\nmatrix {\n    T S\n    S T\n}\n"
BAD_YAML = "gait: g\nlegs: [FL, FR]\nmatrix: [T S, S X]\ntolerance: big\n"


# ---- every file reported -------------------------------------------------------------------
def test_check_reports_every_file_past_a_missing_one(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(BAD_YAML)
    missing = tmp_path / "missing.fsm"
    assert main(["compile", "--check", TROT, str(missing), str(bad)]) == 2
    err = capsys.readouterr().err
    assert "missing.fsm:1:1: error[E006 file-not-found]: no such file" in err
    assert "bad.yaml:3:17: error[E102" in err and "bad.yaml:4:12: error[E005" in err


def test_json_lists_every_failure(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(BAD_YAML)
    latin = tmp_path / "latin.fsm"
    latin.write_bytes(GAIT.encode() + "description \"caf\xe9\"\n".encode("latin-1"))
    folder = tmp_path / "folder.fsm"
    folder.mkdir()
    argv = ["compile", "--check", "--format", "json", str(tmp_path / "none.fsm"), str(latin),
            str(folder), str(bad), TROT]
    assert main(argv) == 2
    out, err = capsys.readouterr()
    items = json.loads(out)
    by_file = {(Path(d["file"]).name, d["code"]) for d in items}
    assert {("none.fsm", "E006"), ("latin.fsm", "E015"), ("folder.fsm", "E006"),
            ("bad.yaml", "E102"), ("bad.yaml", "E005")} <= by_file
    assert err == ""


@pytest.mark.parametrize("data", [b"\xff\xfe\x00g\x00a", b"gait g\nlegs FL\x00 FR\n",
                                  bytes(range(256)), b"gait g\n\xc3"])
@pytest.mark.parametrize("suffix", [".fsm", ".yaml"])
def test_binary_or_non_utf8_spec_is_a_spec_error(tmp_path, capsys, data, suffix):
    path = tmp_path / f"bin{suffix}"
    path.write_bytes(data)
    assert main(["compile", "--check", str(path)]) == 1
    err = capsys.readouterr().err
    assert f"bin{suffix}:1:1: error[E015 not-text]" in err and "Traceback" not in err
    assert main(["graph", str(path)]) == 1
    if suffix == ".fsm":
        assert main(["fmt", str(path)]) == 1
        assert path.read_bytes() == data


def test_a_device_or_fifo_is_refused_not_read_forever(tmp_path, capsys):
    link = tmp_path / "zero.fsm"
    link.symlink_to("/dev/zero")
    assert main(["compile", "--check", str(link)]) == 2
    assert "not a regular file" in capsys.readouterr().err


def test_included_file_that_is_no_spec(spec, tmp_path, diagnose):
    (tmp_path / "notes").write_text("root:x:0:0:root:/root:/bin/bash\n")
    found = diagnose(GAIT + f'reflexes "{tmp_path / "notes"}"\n')
    (diag,) = [d for d in found if d.severity == "error"]
    assert (diag.code, diag.line, diag.column) == ("E011", 7, 10)
    assert "is not a reflex spec" in diag.message and "not found" not in diag.message
    if Path("/etc/passwd").is_file():
        (diag,) = diagnose(GAIT + 'reflexes "/etc/passwd"\n')
        assert diag.code == "E011"


def test_included_binary_reflex_is_its_files_error(spec, diagnose):
    spec("", "r.fsm").write_bytes(b"reflex \xff\n")
    (diag,) = diagnose(GAIT + 'reflexes "r.fsm"\n')
    assert diag.code == "E015" and diag.file.endswith("r.fsm")


def test_thousands_of_errors_print_the_first_ones_and_count_all(spec, capsys):
    path = spec("gait g\nlegs FL FR\nmatrix {\n" + "    T X\n" * 3000 + "}\n")
    assert main(["compile", "--check", str(path)]) == 1
    err = capsys.readouterr().err
    assert main(["compile", "--check", "--format", "json", str(path)]) == 1
    total = len(json.loads(capsys.readouterr().out))
    assert total >= 3000  # one E102 per row at least
    assert err.count(": error[") + err.count(": warning[") == 200
    assert f"... and {total - 200} more" in err and f"{total} error(s)" in err


# ---- messages that used to mislead ---------------------------------------------------------
@pytest.mark.parametrize("line", [
    "durations extension 0.3", "durations extension = 0.3 retraction = 0.2", "durations $",
    "durations extension = 0.3,", "durations = 0.3"])
def test_a_bad_durations_line_is_not_an_unknown_statement(diagnose, line):
    (diag,) = diagnose(GAIT + line + "\n")
    assert diag.line == 7 and "unknown statement" not in diag.message
    assert "modulation" not in (diag.hint or "") and "$end" not in (diag.hint or "")


@pytest.mark.parametrize("text,name", [("", "e.fsm"), ("\n# only a comment\n", "e.fsm"),
                                       ("", "e.yaml"), ("---\n", "e.yaml"), ("{}\n", "e.yaml")])
def test_an_empty_spec_is_one_error(diagnose, text, name):
    (diag,) = diagnose(text, name)
    assert (diag.code, diag.line, diag.column) == ("E004", 1, 1) and "empty" in diag.message


@pytest.mark.parametrize("text,name", [("legs FL FR\nmatrix {\n    T S\n    S T\n}\n", "s.fsm"),
                                       ("legs: [FL, FR]\nmatrix: [T S, S T]\n", "s.yaml")])
def test_a_missing_gait_key_is_reported_once(diagnose, text, name):
    errors = [d for d in diagnose(text, name) if d.severity == "error"]
    assert [d.code for d in errors] == ["E004"] and "gait" in errors[0].message
    assert errors[0].hint and "gait NAME" in errors[0].hint


@pytest.mark.parametrize("text,name,where", [
    ("gait: g\nlegs: FL FR RL RR\nmatrix: [T S S T, S T T S]\n", "s.yaml", (2, 7)),
    ("gait: g\nlegs: [FL, FR, RL, RÉ]\nmatrix: [T S S T, S T T S]\n", "s.yaml", (2, 20)),
    ("gait: g\nlegs: [FL, FR, 3, [x]]\nmatrix: [T S S T, S T T S]\n", "s.yaml", (2, 16)),
    ("gait: g\nlegs: {a: 1}\nmatrix: [T S S T, S T T S]\n", "s.yaml", (2, 7)),
    ("gait g\nlegs: FL FR RL RR\nmatrix {\n    T S S T\n    S T T S\n}\n", "s.fsm", (2, 5)),
    ("gait g\nlegs FL FR RL RÉ\nmatrix {\n    T S S T\n    S T T S\n}\n", "s.fsm", (2, 16)),
])
def test_a_bad_leg_list_has_no_knock_on_errors(diagnose, text, name, where):
    errors = [d for d in diagnose(text, name) if d.severity == "error"]
    assert {d.code for d in errors} <= {"E001", "E005"}, [d.message for d in errors]
    assert (errors[0].line, errors[0].column) == where


def test_graph_shows_the_trigger_guards(spec, capsys):
    spec("reflex X\non contact during extension before targets, airborne 0.05 s, dwell 2 steps,"
         " within 0.03 rad\nstep 1 {\n    hold all\n    until targets_reached\n}\nresume retry\n",
         "r.fsm")
    gait = spec(GAIT + 'reflexes "r.fsm"\n')
    for fmt in ("mermaid", "dot"):
        assert main(["graph", "--format", fmt, str(gait)]) == 0
        out = capsys.readouterr().out
        assert "before targets, airborne 0.05 s, dwell 2 steps, within 0.03 rad" in out, out


def test_graph_shows_a_step_count(spec, capsys):
    reflex = spec("reflex X\non contact during extension\nstep 1 {\n    hold all\n"
                  "    until steps 4\n}\nresume retry\n", "r.fsm")
    gait = spec(GAIT + 'reflexes "r.fsm"\n')
    assert main(["graph", str(gait)]) == 0
    assert "until steps 4" in capsys.readouterr().out
    assert reflex.exists()


# ---- the JSON Schema flags what the compiler rejects -----------------------------------------
GOOD_GAIT = {"gait": "g", "legs": ["FL", "FR"], "matrix": ["T S", "S T"]}
GOOD_STEP = {"actions": [{"do": "lift", "legs": "self", "by": 0.04}], "exit": "targets_reached"}
GOOD_REFLEX = {"reflex": "X", "trigger": {"event": "contact", "state": "extension"},
               "steps": [GOOD_STEP], "resume": "retry"}


@pytest.mark.parametrize("bad", [
    {**GOOD_GAIT, "durations": {"extension": 1.5}},
    {**GOOD_GAIT, "durations": {"support": 0}},
    {**GOOD_GAIT, "feedback_scale": -0.1},
    {**GOOD_GAIT, "timeout": 0},
    {**GOOD_GAIT, "tolerance": 0},
    {**GOOD_GAIT, "legs": []},
    {**GOOD_GAIT, "matrix": []},
    {**GOOD_GAIT, "matrix": ["TS", "S T"]},
    {**GOOD_GAIT, "matrix": [[], ["S", "T"]]},
    {**GOOD_GAIT, "modulation": {"f": [0.0, 3.0]}},
    {**GOOD_REFLEX, "steps": []},
    {**GOOD_REFLEX, "steps": [{**GOOD_STEP, "actions": []}]},
    {**GOOD_REFLEX, "steps": [{**GOOD_STEP, "timeout": 0}]},
    {**GOOD_REFLEX, "steps": [{**GOOD_STEP, "exit": "steps", "steps": 0}]},
    {**GOOD_REFLEX, "steps": [{"actions": [{"do": "lift", "legs": "self", "by": -0.04}]}]},
    {**GOOD_REFLEX, "steps": [{"actions": [{"do": "bend", "legs": [], "by": 0.04}]}]},
    *({**GOOD_REFLEX, "trigger": {"event": "contact", "state": "extension", **guard}} for guard in [
        {"dwell": 0}, {"dwell": 1.5}, {"airborne": -0.05}, {"within": 0},
        {"within": 0.02}, {"when": "any", "within": 0.02}]),  # within needs before/at targets
    {**GOOD_REFLEX, "trigger": {"event": "no_contact", "state": "retraction", "airborne": 0.05}},
])
def test_schema_flags_what_the_compiler_rejects(bad, tmp_path, diagnose):
    validator = jsonschema.Draft202012Validator(json_schema("any"))
    assert not validator.is_valid(bad)
    found = diagnose(yaml.safe_dump(bad), "s.yaml")
    assert any(d.severity == "error" for d in found)  # and the compiler agrees


def test_schema_accepts_the_stock_and_minimal_specs():
    validator = jsonschema.Draft202012Validator(json_schema("any"))
    jsonschema.Draft202012Validator.check_schema(json_schema("any"))
    swing = {**GOOD_REFLEX, "steps": [{"actions": [{"do": "swing", "legs": "self", "by": -0.2}]}]}
    for doc in [GOOD_GAIT, GOOD_REFLEX, swing,
                *(yaml.safe_load(p.read_text()) for p in REPO.glob("gaits/*.yaml")),
                *(yaml.safe_load(p.read_text()) for p in REPO.glob("reflexes/*.yaml"))]:
        assert validator.is_valid(doc), list(validator.iter_errors(doc))[:1]


# ---- fmt writes ----------------------------------------------------------------------------
MESSY = "gait   g\nlegs FL  FR\nmatrix {\n  T   S\n      S T\n}\n"


def test_fmt_keeps_the_mode(tmp_path):
    path = tmp_path / "g.fsm"
    path.write_text(MESSY)
    path.chmod(0o754)
    assert main(["fmt", str(path)]) == 0
    assert stat.S_IMODE(path.stat().st_mode) == 0o754 and path.read_text() != MESSY


def test_fmt_writes_through_a_symlink(tmp_path):
    target = tmp_path / "real" / "g.fsm"
    target.parent.mkdir()
    target.write_text(MESSY)
    target.chmod(0o644)
    link = tmp_path / "link.fsm"
    link.symlink_to(target)
    old = os.umask(0o077)
    try:
        assert main(["fmt", str(link)]) == 0
    finally:
        os.umask(old)
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert target.read_text().startswith("gait g\nlegs FL FR\n")
    assert stat.S_IMODE(target.stat().st_mode) == 0o644  # not narrowed to 0600
    assert sorted(p.name for p in target.parent.iterdir()) == ["g.fsm"]  # no temp file left


def test_fmt_goes_on_past_a_bad_file(tmp_path, capsys):
    good = tmp_path / "g.fsm"
    good.write_text(MESSY)
    assert main(["fmt", str(tmp_path / "missing.fsm"), str(good)]) == 2
    assert good.read_text().startswith("gait g\n")
    assert "missing.fsm: no such file" in capsys.readouterr().err
