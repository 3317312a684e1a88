"""`.fsm` text -> the positioned document tree (`pmfsm.dsl.tree`), with lark (grammar.lark).

`parse_tree` gives lark's tree (and the comments, for `fmt`); `parse` turns it into the
document tree with `pmfsm.dsl.fsm_tree.ToDocument`. A syntax error becomes one E001
diagnostic at the offending token (or, for a line that ends too early, at the end of that
line); an expression nested too deep, one E013.
"""
from __future__ import annotations

import sys
from contextvars import ContextVar
from pathlib import Path

from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from pmfsm.bytecode import private_file, private_folder
from pmfsm.dsl.diagnostics import Diagnostic, Span
from pmfsm.dsl.fsm_tree import ToDocument
from pmfsm.dsl.limits import MAX_EXPRESSION_DEPTH, too_large
from pmfsm.dsl.tree import Map

GRAMMAR = Path(__file__).with_name("grammar.lark")
# first words of statements the grammar knows (for "did you mean" on a garbled line)
KEYWORDS = ("matrix", "modulation", "const", "pose", "group", "on", "step")


class _CommentSink:
    """The lexer's COMMENT callback: appends to the comment list of the parse in progress
    in this thread/context (`parse_tree` sets one per parse, so parses in threads, or one
    started from another, never share a list); outside `parse_tree` comments are dropped."""

    current: ContextVar[list | None] = ContextVar("pmfsm_fsm_comments", default=None)

    def append(self, token: Token) -> None:
        sink = self.current.get()
        if sink is not None:
            sink.append(token)


_COMMENTS = _CommentSink()  # the parser's lexer_callbacks target (see `parse_tree`)
_PARSER: Lark | None = None


def cache_file() -> str | bool:
    """Where lark keeps the LALR tables it pickles, or False for no cache.

    Lark unpickles that file, so it must live where only this user can write: not lark's
    default (a predictable name in the shared temp folder, issue 22), but a 0700 folder,
    $XDG_CACHE_HOME/pmfsm or ~/.cache/pmfsm, checked to be this user's and writable by
    nobody else (else no cache: about 150 ms more per `compile --check`,
    results/bench/compile.txt). No cache where the system has no user ids (Windows).
    The folder and its checks: pmfsm.bytecode (pmfsm's bytecode is cached there too)."""
    folder = private_folder()
    if folder is None:
        return False
    import lark

    name = folder / f"lark-{lark.__version__}-py{sys.version_info[0]}{sys.version_info[1]}.cache"
    # absent: lark writes it (it checks the grammar's hash when it reads it)
    return str(name) if private_file(name) else False


def parser() -> Lark:
    global _PARSER
    if _PARSER is None:
        _PARSER = Lark(
            GRAMMAR.read_text(),
            parser="lalr",
            start=["start", "expr_start"],
            propagate_positions=True,
            maybe_placeholders=False,
            lexer_callbacks={"COMMENT": _COMMENTS.append},
            cache=cache_file(),  # the LALR tables: keeps `compile --check` fast
        )
    return _PARSER


def parse_tree(text: str, file: str = "") -> tuple[Tree | None, list[Token], list[Diagnostic]]:
    """Parse `.fsm` text to lark's tree; also returns the comments (for `fmt`)."""
    big = too_large(len(text.encode("utf-8", "surrogatepass")), "the file")
    if big:
        return None, [], [Diagnostic("E014", big, file, Span(1, 1))]
    comments: list[Token] = []
    reset = _CommentSink.current.set(comments)
    try:
        tree = parser().parse(text, start="start")
    except UnexpectedInput as err:
        return None, [], [syntax_diagnostic(err, text, file)]
    finally:
        _CommentSink.current.reset(reset)
    deep = too_deep(tree, text)
    if deep is not None:
        m = deep.meta
        return None, [], [Diagnostic(
            "E013", f"an expression nests more than {MAX_EXPRESSION_DEPTH} levels deep", file,
            Span(m.line, m.column, m.line, m.end_column if m.end_line == m.line else 0),
            "nesting counts parentheses, calls, signs and powers; name a part of it with "
            "`const`")]
    return tree, comments, []


NESTING = ("paren", "call", "neg", "pos", "pow")  # the expression nodes that nest


def too_deep(tree: Tree, text: str) -> Tree | None:
    """The first expression node of `tree` (parsed from `text`) nested deeper than
    MAX_EXPRESSION_DEPTH, or None. Iterative: it must not itself run out of stack on the
    input it guards against."""
    if sum(text.count(c) for c in "(+-^*") <= MAX_EXPRESSION_DEPTH:
        return None  # each level of nesting is written with one of these: no walk needed
    todo: list[tuple[Tree, int]] = [(tree, 0)]
    while todo:
        node, depth = todo.pop()
        if node.data in NESTING:
            depth += 1
            if depth > MAX_EXPRESSION_DEPTH:
                return node
        todo.extend((child, depth) for child in node.children if isinstance(child, Tree))
    return None


def parse(text: str, file: str = "") -> tuple[Map | None, list[Diagnostic]]:
    tree, _, diagnostics = parse_tree(text, file)
    if tree is None:
        return None, diagnostics
    return ToDocument(text).transform(tree), diagnostics


# ---- syntax errors ---------------------------------------------------------------------
def describe_expected(names: set[str]) -> str:
    readable = set()
    for name in names:
        if name in ("_NL", "$END"):
            readable.add("end of line" if name == "_NL" else "end of file")
            continue
        if name in ("NAME", "SIGNED", "UNSIGNED", "ESCAPED_STRING"):
            readable.add({"NAME": "a name", "SIGNED": "a number", "UNSIGNED": "a number",
                          "ESCAPED_STRING": "a string"}[name])
            continue
        try:
            pattern = parser().get_terminal(name).pattern
            readable.add(f"'{pattern.value}'" if pattern.type == "str" else name.lower())
        except KeyError:
            readable.add(name.lower())
    items = sorted(readable)
    if len(items) > 6:
        items = items[:6] + ["..."]
    return ", ".join(items)


def _end_of_content(text: str, line: int) -> int:
    """Column just after the last character of `line` that is not blank or a comment."""
    lines = text.splitlines()
    if not 1 <= line <= len(lines):
        return 1
    content = lines[line - 1].split("#", 1)[0].rstrip()
    return len(content) + 1


def _last_content_line(text: str) -> int:
    lines = text.splitlines()
    for i in range(len(lines), 0, -1):
        if lines[i - 1].split("#", 1)[0].strip():
            return i
    return 1


def syntax_diagnostic(err: UnexpectedInput, text: str, file: str) -> Diagnostic:
    expected = getattr(err, "expected", None) or getattr(err, "allowed", None) or set()
    hint = f"expected {describe_expected(set(expected))}" if expected else None
    if isinstance(err, UnexpectedCharacters):
        char = text[err.pos_in_stream] if err.pos_in_stream < len(text) else ""
        span = Span(err.line, err.column)
        message = f"unexpected character {char!r}"
    elif isinstance(err, (UnexpectedToken, UnexpectedEOF)) and (
        isinstance(err, UnexpectedEOF) or err.token.type == "$END"
    ):
        line = _last_content_line(text)
        span = Span(line, _end_of_content(text, line))
        message = "unexpected end of file"
    elif isinstance(err, UnexpectedToken) and err.token.type == "_NL":
        line = err.token.line
        span = Span(line, _end_of_content(text, line))
        message = "unexpected end of line"
    else:
        token = err.token  # type: ignore[attr-defined]
        span = Span(token.line, token.column, token.end_line or token.line,
                    token.end_column or token.column + 1)
        message = f"unexpected {token.value!r}"
        first = text.splitlines()[token.line - 1].split()[0] if text.splitlines() else ""
        import difflib  # here: only a syntax error needs it (`compile --check` startup)

        close = difflib.get_close_matches(first, KEYWORDS, n=1, cutoff=0.7)
        if close and first not in KEYWORDS and first not in statement_keys():
            column = text.splitlines()[token.line - 1].index(first) + 1
            return Diagnostic("E003", f"unknown statement '{first}'", file,
                              Span(token.line, column, token.line, column + len(first)),
                              f"did you mean '{close[0]}'?")
    return Diagnostic("E001", message, file, span, hint)


def statement_keys() -> set[str]:
    """The `key value` statements (gait, legs, durations, ...): known, even when the rest
    of their line is wrong."""
    from pmfsm.dsl.schema import KEYS

    return {key for kind in ("gait", "reflex") for key in KEYS[kind][0]}
