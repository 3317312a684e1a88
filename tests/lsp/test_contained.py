"""Bad input stays contained: a huge, binary-laced, deeply nested or garbled document gets
the compiler's diagnostic (its limits hold here too), requests anywhere in it answer
without an error, and the server goes on serving."""
from __future__ import annotations

import pytest
from lsprotocol import types as lsp

from lsp_helpers import as_compiler, comparable, compiler_json

T = lsp.TextDocumentIdentifier
HEAD = "gait g\nlegs FL FR\nmatrix {\n    T S\n    S T\n}\n"
HOSTILE = {
    "huge.fsm": HEAD + "# padding\n" * 8000,  # 80 kB > the 64 KiB limit: E014
    "nul.fsm": HEAD + "const k = 1\0\n",  # E015
    "deep.fsm": HEAD + "pose support: hip = " + "(" * 3000 + "A" + ")" * 3000 + "\n",
    "deep.yaml": "gait: g\nlegs: " + "[" * 5000 + "]" * 5000 + "\n",
    "long.fsm": HEAD + "const k = " + "1 + " * 12000 + "$\n",  # a 48 kB line, E001 at its end
    "garbage.fsm": "\x7f\x1b[31m}}}{{{ \u202e @@@ \ud7ff\n" * 50,
    "laughs.yaml": "".join(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}" if i else "x"] * 9)
                           + "]\n" for i in range(7)) + "gait: g\n",
}


@pytest.fixture(scope="module")
def hostile(client, workdir):
    folder = workdir / "hostile"
    folder.mkdir()
    for name, text in HOSTILE.items():
        (folder / name).write_text(text)
    names = [f"hostile/{n}" for n in HOSTILE]
    return names, compiler_json(workdir, names), {n: client.open(n, HOSTILE[n.split("/")[1]])
                                                  for n in names}


def test_hostile_documents_get_the_compilers_diagnostics(client, hostile):
    names, expected, uris = hostile
    for name in names:
        got = client.diagnostics(uris[name])
        assert got, name  # every one of them is an error
        assert sorted(comparable(as_compiler(d, name)) for d in got) == \
            sorted(map(comparable, expected[name])), name
    codes = {name: {d["code"] for d in expected[name]} for name in names}
    assert codes["hostile/huge.fsm"] == {"E014"} and codes["hostile/nul.fsm"] == {"E015"}


def test_requests_anywhere_in_them_answer_and_the_server_goes_on(client, hostile, workdir):
    names, _, uris = hostile
    for name in names:
        uri = uris[name]
        for position in (lsp.Position(0, 0), lsp.Position(6, 40), lsp.Position(10**6, 10**6)):
            client.request("text_document_hover", lsp.HoverParams(T(uri), position))
            client.request("text_document_completion", lsp.CompletionParams(T(uri), position))
            client.request("text_document_definition", lsp.DefinitionParams(T(uri), position))
        client.request("text_document_formatting", lsp.DocumentFormattingParams(
            T(uri), lsp.FormattingOptions(4, True)))
    assert client.process.returncode is None
    assert b"Traceback" not in client.stderr, client.stderr[-2000:].decode()
    uri = client.open("gaits/trot.fsm")  # still serving
    assert client.diagnostics(uri) == ()


def test_yaml_that_is_no_spec_is_left_alone(client, workdir):
    (workdir / "task.yaml").write_text("name: stairs\nterrain: {kind: stairs}\n")
    uri = client.open("task.yaml")
    assert client.diagnostics(uri) == ()
    assert client.request("text_document_hover", lsp.HoverParams(T(uri), lsp.Position(0, 1))) is None
    # a trajectory generator beside the gaits (gaits/tg/) is no spec either
    assert client.diagnostics(client.open("gaits/tg/trot.yaml")) == ()


def test_columns_after_a_character_beyond_the_bmp_follow_the_agreed_encoding(client, workdir):
    """The compiler counts code points; LSP counts UTF-16 units unless the client agrees
    on another encoding: a `🦿` (one code point, two UTF-16 units) shifts what follows."""
    from pmfsm.lsp.client import Client

    text = HEAD + 'description "\U0001F9BF legs" $\n'
    (workdir / "emoji.fsm").write_text(text)
    (want,) = compiler_json(workdir, ["emoji.fsm"])["emoji.fsm"]
    (utf16,) = client.diagnostics(client.open("emoji.fsm"))
    assert utf16.code == want["code"] == "E001"
    assert utf16.range.start.character == want["column"] - 1 + 1  # the emoji's second unit
    with Client(cwd=workdir, position_encodings=["utf-32"]) as other:
        assert other.init.capabilities.position_encoding == "utf-32"
        (utf32,) = other.diagnostics(other.open("emoji.fsm"))
    assert utf32.range.start.character == want["column"] - 1
