"""`.fsm` text -> the positioned document tree (`pmfsm.dsl.tree`), with lark (grammar.lark).

The conversion only builds nodes, each with its source span; keys, types and meaning are
checked later, by `build` and `validate`, the same way as for YAML. Repeated statements
(`const`, `pose`, `group`, `step`) gather into one collection each, so that the tree has the
shape of the YAML form. A syntax error becomes one E001 diagnostic at the offending token
(or, for a line that ends too early, at the end of that line).
"""
from __future__ import annotations

import difflib
import re
from pathlib import Path

from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from pmfsm.dsl.diagnostics import Diagnostic, Span
from pmfsm.dsl.limits import MAX_EXPRESSION_DEPTH, too_large
from pmfsm.dsl.tree import Entry, Map, Node, Scalar, Seq

GRAMMAR = Path(__file__).with_name("grammar.lark")
# first words of statements the grammar knows (for "did you mean" on a garbled line)
KEYWORDS = ("matrix", "modulation", "const", "pose", "group", "on", "step")
_COMMENTS: list[Token] = []  # filled by the lexer during one parse (see `parse_tree`)
_PARSER: Lark | None = None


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
            cache=True,  # the LALR tables, in the temp dir: keeps `compile --check` fast
        )
    return _PARSER


def parse_tree(text: str, file: str = "") -> tuple[Tree | None, list[Token], list[Diagnostic]]:
    """Parse `.fsm` text to lark's tree; also returns the comments (for `fmt`)."""
    big = too_large(len(text.encode("utf-8", "surrogatepass")), "the file")
    if big:
        return None, [], [Diagnostic("E014", big, file, Span(1, 1))]
    _COMMENTS.clear()
    try:
        tree = parser().parse(text, start="start")
    except UnexpectedInput as err:
        return None, [], [syntax_diagnostic(err, text, file)]
    comments = list(_COMMENTS)
    _COMMENTS.clear()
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
    return convert(tree, text), diagnostics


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


# ---- lark tree -> document tree ----------------------------------------------------------
def tok_span(tok: Token) -> Span:
    return Span(tok.line, tok.column, tok.end_line or tok.line, tok.end_column or tok.column + 1)


def tree_span(tree: Tree) -> Span:
    m = tree.meta
    if getattr(m, "empty", True):
        return Span(1, 1)
    return Span(m.line, m.column, m.end_line, m.end_column)


def scalar(item: Token | Tree) -> Scalar:
    """A NAME, number or string, as a Scalar."""
    if isinstance(item, Token):
        return Scalar(item.value, tok_span(item), item.value)
    value = item.children[0]
    if item.data == "number":
        number = float(value) if any(c in value for c in ".eE") else int(value)
        return Scalar(number, tok_span(value), value.value)
    if item.data == "string":
        inner = re.sub(r'\\(["\\])', r"\1", value.value[1:-1])  # escapes: \" and \\ only
        return Scalar(inner, tok_span(value), value.value,
                      text_column=value.column + 1)
    raise AssertionError(item.data)


def with_unit(node: Scalar | Seq, unit: Tree | None) -> Scalar | Seq:
    if unit is not None:
        node.unit = unit.children[0].value
        node.unit_span = tok_span(unit.children[0])
    return node


class _Text:
    """The source text, so that an expression travels as its own text (with its span)."""

    def __init__(self, text: str):
        self.text = text

    def expression(self, tree: Tree | Token) -> Scalar:
        if isinstance(tree, Token):
            return Scalar(tree.value, tok_span(tree), tree.value)
        m = tree.meta
        source = self.text[m.start_pos:m.end_pos]
        return Scalar(source, tree_span(tree), source)


def convert(tree: Tree, text: str) -> Map:
    """lark's tree of a whole spec -> a Map of top-level entries."""
    return _convert(tree, _Text(text))


def _convert(tree: Tree, src: _Text) -> Map:
    entries: list[Entry] = []
    collections: dict[str, Entry] = {}

    def add_collection(key: str, span: Span, seq: bool = False) -> Map | Seq:
        if key not in collections:
            collections[key] = Entry(key, span, Seq([], span) if seq else Map([], span))
            entries.append(collections[key])
        return collections[key].value  # type: ignore[return-value]

    for stmt in tree.children:
        span = tree_span(stmt)
        kids = stmt.children
        if stmt.data == "entry":
            key_tok = kids[0].children[0]
            entries.append(Entry(key_tok.value, tok_span(key_tok), _entry_value(kids[1:])))
        elif stmt.data == "matrix":
            head = Span(span.line, span.column, span.line, span.column + len("matrix"))
            rows = [Seq([scalar(c) for c in row.children], tree_span(row)) for row in kids]
            entries.append(Entry("matrix", head, Seq(rows, span)))
        elif stmt.data == "modulation":
            head = Span(span.line, span.column, span.line, span.column + len("modulation"))
            items = []
            for item in kids:
                name, rng = item.children[0], item.children[1]
                unit = item.children[2] if len(item.children) > 2 else None
                seq = Seq([scalar(n) for n in rng.children], tree_span(rng))
                items.append(Entry(name.value, tok_span(name), with_unit(seq, unit)))
            entries.append(Entry("modulation", head, Map(items, span)))
        elif stmt.data == "const":
            consts = add_collection("constants", span)
            consts.entries.append(Entry(kids[0].value, tok_span(kids[0]), src.expression(kids[1])))
        elif stmt.data == "pose":
            state = kids[0]
            fields = [k for k in kids[1:] if isinstance(k, Tree)]
            pose = Map([Entry(f.children[0].value, tok_span(f.children[0]),
                              src.expression(f.children[1])) for f in fields], span)
            if isinstance(kids[1], Token):  # pose STATE for GROUP: ...
                overrides = add_collection("pose_overrides", span)
                target = kids[1]
                group = next((e.value for e in overrides.entries if e.key == target.value), None)
                if group is None:
                    group = Map([], span)
                    overrides.entries.append(Entry(target.value, tok_span(target), group))
                group.entries.append(Entry(state.value, tok_span(state), pose))
            else:
                add_collection("poses", span).entries.append(
                    Entry(state.value, tok_span(state), pose))
        elif stmt.data == "group":
            groups = add_collection("groups", span)
            legs = Seq([scalar(t) for t in kids[1:]], tree_span(stmt))
            groups.entries.append(Entry(kids[0].value, tok_span(kids[0]), legs))
        elif stmt.data == "trigger":
            guards = [k for k in kids if isinstance(k, Tree)]
            when = [k for k in kids[2:] if isinstance(k, Token)]
            trigger = [Entry("event", tok_span(kids[0]), scalar(kids[0])),
                       Entry("state", tok_span(kids[1]), scalar(kids[1]))]
            if when:
                words = "_".join(t.value for t in when)
                wspan = Span(when[0].line, when[0].column, when[-1].end_line, when[-1].end_column)
                trigger.append(Entry("when", wspan, Scalar(words, wspan, words)))
            for guard in guards:  # `airborne 0.05 s`: a key, a number, an optional unit
                name, rest = guard.children[0], guard.children[1:]
                value = with_unit(scalar(rest[0]), rest[1] if len(rest) > 1 else None)
                trigger.append(Entry(name.value, tok_span(name), value))
            head = Span(span.line, span.column, span.line, span.column + 2)
            entries.append(Entry("trigger", head, Map(trigger, span)))
        elif stmt.data == "step":
            steps = add_collection("steps", span, seq=True)
            steps.items.append(_step(stmt, span))
    return Map(entries, tree_span(tree) if tree.children else Span(1, 1))


def _entry_value(parts: list) -> Node:
    first = parts[0]
    if first.data == "number":
        return with_unit(scalar(first), parts[1] if len(parts) > 1 else None)
    if first.data == "words":
        items = [scalar(w) for w in first.children]
        if len(items) == 1:
            return items[0]
        return Seq(items, Span(items[0].span.line, items[0].span.column,
                               items[-1].span.end_line, items[-1].span.end_column))
    # pairs
    pairs = [Entry(p.children[0].value, tok_span(p.children[0]), scalar(p.children[1]))
             for p in first.children]
    return Map(pairs, tree_span(first))


def _step(stmt: Tree, span: Span) -> Map:
    entries: list[Entry] = []
    actions: list[Node] = []
    for item in stmt.children:
        if isinstance(item, Tree) and item.data == "number":
            entries.append(Entry("number", tok_span(item.children[0]), scalar(item)))
        elif item.data == "action":
            do, rest = item.children[0], item.children[1:]
            names = [t for t in rest if isinstance(t, Token)]
            fields = [Entry("do", tok_span(do), scalar(do)),
                      Entry("legs", tok_span(names[0]),
                            Seq([scalar(t) for t in names], tok_span(names[0])))]
            amount = [t for t in rest if isinstance(t, Tree) and t.data == "number"]
            if amount:
                units = [t for t in rest if isinstance(t, Tree) and t.data == "unit"]
                by = with_unit(scalar(amount[0]), units[0] if units else None)
                fields.append(Entry("by", by.span, by))
            actions.append(Map(fields, tree_span(item)))
        elif item.data == "until":
            exit_tok = item.children[0]
            entries.append(Entry("exit", tok_span(exit_tok), scalar(exit_tok)))
            rest = item.children[1:]
            if rest and isinstance(rest[0], Tree):
                entries.append(Entry("steps", tok_span(rest[0].children[0]), scalar(rest[0])))
                rest = rest[1:]
            if rest:  # TIMEOUT number
                entries.append(Entry("timeout", tok_span(rest[0]), scalar(rest[1])))
    entries.insert(0, Entry("actions", span, Seq(actions, span)))
    return Map(entries, span)
