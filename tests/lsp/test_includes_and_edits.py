"""An include chain (a gait, its reflex, the reflex's unsaved edits), and an edit sequence
that breaks a spec and fixes it again, each step's diagnostics those of the compiler."""
from __future__ import annotations

from lsp_helpers import as_compiler, comparable, compiler_json

GAIT = "gait g\nlegs FL FR RL RR\nmatrix {\n    T S S T\n    S T T S\n}\nreflexes bump\n"
REFLEX = """\
reflex B
on contact during extension before targets
step 1 {
    lift self by 0.04 m
    until targets_reached
}
resume retry
"""


def test_error_in_an_included_reflex_is_shown_at_the_include(client, workdir):
    folder = workdir / "chain"
    folder.mkdir()
    (folder / "g.fsm").write_text(GAIT)
    (folder / "bump.fsm").write_text(REFLEX.replace("lift self", "lift FX"))  # E301
    gait = client.open("chain/g.fsm")
    (diag,) = client.diagnostics(gait)
    expected = compiler_json(workdir, ["chain/g.fsm"])["chain/bump.fsm"]
    (want,) = expected
    assert diag.code == want["code"] == "E301"
    # at the include's name in the gait (line 7, `bump`), the reflex's place related
    assert (diag.range.start.line, diag.range.start.character) == (6, 9)
    assert diag.message.startswith(f"in chain/bump.fsm:{want['line']}:{want['column']}: "
                                   f"{want['message']}")
    (related,) = diag.related_information
    assert related.location.uri == client.uri("chain/bump.fsm")
    assert (related.location.range.start.line + 1, related.location.range.start.character + 1) \
        == (want["line"], want["column"])
    # the reflex opened and fixed in the editor, unsaved: the gait is clean again
    reflex = client.open("chain/bump.fsm")
    assert [d.code for d in client.diagnostics(reflex)] == []  # alone, FX is not judged
    client.change(reflex, REFLEX)
    client.diagnostics_until(gait, lambda found: found == ())
    # broken again in the editor: the gait shows it again, without anything saved
    client.change(reflex, REFLEX.replace("during extension", "during extensoin"))
    (diag,) = client.diagnostics_until(gait, lambda found: [d.code for d in found] == ["E302"])
    assert diag.range.start.line == 6 and "chain/bump.fsm:2:" in diag.message
    # closed unsaved: the gait reads the file on disk again (FX)
    client.close_document(reflex)
    client.diagnostics_until(gait, lambda found: [d.code for d in found] == ["E301"])

def test_missing_include_is_the_compilers_e006(client, workdir):
    (workdir / "chain2").mkdir()
    (workdir / "chain2/g.fsm").write_text(GAIT.replace("bump", "nowhere"))
    got = [as_compiler(d, "chain2/g.fsm") for d in client.diagnostics(client.open("chain2/g.fsm"))]
    want = compiler_json(workdir, ["chain2/g.fsm"])["chain2/g.fsm"]
    assert sorted(map(comparable, got)) == sorted(map(comparable, want))
    assert [d["code"] for d in want] == ["E006"]


def test_break_and_fix_as_one_types(client, workdir):
    """Each keystroke a version; the diagnostics of the last version are the compiler's
    for that text, and earlier ones never overwrite it."""
    text = (workdir / "gaits/trot.fsm").read_text()
    uri = client.open("gaits/typing.fsm", text)
    assert client.diagnostics(uri) == ()
    broken = text.replace("    S T T S", "    S T S")  # E101 row-length, typed in steps
    steps = [text.replace("    S T T S", "    S T " + "T S"[:n]) for n in range(3, -1, -1)]
    for version_text in steps:
        version = client.change(uri, version_text)
    final = client.diagnostics(uri, version)
    (workdir / "gaits/typing.fsm").write_text(steps[-1])
    want = compiler_json(workdir, ["gaits/typing.fsm"])["gaits/typing.fsm"]
    assert sorted(comparable(as_compiler(d, "gaits/typing.fsm")) for d in final) == \
        sorted(map(comparable, want))
    assert {d["code"] for d in want} == {"E101"}
    version = client.change(uri, broken.replace("S T S", "S T T S"))  # fixed again
    assert client.diagnostics(uri, version) == ()
    # no publication is for a version older than one published before it
    versions = [p.version for _, p in client.published[uri]]
    assert versions == sorted(versions)


def test_keystrokes_as_incremental_changes(client, workdir):
    """Editors send ranges, not whole texts: typing a T over an S, then deleting it."""
    text = (workdir / "gaits/trot.fsm").read_text()
    uri = client.open("gaits/keys.fsm", text)
    assert client.diagnostics(uri) == ()
    row = text.split("\n").index("    S T T S")
    client.edit(uri, (row, 10), (row, 11), "")  # "    S T T " : a row one cell short
    (workdir / "gaits/keys.fsm").write_text(text.replace("    S T T S", "    S T T "))
    want = compiler_json(workdir, ["gaits/keys.fsm"])["gaits/keys.fsm"]
    got = client.diagnostics(uri)
    assert sorted(comparable(as_compiler(d, "gaits/keys.fsm")) for d in got) == \
        sorted(map(comparable, want)) and {d["code"] for d in want} == {"E101"}
    assert client.diagnostics(uri, client.edit(uri, (row, 10), (row, 10), "S")) == ()


def test_a_debounce_gathers_a_burst_of_edits_into_one_check(workdir):
    """With debounceMs, the edits of a burst are checked once, as the last one left the
    text; no intermediate version is published."""
    from pmfsm.lsp.client import Client

    text = (workdir / "gaits/trot.fsm").read_text()
    with Client(cwd=workdir, init_options={"debounceMs": 1500}) as slow:
        uri = slow.open("gaits/burst.fsm", text)
        assert slow.diagnostics(uri) == ()
        before = len(slow.published[uri])
        for tolerance in ("0.2", "0.3", "0.4", "0.5"):
            version = slow.change(uri, text.replace("tolerance 0.1", f"tolerance {tolerance}"))
        assert slow.diagnostics(uri, version) == ()
        assert [p.version for _, p in slow.published[uri][before:]] == [version]
