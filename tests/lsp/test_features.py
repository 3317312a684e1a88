"""Hover, completion, definition, references, formatting and quick fixes on the stock
specs, through the real server; each answer checked against what the compiler says (the
compiled table, the model checker's bounds, `pmfsm fmt`)."""
from __future__ import annotations

import subprocess
import sys

import pytest
from lsprotocol import types as lsp

from pmfsm.dsl import compile_file

T = lsp.TextDocumentIdentifier
TROT = "gaits/trot_stairs.fsm"


def at(text: str, line_start: str, word: str, offset: int = 0) -> lsp.Position:
    """The position of `word` in the first line that starts with `line_start`."""
    for i, line in enumerate(text.split("\n")):
        if line.lstrip().startswith(line_start):
            return lsp.Position(i, line.index(word, line.index(line_start)) + offset)
    raise AssertionError(f"no line starts with {line_start!r}")


@pytest.fixture(scope="module")
def trot(client, workdir):
    """The stock trot with both stock reflexes included (uri, text)."""
    text = (workdir / "gaits/trot.fsm").read_text() + "reflexes upstairs downstairs\n"
    (workdir / TROT).write_text(text)
    uri = client.open(TROT)
    assert client.diagnostics(uri) == ()
    return uri, text


def hover(client, uri, position) -> str | None:
    h = client.request("text_document_hover", lsp.HoverParams(T(uri), position))
    return h.contents.value if h else None


def labels(client, uri, position) -> list[str]:
    r = client.request("text_document_completion", lsp.CompletionParams(T(uri), position))
    return [i.label for i in r.items] if r else []


def test_hover_key_constant_expression_duration_leg_reflex(client, workdir, trot):
    uri, text = trot
    assert "target tolerance delta, rad" in hover(client, uri, at(text, "tolerance", "tolerance"))
    assert hover(client, uri, at(text, "pose extension", "hip_nom", 2)).startswith("**hip_nom** = 0.9")
    # the extension hip: hip_nom - 1.5*A; nominal A = 0.3 -> 0.45 rad; A in [0, 0.6]
    expression = hover(client, uri, at(text, "pose extension", "hip", 1))
    assert "0.45 rad, over the box [0, 0.9]" in expression and "FL FR RL RR" in expression
    duration = hover(client, uri, at(text, "durations", "retraction", 1))
    fsm = compile_file(workdir / TROT)
    from pmfsm.dsl import modelcheck

    for f in (2.0, 4.0):  # the trot's f range
        T_ = modelcheck.Model(fsm, 40.0, f=f).T
        assert f"at f = {f:g} Hz: {0.16 * T_:.3g} ideal control steps (T = {T_} steps" in duration
    leg = hover(client, uri, at(text, "legs", "RL"))
    assert [line.split("`")[1] for line in leg.splitlines()[1:]] == [s.name for s in fsm.states]
    assert [line.rsplit(": ", 1)[1] for line in leg.splitlines()[1:]] == \
        [s.phases["RL"] for s in fsm.states]
    reflex = hover(client, uri, at(text, "reflexes", "upstairs", 1))
    bounds = subprocess.run([sys.executable, "-m", "pmfsm", "compile", TROT, "--check",
                             "--bounds"], cwd=workdir, capture_output=True, text=True).stdout
    hold = bounds.split("longest reflex hold: ")[1].split(",")[0]  # "UR 14 steps"
    assert f"worst-case hold: {hold.split()[1]} control steps" in reflex
    assert "on contact in extension before targets, airborne 0.05 s, dwell 2 steps" in reflex
    assert hover(client, uri, lsp.Position(0, 3)) is None  # a comment


def test_completion_keys_states_legs_actions_and_include_paths(client, workdir, trot):
    uri, text = trot
    lines = text.split("\n")
    edited = text + "pose \ngroup diag: \n\n"
    version = client.change(uri, edited)
    client.diagnostics(uri, version)
    n = len(lines)
    assert labels(client, uri, lsp.Position(n - 1, 5)) == ["extension", "retraction", "support"]
    assert {"FL", "FR", "RL", "RR"} <= set(labels(client, uri, lsp.Position(n, 12)))
    top = labels(client, uri, lsp.Position(n + 1, 0))
    assert {"gait", "legs", "matrix", "tolerance", "const", "pose", "reflexes"} <= set(top)
    assert {"hip_nom", "f", "A", "h", "clip"} <= set(
        labels(client, uri, at(edited, "pose support", "hip_nom")))
    includes = set(labels(client, uri, at(edited, "reflexes", "upstairs")))
    assert {"upstairs", "downstairs"} <= includes and not {"trot.fsm", "pace.fsm"} & includes
    client.change(uri, text)
    reflex_uri = client.open("reflexes/upstairs.fsm")
    reflex = (workdir / "reflexes/upstairs.fsm").read_text()
    client.diagnostics(reflex_uri)
    # legs from the gait that includes it; actions at a step's line start
    after_action = at(reflex, "retract swing", "swing")
    assert {"self", "swing", "FL", "RR", "front", "rear"} <= set(labels(client, reflex_uri, after_action))
    assert {"lift", "retract", "until"} <= set(labels(client, reflex_uri, at(reflex, "retract", "retract")))


def test_yaml_key_completion_and_hover(client, workdir):
    uri = client.open("gaits/trot.yaml")
    assert client.diagnostics(uri) == ()
    text = (workdir / "gaits/trot.yaml").read_text()
    keys = labels(client, uri, at(text, "f:", "f"))
    assert keys == ["f", "A", "h"]  # the keys of `modulation`
    assert "rad per unit of feedback action" in hover(client, uri, at(text, "feedback_scale", "feedback", 1))
    # a pose in a flow mapping: the same value as the .fsm twin's
    assert "0.45 rad, over the box [0, 0.9]" in hover(client, uri, at(text, "extension: {hip", "hip", 1))
    reflex = (workdir / "reflexes/upstairs.yaml").read_text()
    ruri = client.open("reflexes/upstairs.yaml")
    assert client.diagnostics(ruri) == ()
    trigger = at(reflex, "trigger:", "state: ")
    assert labels(client, ruri, lsp.Position(trigger.line, trigger.character + 7)) == \
        ["extension", "retraction", "support"]  # the value of `state` in the flow mapping
    assert {"event", "state", "when", "airborne", "dwell", "within"} <= set(
        labels(client, ruri, lsp.Position(trigger.line, trigger.character)))  # its keys
    assert "what the leg senses" in hover(client, ruri, at(reflex, "trigger:", "event", 1))


def test_definition_and_references(client, workdir, trot):
    uri, text = trot
    (d,) = client.request("text_document_definition", lsp.DefinitionParams(
        T(uri), at(text, "pose support", "hip_nom", 1)))
    assert d.uri == uri and d.range.start == at(text, "const hip_nom", "hip_nom")
    (inc,) = client.request("text_document_definition", lsp.DefinitionParams(
        T(uri), at(text, "reflexes", "downstairs", 2)))
    assert inc.uri == client.uri("reflexes/downstairs.fsm")
    refs = client.request("text_document_references", lsp.ReferenceParams(
        context=lsp.ReferenceContext(True), text_document=T(uri),
        position=at(text, "const hip_nom", "hip_nom")))
    assert sorted(r.range.start.line for r in refs) == [
        i for i, line in enumerate(text.split("\n")) if "hip_nom" in line.split("#")[0]]
    no_decl = client.request("text_document_references", lsp.ReferenceParams(
        context=lsp.ReferenceContext(False), text_document=T(uri),
        position=at(text, "const hip_nom", "hip_nom")))
    assert len(no_decl) == len(refs) - 1


def test_formatting_is_pmfsm_fmt(client, workdir):
    messy = (workdir / "gaits/trot.fsm").read_text().replace(
        "    T S S T", "  T   S S T").replace("tolerance 0.1 rad", "tolerance    0.1   rad")
    path = workdir / "gaits/messy.fsm"
    path.write_text(messy)
    uri = client.open("gaits/messy.fsm")
    (edit,) = client.request("text_document_formatting", lsp.DocumentFormattingParams(
        T(uri), lsp.FormattingOptions(4, True)))
    subprocess.run([sys.executable, "-m", "pmfsm", "fmt", "gaits/messy.fsm"], cwd=workdir,
                   check=True, capture_output=True)
    assert edit.new_text == path.read_text() != messy
    # a range holding the matrix only: the tolerance line is left as it is
    start = at(messy, "T   S", "T")
    edits = client.request("text_document_range_formatting", lsp.DocumentRangeFormattingParams(
        T(uri), lsp.Range(lsp.Position(start.line, 0), lsp.Position(start.line + 1, 0)),
        lsp.FormattingOptions(4, True)))
    assert [(e.range.start.line, e.new_text) for e in edits] == [(start.line, "    T S S T\n")]


def test_quick_fixes_did_you_mean_and_missing_key(client, workdir, trot):
    uri, text = trot
    typo = text.replace("pose retraction:", "pose retractoin:")
    (diag,) = client.diagnostics(uri, client.change(uri, typo))
    (action,) = client.request("text_document_code_action", lsp.CodeActionParams(
        T(uri), diag.range, lsp.CodeActionContext([diag])))
    (edit,) = action.edit.changes[uri]
    lines = typo.split("\n")
    line = lines[edit.range.start.line]
    lines[edit.range.start.line] = line[:edit.range.start.character] + edit.new_text + \
        line[edit.range.end.character:]
    assert "\n".join(lines) == text  # the fix gives back the stock spec
    assert client.diagnostics(uri, client.change(uri, "\n".join(lines))) == ()
    missing = client.open("gaits/nameless.fsm", "legs FL FR\nmatrix {\n    T S\n    S T\n}\n")
    (diag,) = client.diagnostics(missing)
    assert diag.code == "E004"
    (action,) = client.request("text_document_code_action", lsp.CodeActionParams(
        T(missing), diag.range, lsp.CodeActionContext([diag])))
    (edit,) = action.edit.changes[missing]
    assert edit.new_text == "gait nameless\n" and edit.range.start == lsp.Position(0, 0)
    fixed = edit.new_text + "legs FL FR\nmatrix {\n    T S\n    S T\n}\n"
    assert client.diagnostics(missing, client.change(missing, fixed)) == ()
