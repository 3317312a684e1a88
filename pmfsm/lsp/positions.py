"""Compiler positions <-> LSP positions.

The compiler counts lines and columns from 1, in code points (lark, PyYAML), with an
exclusive end column. LSP counts from 0, in the position encoding agreed at `initialize`
(UTF-16 code units unless the client offers another). A non-BMP character (an emoji in a
comment) is one code point but two UTF-16 units: everything after it on the line shifts.
"""
from __future__ import annotations

from lsprotocol import types as lsp

from pmfsm.dsl.diagnostics import Span

UNIT_BYTES = {"utf-8": 1, "utf-16": 2, "utf-32": 4}


class Codec:
    """Converts columns of one document's lines between code points and client units."""

    def __init__(self, text: str, encoding: str = "utf-16"):
        self.lines = text.split("\n")
        self.encoding = str(encoding).lower().replace("_", "-")
        if self.encoding not in UNIT_BYTES:
            self.encoding = "utf-16"

    def _units(self, chars: str) -> int:
        if self.encoding == "utf-32":
            return len(chars)
        codec = "utf-16-le" if self.encoding == "utf-16" else "utf-8"
        return len(chars.encode(codec, "surrogatepass")) // UNIT_BYTES[self.encoding]

    def line_text(self, line0: int) -> str:
        return self.lines[line0].rstrip("\r") if 0 <= line0 < len(self.lines) else ""

    def to_client(self, line0: int, char0: int) -> lsp.Position:
        """0-based line and code-point column -> an LSP Position. A column past the
        line's end (the compiler points just after the last character of a line that ends
        too early) stays past it: LSP reads that as the line's end."""
        text = self.line_text(line0)
        char0 = max(char0, 0)
        return lsp.Position(line=max(line0, 0),
                            character=self._units(text[:char0]) + max(0, char0 - len(text)))

    def to_chars(self, position: lsp.Position) -> tuple[int, int]:
        """An LSP Position -> 0-based line and code-point column (clamped to the line)."""
        text = self.line_text(position.line)
        if self.encoding == "utf-32":
            return position.line, min(position.character, len(text))
        units = 0
        for i, ch in enumerate(text):
            if units >= position.character:
                return position.line, i
            units += self._units(ch)
        return position.line, len(text)

    def span_range(self, span: Span | None) -> lsp.Range:
        """A compiler span -> an LSP range (the first character of the file if None)."""
        if span is None:
            return lsp.Range(self.to_client(0, 0), self.to_client(0, 1))
        end_line = span.end_line or span.line
        return lsp.Range(self.to_client(span.line - 1, span.column - 1),
                         self.to_client(end_line - 1, span.end_column - 1))

    def offset(self, position: lsp.Position) -> int:
        """An LSP Position -> an index into the text."""
        line, char = self.to_chars(position)
        return sum(len(x) + 1 for x in self.lines[:line]) + char

    def end(self) -> lsp.Position:
        return self.to_client(len(self.lines) - 1, len(self.line_text(len(self.lines) - 1)))
