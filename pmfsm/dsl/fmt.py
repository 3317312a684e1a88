"""Canonical formatting of `.fsm` files, comments kept (`pmfsm fmt`).

One statement per line; blocks open with `{` on the statement's line, hold one item per
line indented by 4 spaces and close with `}` alone; single spaces between words; `a = x`
pairs separated by `, `; in expressions `+` and `-` are spaced and `*`, `/`, `^` are not,
parentheses stay as written, numbers keep their spelling. Own-line comments stay before
the line they preceded, trailing comments stay on their line (aligned within a run of
consecutive commented lines), and runs of blank lines shrink to one.
"""
from __future__ import annotations

from dataclasses import dataclass

from lark import Token, Tree

from pmfsm.dsl.diagnostics import Diagnostic
from pmfsm.dsl.operators import BINARY, BY_SYMBOL
from pmfsm.dsl.parse_fsm import parse_tree

INDENT = "    "


def _operator(symbol: str) -> str:
    """Sums spaced (`a + b`), products and powers not (`2*A`, `A^2`)."""
    op = BY_SYMBOL[symbol]
    return f" {op.symbol} " if op.level == 1 else op.symbol


@dataclass
class Line:
    src: int  # source line it came from
    depth: int
    text: str
    closes: bool = False  # a closing brace


def expression(node: Tree | Token) -> str:
    if isinstance(node, Token):
        return node.value
    data, kids = node.data, node.children
    if data == "num" or data == "name":
        return kids[0].value
    if data == "paren":
        return f"({expression(kids[0])})"
    if data == "neg":
        return f"-{expression(kids[0])}"
    if data == "pos":
        return f"+{expression(kids[0])}"
    if data in ("sum", "product"):  # operands and operator tokens alternate
        return "".join(_operator(k.value) if isinstance(k, Token) else expression(k)
                       for k in kids)
    if data == "pow":
        return f"{expression(kids[0])}{BINARY['pow'].symbol}{expression(kids[1])}"
    if data == "call":
        return f"{kids[0].value}({', '.join(expression(k) for k in kids[1:])})"
    raise AssertionError(data)


def _atom(node: Tree | Token) -> str:
    """A number, string, NAME or unit as written."""
    if isinstance(node, Token):
        return node.value
    return node.children[0].value


def _entry(kids: list) -> str:
    key = kids[0].children[0].value
    first = kids[1]
    if first.data == "number":
        unit = f" {_atom(kids[2])}" if len(kids) > 2 else ""
        return f"{key} {_atom(first)}{unit}"
    if first.data == "words":
        return f"{key} {' '.join(_atom(w) for w in first.children)}"
    pairs = ", ".join(f"{p.children[0].value} = {_atom(p.children[1])}" for p in first.children)
    return f"{key} {pairs}"


def _lines(stmt: Tree) -> list[Line]:
    line, kids = stmt.meta.line, stmt.children
    data = stmt.data
    if data == "entry":
        return [Line(line, 0, _entry(kids))]
    if data == "const":
        return [Line(line, 0, f"const {kids[0].value} = {expression(kids[1])}")]
    if data == "pose":
        target = f" for {kids[1].value}" if isinstance(kids[1], Token) else ""
        fields = ", ".join(f"{f.children[0].value} = {expression(f.children[1])}"
                           for f in kids if isinstance(f, Tree))
        return [Line(line, 0, f"pose {kids[0].value}{target}: {fields}")]
    if data == "require":
        return [Line(line, 0, f"require {kids[0].value} >= {_atom(kids[1])}")]
    if data == "group":
        return [Line(line, 0, f"group {kids[0].value}: {' '.join(k.value for k in kids[1:])}")]
    if data == "trigger":
        words = " ".join(k.value for k in kids[1:] if isinstance(k, Token))
        guards = "".join(", " + " ".join(_atom(c) for c in g.children)
                         for g in kids if isinstance(g, Tree))
        return [Line(line, 0, f"on {kids[0].value} during {words}{guards}")]
    # blocks
    items: list[Line] = []
    if data == "matrix":
        head = "matrix {"
        items = [Line(r.meta.line, 1, " ".join(_atom(c) for c in r.children)) for r in kids]
    elif data == "modulation":
        head = "modulation {"
        for item in kids:
            name, rng = item.children[0].value, item.children[1]
            unit = f" {_atom(item.children[2])}" if len(item.children) > 2 else ""
            lo, hi = (_atom(n) for n in rng.children)
            items.append(Line(item.meta.line, 1, f"{name} in [{lo}, {hi}]{unit}"))
    else:  # step
        number = [k for k in kids if isinstance(k, Tree) and k.data == "number"]
        head = f"step {_atom(number[0])} {{" if number else "step {"
        for item in kids:
            if item.data == "action":
                words = [k.value for k in item.children if isinstance(k, Token)]
                rest = [k for k in item.children if isinstance(k, Tree)]
                amount = f" by {' '.join(_atom(k) for k in rest)}" if rest else ""
                items.append(Line(item.meta.line, 1, " ".join(words) + amount))
            elif item.data == "until":
                words = [_atom(k) for k in item.children]
                items.append(Line(item.meta.line, 1, "until " + " ".join(words)))
    return [Line(line, 0, head), *items, Line(stmt.meta.end_line, 0, "}", closes=True)]


def format_text(text: str, file: str = "") -> tuple[str | None, list[Diagnostic]]:
    """The canonical form of `.fsm` text, or None and the syntax error."""
    tree, comments, diagnostics = parse_tree(text, file)
    if tree is None:
        return None, diagnostics
    src_lines = text.splitlines()

    def blank_before(line: int) -> bool:
        return line >= 2 and line - 2 < len(src_lines) and not src_lines[line - 2].strip()

    code: list[Line] = []
    for stmt in tree.children:
        code.extend(_lines(stmt))
    code_lines = {ln.src for ln in code}
    trailing = {c.line: c.value.rstrip() for c in comments if c.line in code_lines}
    own = [c for c in comments if c.line not in code_lines]

    out: list[tuple[int, str, str | None]] = []  # depth, text, trailing comment
    previous_opened = True  # at the start of the file, or right after a `{`

    def emit_blank(line: int) -> None:
        if blank_before(line) and not previous_opened and out and out[-1] != (0, "", None):
            out.append((0, "", None))

    last_for_line = {ln.src: i for i, ln in enumerate(code)}
    for i, ln in enumerate(code):
        while own and own[0].line < ln.src:
            comment = own.pop(0)
            emit_blank(comment.line)
            out.append((ln.depth + 1 if ln.closes else ln.depth, comment.value.rstrip(), None))
            previous_opened = False
        if not ln.closes:
            emit_blank(ln.src)
        tail = trailing.get(ln.src) if last_for_line[ln.src] == i else None
        out.append((ln.depth, ln.text, tail))
        previous_opened = ln.text.endswith("{")
    for comment in own:
        emit_blank(comment.line)
        out.append((0, comment.value.rstrip(), None))
        previous_opened = False
    return _render(out), []


def _render(out: list[tuple[int, str, str | None]]) -> str:
    """Lines with indentation; trailing comments aligned within runs of commented lines."""
    rendered: list[str] = []
    i = 0
    while i < len(out):
        j = i
        while j < len(out) and out[j][2] is not None and out[j][0] == out[i][0]:
            j += 1
        if j > i:  # a run of lines with trailing comments, same depth
            width = max(len(out[k][1]) for k in range(i, j))
            for k in range(i, j):
                depth, text, tail = out[k]
                rendered.append(f"{INDENT * depth}{text.ljust(width)}  {tail}")
            i = j
            continue
        depth, text, _ = out[i]
        rendered.append(f"{INDENT * depth}{text}" if text else "")
        i += 1
    return "\n".join(rendered).rstrip("\n") + "\n"
