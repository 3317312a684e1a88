"""Formatting through `pmfsm fmt` (`pmfsm.dsl.fmt.format_text`, the one formatter), for
the whole document or for a range: the formatted text's changed lines that overlap the
range. A `.fsm` file with a syntax error is left as it is (its diagnostic says why)."""
from __future__ import annotations

import difflib

from lsprotocol import types as lsp

from pmfsm.dsl.fmt import format_text
from pmfsm.lsp.positions import Codec


def format_edits(text: str, file: str, encoding: str,
                 within: lsp.Range | None = None) -> list[lsp.TextEdit]:
    formatted, _ = format_text(text, file)
    if formatted is None or formatted == text:
        return []
    codec = Codec(text, encoding)
    if within is None:
        return [lsp.TextEdit(lsp.Range(lsp.Position(0, 0), codec.end()), formatted)]
    old, new = text.splitlines(keepends=True), formatted.splitlines(keepends=True)
    first, last = within.start.line, within.end.line
    if within.end.character == 0 and last > first:
        last -= 1  # a range ending at a line's start does not take that line
    edits = []
    matcher = difflib.SequenceMatcher(a=old, b=new, autojunk=False)
    for tag, i1, i2, j1, j2 in matcher.get_opcodes():
        inside = first <= i1 <= last + 1 if i1 == i2 else i1 <= last and i2 - 1 >= first
        if tag == "equal" or not inside:
            continue
        start = lsp.Position(i1, 0)
        end = lsp.Position(i2, 0) if i2 < len(old) else codec.end()
        edits.append(lsp.TextEdit(lsp.Range(start, end), "".join(new[j1:j2])))
    return edits
