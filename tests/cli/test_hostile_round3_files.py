"""Hostile input, round 3 (issue 38): spec files that name other files, and names with
terminal escapes.

A gait's include is a reflex name or a path relative to the gait: an absolute one is
refused before any file is opened; one that resolves to a file that is no reflex spec is
named and never parsed, so none of its lines are quoted. Every diagnostic escapes control
and bidi characters (message, file name and the quoted source line), YAML and .fsm alike.
"""
from __future__ import annotations

from pathlib import Path

import pytest

from pmfsm.cli import main
from pmfsm.dsl.diagnostics import Diagnostic, Span, visible

REPO = Path(__file__).resolve().parents[2]
SECRET = "hunter2-secret-token"
GAIT_FSM = "gait g\nlegs FL FR\nmatrix {{\n    T S\n    S T\n}}\nreflexes {name}\n"
GAIT_YAML = "gait: g\nlegs: [FL, FR]\nmatrix: [T S, S T]\nreflexes: [{name}]\n"


def run(argv, capsys) -> tuple[int, str]:
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert code != 70 and "Traceback" not in err, err
    return code, out + err


@pytest.fixture
def foreign(tmp_path):
    """Files elsewhere on the machine that are no reflex specs."""
    folder = tmp_path / "elsewhere"
    folder.mkdir()
    (folder / "compose.yaml").write_text(f"services:\n  db:\n    password: {SECRET}\n")
    (folder / "notes.fsm").write_text(f"# notes\n{SECRET} is the password\n")
    (folder / "shadow").write_text(f"root:{SECRET}:19000:0:99999:7:::\n")
    return folder


def checked(tmp_path, template, include, capsys) -> tuple[int, str, str]:
    """`compile --check` of a gait in tmp_path/gaits/ (template: GAIT_FSM or GAIT_YAML)
    including `include`: (exit code, its output, the gait's suffix)."""
    suffix = ".fsm" if template is GAIT_FSM else ".yaml"
    gait = tmp_path / "gaits" / f"g{suffix}"
    gait.parent.mkdir()
    gait.write_text(template.format(name=f'"{include}"'))
    return (*run(["compile", "--check", gait], capsys), suffix)


@pytest.mark.parametrize("template", [GAIT_FSM, GAIT_YAML], ids=["fsm", "yaml"])
@pytest.mark.parametrize("target", ["compose.yaml", "notes.fsm", "shadow"])
def test_an_absolute_include_is_refused_unread(template, target, foreign, tmp_path, capsys):
    code, text, suffix = checked(tmp_path, template, foreign / target, capsys)
    assert code == 1 and SECRET not in text
    assert "E011" in text and "absolute path" in text and f"g{suffix}:" in text


@pytest.mark.parametrize("template", [GAIT_FSM, GAIT_YAML], ids=["fsm", "yaml"])
@pytest.mark.parametrize("target", ["compose.yaml", "notes.fsm"])
def test_a_relative_include_of_a_foreign_file_is_named_not_quoted(template, target, foreign,
                                                                   tmp_path, capsys):
    code, text, _ = checked(tmp_path, template, f"../elsewhere/{target}", capsys)
    assert code == 1 and SECRET not in text
    assert "is not a reflex spec" in text and target in text and "not read further" in text


def test_a_real_reflex_beside_the_gait_still_reports_its_own_errors(tmp_path, capsys):
    (tmp_path / "r.yaml").write_text("reflex: R\ncode: 1\ntrigger: {event: contact}\n"
                                     "steps: []\nresume: retry\nbogus_key: 1\n")
    (tmp_path / "g.fsm").write_text(GAIT_FSM.format(name="r"))
    code, text = run(["compile", "--check", tmp_path / "g.fsm"], capsys)
    assert code == 1 and "r.yaml:" in text and "bogus_key" in text  # located in its file


def test_a_gait_name_with_escapes_is_escaped_in_yaml_and_fsm(tmp_path, capsys):
    (tmp_path / "g.yaml").write_text('gait: "tr\\e[31mot \\u202e x"\nlegs: [FL, FR]\n'
                                     "matrix: [T S, S T]\n")
    (tmp_path / "g.fsm").write_text('gait "tr\x1b[31mot \u202e x"\nlegs FL FR\n'
                                    "matrix {\n    T S\n    S T\n}\n")
    for name in ("g.yaml", "g.fsm"):
        code, text = run(["compile", "--check", tmp_path / name], capsys)
        assert code == 1 and "E005" in text, text
        assert "\x1b" not in text and "\u202e" not in text, name
        assert "tr\\x1b[31mot \\u202e x" in text


def test_the_caret_stays_under_an_escaped_character():
    d = Diagnostic("E005", "bad", "f.fsm", Span(1, 4, 1, 5))
    rendered = d.render("ab\x1bcd\n").splitlines()
    source, carets = rendered[1], rendered[2]
    assert source == " 1 | ab\\x1bcd"
    assert carets.index("^") == source.index("c") and carets.count("^") == 1
    assert visible("line one\nline two") == "line one\nline two"  # breaks are kept
    assert visible("a\u2066b\x07") == "a\\u2066b\\x07"
