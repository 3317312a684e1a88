"""What a pose reads besides (f, A, h): the per-leg constants side and fore, folded into
each leg's poses while the gait is validated, and the body inputs roll and pitch, which
stay variables (pmfsm.dsl.vocab). Used while validating (`resolve.leg_poses`), whose
folded poses compilation takes as they are; `check_finite` is the pose finiteness check
(E125) over the modulation box, and over the body inputs' ranges for a pose that reads them.
"""
from __future__ import annotations

from pmfsm.dsl import ir, vocab
from pmfsm.dsl.diagnostics import Span
from pmfsm.dsl.expr import names_in, not_finite_at, substitute

# `out` below is a resolve.Checker (its `emit`), passed in: this module imports no resolve


def leg_constants(legs: list[str], known: dict[str, tuple[str, ...]]
                  ) -> dict[str, dict[str, float | str]]:
    """constant -> leg -> its value (+1, -1 or 0), or a reason it has none (a str: the
    gait has neither group, or the leg is in both)."""
    out: dict[str, dict[str, float | str]] = {}
    for name, (plus, minus) in vocab.LEG_CONSTANTS.items():
        values: dict[str, float | str] = {}
        for leg in legs:
            if plus not in known and minus not in known:
                values[leg] = f"the gait has no groups {plus} and {minus}"
            elif leg in known.get(plus, ()) and leg in known.get(minus, ()):
                values[leg] = f"leg {leg} is in both groups {plus} and {minus}"
            else:
                values[leg] = 1.0 if leg in known.get(plus, ()) else \
                    -1.0 if leg in known.get(minus, ()) else 0.0
        out[name] = values
    return out


def fold_leg_constants(per_leg: dict, known: dict[str, tuple[str, ...]],
                        spans: dict[int, tuple[str, Span | None]], points_for,
                        out) -> None:
    """Replace side and fore in every leg's poses by that leg's values (in place), then
    check each substituted pose finite over the box (E125), one diagnostic per field."""
    values = leg_constants(list(per_leg), known)
    reported: set[tuple] = set()
    for leg, by_state in per_leg.items():
        for state, fields in by_state.items():
            for field, ast in fields.items():
                used = names_in(ast) & set(ir.LEG_CONSTANTS)
                if not used:
                    continue
                what, span = spans.get(id(ast), (f"the {state} {field}", None))
                missing = [(name, values[name][leg]) for name in sorted(used)
                           if isinstance(values[name][leg], str)]
                if missing:
                    name, why = missing[0]
                    if (what, span, why) not in reported:
                        reported.add((what, span, why))
                        plus, minus = vocab.LEG_CONSTANTS[name]
                        out.emit("E009", f"{what} reads '{name}', but {why}", span,
                                 f"{name} is +1 for the legs of group {plus} and -1 for "
                                 f"those of {minus}: declare the groups")
                    continue
                folded = substitute(ast, {name: values[name][leg] for name in used})
                fields[field] = folded
                key = (repr(folded), span)
                if folded[0] != "num" and key not in reported:
                    reported.add(key)
                    check_finite(folded, f"{what} of leg {leg}", span, points_for(folded), out)


def check_finite(ast: list, what: str, span: Span | None, points: list[dict],
                  out) -> None:
    """A pose must be a finite float32 over the whole modulation box (checked at its
    corners and centre, `points`), or the runtime would hand NaN or inf to the physics."""
    bad = not_finite_at(ast, points)
    if bad is not None:
        point, why = bad
        where = ", ".join(f"{k} = {v:g}" for k, v in point.items())
        hint = "the modulation box is the ranges of f, A and h"
        if any(name in point for name in ir.BODY_VARIABLES):
            hint += ", with roll in [-pi, pi] and pitch in [-pi/2, pi/2] rad"
        out.emit("E125", f"{what} is not finite at {where}: {why}", span, hint)
