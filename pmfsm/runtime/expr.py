"""Pose expressions -> one batched tensor evaluator, built once, never re-parsed.

The compiler hands poses over as small nested-list ASTs of the modulation variables
(f Hz, A rad, h m) and the body inputs (roll, pitch rad); see `pmfsm.dsl.compiled`. `ExprBank(exprs)` folds constant subtrees,
then groups the expressions by *skeleton* (the AST with its numbers blanked out): every
group is evaluated once for the whole batch with its numbers as a [M_group] tensor, so a
gait whose legs share one formula with different constants costs one formula's worth of
tensor ops per step, however many legs and poses it has.

The bank's input is rho [N, 3] when no expression reads the body (`uses_body` False: the
stock gaits), else [N, 5] = (f, A, h, roll, pitch).
"""
from __future__ import annotations

from typing import Callable

import torch

from pmfsm.affine import affine as _shared_affine
from pmfsm.dsl.compiled import BODY_VARIABLES, VARIABLES
from pmfsm.dsl.operators import BINARY, FUNCTIONS, compute

# column of the bank's input: rho [N, 3], then the body inputs when a pose reads them
VAR_INDEX = {name: i for i, name in enumerate((*VARIABLES, *BODY_VARIABLES))}

# the operator table of the spec language, with each operator's torch function
_BINARY = {name: getattr(torch, op.torch_name) for name, op in BINARY.items()}
_UNARY_CALLS = {name: getattr(torch, fn.torch_name) for name, fn in FUNCTIONS.items()
                if fn.torch_name is not None}

Node = tuple  # internal, hashable form of an AST
Evaluator = Callable[[torch.Tensor, torch.Tensor], torch.Tensor]  # (x [N,3|5], consts [K,M]) -> [N|1, M]


def _normalize(expr) -> Node:
    """Nested lists -> nested tuples, checked; constant subtrees folded to ("num", value)."""
    if not isinstance(expr, (list, tuple)) or not expr:
        raise ValueError(f"bad expression node {expr!r}")
    op = expr[0]
    if op == "num":
        return ("num", float(expr[1]))
    if op == "var":
        if expr[1] not in VAR_INDEX:
            raise ValueError(f"unknown variable {expr[1]!r} (expected one of {tuple(VAR_INDEX)})")
        return ("var", expr[1])
    if op == "neg":
        x = _normalize(expr[1])
        return ("num", -x[1]) if x[0] == "num" else ("neg", x)
    if op in _BINARY:
        a, b = _normalize(expr[1]), _normalize(expr[2])
        if a[0] == "num" and b[0] == "num":  # 1/0, (-1)^0.5: inf, NaN, as torch gives them
            return ("num", compute(BINARY[op].python, a[1], b[1])[0])
        return (op, a, b)
    if op == "call":
        name, args = expr[1], tuple(_normalize(a) for a in expr[2])
        fn = FUNCTIONS.get(name)
        if fn is None:
            raise ValueError(f"unknown function {name!r}")
        if len(args) < fn.min_args or (fn.max_args is not None and len(args) > fn.max_args):
            raise ValueError(f"{name} takes {fn.min_args}..{fn.max_args or 'any'} "
                             f"argument(s), got {len(args)}")
        if all(a[0] == "num" for a in args):
            return ("num", compute(fn.python, *(a[1] for a in args))[0])
        return ("call", name, args)
    raise ValueError(f"unknown expression operator {op!r}")


def _affine(node) -> list[float] | None:
    """[c0, c_f, c_A, c_h, c_roll, c_pitch] if node is affine in them, else None (pmfsm.affine)."""
    return _shared_affine(node, VAR_INDEX)


def _skeleton(node: Node, consts: list[float]) -> Node:
    """The node with its numbers replaced by ("#",), appending them to `consts` in order."""
    if node[0] == "num":
        consts.append(node[1])
        return ("#",)
    if node[0] == "var":
        return node
    if node[0] == "neg":
        return ("neg", _skeleton(node[1], consts))
    if node[0] == "call":
        return ("call", node[1], tuple(_skeleton(a, consts) for a in node[2]))
    return (node[0], _skeleton(node[1], consts), _skeleton(node[2], consts))


def _build(skel: Node, counter: list[int]) -> Evaluator:
    """Closure evaluating a skeleton: numbers read row k of consts [K, M] in order."""
    kind = skel[0]
    if kind == "#":
        k = counter[0]
        counter[0] += 1
        return lambda rho, consts: consts[k]
    if kind == "var":
        col = VAR_INDEX[skel[1]]
        return lambda rho, consts: rho[:, col : col + 1]
    if kind == "neg":
        inner = _build(skel[1], counter)
        return lambda rho, consts: torch.neg(inner(rho, consts))
    if kind == "call":
        name, args = skel[1], [_build(a, counter) for a in skel[2]]
        if name in _UNARY_CALLS:
            fn, (arg,) = _UNARY_CALLS[name], args
            return lambda rho, consts: fn(arg(rho, consts))
        if name == "clip":
            x, lo, hi = args
            return lambda rho, consts: torch.minimum(
                torch.maximum(x(rho, consts), lo(rho, consts)), hi(rho, consts)
            )
        reduce = torch.minimum if name == "min" else torch.maximum

        def minmax(rho, consts):
            out = args[0](rho, consts)
            for arg in args[1:]:
                out = reduce(out, arg(rho, consts))
            return out

        return minmax
    fn = _BINARY[kind]
    a, b = _build(skel[1], counter), _build(skel[2], counter)
    return lambda rho, consts: fn(a(rho, consts), b(rho, consts))


def _reads_body(node: Node) -> bool:
    if node[0] == "var":
        return node[1] in BODY_VARIABLES
    if node[0] == "num":
        return False
    children = node[2] if node[0] == "call" else node[1:]
    return any(_reads_body(child) for child in children)


class ExprBank:
    """M expressions of (f, A, h[, roll, pitch]), evaluated together: `bank(x) -> [N, M]`,
    x = rho [N, 3], or (rho, body) [N, 5] when `uses_body`.

    Affine expressions (the usual case: poses like 0.9 - 0.5·A) are evaluated all at once
    as one matrix product x @ W + c; the others per skeleton group."""

    def __init__(self, exprs: list, device: torch.device | str | None = None, dtype=torch.float32):
        self.size = len(exprs)
        affine_members: list[int] = []
        affine_rows: list[list[float]] = []
        groups: dict[Node, tuple[list[int], list[list[float]]]] = {}
        self.uses_body = False
        for i, expr in enumerate(exprs):
            node = _normalize(expr)
            self.uses_body |= _reads_body(node)
            coefficients = _affine(node)
            if coefficients is not None:
                affine_members.append(i)
                affine_rows.append(coefficients)
                continue
            consts: list[float] = []
            skel = _skeleton(node, consts)
            members, table = groups.setdefault(skel, ([], []))
            members.append(i)
            table.append(consts)
        order: list[int] = list(affine_members)
        self._affine: tuple[torch.Tensor, torch.Tensor] | None = None
        width = 1 + len(VAR_INDEX) if self.uses_body else 1 + len(VARIABLES)
        if affine_members:  # (without body inputs their zero columns are dropped: [4, M_a])
            rows = [row[:width] for row in affine_rows]
            w = torch.tensor(rows, dtype=dtype, device=device).T.contiguous()  # [width, M_a]
            self._affine = (w[0].contiguous(), w[1:].contiguous())  # bias [M_a], weight [3|5, M_a]
        self._groups: list[tuple[Evaluator, torch.Tensor]] = []
        for skel, (members, table) in groups.items():
            consts = torch.tensor(table, dtype=dtype, device=device).T.contiguous()  # [K, M_g]
            self._groups.append((_build(skel, [0]), consts))
            order += members
        # position of expression i in the concatenated output
        self._perm = torch.argsort(torch.tensor(order, dtype=torch.long)).to(device)
        self._identity = order == list(range(self.size))

    def __call__(self, rho: torch.Tensor) -> torch.Tensor:
        n = rho.shape[0]
        parts = [] if self._affine is None else [torch.addmm(self._affine[0], rho, self._affine[1])]
        for fn, consts in self._groups:
            parts.append(torch.as_tensor(fn(rho, consts)).expand(n, consts.shape[1]))
        out = parts[0] if len(parts) == 1 else torch.cat(parts, dim=1)
        return out if self._identity else out.index_select(1, self._perm)
