"""YAML text -> the positioned document tree (`pmfsm.dsl.tree`).

PyYAML's composer keeps a start and end mark on every node; we keep them as spans (1-based)
on every key, value and matrix cell. Scalars get their YAML 1.1 types (int, float, bool,
null, str) from the safe loader's resolver. A YAML syntax error becomes one E002 diagnostic
at the mark PyYAML reports. `BoundedLoader` holds every YAML file the project reads to the
limits of `pmfsm.dsl.limits`: nesting depth (E013), size with aliases expanded (E014, the
"billion laughs"), each blamed on the node or alias that crosses the limit.
"""
from __future__ import annotations

import re

import yaml

from pmfsm.dsl.diagnostics import Diagnostic, Span
from pmfsm.dsl.limits import MAX_YAML_DEPTH, MAX_YAML_NODES, integer, shown, too_large
from pmfsm.dsl.tree import Entry, Map, Node, Scalar, Seq


class LimitError(yaml.composer.ComposerError):
    """A document beyond a limit; `code` is its diagnostic code."""

    def __init__(self, code: str, problem: str, mark, hint: str):
        super().__init__(problem=problem, problem_mark=mark)
        self.code, self.hint = code, hint


# YAML 1.1 reads `1e-3` (no dot) as a string; a spec or a task means the number
EXPONENT_FLOAT = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")


class BoundedLoader(yaml.SafeLoader):
    """The safe loader, refusing documents nested too deep, or too big once expanded.

    Every composed node counts 1 and every alias the expanded size of its anchor, so the
    count is the size of the document a consumer walking it would see; the first alias
    (or node) past MAX_YAML_NODES is the one blamed. An alias to an anchor still open is a
    cycle, refused too."""

    def __init__(self, stream):
        super().__init__(stream)
        self._depth = 0
        self._nodes = 0  # expanded size of everything composed so far
        self._sizes: dict[int, int] = {}  # id(anchored node) -> its expanded size

    def _count(self, size: int, mark, alias: bool) -> None:
        self._nodes += size
        if self._nodes > MAX_YAML_NODES:
            what = "this alias expands" if alias else "this value brings"
            raise LimitError("E014", f"{what} the document past {MAX_YAML_NODES} values",
                             mark, "aliases (*name) are expanded where they are used; "
                             "write the values out, or fewer of them")

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            anchored = self.anchors.get(event.anchor)
            if anchored is not None:
                size = self._sizes.get(id(anchored))
                if size is None:
                    raise yaml.composer.ComposerError(
                        problem="a recursive alias (a value that contains itself)",
                        problem_mark=event.start_mark)
                self._count(size, event.start_mark, alias=True)
            return super().compose_node(parent, index)
        self._depth += 1
        if self._depth > MAX_YAML_DEPTH:
            raise LimitError("E013", f"nested more than {MAX_YAML_DEPTH} levels deep",
                             event.start_mark, "flatten the document")
        before = self._nodes
        self._count(1, event.start_mark, alias=False)
        node = super().compose_node(parent, index)
        self._depth -= 1
        if getattr(event, "anchor", None) is not None:
            self._sizes[id(node)] = self._nodes - before
        return node


    # ---- YAML 1.1's number surprises, refused where the value is read ---------------
    def _refuse(self, node, problem: str, hint: str):
        raise LimitError("E010", problem, node.start_mark, hint)

    def construct_yaml_int(self, node):
        text = str(node.value).replace("_", "")
        if ":" in text:  # YAML 1.1 base 60: `1:30` is 90
            self._refuse(node, f"'{shown(node.value)}' is a base-60 number in YAML 1.1 "
                         f"(it would read as {super().construct_yaml_int(node)})",
                         "write the number itself, or quote it if you mean text")
        digits = text.lstrip("+-")
        if len(digits) > 1 and digits[0] == "0" and digits[1] not in "bxo":  # `010` is 8
            self._refuse(node, f"'{shown(node.value)}' is an octal number in YAML 1.1 "
                         f"(it would read as {super().construct_yaml_int(node)})",
                         "drop the leading zeros for a decimal number (or write 0o10)")
        if digits.isdigit():
            return integer(text)  # no int() past Python's 4300-digit limit
        return super().construct_yaml_int(node)

    def construct_yaml_float(self, node):
        if ":" in str(node.value):  # YAML 1.1 base 60: `1:30.5` is 90.5
            self._refuse(node, f"'{shown(node.value)}' is a base-60 number in YAML 1.1 "
                         f"(it would read as {super().construct_yaml_float(node)})",
                         "write the number itself, or quote it if you mean text")
        return super().construct_yaml_float(node)


BoundedLoader.add_constructor("tag:yaml.org,2002:int", BoundedLoader.construct_yaml_int)
BoundedLoader.add_constructor("tag:yaml.org,2002:float", BoundedLoader.construct_yaml_float)
BoundedLoader.add_implicit_resolver("tag:yaml.org,2002:float", EXPONENT_FLOAT,
                                    list("-+0123456789."))


def _span(node: yaml.Node) -> Span:
    start, end = node.start_mark, node.end_mark
    return Span(start.line + 1, start.column + 1, end.line + 1, end.column + 1)


def parse(text: str, file: str = "") -> tuple[Node | None, list[Diagnostic]]:
    big = too_large(len(text.encode("utf-8", "surrogatepass")), "the file")
    if big:
        return None, [Diagnostic("E014", big, file, Span(1, 1))]
    try:
        loader = BoundedLoader(text)
    except yaml.reader.ReaderError as err:  # a character YAML does not allow
        return None, [_reader_error(err, text, file)]
    try:
        root = loader.get_single_node()
        if root is None or root.tag == "tag:yaml.org,2002:null":  # "" or "---": empty
            return Map([], Span(1, 1)), []
        return _convert(root, loader), []
    except LimitError as err:
        mark = err.problem_mark
        return None, [Diagnostic(err.code, err.problem, file,
                                 Span(mark.line + 1, mark.column + 1), err.hint)]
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


def _convert(node: yaml.Node, loader: yaml.SafeLoader) -> Node:
    """A composed node -> tree node (the loader has refused cycles, depth and size)."""
    if isinstance(node, yaml.MappingNode):
        entries = [Entry(str(key.value), _span(key), _convert(value, loader))
                   for key, value in node.value]
        return Map(entries, _span(node))
    if isinstance(node, yaml.SequenceNode):
        return Seq([_convert(item, loader) for item in node.value], _span(node))
    value = loader.construct_object(node, deep=True)
    quoted = node.style in ('"', "'")
    span = _span(node)
    return Scalar(value, span, node.value, text_column=span.column + 1 if quoted else 0)
