"""The affine fast path of pose expressions (pmfsm.runtime.expr): plain Python, no imports.

A node is the compiler's normalised expression tuple: ("num", x), ("var", name),
("neg", a), (op, a, b) with op in add sub mul div pow, ("call", name, args).
"""
from __future__ import annotations


def affine(node: tuple, var_index: dict[str, int]) -> list[float] | None:
    """[c0, c_1, ..., c_V] if node == c0 + sum_i c_i * var_i, else None.

    var_index: variable name -> its position (0-based) among the V variables."""
    kind = node[0]
    if kind == "num":
        return [node[1]] + [0.0] * len(var_index)
    if kind == "var":
        out = [0.0] * (1 + len(var_index))
        out[1 + var_index[node[1]]] = 1.0
        return out
    if kind == "neg":
        inner = affine(node[1], var_index)
        return None if inner is None else [-c for c in inner]
    if kind in ("add", "sub", "mul", "div"):
        a, b = affine(node[1], var_index), affine(node[2], var_index)
        if a is None or b is None:
            return None
        if kind == "add":
            return [x + y for x, y in zip(a, b)]
        if kind == "sub":
            return [x - y for x, y in zip(a, b)]
        a_const, b_const = not any(a[1:]), not any(b[1:])
        if kind == "mul" and (a_const or b_const):
            scale, other = (a[0], b) if a_const else (b[0], a)
            return [scale * c for c in other]
        if kind == "div" and b_const and b[0] != 0.0:
            return [c / b[0] for c in a]
    return None
