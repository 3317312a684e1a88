"""lark's tree of a `.fsm` spec -> the positioned document tree (`pmfsm.dsl.tree`).

`ToDocument` is a lark `Transformer` with one method per grammar rule; it only builds
nodes, each with its source span; keys, types and meaning are checked later, by `build` and
`validate`, the same way as for YAML. Every statement becomes a `Placed` node (where it goes
in the document); `start` gathers repeated statements (`const`, `pose`, `group`, `step`)
into one collection each, so that the tree has the shape of the YAML form. An expression
travels as its source text (with its span) and lark's own subtree of it (`Scalar.tree`):
`pmfsm.dsl.expr` folds that subtree, so a `.fsm` expression is parsed once, with the file.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

from lark import Token, Transformer, Tree, v_args

from pmfsm.dsl.diagnostics import Span
from pmfsm.dsl.limits import integer
from pmfsm.dsl.tree import Entry, Map, Node, Scalar, Seq

# the collections repeated statements gather into; "" is a top-level entry of its own
COLLECTIONS = {"constants": Map, "poses": Map, "groups": Map, "steps": Seq}


@dataclass
class Placed:
    """A statement's node and where it goes: `collection` ("" = the top level), and for a
    pose override, the group or leg (`target`) it is filed under."""

    collection: str
    span: Span  # the statement's
    entry: Entry | None = None
    item: Node | None = None  # an element of a Seq collection (a step)
    target: Token | None = None


def tok_span(tok: Token) -> Span:
    return Span(tok.line, tok.column, tok.end_line or tok.line, tok.end_column or tok.column + 1)


def meta_span(meta) -> Span:
    if getattr(meta, "empty", True):
        return Span(1, 1)
    return Span(meta.line, meta.column, meta.end_line, meta.end_column)


def head_span(meta, keyword: str) -> Span:
    """The statement's keyword (`matrix`, `modulation`, `on`)."""
    span = meta_span(meta)
    return Span(span.line, span.column, span.line, span.column + len(keyword))


def as_scalar(item: Token | Scalar) -> Scalar:
    """A NAME token as a Scalar (numbers and strings are Scalars already)."""
    if isinstance(item, Token):
        return Scalar(item.value, tok_span(item), item.value)
    return item


def with_unit(node: Scalar | Seq, unit: Token | None) -> Scalar | Seq:
    if unit is not None:
        node.unit, node.unit_span = unit.value, tok_span(unit)
    return node


class ToDocument(Transformer):
    """One method per rule of grammar.lark's statements. The expression rules (sum,
    product, neg, pos, pow, num, name, call, paren) have no method: lark's default rebuilds
    their subtree as it is, with its positions, and `expression` keeps it."""

    def __init__(self, text: str):
        super().__init__(visit_tokens=False)
        self.text = text

    def expression(self, part: Tree | Token) -> Scalar:
        """An expression: its source text, its span and lark's subtree (`part`)."""
        if isinstance(part, Token):
            return as_scalar(part)
        meta = part.meta
        source = self.text[meta.start_pos:meta.end_pos]
        return Scalar(source, meta_span(meta), source, tree=part)

    # ---- values -----------------------------------------------------------------------
    def number(self, kids: list) -> Scalar:
        tok = kids[0]
        value = float(tok) if any(c in tok for c in ".eE") else integer(tok)
        return Scalar(value, tok_span(tok), tok.value)

    def string(self, kids: list) -> Scalar:
        tok = kids[0]
        inner = re.sub(r'\\(["\\])', r"\1", tok.value[1:-1])  # escapes: \" and \\ only
        return Scalar(inner, tok_span(tok), tok.value, text_column=tok.column + 1)

    def unit(self, kids: list) -> Token:
        return kids[0]

    def key(self, kids: list) -> Token:
        return kids[0]

    def words(self, kids: list) -> Node:
        items = [as_scalar(w) for w in kids]
        if len(items) == 1:
            return items[0]
        first, last = items[0].span, items[-1].span
        return Seq(items, Span(first.line, first.column, last.end_line, last.end_column))

    def pair(self, kids: list) -> Entry:
        return Entry(kids[0].value, tok_span(kids[0]), as_scalar(kids[1]))

    @v_args(meta=True)
    def pairs(self, meta, kids: list) -> Map:
        return Map(kids, meta_span(meta))

    @v_args(meta=True)
    def range(self, meta, kids: list) -> Seq:
        return Seq(kids, meta_span(meta))

    @v_args(meta=True)
    def row(self, meta, kids: list) -> Seq:
        return Seq([as_scalar(c) for c in kids], meta_span(meta))

    def mod_item(self, kids: list) -> Entry:
        name, rng, *unit = kids
        return Entry(name.value, tok_span(name), with_unit(rng, unit[0] if unit else None))

    def pose_field(self, kids: list) -> Entry:
        return Entry(kids[0].value, tok_span(kids[0]), self.expression(kids[1]))

    def guard(self, kids: list) -> Entry:  # `airborne 0.05 s`: a key, a number, a unit
        name, value, *unit = kids
        return Entry(name.value, tok_span(name), with_unit(value, unit[0] if unit else None))

    # ---- statements ---------------------------------------------------------------------
    def entry(self, kids: list) -> Placed:
        key, value, *unit = kids
        if isinstance(value, Scalar):
            value = with_unit(value, unit[0] if unit else None)
        return Placed("", value.span, Entry(key.value, tok_span(key), value))

    @v_args(meta=True)
    def matrix(self, meta, kids: list) -> Placed:
        span = meta_span(meta)
        return Placed("", span, Entry("matrix", head_span(meta, "matrix"), Seq(kids, span)))

    @v_args(meta=True)
    def modulation(self, meta, kids: list) -> Placed:
        span = meta_span(meta)
        return Placed("", span, Entry("modulation", head_span(meta, "modulation"),
                                      Map(kids, span)))

    @v_args(meta=True)
    def const(self, meta, kids: list) -> Placed:
        return Placed("constants", meta_span(meta),
                      Entry(kids[0].value, tok_span(kids[0]), self.expression(kids[1])))

    @v_args(meta=True)
    def pose(self, meta, kids: list) -> Placed:
        state, fields = kids[0], [k for k in kids[1:] if isinstance(k, Entry)]
        span = meta_span(meta)
        entry = Entry(state.value, tok_span(state), Map(fields, span))
        if isinstance(kids[1], Token):  # pose STATE for GROUP: ...
            return Placed("pose_overrides", span, entry, target=kids[1])
        return Placed("poses", span, entry)

    @v_args(meta=True)
    def group(self, meta, kids: list) -> Placed:
        span = meta_span(meta)
        legs = Seq([as_scalar(t) for t in kids[1:]], span)
        return Placed("groups", span, Entry(kids[0].value, tok_span(kids[0]), legs))

    @v_args(meta=True)
    def require(self, meta, kids: list) -> Placed:  # `require support >= 2`
        return Placed("require", meta_span(meta), Entry(kids[0].value, tok_span(kids[0]), kids[1]))

    @v_args(meta=True)
    def trigger(self, meta, kids: list) -> Placed:
        event, state = kids[0], kids[1]
        when = [k for k in kids[2:] if isinstance(k, Token)]
        fields = [Entry("event", tok_span(event), as_scalar(event)),
                  Entry("state", tok_span(state), as_scalar(state))]
        if when:
            words = "_".join(t.value for t in when)
            wspan = Span(when[0].line, when[0].column, when[-1].end_line, when[-1].end_column)
            fields.append(Entry("when", wspan, Scalar(words, wspan, words)))
        fields += [k for k in kids if isinstance(k, Entry)]  # the guards
        span = meta_span(meta)
        return Placed("", span, Entry("trigger", head_span(meta, "on"), Map(fields, span)))

    @v_args(meta=True)
    def action(self, meta, kids: list) -> Map:
        do, rest = kids[0], kids[1:]  # NAME NAME+ ("by" number unit?)?
        cut = next((i for i, k in enumerate(rest) if isinstance(k, Scalar)), len(rest))
        names, amount = rest[:cut], rest[cut:]
        fields = [Entry("do", tok_span(do), as_scalar(do)),
                  Entry("legs", tok_span(names[0]),
                        Seq([as_scalar(t) for t in names], tok_span(names[0])))]
        if amount:
            by = with_unit(amount[0], amount[1] if len(amount) > 1 else None)
            fields.append(Entry("by", by.span, by))
        return Map(fields, meta_span(meta))

    def until(self, kids: list) -> list[Entry]:
        exit_tok, rest = kids[0], kids[1:]
        entries = [Entry("exit", tok_span(exit_tok), as_scalar(exit_tok))]
        if rest and isinstance(rest[0], Scalar):
            entries.append(Entry("steps", rest[0].span, rest[0]))
            rest = rest[1:]
        if rest:  # TIMEOUT number
            entries.append(Entry("timeout", tok_span(rest[0]), rest[1]))
        return entries

    @v_args(meta=True)
    def step(self, meta, kids: list) -> Placed:
        span = meta_span(meta)
        actions = [k for k in kids if isinstance(k, Map)]
        entries = [Entry("actions", span, Seq(actions, span))]
        entries += [Entry("number", k.span, k) for k in kids if isinstance(k, Scalar)]
        for k in kids:
            if isinstance(k, list):
                entries += k
        return Placed("steps", span, item=Map(entries, span))

    # ---- the whole spec -------------------------------------------------------------------
    @v_args(meta=True)
    def start(self, meta, kids: list[Placed]) -> Map:
        entries: list[Entry] = []
        collections: dict[str, Entry] = {}
        for placed in kids:
            if not placed.collection:
                entries.append(placed.entry)
                continue
            span = placed.span
            if placed.collection not in collections:
                kind = COLLECTIONS.get(placed.collection, Map)
                collections[placed.collection] = Entry(placed.collection, span, kind([], span))
                entries.append(collections[placed.collection])
            into = collections[placed.collection].value
            if placed.item is not None:
                into.items.append(placed.item)
            elif placed.target is not None:
                _file_override(into, placed)
            else:
                into.entries.append(placed.entry)
        return Map(entries, meta_span(meta) if kids else Span(1, 1))


def _file_override(overrides: Map, placed: Placed) -> None:
    """`pose STATE for TARGET`: under TARGET's mapping of poses (one per target)."""
    target = placed.target
    group = next((e.value for e in overrides.entries if e.key == target.value), None)
    if group is None:
        group = Map([], placed.span)
        overrides.entries.append(Entry(target.value, tok_span(target), group))
    group.entries.append(placed.entry)
