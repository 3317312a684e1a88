"""Pose expressions of the exported table -> one numpy evaluator for one robot.

The twin of `pmfsm.runtime.expr.ExprBank` (same constant folding in float64, same affine
fast path, float32 arithmetic), written for numpy so the robot side needs no torch.
Expressions are the compiler's nested-list ASTs (pmfsm/dsl/compiled.py):
["num", x], ["var", "f"|"A"|"h"|"roll"|"pitch"], ["neg", x], [op, x, y] with op in add sub mul div pow,
["call", name, [args]] with name in min max abs clip sin cos sqrt.
"""
from __future__ import annotations

import math
import operator
from typing import Callable

import numpy as np

from pmfsm.affine import affine as _shared_affine

VARIABLES = ("f", "A", "h")  # columns of rho (Hz, rad, m)
BODY_VARIABLES = ("roll", "pitch")  # then the body's, rad, when a pose reads them
VAR_INDEX = {name: i for i, name in enumerate((*VARIABLES, *BODY_VARIABLES))}
FLOAT32_MAX = 3.4028234663852886e38

_PY_BINARY = {"add": operator.add, "sub": operator.sub, "mul": operator.mul,
              "div": operator.truediv, "pow": operator.pow}
_NP_BINARY = {"add": np.add, "sub": np.subtract, "mul": np.multiply, "div": np.divide,
              "pow": np.power}
_PY_CALLS = {"min": lambda *xs: min(xs), "max": lambda *xs: max(xs),  # min(x) is x
             "abs": abs, "sin": math.sin, "cos": math.cos,
             "sqrt": math.sqrt, "clip": lambda x, lo, hi: min(max(x, lo), hi)}
_ARITY = {"min": (1, None), "max": (1, None), "abs": (1, 1), "sin": (1, 1), "cos": (1, 1),
          "sqrt": (1, 1), "clip": (3, 3)}
_NP_UNARY = {"abs": np.abs, "sin": np.sin, "cos": np.cos, "sqrt": np.sqrt}


class ExprError(ValueError):
    pass


def _fold(fn: Callable, *args: float) -> float:
    """fn(*args) in float64 with a float32 tensor's inf/NaN where Python raises (as the
    compiler's `pmfsm.dsl.operators.compute`)."""
    try:
        result = fn(*args)
    except ZeroDivisionError:
        return math.copysign(math.inf, args[0]) if args and args[0] else math.nan
    except OverflowError:
        return math.inf
    except (ValueError, TypeError):
        return math.nan
    if isinstance(result, complex):
        return math.nan
    result = float(result)
    if abs(result) > FLOAT32_MAX and not math.isnan(result):
        return math.copysign(math.inf, result)
    return result


def normalize(expr) -> tuple:
    """Nested lists -> nested tuples, checked; constant subtrees folded to ("num", value)."""
    if not isinstance(expr, (list, tuple)) or not expr:
        raise ExprError(f"bad expression node {expr!r:.60}")
    op = expr[0]
    if op == "num":
        return ("num", float(expr[1]))
    if op == "var":
        if expr[1] not in VAR_INDEX:
            raise ExprError(f"unknown variable {expr[1]!r:.20} (expected f, A, h, roll or pitch)")
        return ("var", expr[1])
    if op == "neg":
        x = normalize(expr[1])
        return ("num", -x[1]) if x[0] == "num" else ("neg", x)
    if op in _PY_BINARY:
        a, b = normalize(expr[1]), normalize(expr[2])
        if a[0] == "num" and b[0] == "num":
            return ("num", _fold(_PY_BINARY[op], a[1], b[1]))
        return (op, a, b)
    if op == "call":
        name, args = expr[1], tuple(normalize(a) for a in expr[2])
        if name not in _ARITY:
            raise ExprError(f"unknown function {name!r:.20}")
        lo, hi = _ARITY[name]
        if len(args) < lo or (hi is not None and len(args) > hi):
            raise ExprError(f"{name} takes {lo}..{hi or 'any'} argument(s), got {len(args)}")
        if all(a[0] == "num" for a in args):
            return ("num", _fold(_PY_CALLS[name], *(a[1] for a in args)))
        return ("call", name, args)
    raise ExprError(f"unknown expression operator {op!r:.20}")


def affine(node) -> list[float] | None:
    """[c0, c_f, c_A, c_h, c_roll, c_pitch] if node is affine in them, else None (pmfsm.affine)."""
    return _shared_affine(node, VAR_INDEX)


def _build(node: tuple) -> Callable[[np.ndarray], np.float32]:
    """A closure evaluating a (non-affine) node at x = rho [3] or (rho, body) [5] float32,
    in float32."""
    kind = node[0]
    if kind == "num":
        value = np.float32(node[1])
        return lambda rho: value
    if kind == "var":
        col = VAR_INDEX[node[1]]
        return lambda rho: rho[col]
    if kind == "neg":
        inner = _build(node[1])
        return lambda rho: np.negative(inner(rho))
    if kind == "call":
        name, args = node[1], [_build(a) for a in node[2]]
        if name in _NP_UNARY:
            fn, (arg,) = _NP_UNARY[name], args
            return lambda rho: fn(arg(rho))
        if name == "clip":
            x, lo, hi = args
            return lambda rho: np.minimum(np.maximum(x(rho), lo(rho)), hi(rho))
        reduce = np.minimum if name == "min" else np.maximum

        def minmax(rho):
            out = args[0](rho)
            for arg in args[1:]:
                out = reduce(out, arg(rho))
            return out

        return minmax
    fn, a, b = _NP_BINARY[kind], _build(node[1]), _build(node[2])
    return lambda rho: fn(a(rho), b(rho))


def reads_body(node: tuple) -> bool:
    if node[0] == "var":
        return node[1] in BODY_VARIABLES
    if node[0] == "num":
        return False
    return any(reads_body(a) for a in (node[2] if node[0] == "call" else node[1:]))


class ExprBank:
    """M expressions of (f, A, h[, roll, pitch]): `bank(x) -> [M] float32`, x = rho [3]
    float32, or (rho, body) [5] when `uses_body`. Affine ones (the usual poses,
    0.9 - 0.5·A) as one product x @ W + c, the others one by one."""

    def __init__(self, exprs: list):
        self.size = len(exprs)
        rows, self._affine_index, self._others = [], [], []
        nodes = [normalize(expr) for expr in exprs]
        self.uses_body = any(reads_body(node) for node in nodes)
        width = 1 + len(VAR_INDEX) if self.uses_body else 1 + len(VARIABLES)
        for i, node in enumerate(nodes):
            coefficients = affine(node)
            if coefficients is None:
                self._others.append((i, _build(node)))
            else:
                self._affine_index.append(i)
                rows.append(coefficients[:width])  # without body inputs: their 0 columns go
        w = np.array(rows, dtype=np.float32).reshape(-1, width).T  # [4|6, M_a]
        self._bias, self._weight = w[0].copy(), np.ascontiguousarray(w[1:])
        self._all_affine = not self._others and self._affine_index == list(range(self.size))

    def __call__(self, rho: np.ndarray) -> np.ndarray:
        values = rho @ self._weight + self._bias
        if self._all_affine:
            return values
        out = np.empty(self.size, dtype=np.float32)
        out[self._affine_index] = values
        with np.errstate(all="ignore"):  # inf / NaN as torch gives them
            for i, fn in self._others:
                out[i] = fn(rho)
        return out
