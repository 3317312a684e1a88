"""Pose expressions: text -> the nested-list AST of `compiled.py`, constants folded.

Expressions use f (Hz), A (rad), h (m), named constants, numbers, `+ - * / ^` (or `**`),
parentheses and the calls min, max, abs, clip, sin, cos, sqrt. Every named constant is
replaced by its value and every constant sub-expression is computed, so the runtime only
sees numbers, variables and operations. The grammar is `expr_start` of grammar.lark, shared
with `.fsm` files, so an expression reads the same in both syntaxes.
"""
from __future__ import annotations

import math

from lark import Token, Tree
from lark.exceptions import UnexpectedInput

from pmfsm.dsl import ir
from pmfsm.dsl.diagnostics import Diagnostic, Span, did_you_mean
from pmfsm.dsl.parse_fsm import describe_expected, parser

# call name -> (min args, max args or None, how to compute it on numbers)
FUNCTIONS = {
    "min": (1, None, min),
    "max": (1, None, max),
    "abs": (1, 1, abs),
    "clip": (3, 3, lambda x, lo, hi: min(max(x, lo), hi)),
    "sin": (1, 1, math.sin),
    "cos": (1, 1, math.cos),
    "sqrt": (1, 1, math.sqrt),
}
BINARY = {
    "add": lambda a, b: a + b,
    "sub": lambda a, b: a - b,
    "mul": lambda a, b: a * b,
    "div": lambda a, b: a / b,
    "pow": lambda a, b: a ** b,
}


class _Failed(Exception):
    pass


def parse_expression(
    expr: ir.Expression,
    constants: dict[str, float],
    file: str,
    variables: tuple[str, ...] = ir.VARIABLES,
    what: str = "expression",
) -> tuple[list | None, list[Diagnostic]]:
    """The folded AST of `expr` (None on error) and the diagnostics found."""
    base = expr.span or Span(1, 1)
    diagnostics: list[Diagnostic] = []

    def at(line: int, column: int, end_column: int = 0) -> Span:
        col = base.column + column - 1 if line == 1 else column
        end = base.column + end_column - 1 if line == 1 and end_column else 0
        return Span(base.line + line - 1, col, base.line + line - 1, end)

    def tok_at(tok: Token) -> Span:
        return at(tok.line, tok.column, tok.end_column or 0)

    text = expr.text.strip()
    offset = len(expr.text) - len(expr.text.lstrip())
    if not text:
        return None, [Diagnostic("E008", f"{what} is empty", file, base)]
    try:
        tree = parser().parse(text, start="expr_start").children[0]
    except UnexpectedInput as err:
        expected = getattr(err, "expected", None) or getattr(err, "allowed", None) or ()
        hint = f"expected {describe_expected(set(expected))}" if expected else None
        column = getattr(err, "column", 1)
        if getattr(err, "token", None) is not None and err.token.type == "$END":
            column = len(text) + 1
        column = column if isinstance(column, int) and column > 0 else len(text) + 1
        return None, [Diagnostic("E008", f"cannot read {what} '{text}'", file,
                                 at(getattr(err, "line", 1) or 1, column + offset), hint)]

    def fold(node: Tree | Token) -> list:
        data = node.data if isinstance(node, Tree) else "tok"
        if data == "num":
            return ["num", float(node.children[0])]
        if data == "paren" or data == "pos":
            return fold(node.children[0])
        if data == "name":
            tok = node.children[0]
            name = tok.value
            if name in variables:
                return ["var", name]
            if name in constants:
                return ["num", constants[name]]
            if name in ir.VARIABLES:
                diagnostics.append(Diagnostic(
                    "E123", f"{what} must be a constant, but uses the modulation parameter "
                    f"{name}", file, tok_at(tok)))
                raise _Failed
            known = [*variables, *constants]
            diagnostics.append(Diagnostic(
                "E009", f"unknown name '{name}' in {what}", file, tok_at(tok),
                did_you_mean(name, known) or f"known names: {', '.join(known)}"))
            raise _Failed
        if data == "neg":
            inner = fold(node.children[0])
            return ["num", -inner[1]] if inner[0] == "num" else ["neg", inner]
        if data in BINARY:
            a, b = fold(node.children[0]), fold(node.children[1])
            if a[0] == "num" and b[0] == "num":
                return ["num", _compute(BINARY[data], (a[1], b[1]), node)]
            return [data, a, b]
        if data == "call":
            tok, args = node.children[0], node.children[1:]
            if tok.value not in FUNCTIONS:
                diagnostics.append(Diagnostic(
                    "E124", f"unknown function '{tok.value}' in {what}", file, tok_at(tok),
                    did_you_mean(tok.value, FUNCTIONS)
                    or f"functions: {', '.join(FUNCTIONS)}"))
                raise _Failed
            lo, hi, fn = FUNCTIONS[tok.value]
            if len(args) < lo or (hi is not None and len(args) > hi):
                want = f"{lo}" if lo == hi else f"at least {lo}"
                diagnostics.append(Diagnostic(
                    "E124", f"{tok.value}() takes {want} argument(s), not {len(args)}",
                    file, tok_at(tok)))
                raise _Failed
            folded = [fold(a) for a in args]
            if all(a[0] == "num" for a in folded):
                return ["num", _compute(fn, tuple(a[1] for a in folded), node)]
            return ["call", tok.value, folded]
        raise AssertionError(data)

    def _compute(fn, values: tuple, node: Tree) -> float:
        try:
            result = float(fn(*values))
        except (ZeroDivisionError, ValueError, OverflowError, TypeError) as err:
            result = math.nan
            reason = str(err)
        else:
            reason = "the result is not a finite number"
        if not math.isfinite(result):
            m = node.meta
            diagnostics.append(Diagnostic(
                "E010", f"{what} cannot be computed: {reason}", file,
                at(m.line, m.column + offset, m.end_column + offset)
                if not getattr(m, "empty", True) else base))
            raise _Failed
        return result

    try:
        return fold(tree), diagnostics
    except _Failed:
        return None, diagnostics


def evaluate(ast: list, values: dict[str, float]) -> float:
    """The value of a folded AST for given f, A, h (used by tests and `compile` output)."""
    op = ast[0]
    if op == "num":
        return ast[1]
    if op == "var":
        return values[ast[1]]
    if op == "neg":
        return -evaluate(ast[1], values)
    if op in BINARY:
        return BINARY[op](evaluate(ast[1], values), evaluate(ast[2], values))
    if op == "call":
        return FUNCTIONS[ast[1]][2](*(evaluate(a, values) for a in ast[2]))
    raise ValueError(f"not an expression: {ast!r}")


def to_text(ast: list) -> str:
    """A readable form of a folded AST, fully parenthesized where it nests."""
    op = ast[0]
    if op == "num":
        return f"{ast[1]:g}"
    if op == "var":
        return ast[1]
    if op == "neg":
        return f"-{_group(ast[1])}"
    if op in BINARY:
        sign = {"add": "+", "sub": "-", "mul": "*", "div": "/", "pow": "^"}[op]
        return f"{_group(ast[1])} {sign} {_group(ast[2])}"
    return f"{ast[1]}({', '.join(to_text(a) for a in ast[2])})"


def _group(ast: list) -> str:
    return to_text(ast) if ast[0] in ("num", "var", "call") else f"({to_text(ast)})"
