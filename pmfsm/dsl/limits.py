"""The limits every input file is held to (specs and typed YAML alike), in one place.

A spec, a task or a config is shared between people, so it is untrusted input: each limit
below turns what would otherwise exhaust memory, the stack or the physics into one located
diagnostic. docs/spec-language.md ("Limits") lists them.
"""
from __future__ import annotations

import math

MAX_FILE_BYTES = 64 << 10  # 64 KiB: the stock specs and tasks are 1-3 kB; parsing time stays < 1 s
MAX_YAML_NODES = 50_000  # YAML values once every alias is expanded ("billion laughs")
MAX_SHOWN = 200  # diagnostics rendered as text per run; the rest are counted (all in JSON)
MAX_YAML_DEPTH = 100  # nested YAML lists / mappings
MAX_EXPRESSION_DEPTH = 100  # nested (...), calls, unary signs and powers in an expression
FLOAT32_MAX = 3.4028234663852886e38  # largest finite float32
FLOAT32_TINY = 1.1754943508222875e-38  # smallest normal float32; below it precision is lost


def unrepresentable(value: float | int) -> str | None:
    """Why `value` is no number a float32 tensor holds faithfully, or None if it is one."""
    too_big = f"is too large (beyond ±{FLOAT32_MAX:.4g}, the float32 range)"
    if isinstance(value, int):  # compared exactly: float(10**400) would overflow
        return too_big if abs(value) > FLOAT32_MAX else None
    if math.isnan(value):
        return "is not a number (NaN)"
    if math.isinf(value):
        return "is infinite"
    if abs(value) > FLOAT32_MAX:
        return too_big
    if value != 0 and abs(value) < FLOAT32_TINY:
        return f"is too small (nonzero but below {FLOAT32_TINY:.4g}, the float32 range)"
    return None


def too_large(size: int, what: str) -> str | None:
    """A message if a file of `size` bytes exceeds MAX_FILE_BYTES."""
    if size <= MAX_FILE_BYTES:
        return None
    return (f"{what} is {size} bytes; files are limited to {MAX_FILE_BYTES} bytes "
            f"({MAX_FILE_BYTES >> 10} KiB)")
