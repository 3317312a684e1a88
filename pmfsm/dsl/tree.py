"""The positioned document tree both surface syntaxes parse into.

`parse_fsm` (lark) and `parse_yaml` each turn text into these three node kinds, every node
carrying the span of its source text; `build` then turns one tree into the IR, checking
keys and types the same way for both syntaxes. That is how a `.fsm` file and its YAML twin
get the same diagnostics and the same IR.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Union

from pmfsm.dsl.diagnostics import Span

ScalarValue = Union[str, int, float, bool, None]


@dataclass
class Scalar:
    value: ScalarValue
    span: Span
    text: str = ""  # the source text (an expression's text, a number as written)
    unit: str | None = None  # `.fsm` only: a unit written after a number ("0.1 rad")
    unit_span: Span | None = None
    text_column: int = 0  # column where `text` starts (after a quote), 0 = span.column
    tree: Any = None  # `.fsm` only: an expression's lark subtree, positions in the file


@dataclass
class Seq:
    items: list["Node"]
    span: Span
    unit: str | None = None  # `.fsm` only: "[1.0, 3.0] Hz"
    unit_span: Span | None = None


@dataclass
class Entry:
    key: str
    key_span: Span
    value: "Node"


@dataclass
class Map:
    entries: list[Entry]
    span: Span


Node = Union[Scalar, Seq, Map]


def kind_name(node: Node) -> str:
    if isinstance(node, Map):
        return "a mapping"
    if isinstance(node, Seq):
        return "a list"
    if isinstance(node.value, bool):
        return "a boolean"
    if isinstance(node.value, (int, float)):
        return "a number"
    if node.value is None:
        return "nothing"
    return f"'{node.value}'"
