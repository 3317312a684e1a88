"""The operators and functions of pose expressions: the one table everything reads.

The parser (`pmfsm.dsl.expr`), the formatter (`pmfsm.dsl.fmt`), the readable form of
`pmfsm compile` and the batched evaluator (`pmfsm.runtime.expr`) all take the symbols,
AST names and meanings from here, so they cannot disagree. Torch is named, not imported
(`torch_name` is an attribute of the `torch` module), so the DSL stays torch-free.
"""
from __future__ import annotations

import math
import operator
from dataclasses import dataclass
from typing import Callable

from pmfsm.dsl.limits import FLOAT32_MAX


@dataclass(frozen=True)
class Binary:
    name: str  # the AST node, ["add", x, y]
    symbol: str  # as written in a spec
    level: int  # 1 sums, 2 products, 3 powers (binds tighter)
    python: Callable[[float, float], float]
    torch_name: str


@dataclass(frozen=True)
class Function:
    name: str
    min_args: int
    max_args: int | None  # None: any number
    python: Callable[..., float]
    torch_name: str | None  # None: composed by the runtime (min, max, clip)


BINARY: dict[str, Binary] = {op.name: op for op in (
    Binary("add", "+", 1, operator.add, "add"),
    Binary("sub", "-", 1, operator.sub, "sub"),
    Binary("mul", "*", 2, operator.mul, "mul"),
    Binary("div", "/", 2, operator.truediv, "div"),
    Binary("pow", "^", 3, operator.pow, "pow"),
)}
BY_SYMBOL: dict[str, Binary] = {op.symbol: op for op in BINARY.values()} | {"**": BINARY["pow"]}

FUNCTIONS: dict[str, Function] = {fn.name: fn for fn in (
    Function("min", 1, None, lambda *xs: min(xs), None),  # min(x) is x
    Function("max", 1, None, lambda *xs: max(xs), None),
    Function("abs", 1, 1, abs, "abs"),
    Function("clip", 3, 3, lambda x, lo, hi: min(max(x, lo), hi), None),
    Function("sin", 1, 1, math.sin, "sin"),
    Function("cos", 1, 1, math.cos, "cos"),
    Function("sqrt", 1, 1, math.sqrt, "sqrt"),
)}


def compute(fn: Callable[..., float], *args: float) -> tuple[float, str | None]:
    """`fn(*args)` as a float32 tensor op gives it, and why it is not finite (None if it
    is): Python raises where torch returns inf or NaN (1/0, sqrt(-1)), or gives a complex
    number ((-1)^0.5); beyond the float32 range a tensor holds ±inf."""
    try:
        result = fn(*args)
    except ZeroDivisionError:
        numerator = args[0] if args else 0.0
        return (math.copysign(math.inf, numerator) if numerator else math.nan), \
            "division by zero"
    except OverflowError:
        return math.inf, "the result is too large"
    except (ValueError, TypeError):
        return math.nan, "the result is not a real number"
    if isinstance(result, complex):
        return math.nan, "the result is not a real number"
    result = float(result)
    if math.isnan(result):
        return result, "the result is not a number (NaN)"
    if abs(result) > FLOAT32_MAX:
        return math.copysign(math.inf, result), "the result is too large for a float32"
    return result, None
