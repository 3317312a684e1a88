"""Compiler diagnostics -> LSP diagnostics, per document.

Code, severity, message, hint and range are the compiler's (`Diagnostic.to_dict`, what
`pmfsm compile --check --format json` prints). The message carries the hint and, for the
model checker's findings, the counterexample as the terminal shows it; each transition of
the counterexample is also related information at the spec line that produced it. A
diagnostic of an included reflex is shown at the include's name in the gait, its own place
in the reflex file being the related information.
"""
from __future__ import annotations

from pathlib import Path

from lsprotocol import types as lsp

from pmfsm.dsl.diagnostics import Diagnostic, Span, sort_key
from pmfsm.dsl.limits import MAX_SHOWN
from pmfsm.lsp.analysis import Analysis
from pmfsm.lsp.positions import Codec

SOURCE = "pmfsm"


def uri_of(path: Path) -> str:
    return path.resolve().as_uri()


def message_of(diag: Diagnostic) -> str:
    """The message, its hint and its counterexample, as the terminal prints them."""
    lines = [diag.message]
    if diag.hint:
        lines.append(f"hint: {diag.hint}")
    if diag.trace:
        lines.append(f"counterexample, {len(diag.trace) - 1} transition(s) from the start:")
        lines += [f"{i:>3}  {s.state}  {s.phases}  {s.event}" for i, s in enumerate(diag.trace)]
    return "\n".join(lines)


class Converter:
    """Builds the LSP diagnostics of one analysis (one gait or reflex document)."""

    def __init__(self, analysis: Analysis, encoding: str, texts: dict[Path, str]):
        self.analysis, self.encoding = analysis, encoding
        self.texts = texts  # path -> text, for ranges in other files (includes)
        self._codecs: dict[Path, Codec] = {}

    def codec(self, path: Path) -> Codec:
        if path not in self._codecs:
            text = self.texts.get(path)
            if text is None:
                sources = self.analysis.checked.sources if self.analysis.checked else {}
                text = next((t for f, t in sources.items()
                             if self.analysis.files.get(f) == path), "")
            self._codecs[path] = Codec(text, self.encoding)
        return self._codecs[path]

    def location(self, file: str, span: Span | None) -> lsp.Location | None:
        path = self.analysis.files.get(file)
        if path is None:
            return None
        return lsp.Location(uri=uri_of(path), range=self.codec(path).span_range(span))

    def include_span(self, file: str) -> Span | None:
        """Where the gait names the included reflex `file` (None: given another way)."""
        checked = self.analysis.checked
        if checked is None or checked.spec is None:
            return None
        names = {n.value: n.span for n in getattr(checked.spec, "reflexes", [])}
        for name, ref in checked.included.items():
            if ref.file == file:
                return names.get(name)
        return None

    def one(self, diag: Diagnostic) -> lsp.Diagnostic:
        own = self.analysis.file
        related: list[lsp.DiagnosticRelatedInformation] = []
        message = message_of(diag)
        if diag.file in ("", own):
            where = self.analysis.path
            span = diag.span
        else:  # in an included reflex: at the include, the reflex's place related
            where, span = self.analysis.path, self.include_span(diag.file)
            message = f"in {diag.file}:{diag.line}:{diag.column}: {message}"
            there = self.location(diag.file, diag.span)
            if there is not None:
                related.append(lsp.DiagnosticRelatedInformation(there, diag.message))
        for other in diag.also:
            there = self.location(diag.file or own, other)
            if there is not None:
                related.append(lsp.DiagnosticRelatedInformation(there, "also here"))
        for i, step in enumerate(diag.trace):
            for file, at in step.at:
                there = self.location(file, at)
                if there is not None:
                    related.append(lsp.DiagnosticRelatedInformation(
                        there, f"counterexample step {i}: {step.state} ({step.phases}): "
                        f"{step.event}"))
        return lsp.Diagnostic(
            range=self.codec(where).span_range(span),
            message=message,
            severity=(lsp.DiagnosticSeverity.Warning if diag.severity == "warning"
                      else lsp.DiagnosticSeverity.Error),
            code=diag.code,
            source=SOURCE,
            related_information=related or None,
            data={"name": diag.name, "hint": diag.hint, "file": diag.file},
        )

    def all(self) -> list[lsp.Diagnostic]:
        """Every diagnostic in the compiler's order (the first MAX_SHOWN: a hostile file's
        thousands of errors stay a readable list, as in the terminal)."""
        ordered = sorted(self.analysis.diagnostics, key=sort_key)
        return [self.one(d) for d in ordered[:MAX_SHOWN]]
