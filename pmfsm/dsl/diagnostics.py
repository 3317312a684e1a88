"""Diagnostics: what the spec compiler tells a person about their spec.

A `Diagnostic` has a stable code (`E101`, `W201`, ...; the list is `CODES`, documented in
docs/spec-language.md), a severity, a position (1-based line and column, end column
exclusive) and a message with an optional hint. `render` prints it the way compilers do::

    gaits/bad.fsm:4:7: error[E103 successive-transfer]: leg FR is in transfer ...
       4 |     S T S T
         |       ^
      hint: ...

`SpecError` carries the rendered diagnostics of a spec that failed to compile.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable, Literal

from pmfsm.dsl.limits import MAX_SHOWN
from pmfsm.errors import UserError

Severity = Literal["error", "warning"]

# code -> short name. Stable: never renumber; retire a code rather than reuse it.
CODES: dict[str, str] = {
    # the text of a spec
    "E001": "syntax",
    "E002": "yaml-syntax",
    "E003": "unknown-key",
    "E004": "missing-key",
    "E005": "wrong-type",
    "E006": "file-not-found",
    "E007": "duplicate-key",
    "E008": "expression-syntax",
    "E009": "unknown-name",
    "E010": "bad-value",
    "E011": "wrong-spec-kind",
    "E012": "number-range",
    "E013": "too-deep",
    "E014": "too-large",
    "E015": "not-text",
    # gaits
    "E101": "row-length",
    "E102": "bad-symbol",
    "E103": "successive-transfer",
    "E104": "duplicate-leg",
    "E105": "empty-matrix",
    "E106": "no-legs",
    "E110": "duration-range",
    "E111": "duration-sum",
    "E112": "range-order",
    "E113": "non-positive",
    "E114": "unit-mismatch",
    "E120": "pose-fields",
    "E121": "unknown-group",
    "E122": "group-unknown-leg",
    "E123": "not-constant",
    "E124": "bad-call",
    "E125": "pose-not-finite",
    # reflexes
    "E301": "unknown-leg",
    "E302": "unknown-state",
    "E303": "unknown-action",
    "E304": "duplicate-reflex-id",
    "E305": "duplicate-reflex-code",
    "E306": "no-steps",
    "E307": "action-amount",
    "E308": "step-count",
    "E309": "step-order",
    # binding a spec to a robot (pmfsm.envs.binding)
    "E501": "leg-binding",
    # warnings
    "W201": "leg-never-swings",
    "W202": "row-without-swing",
    "W203": "row-without-support",
    "W204": "duty-factor",
    # the model checker (pmfsm.dsl.modelcheck, pmfsm.dsl.properties): over every path
    "E401": "transfer-twice",
    "E402": "trap",
    "E403": "invariant",
    "E404": "search-bound",
    "W401": "reflex-never-fires",
    "W402": "unreachable",
}


EXCERPT_WIDTH = 120  # characters of a source line shown under a diagnostic


@dataclass(frozen=True)
class Span:
    """A source range: 1-based line and column; `end_column` is exclusive."""

    line: int
    column: int
    end_line: int = 0  # 0: same as line
    end_column: int = 0  # 0: column + 1

    def __post_init__(self) -> None:
        if self.end_line == 0:
            object.__setattr__(self, "end_line", self.line)
        if self.end_column == 0 or (
            self.end_line == self.line and self.end_column <= self.column
        ):
            object.__setattr__(self, "end_column", self.column + 1)


@dataclass(frozen=True)
class TraceStep:
    """One step of a counterexample: the configuration it leaves and the event that
    leaves it, with the spec places (file, span) that produced the transition."""

    state: str  # "0.extension", or "0.extension, UR step 1 (FL)" in a reflex
    phases: str  # per leg: "FL ext FR sup ..." ('^' marks a leg off the ground by a reflex)
    event: str  # what happens, and in how many control steps
    at: tuple[tuple[str, Span], ...] = ()

    def to_dict(self) -> dict:
        return {"state": self.state, "phases": self.phases, "event": self.event,
                "at": [{"file": f, "line": s.line, "column": s.column,
                        "end_column": s.end_column} for f, s in self.at]}


@dataclass(frozen=True)
class Diagnostic:
    code: str
    message: str
    file: str = ""
    span: Span | None = None
    hint: str | None = None
    severity: Severity = field(default="error")
    also: tuple[Span, ...] = ()  # further places the message refers to (shown with carets)
    trace: tuple[TraceStep, ...] = ()  # a counterexample, shortest first (E4xx)

    def __post_init__(self) -> None:
        if self.code not in CODES:
            raise ValueError(f"unknown diagnostic code {self.code}")  # a bug, not a user error
        object.__setattr__(self, "severity", "warning" if self.code[0] == "W" else "error")

    @property
    def name(self) -> str:
        return CODES[self.code]

    @property
    def line(self) -> int:
        return self.span.line if self.span else 1

    @property
    def column(self) -> int:
        return self.span.column if self.span else 1

    @property
    def end_column(self) -> int:
        return self.span.end_column if self.span else 2

    def to_dict(self) -> dict:
        out = {
            "file": self.file,
            "line": self.line,
            "column": self.column,
            "end_column": self.end_column,
            "severity": self.severity,
            "code": self.code,
            "name": self.name,
            "message": self.message,
            "hint": self.hint,
        }
        if self.trace:
            out["trace"] = [step.to_dict() for step in self.trace]
        return out

    def render(self, source: str | list[str] | None = None,
               sources: dict[str, list[str]] | None = None) -> str:
        """`file:line:col: severity[CODE name]: message`, the source line, a caret, a hint,
        and a counterexample trace if there is one. `source`: the file's text, or its
        lines (split once for many diagnostics); `sources`: file -> lines, for a trace's
        places in other files."""
        head = f"{visible(self.file or '<spec>')}:{self.line}:{self.column}: {self.severity}"
        lines = [f"{head}[{self.code} {self.name}]: {visible(self.message)}"]
        if source is not None and self.span is not None:
            src_lines = source.splitlines() if isinstance(source, str) else source
            spans = sorted({self.span, *self.also}, key=lambda s: (s.line, s.column))
            for line in sorted({s.line for s in spans}):
                lines.extend(_excerpt(src_lines, [s for s in spans if s.line == line]))
        if self.hint:
            lines.append(f"  hint: {visible(self.hint)}")
        if self.trace:
            lines.append(f"  counterexample, {len(self.trace) - 1} transition(s) from the start:")
            for i, step in enumerate(self.trace):
                lines.append(visible(f"  {i:>3}  {step.state:<28} {step.phases:<24} {step.event}"))
                for file, span in step.at:
                    src = (sources or {}).get(file)
                    lines.append(f"         {visible(file)}:{span.line}:{span.column}")
                    if src is not None:
                        lines.extend("       " + x for x in _excerpt(src, [span]))
        return "\n".join(lines)


def visible(text: str) -> str:
    """`text` safe to print on a terminal: control characters (ESC, CR, ...) and invisible
    format characters (bidi overrides and isolates, zero-width joiners) written as \\x1b,
    \\u202e escapes, so a spec, task or file name cannot recolour, rewrite or reorder what
    the terminal shows. Printable text (and its line breaks) comes back unchanged."""
    if text.isprintable():
        return text
    return "".join(c if c == "\n" else _visible_char(c) for c in text)


def _visible_char(c: str) -> str:
    if c.isprintable() or c == " ":
        return c
    if c == "\t":
        return " "
    code = ord(c)
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}" if code < 0x10000 \
        else f"\\U{code:08x}"


def _excerpt(src_lines: list[str], spans: list[Span]) -> list[str]:
    """The source line of `spans` (all on one line) and a caret line under each span;
    invisible characters escaped (`visible`), the carets widened under them."""
    line = spans[0].line
    if not 1 <= line <= len(src_lines):
        return []
    raw = src_lines[line - 1].expandtabs(1)
    marked = [False] * (len(raw) + 1)
    for span in spans:
        start = max(span.column, 1)
        end = span.end_column if span.end_line == span.line else len(raw) + 1
        end = max(start + 1, min(end, len(raw) + 1))
        for i in range(start - 1, min(end - 1, len(marked))):
            marked[i] = True
    pieces = [_visible_char(c) for c in raw] + [" "]
    text = "".join(pieces[:-1])
    caret_line = "".join(("^" if m else " ") * len(p) for p, m in zip(pieces, marked))
    if len(text) > EXCERPT_WIDTH:  # a huge line (a generated or hostile file): a window
        first = caret_line.find("^")
        start = max(0, min(first - 10, len(text) - EXCERPT_WIDTH))
        stop = start + EXCERPT_WIDTH
        text = ("..." if start else "") + text[start:stop] + ("..." if stop < len(text) else "")
        caret_line = ("   " if start else "") + caret_line[start:stop]
    number = str(line)
    return [f" {number} | {text}", f" {' ' * len(number)} | {caret_line.rstrip()}"]


def did_you_mean(word: str, choices: Iterable[str]) -> str | None:
    """A hint naming the closest choice, or None if nothing is close."""
    import difflib  # here: a spec without errors never needs it (`compile --check` startup)

    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f"did you mean '{close[0]}'?" if close else None


def sort_key(diag: Diagnostic) -> tuple:
    return (diag.file, diag.line, diag.column, diag.code)


def render_all(diagnostics: Iterable[Diagnostic], sources: dict[str, str]) -> str:
    """Render diagnostics in file/position order, each with its source line (each file's
    text split into lines once: a file with thousands of errors renders in linear time)."""
    lines = {file: text.splitlines() for file, text in sources.items()}
    ordered = sorted(diagnostics, key=sort_key)
    shown = "\n".join(d.render(lines.get(d.file), lines) for d in ordered[:MAX_SHOWN])
    if len(ordered) > MAX_SHOWN:  # a generated or hostile file: the first ones tell
        shown += f"\n... and {len(ordered) - MAX_SHOWN} more"
    return shown


def to_json(diagnostics: Iterable[Diagnostic]) -> str:
    import json  # here: only `--format json` needs it

    return json.dumps([d.to_dict() for d in sorted(diagnostics, key=sort_key)], indent=2)


def has_errors(diagnostics: Iterable[Diagnostic], strict: bool = False) -> bool:
    return any(d.severity == "error" or strict for d in diagnostics)


class SpecError(UserError):
    """A spec failed to load or compile; `render()` shows every diagnostic."""

    exit_code = 1

    def __init__(self, diagnostics: list[Diagnostic], sources: dict[str, str]):
        self.diagnostics = sorted(diagnostics, key=sort_key)
        self.sources = sources
        errors = sum(d.severity == "error" for d in diagnostics)
        super().__init__(f"{errors} error(s) in spec")

    def render(self) -> str:
        errors = sum(d.severity == "error" for d in self.diagnostics)
        text = render_all(self.diagnostics, self.sources)
        return f"{text}\n{errors} error(s); nothing was compiled"

    def __str__(self) -> str:
        return self.render()
