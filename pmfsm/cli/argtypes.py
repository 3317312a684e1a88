"""argparse `type=` functions for the flags of every subcommand: a bad value is a usage
error (exit 2, one line naming the flag) before any work starts.

Floats must be finite (no nan/inf) and representable in float32 (the env and the networks
compute in float32); seeds must fit the generators they feed (torch and numpy take 64-bit
seeds; evaluation adds 10000 and worker processes add multiples of 1000, hence the margin).
"""
from __future__ import annotations

import argparse
import math

from pmfsm.dsl.limits import MAX_ROBOTS, SEED_MAX, shown

FLOAT32_MAX = 3.4028234663852886e38


def _number(text: str, kind: type):
    try:
        return kind(text)
    except ValueError:
        what = "an integer" if kind is int else "a number"
        raise argparse.ArgumentTypeError(f"expected {what}, got {shown(repr(text))}") from None


def finite_float(text: str) -> float:
    value = _number(text, float)
    if not math.isfinite(value) or abs(value) > FLOAT32_MAX:
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def positive_float(text: str) -> float:
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return value


def positive_int(text: str) -> int:
    value = _number(text, int)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {text!r}")
    if value > 2**62:
        raise argparse.ArgumentTypeError(f"too large: {text[:30]!r}")
    return value


def robots(text: str) -> int:
    """A number of robots simulated side by side (envs, episodes, repetitions): each one is
    a MuJoCo model and data in memory, so it is bounded."""
    value = positive_int(text)
    if value > MAX_ROBOTS:
        raise argparse.ArgumentTypeError(f"at most {MAX_ROBOTS} robots, got {text[:30]!r}")
    return value


def non_negative_int(text: str) -> int:
    value = _number(text, int)
    if not 0 <= value <= 2**62:
        raise argparse.ArgumentTypeError(f"must be between 0 and 2**62, got {text[:30]!r}")
    return value


def seed(text: str) -> int:
    value = _number(text, int)
    if not 0 <= value <= SEED_MAX:
        raise argparse.ArgumentTypeError(f"a seed is an integer from 0 to 2**62, got "
                                         f"{text if len(text) <= 30 else text[:27] + '...'}")
    return value


MAX_SCENARIO_SEEDS = 16


def seed_list(text: str) -> tuple[int, ...]:
    """'0,1': 1 to 16 distinct comma-separated seeds (a repeated seed would count the same
    scenarios twice)."""
    values = tuple(seed(p) for p in text.split(","))
    if not values or len(values) > MAX_SCENARIO_SEEDS or len(set(values)) != len(values):
        raise argparse.ArgumentTypeError(
            f"give 1 to {MAX_SCENARIO_SEEDS} distinct comma-separated seeds, got {shown(text)}")
    return values
