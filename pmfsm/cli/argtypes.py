"""argparse `type=` functions for the flags of every subcommand: a bad value is a usage
error (exit 2, one line naming the flag) before any work starts.

Floats must be finite (no nan/inf) and representable in float32 (the env and the networks
compute in float32); seeds are 0 to 2**32 - 1 (SEED_MAX): torch's CPU generator keeps only
the low 32 bits of a seed, so a larger one would silently alias a small one (`--seed
4294967297` ran `--seed 1`); it is refused instead.

`renamed(parser, old, new)` keeps an old flag spelling as a one-line usage error (exit 2)
that names the new one.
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
        raise argparse.ArgumentTypeError(
            f"a seed is an integer from 0 to {SEED_MAX} (2**32 - 1: torch keeps 32 bits of a "
            f"seed), got {text if len(text) <= 30 else text[:27] + '...'}")
    return value


MAX_SCENARIO_SEEDS = 16


def seed_list(text: str) -> tuple[int, ...]:
    """'0,1', a range '0-4' (inclusive) or a mix '0-2,7': 1 to 16 distinct seeds, in the
    order given (a repeated seed would count the same scenarios twice). An experiment's
    training seeds take the same syntax (pmfsm.experiment.values.parse_seeds)."""
    values: list[int] = []
    for part in text.split(","):
        lo, sep, hi = part.strip().partition("-")
        first, last = (seed(lo), seed(hi)) if sep and lo else (seed(part), seed(part))
        if last < first or last - first >= MAX_SCENARIO_SEEDS:
            raise argparse.ArgumentTypeError(
                f"a range goes up, by at most {MAX_SCENARIO_SEEDS} seeds, got {shown(part)}")
        values += range(first, last + 1)
    if len(values) > MAX_SCENARIO_SEEDS or len(set(values)) != len(values):
        raise argparse.ArgumentTypeError(
            f"give 1 to {MAX_SCENARIO_SEEDS} distinct seeds ('0,1' or '0-4'), got {shown(text)}")
    return tuple(values)


class _Renamed(argparse.Action):
    """An old spelling of a flag: using it is a one-line usage error naming the new one."""

    def __init__(self, option_strings, dest, new: str = "", **kwargs):
        super().__init__(option_strings, dest=argparse.SUPPRESS, nargs="?",
                         default=argparse.SUPPRESS, help=argparse.SUPPRESS)
        self.new = new

    def __call__(self, parser, namespace, values, option_string=None):
        from pmfsm.errors import UsageError

        raise UsageError(f"{parser.prog} {option_string} was renamed to {self.new}")


def renamed(parser: argparse.ArgumentParser, new: str, *old: str) -> None:
    """Refuse each of `old` (earlier spellings) with "renamed to `new`" (exit 2)."""
    parser.add_argument(*old, action=_Renamed, new=new)
