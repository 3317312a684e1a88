"""Semantic checks of the IR. Every check emits diagnostics; none stops at the first error.

`check_gait` and `check_reflex` return everything wrong with a spec at once. A gait is
validated once: `validate_gait` also returns what its resolvers (`pmfsm.dsl.resolve`:
constants, groups, every leg's poses) resolved, and `pmfsm.dsl.compile` builds the table
from that, checking nothing again.
"""
from __future__ import annotations

import math

from pmfsm.dsl import ir
from pmfsm.dsl.diagnostics import Diagnostic, did_you_mean
from pmfsm.dsl.resolve import (  # noqa: F401  (Checker, derived_groups: re-exported)
    Checker, Resolved, constants, derived_groups, groups, leg_poses)
from pmfsm.dsl.schema import GAIT_SCALARS

DUTY_TOLERANCE = 0.1  # |declared support fraction - a leg's duty factor| that warns (W204)
SYMBOLS = ("S", "T")


# ---- gait checks -------------------------------------------------------------------------
def check_gait(spec: ir.GaitSpec, file: str) -> list[Diagnostic]:
    return validate_gait(spec, file)[1]


def validate_gait(spec: ir.GaitSpec, file: str) -> tuple[Resolved, list[Diagnostic]]:
    """Every check of a gait, and what its resolvers resolved on the way (for compile)."""
    out = Checker(file)
    legs = [leg.value for leg in spec.legs]
    if "legs" in spec.spans and not legs:
        out.emit("E106", "the gait has no legs", spec.at("legs"), "list them: legs FL FR RL RR")
    first: dict[str, ir.Name] = {}
    for leg in spec.legs:
        if leg.value in first:
            out.emit("E104", f"leg '{leg.value}' is listed twice", leg.span,
                     f"first listed at column {first[leg.value].span.column}")
        else:
            first[leg.value] = leg
    _check_matrix(spec, legs, out)
    _check_numbers(spec, out)
    consts = constants(spec, out)
    known = groups(spec, out)
    return Resolved(consts, known, leg_poses(spec, consts, known, out)), out.diagnostics


def _check_matrix(spec: ir.GaitSpec, legs: list[str], out: Checker) -> None:
    rows = spec.matrix
    if "matrix" in spec.spans and not rows:
        out.emit("E105", "the gait matrix has no rows", spec.at("matrix"),
                 "write one row of S/T per gait state, e.g. 'T S S T'")
        return
    for i, row in enumerate(rows):
        if legs and len(row.cells) != len(legs):
            out.emit("E101", f"row {i + 1} has {len(row.cells)} cell(s), but there are "
                     f"{len(legs)} legs ({' '.join(legs)})", row.span,
                     "write one S or T per leg, in the order of `legs`")
        for cell in row.cells:
            if cell.symbol not in SYMBOLS:
                hint = ("the matrix uses S (support) and T (transfer), never 0/1"
                        if cell.symbol in ("0", "1") else
                        "separate cells with spaces" if set(cell.symbol) <= set("ST") else
                        "write S (support) or T (transfer)")
                out.emit("E102", f"'{cell.symbol}' is not a gait symbol", cell.span, hint)
    if not rows or not legs:
        return
    n = len(rows)

    def cell(i: int, j: int) -> ir.Cell | None:
        cells = rows[i].cells
        return cells[j] if j < len(cells) and len(cells) == len(legs) else None

    for j, leg in enumerate(legs):
        column = [cell(i, j) for i in range(n)]
        if all(c is not None and c.symbol == "S" for c in column):
            out.emit("W201", f"leg {leg} never swings (S in every row)", spec.legs[j].span,
                     "give it a T in some row, or drop the leg")
        for i in range(n):
            a, b = column[i], column[(i + 1) % n]
            if n == 2 and i == 1:
                break  # with two rows, 2 -> 1 is the same pair of cells as 1 -> 2
            if a is not None and b is not None and a.symbol == b.symbol == "T":
                nxt = (i + 1) % n + 1
                where = f"rows {i + 1} and {nxt}" if nxt != i + 1 else f"row {i + 1} (the only row)"
                out.emit("E103", f"leg {leg} is in transfer in {where}"
                         + (" (the matrix is cyclic: the last row is followed by the first)"
                            if nxt == 1 else ""),
                         b.span, "a leg in T must be in S in the next row; write the swing in "
                         "one row", also=(a.span,))
    for i, row in enumerate(rows):
        symbols = [c.symbol for c in row.cells]
        if len(symbols) == len(legs) and all(s in SYMBOLS for s in symbols):
            if "T" not in symbols:
                out.emit("W202", f"row {i + 1} has no leg in transfer", row.span)
            if "S" not in symbols:
                out.emit("W203", f"row {i + 1} has no leg in support", row.span,
                         "every leg is in the air")
    if not any(d.code == "E103" for d in out.diagnostics):  # else the rows are moot
        _check_duty(spec, legs, out)


def _check_duty(spec: ir.GaitSpec, legs: list[str], out: Checker) -> None:
    rows = spec.matrix
    if any(len(r.cells) != len(legs) for r in rows):
        return
    support = spec.durations.support
    by_duty: dict[float, list[str]] = {}
    for j, leg in enumerate(legs):
        count = sum(r.cells[j].symbol == "S" for r in rows)
        if count < len(rows):  # legs that never swing have W201
            by_duty.setdefault(count / len(rows), []).append(leg)
    for duty, names in by_duty.items():
        if abs(duty - support) > DUTY_TOLERANCE:
            out.emit("W204", f"support lasts {support:g} of the cycle, but leg(s) "
                     f"{' '.join(names)} are in support in {duty:.2f} of the rows",
                     spec.durations.at("support") or spec.at("durations") or spec.at("matrix"),
                     f"set durations.support near {duty:.2f} (and extension + retraction "
                     f"to {1 - duty:.2f})")


def _check_numbers(spec: ir.GaitSpec, out: Checker) -> None:
    d = spec.durations
    values = {s: getattr(d, s) for s in ir.SUB_STATES}
    ok = True
    for state, value in values.items():
        if not 0.0 < value < 1.0:
            ok = False
            out.emit("E110", f"duration of {state} is {value:g}, outside (0, 1)", d.at(state),
                     "durations are fractions of the cycle")
    total = sum(values.values())
    if ok and not math.isclose(total, 1.0, abs_tol=1e-6):
        out.emit("E111", f"durations sum to {total:g}, not 1", d.span,
                 f"e.g. support = {1 - values['extension'] - values['retraction']:g}")
    for name in ir.VARIABLES:
        rng: ir.Range = getattr(spec.modulation, name)
        if rng.min > rng.max:
            out.emit("E112", f"the range of {name} is [{rng.min:g}, {rng.max:g}]: min > max",
                     rng.span, "write [min, max]")
    f = spec.modulation.f
    if f.min <= 0:  # T = ceil(1/(f dt)) needs f > 0: f <= 0 would jump every target at once
        out.emit("E113", f"the range of f starts at {f.min:g} Hz; it must be > 0", f.span,
                 "the ideal cycle lasts 1/f s")
    # the > 0 bounds, then the >= 0 ones (the order these have always been reported in)
    for name, key in sorted(GAIT_SCALARS.items(), key=lambda item: not item[1].strict):
        strict, value = key.strict, getattr(spec, name)
        if value < 0 or (strict and value == 0):
            out.emit("E113", f"{name} is {value:g}; it must be {'> 0' if strict else '>= 0'}",
                     spec.at(name))


# ---- reflex checks -----------------------------------------------------------------------
def check_reflex(spec: ir.ReflexSpec, file: str, legs: list[str] | None = None,
                 known: dict[str, tuple[str, ...]] | None = None) -> list[Diagnostic]:
    """Checks a reflex; leg and group names only when the gait (`legs`, `known`) is given."""
    out = Checker(file)

    def choice(value: str, allowed: tuple[str, ...], code: str, what: str, span) -> None:
        if value and value not in allowed:
            out.emit(code, f"unknown {what} '{value}'", span,
                     did_you_mean(value, allowed) or f"one of: {', '.join(allowed)}")

    t = spec.trigger
    choice(t.event, ir.EVENTS, "E010", "trigger event", t.at("event"))
    choice(t.state, ir.SUB_STATES, "E302", "sub-automaton state", t.at("state"))
    choice(t.when, ir.WHENS, "E010", "trigger condition", t.at("when"))
    choice(spec.resume, ir.RESUMES, "E010", "resume point", spec.at("resume"))
    if t.airborne < 0:
        out.emit("E113", f"trigger airborne is {t.airborne:g} s; it must be >= 0", t.at("airborne"))
    if t.dwell < 1:
        out.emit("E113", f"trigger dwell is {t.dwell}; it must be >= 1 control step", t.at("dwell"))
    if t.within is not None and t.within <= 0:
        out.emit("E113", f"trigger within is {t.within:g} rad; it must be > 0", t.at("within"))
    if t.airborne > 0 and t.event != "contact":
        out.emit("E010", "trigger airborne applies to contact events only", t.at("airborne"),
                 "a no_contact event is already airborne; use dwell to ask for persistence")
    if t.within is not None and t.when == "any":
        out.emit("E010", "trigger within applies to 'before targets' / 'at targets' only",
                 t.at("within"), "add 'before targets' or 'at targets', or leave within out")
    if spec.code is not None and spec.code < 1:
        out.emit("E010", f"reflex code {spec.code} must be 1 or more", spec.at("code"),
                 "0 means 'no reflex active'")
    if not spec.steps and "steps" in spec.spans:
        out.emit("E306", f"reflex {spec.reflex} has no steps", spec.at("steps"))
    for index, step in enumerate(spec.steps, start=1):
        if step.number is not None and step.number != index:
            out.emit("E309", f"step {step.number} is the reflex's step {index}",
                     step.at("number"), "number the steps 1, 2, ... in order")
        choice(step.exit, ir.STEP_EXITS, "E010", "step exit", step.at("exit"))
        if step.exit == "steps" and not step.steps:
            out.emit("E308", f"step {index} ends after a number of steps, but gives none",
                     step.at("exit"), "write: until steps 10")
        if step.exit != "steps" and step.steps is not None:
            out.emit("E308", f"step {index} gives a step count, but exits on {step.exit}",
                     step.at("steps"), "use `timeout N` to bound the step")
        if step.timeout is not None and step.timeout <= 0:
            out.emit("E113", f"step {index} timeout is {step.timeout}; it must be > 0",
                     step.at("timeout"))
        if not step.actions:
            out.emit("E306", f"step {index} has no actions", step.span)
        for action in step.actions:
            _check_action(action, index, legs, known, out)
    return out.diagnostics


def _check_action(action: ir.Action, index: int, legs, known, out: Checker) -> None:
    if action.do not in ir.ACTIONS:
        out.emit("E303", f"unknown action '{action.do}' in step {index}", action.at("do"),
                 did_you_mean(action.do, ir.ACTIONS) or f"actions: {', '.join(ir.ACTIONS)}")
        return
    if action.do in ir.AMOUNT_ACTIONS and action.by is None:
        unit = "rad" if action.do == "swing" else "m"
        out.emit("E307", f"{action.do} needs an amount", action.span, f"write: {action.do} "
                 f"{' '.join(n.value for n in action.legs)} by 0.03 ({unit})")
    elif action.do not in ir.AMOUNT_ACTIONS and action.by is not None:
        out.emit("E307", f"{action.do} takes no amount", action.at("by"))
    elif action.do != "swing" and action.by is not None and action.by <= 0:
        out.emit("E307", f"{action.do} amount is {action.by:g} m; it must be > 0",
                 action.at("by"), "the action gives the direction; the amount is a distance")
    names = [n.value for n in action.legs]
    if not names:  # YAML `legs: []` (the .fsm grammar needs a name)
        out.emit("E301", f"{action.do} in step {index} names no legs", action.at("legs"),
                 "name self, others, swing, stance, all, a group or legs")
    words = [n for n in action.legs if n.value in ir.SELECTOR_WORDS]
    if words and len(names) > 1:
        out.emit("E010", f"the selector '{words[0].value}' stands alone", words[0].span,
                 "name either one of self/others/swing/stance/all, or groups and legs")
    if legs is None:
        return
    for name in action.legs:
        if name.value not in ir.SELECTOR_WORDS and name.value not in legs \
                and name.value not in (known or {}):
            choices = [*ir.SELECTOR_WORDS, *(known or {}), *legs]
            out.emit("E301", f"'{name.value}' is no leg, group or selector", name.span,
                     did_you_mean(name.value, choices) or f"one of: {', '.join(choices)}")


def check_reflex_set(reflexes: list[ir.ReflexSpec]) -> list[Diagnostic]:
    """Ids and codes must be unique across the reflexes one gait runs."""
    out: list[Diagnostic] = []
    codes = assign_codes(reflexes)
    seen_code: dict[int, ir.ReflexSpec] = {}
    seen_id: set[str] = set()
    for reflex, code in zip(reflexes, codes):
        if reflex.reflex and reflex.reflex in seen_id:
            out.append(Diagnostic("E304", f"reflex id '{reflex.reflex}' is used twice",
                                  reflex.source, reflex.at("reflex"),
                                  "give each reflex its own id"))
        seen_id.add(reflex.reflex)
        if code in seen_code and reflex.code is not None:
            out.append(Diagnostic("E305", f"reflex code {code} is used by "
                                  f"{seen_code[code].reflex} too", reflex.source,
                                  reflex.at("code"), "codes must be unique"))
        seen_code.setdefault(code, reflex)
    return out


def assign_codes(reflexes: list[ir.ReflexSpec]) -> list[int]:
    """Declared codes; an undeclared reflex gets its 1-based position, or the next free."""
    taken = {r.code for r in reflexes if r.code is not None}
    codes = []
    for position, reflex in enumerate(reflexes, start=1):
        if reflex.code is not None:
            codes.append(reflex.code)
            continue
        code = position
        while code in taken:
            code += 1
        taken.add(code)
        codes.append(code)
    return codes
