"""YAML text -> the positioned document tree (`pmfsm.dsl.tree`).

PyYAML's composer keeps a start and end mark on every node; we keep them as spans (1-based)
on every key, value and matrix cell. Scalars get their YAML 1.1 types (int, float, bool,
null, str) from the safe loader's resolver. A YAML syntax error becomes one E002 diagnostic
at the mark PyYAML reports.
"""
from __future__ import annotations

import re

import yaml

from pmfsm.dsl.diagnostics import Diagnostic, Span
from pmfsm.dsl.tree import Entry, Map, Node, Scalar, Seq


def _span(node: yaml.Node) -> Span:
    start, end = node.start_mark, node.end_mark
    return Span(start.line + 1, start.column + 1, end.line + 1, end.column + 1)


def parse(text: str, file: str = "") -> tuple[Node | None, list[Diagnostic]]:
    try:
        loader = yaml.SafeLoader(text)
    except yaml.reader.ReaderError as err:  # a character YAML does not allow
        return None, [_reader_error(err, text, file)]
    try:
        root = loader.get_single_node()
        if root is None:
            return Map([], Span(1, 1)), []
        return _convert(root, loader, set()), []
    except yaml.MarkedYAMLError as err:
        return None, [_syntax_error(err, text, file)]
    except yaml.reader.ReaderError as err:
        return None, [_reader_error(err, text, file)]
    except yaml.YAMLError as err:
        return None, [Diagnostic("E002", str(err).splitlines()[0], file, Span(1, 1))]
    finally:
        loader.dispose()


def _syntax_error(err: yaml.MarkedYAMLError, text: str, file: str) -> Diagnostic:
    mark = err.problem_mark or err.context_mark
    span = Span(mark.line + 1, mark.column + 1) if mark else Span(1, 1)
    problem = err.problem or err.context or "invalid YAML"
    hint = err.context if err.context and err.problem else None
    also: tuple[Span, ...] = ()
    if mark and "expected ',' or" in problem:
        # an unclosed [ or {: PyYAML points at the next token, often lines later; point
        # just after the last thing written before it, where the ] or } belongs
        lines = text.splitlines()
        line, col = mark.line, mark.column
        before = lines[line][:col] if line < len(lines) else ""
        if err.context_mark and line > err.context_mark.line:
            before = ""  # the collection broke on a later line: the closer belongs before it
        while not before.strip() and line > 0:
            line -= 1
            before = re.sub(r"(^|\s)#.*$", "", lines[line]).rstrip()
            col = len(before)
        if (line, col) != (mark.line, mark.column):
            span = Span(line + 1, len(before.rstrip()) + 1)
        closer = "]" if "']'" in problem else "}"
        opener = "[" if closer == "]" else "{"
        opened = err.context_mark
        if opened:
            also = (Span(opened.line + 1, opened.column + 1),)
            problem = (f"the '{opener}' at line {opened.line + 1}, column {opened.column + 1} "
                       f"is not closed")
        hint = f"expected ',' or '{closer}' here"
    return Diagnostic("E002", problem, file, span, hint, also=also)


def _reader_error(err: yaml.reader.ReaderError, text: str, file: str) -> Diagnostic:
    before = text[: err.position]
    line = before.count("\n") + 1
    column = len(before) - (before.rfind("\n") + 1) + 1
    return Diagnostic("E002", f"the character U+{err.character:04X} is not allowed in YAML", file,
                      Span(line, column), "remove it, or quote it as an escape in a string")


def _convert(node: yaml.Node, loader: yaml.SafeLoader, open_nodes: set[int]) -> Node:
    if id(node) in open_nodes:  # an alias inside its own anchor: a cycle
        raise yaml.MarkedYAMLError(problem="a recursive alias (a value that contains itself)",
                                   problem_mark=node.start_mark)
    if isinstance(node, (yaml.MappingNode, yaml.SequenceNode)):
        open_nodes.add(id(node))
        try:
            if isinstance(node, yaml.MappingNode):
                entries = [
                    Entry(str(key.value), _span(key), _convert(value, loader, open_nodes))
                    for key, value in node.value
                ]
                return Map(entries, _span(node))
            return Seq([_convert(item, loader, open_nodes) for item in node.value], _span(node))
        finally:
            open_nodes.discard(id(node))
    value = loader.construct_object(node, deep=True)
    quoted = node.style in ('"', "'")
    span = _span(node)
    return Scalar(value, span, node.value, text_column=span.column + 1 if quoted else 0)
