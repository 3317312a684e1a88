"""Pose expressions: text -> the nested-list AST of `compiled.py`, constants folded.

Expressions use f (Hz), A (rad), h (m), in poses also the body inputs roll and pitch (rad)
and the per-leg constants side and fore (`pmfsm.dsl.vocab`), named constants, numbers, `+ - * / ^` (or `**`),
parentheses and the calls of `pmfsm.dsl.operators` (min, max, abs, clip, sin, cos, sqrt).
Every named constant is replaced by its value and every constant sub-expression is
computed, so the runtime only sees numbers, variables and operations. The grammar is
`expr_start` of grammar.lark, shared with `.fsm` files, so an expression reads the same in
both syntaxes. An expression of a `.fsm` file arrives with lark's subtree of it from the
file's one parse (`ir.Expression.tree`, positions in the file); a YAML value or a default
pose is text, parsed here. `_Fold` has one method per grammar rule and folds that tree; a
problem (an unknown name, a constant that cannot be computed) is one located diagnostic.

Depth: nesting ((...), calls, unary signs, powers) is limited to MAX_EXPRESSION_DEPTH
(E013); a sum or product of any length is one flat node of the grammar and becomes a
shallow AST (left to right up to LEFT_TO_RIGHT terms, pairwise beyond).
"""
from __future__ import annotations

import functools

from lark import Token, Transformer, Tree, v_args
from lark.exceptions import UnexpectedInput, VisitError

from pmfsm.dsl import ir
from pmfsm.dsl.diagnostics import Diagnostic, Span, did_you_mean
from pmfsm.dsl.limits import FLOAT32_MAX, MAX_EXPRESSION_DEPTH, shown, unrepresentable
from pmfsm.dsl.operators import BINARY, BY_SYMBOL, FUNCTIONS, compute
from pmfsm.dsl.parse_fsm import describe_expected, parser, too_deep
from pmfsm.dsl.vocab import BODY_RANGES

LEFT_TO_RIGHT = 32  # terms of a sum or product computed left to right, as written
INVERSE = {"add": "sub", "sub": "add", "mul": "div", "div": "mul"}


class _Failed(Exception):
    def __init__(self, diagnostic: Diagnostic):
        super().__init__(diagnostic.message)
        self.diagnostic = diagnostic


class _Fold(Transformer):
    """lark's expression tree -> folded AST (nested lists), one method per rule."""

    def __init__(self, constants: dict[str, float], variables: tuple[str, ...], what: str,
                 file: str, span_of):
        super().__init__(visit_tokens=False)
        self.constants, self.variables, self.what = constants, variables, what
        self.file, self.span_of = file, span_of  # span_of(token or meta) -> Span

    def fail(self, code: str, message: str, where, hint: str | None = None):
        raise _Failed(Diagnostic(code, message, self.file, self.span_of(where), hint))

    def num(self, children: list) -> list:
        tok = children[0]
        value = float(tok)
        why = unrepresentable(value)
        if why:
            self.fail("E012", f"the number {shown(tok.value)} in {self.what} {why}", tok,
                      "numbers must be finite and fit a float32")
        return ["num", value]

    def name(self, children: list) -> list:
        tok = children[0]
        if tok.value in self.variables:
            return ["var", tok.value]
        if tok.value in self.constants:
            return ["num", self.constants[tok.value]]
        if tok.value in ir.VARIABLES:
            self.fail("E123", f"{self.what} must be a constant, but uses the modulation "
                      f"parameter {tok.value}", tok)
        if tok.value in ir.BODY_VARIABLES or tok.value in ir.LEG_CONSTANTS:
            kind = "body input" if tok.value in ir.BODY_VARIABLES else "per-leg constant"
            self.fail("E123", f"{self.what} must be a constant, but uses the {kind} "
                      f"{tok.value}", tok, "only poses may read roll, pitch, side and fore")
        # the hint names the modulation parameters and constants as it always did; the
        # body inputs and per-leg constants a pose may also read come second
        extra = [v for v in self.variables if v not in ir.VARIABLES]
        known = [*(v for v in self.variables if v in ir.VARIABLES), *self.constants]
        self.fail("E009", f"unknown name '{tok.value}' in {self.what}", tok,
                  did_you_mean(tok.value, known) or did_you_mean(tok.value, extra)
                  or f"known names: {', '.join(known)}")

    def paren(self, children: list) -> list:
        return children[0]

    def pos(self, children: list) -> list:
        return children[0]

    def neg(self, children: list) -> list:
        inner = children[0]
        return ["num", -inner[1]] if inner[0] == "num" else ["neg", inner]

    @v_args(meta=True)
    def pow(self, meta, children: list) -> list:
        return self.binary("pow", children[0], children[1], meta)

    @v_args(meta=True)
    def sum(self, meta, children: list) -> list:
        """x1 op x2 op x3 ...: operands and operator tokens alternate."""
        terms = children[0::2]
        ops = [BY_SYMBOL[tok.value].name for tok in children[1::2]]
        if len(terms) <= LEFT_TO_RIGHT:
            out = terms[0]
            for op, term in zip(ops, terms[1:]):
                out = self.binary(op, out, term, meta)
            return out
        return self.pairwise(terms, ops, meta)

    product = sum

    def pairwise(self, terms: list, ops: list[str], meta) -> list:
        """A balanced tree of the chain: a - b + c = a - (b - c), a / b * c = a / (b / c)."""
        if len(terms) == 1:
            return terms[0]
        k = len(terms) // 2
        join, right_ops = ops[k - 1], ops[k:]
        if join in ("sub", "div"):
            right_ops = [INVERSE[op] for op in right_ops]
        return self.binary(join, self.pairwise(terms[:k], ops[:k - 1], meta),
                           self.pairwise(terms[k:], right_ops, meta), meta)

    @v_args(meta=True)
    def call(self, meta, children: list) -> list:
        tok, args = children[0], children[1:]
        fn = FUNCTIONS.get(tok.value)
        if fn is None:
            self.fail("E124", f"unknown function '{tok.value}' in {self.what}", tok,
                      did_you_mean(tok.value, FUNCTIONS) or f"functions: {', '.join(FUNCTIONS)}")
        if len(args) < fn.min_args or (fn.max_args is not None and len(args) > fn.max_args):
            want = f"{fn.min_args}" if fn.min_args == fn.max_args else f"at least {fn.min_args}"
            self.fail("E124", f"{tok.value}() takes {want} argument(s), not {len(args)}", tok)
        if all(a[0] == "num" for a in args):
            return ["num", self.computed(fn.python, [a[1] for a in args], meta)]
        return ["call", tok.value, args]

    def binary(self, op: str, a: list, b: list, meta) -> list:
        if a[0] == "num" and b[0] == "num":
            return ["num", self.computed(BINARY[op].python, [a[1], b[1]], meta)]
        return [op, a, b]

    def computed(self, fn, values: list[float], meta) -> float:
        result, why = compute(fn, *values)
        if why:
            code = "E012" if "too large" in why else "E010"
            self.fail(code, f"{self.what} cannot be computed: {why}", meta)
        return result


def parse_expression(
    expr: ir.Expression,
    constants: dict[str, float],
    file: str,
    variables: tuple[str, ...] = ir.VARIABLES,
    what: str = "expression",
) -> tuple[list | None, list[Diagnostic]]:
    """The folded AST of `expr` (None on error) and the diagnostics found."""
    base = expr.span or Span(1, 1)
    text = expr.text.strip()
    offset = len(expr.text) - len(expr.text.lstrip())

    def at(line: int, column: int, end_column: int = 0) -> Span:
        col = base.column + column - 1 if line == 1 else column
        end = base.column + end_column - 1 if line == 1 and end_column else 0
        return Span(base.line + line - 1, col, base.line + line - 1, end)

    def in_text(where) -> Span:  # positions in `text`, parsed here
        if isinstance(where, Token):
            return at(where.line, where.column + offset, (where.end_column or 0) + offset)
        if getattr(where, "empty", True):
            return base
        return at(where.line, where.column + offset, where.end_column + offset)

    if expr.tree is not None:  # `.fsm`: lark's subtree from the file's parse, kept
        tree, span_of = expr.tree, _in_file(base)
    elif not text:
        return None, [Diagnostic("E008", f"{what} is empty", file, base)]
    else:
        span_of = in_text
        try:
            tree = _expression_tree(text)
        except UnexpectedInput as err:
            return None, [_unreadable(err, text, what, file, at(getattr(err, "line", 1) or 1,
                                                                _column(err, text) + offset))]
    deep = too_deep(tree, text)
    if deep is not None:
        return None, [depth_diagnostic(what, file, span_of(deep.meta))]
    try:
        return _Fold(constants, variables, what, file, span_of).transform(tree), []
    except VisitError as err:
        if isinstance(err.orig_exc, _Failed):
            return None, [err.orig_exc.diagnostic]
        raise


def _in_file(base: Span):
    """span_of for a subtree kept from the file's parse: its positions are the file's (an
    expression of a `.fsm` file is one line: it ends on the line it starts)."""
    def span_of(where) -> Span:
        if isinstance(where, Token):
            return Span(where.line, where.column, where.line, where.end_column or 0)
        if getattr(where, "empty", True):
            return base
        return Span(where.line, where.column, where.line, where.end_column)

    return span_of


@functools.lru_cache(maxsize=1024)
def _expression_tree(text: str) -> Tree:
    """lark's tree of one expression given as text (YAML, the default poses), cached by its
    text: the default poses recur in every gait. Transforming never changes the tree."""
    return parser().parse(text, start="expr_start").children[0]


def _column(err: UnexpectedInput, text: str) -> int:
    """The column (in `text`) of a syntax error in an expression."""
    column = getattr(err, "column", 1)
    if getattr(err, "token", None) is not None and err.token.type == "$END":
        column = len(text) + 1
    return column if isinstance(column, int) and column > 0 else len(text) + 1


def _unreadable(err: UnexpectedInput, text: str, what: str, file: str, span: Span) -> Diagnostic:
    expected = getattr(err, "expected", None) or getattr(err, "allowed", None) or ()
    hint = f"expected {describe_expected(set(expected))}" if expected else None
    return Diagnostic("E008", f"cannot read {what} '{text}'", file, span, hint)


def depth_diagnostic(what: str, file: str, span: Span) -> Diagnostic:
    return Diagnostic("E013", f"{what} nests more than {MAX_EXPRESSION_DEPTH} levels deep",
                      file, span, "nesting counts parentheses, calls, signs and powers; "
                      "name a part of it with `const`")


# ---- folded ASTs ---------------------------------------------------------------------------
FAST = {"add", "sub", "mul"}  # never raise on floats: inf or NaN at worst


def evaluate_over(ast: list, points: list[dict[str, float]]) -> tuple[list[float], str | None]:
    """The values of a folded AST at each point (f, A, h), as float32 tensors compute them,
    and the first reason a value is not finite (None if every one is). One walk of the
    tree for all the points."""
    op = ast[0]
    if op == "num":
        return [ast[1]] * len(points), None
    if op == "var":
        return [p[ast[1]] for p in points], None
    if op == "neg":
        values, why = evaluate_over(ast[1], points)
        return [-v for v in values], why
    args = [evaluate_over(a, points) for a in (ast[1:] if op in BINARY else ast[2])]
    why = next((w for _, w in args if w), None)
    columns = list(zip(*(values for values, _ in args)))
    if op in FAST:
        fn = BINARY[op].python
        out = [fn(a, b) for a, b in columns]
        if why is None and not all(abs(v) <= FLOAT32_MAX for v in out):  # also NaN
            why = "the result is too large for a float32"
        return out, why
    fn = BINARY[op].python if op in BINARY else FUNCTIONS[ast[1]].python
    out = []
    for values in columns:
        value, reason = compute(fn, *values)
        out.append(value)
        why = why or reason
    return out, why


def evaluate(ast: list, values: dict[str, float]) -> float:
    """The value of a folded AST for given f, A, h (used by tests and checks)."""
    return evaluate_over(ast, [values])[0][0]


def box_points(modulation: ir.Modulation, body: bool = False) -> list[dict[str, float]]:
    """The corners and the centre of the modulation box (f, A, h); with `body`, of the
    box times the body inputs' ranges (roll, pitch: vocab.BODY_RANGES), 33 points."""
    ranges = [(getattr(modulation, name).min, getattr(modulation, name).max)
              for name in ir.VARIABLES]
    names = list(ir.VARIABLES)
    if body:
        ranges += [BODY_RANGES[name] for name in ir.BODY_VARIABLES]
        names += ir.BODY_VARIABLES
    points = [{}]
    for name, (lo, hi) in zip(names, ranges):
        points = [{**p, name: v} for p in points for v in (lo, hi)]
    points.append({name: (lo + hi) / 2 for name, (lo, hi) in zip(names, ranges)})
    return points


def names_in(ast: list) -> set[str]:
    """The variables a folded AST reads."""
    op = ast[0]
    if op == "num":
        return set()
    if op == "var":
        return {ast[1]}
    if op == "neg":
        return names_in(ast[1])
    args = ast[1:] if op in BINARY else ast[2]
    return set().union(*(names_in(a) for a in args))


def substitute(ast: list, values: dict[str, float]) -> list:
    """`ast` with the named variables replaced by numbers, constant subtrees folded again
    (as the compiler folds them: a node whose value is not finite stays unfolded, so that
    the finiteness check (E125) sees it). The per-leg constants side and fore go in so."""
    op = ast[0]
    if op == "num":
        return ast
    if op == "var":
        return ["num", values[ast[1]]] if ast[1] in values else ast
    if op == "neg":
        inner = substitute(ast[1], values)
        return ["num", -inner[1]] if inner[0] == "num" else ["neg", inner]
    if op in BINARY:
        a, b = substitute(ast[1], values), substitute(ast[2], values)
        if a[0] == "num" and b[0] == "num":
            value, why = compute(BINARY[op].python, a[1], b[1])
            if why is None:
                return ["num", value]
        return [op, a, b]
    args = [substitute(a, values) for a in ast[2]]
    if all(a[0] == "num" for a in args):
        value, why = compute(FUNCTIONS[ast[1]].python, *(a[1] for a in args))
        if why is None:
            return ["num", value]
    return ["call", ast[1], args]


def not_finite_at(ast: list, points: list[dict[str, float]]) -> tuple[dict, str] | None:
    """The first point where `ast` is not a finite float32, and why; None if none."""
    values, why = evaluate_over(ast, points)
    for point, value in zip(points, values):
        if not abs(value) <= FLOAT32_MAX:  # inf, beyond float32, or NaN
            return point, why or "the result is not finite"
    return None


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
        return f"{_group(ast[1])} {BINARY[op].symbol} {_group(ast[2])}"
    return f"{ast[1]}({', '.join(to_text(a) for a in ast[2])})"


def _group(ast: list) -> str:
    return to_text(ast) if ast[0] in ("num", "var", "call") else f"({to_text(ast)})"
