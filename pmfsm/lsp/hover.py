"""Hover: what the word under the cursor means, computed by the compiler's own parts.

A key: its schema documentation. A constant: its value. A pose field (hip, knee, lift):
its expression's value at nominal rho (the centre of the modulation box, body level) and
its range over the box, per leg. A duration: the ideal control steps at both ends of the
f range. A leg: its phase in every FSM state, row by row. A reflex: its trigger and its
worst-case hold from the model checker's bounds (`pmfsm compile --check --bounds`).
"""
from __future__ import annotations

import math

from pmfsm.dsl import expr, ir
from pmfsm.lsp import keys
from pmfsm.lsp.analysis import Analysis
from pmfsm.lsp.words import Cursor, yaml_context

UNITS = {"hip": "rad", "knee": "rad", "lift": "m"}
VARIABLE_DOCS = {"f": "frequency (Hz)", "A": "amplitude (rad)", "h": "foot lift (m)",
                 "roll": "the trunk's roll (rad, > 0 left side up)",
                 "pitch": "the trunk's pitch (rad, > 0 nose down)",
                 "side": "+1 for a left leg, -1 for a right one",
                 "fore": "+1 for a front leg, -1 for a rear one"}


def hover_text(a: Analysis, c: Cursor, control_hz: float, others: list[Analysis]) -> str | None:
    """Markdown for the word under the cursor, or None."""
    if c.in_comment or not c.word:
        return None
    spec = a.spec
    word = c.word
    if isinstance(spec, ir.GaitSpec):
        found = _gait(a, spec, c, control_hz)
        if found:
            return found
    if isinstance(spec, ir.ReflexSpec) and (c.first == "reflex" and word == spec.reflex):
        return reflex_text(spec.reflex, a.path, [a, *others])
    if word in VARIABLE_DOCS and c.first not in ("legs", "reflex", "gait"):
        return f"`{word}`: {VARIABLE_DOCS[word]}" + _range_of(spec, word)
    return _key(a, c)


def _key(a: Analysis, c: Cursor) -> str | None:
    from pmfsm.lsp.complete import spec_kind

    top = spec_kind(a, c)
    if c.suffix == ".fsm":
        block = c.block()
        kind = {"modulation": "modulation", "step": "step", "matrix": None}.get(block, top) \
            if block else top
        if c.first == "durations":
            kind = "durations" if c.word != "durations" else top
        elif c.first == "on" and c.word != "on":
            kind = "trigger"
        elif c.first == "pose" and c.word in ir.POSE_FIELDS:
            kind = "pose"
        elif block == "step" and c.word in ir.ACTIONS:
            return f"`{c.word}`: an action ({keys.doc('action', 'do')})"
    else:
        kind = keys.kind_of(yaml_context(c)[0], top)
    if kind is None:
        return None
    text = keys.doc(kind, c.word)
    return f"**{c.word}** ({kind}): {text}" if text else None


def _range_of(spec, name: str) -> str:
    if isinstance(spec, ir.GaitSpec) and name in ir.VARIABLES:
        r = getattr(spec.modulation, name)
        return f", modulated within [{r.min:g}, {r.max:g}]"
    return ""


def _gait(a: Analysis, spec: ir.GaitSpec, c: Cursor, control_hz: float) -> str | None:
    word = c.word
    resolved = a.checked.resolved if a.checked else None
    legs = [leg.value for leg in spec.legs]
    if c.first == "reflexes" or (c.suffix != ".fsm" and "reflexes" in c.yaml_parents()):
        name, _, _ = c.path_word()
        ref = a.checked.included.get(name) if a.checked else None
        return reflex_text(ref.file if ref else name, a.path, [a], a) if name else None
    if resolved is not None and word in resolved.constants and word not in ir.POSE_FIELDS:
        value = resolved.constants[word]
        where = "a default constant" if word not in {k.name for k in spec.constants} \
            else "a constant"
        return f"**{word}** = {value:g} ({where}; constants do not depend on rho)"
    if word in legs and c.first not in ("gait",):
        return leg_text(a, spec, word)
    if word in ir.SUB_STATES and (c.first == "durations" or "durations" in _parents(c)):
        return duration_text(a, spec, word, control_hz)
    if word in ir.POSE_FIELDS and (c.first == "pose" or c.suffix != ".fsm"):
        state, target = _pose_of(c)
        if state:
            return pose_text(a, spec, state, word, target)
    return None


def _parents(c: Cursor) -> list[str]:
    return c.yaml_parents() if c.suffix != ".fsm" else []


def _pose_of(c: Cursor) -> tuple[str | None, str | None]:
    """The sub-state (and override target) of the pose the cursor is in."""
    if c.suffix == ".fsm":
        words = c.code.replace(":", " ").split()
        state = words[1] if len(words) > 1 else None
        target = words[3] if len(words) > 3 and words[2] == "for" else None
        return state, target
    parents = yaml_context(c)[0]
    state = next((p for p in reversed(parents) if p in ir.SUB_STATES), None)
    target = parents[parents.index("pose_overrides") + 1] if "pose_overrides" in parents \
        and parents.index("pose_overrides") + 1 < len(parents) else None
    return state, target


def pose_text(a: Analysis, spec: ir.GaitSpec, state: str, field: str, target: str | None) -> str | None:
    resolved = a.checked.resolved if a.checked else None
    if resolved is None or not resolved.poses:
        return None
    legs = list(resolved.groups.get(target, (target,))) if target else list(resolved.poses)
    centre = {name: (getattr(spec.modulation, name).min + getattr(spec.modulation, name).max) / 2
              for name in ir.VARIABLES}
    level = {"roll": 0.0, "pitch": 0.0}
    points = [{**p, **level} for p in expr.box_points(spec.modulation)]
    rows: dict[str, list[str]] = {}
    for leg in legs:
        ast = resolved.poses.get(leg, {}).get(state, {}).get(field)
        if ast is None:
            continue
        values, why = expr.evaluate_over(ast, points + [{**centre, **level}])
        finite = [v for v in values[:-1] if math.isfinite(v)]
        line = f"{_num(values[-1])} {UNITS[field]}"
        if finite:
            line += f", over the box [{_num(min(finite))}, {_num(max(finite))}]"
        if why:
            line += f" ({why})"
        rows.setdefault(f"`{expr.to_text(ast)}`: {line}", []).append(leg)
    if not rows:
        return None
    nominal = ", ".join(f"{k} = {v:g}" for k, v in centre.items())
    out = [f"**{state} {field}** ({UNITS[field]}) at nominal rho ({nominal}; body level)"]
    out += [f"- {' '.join(legs_)}: {text}" for text, legs_ in rows.items()]
    return "\n".join(out)


def duration_text(a: Analysis, spec: ir.GaitSpec, state: str, control_hz: float) -> str:
    from pmfsm.dsl import modelcheck

    d = getattr(spec.durations, state)
    f = spec.modulation.f
    lines = [f"**{state}**: {d:g} of a cycle"]
    if a.fsm is not None:
        for hz in sorted({f.min, f.max}):
            T = modelcheck.Model(a.fsm, control_hz, f=hz).T
            lines.append(f"- at f = {hz:g} Hz: {d * T:.3g} ideal control steps "
                         f"(T = {T} steps a cycle at {control_hz:g} Hz control)")
    else:
        lines.append("- (fix the spec's errors to see its ideal steps)")
    return "\n".join(lines)


def leg_text(a: Analysis, spec: ir.GaitSpec, leg: str) -> str:
    index = [x.value for x in spec.legs].index(leg)
    lines = [f"**leg {leg}** (column {index + 1} of the matrix)"]
    if a.fsm is not None:
        lines += [f"- `{s.name}`: {s.phases[leg]}" for s in a.fsm.states]
    else:
        for i, row in enumerate(spec.matrix, start=1):
            cell = row.cells[index].symbol if index < len(row.cells) else "?"
            what = {"T": "transfer: extension, then retraction", "S": "support"}.get(cell, cell)
            lines.append(f"- row {i}: {cell} ({what})")
    return "\n".join(lines)


def reflex_text(name: str, path, analyses: list[Analysis], gait: Analysis | None = None) -> str:
    """A reflex's trigger and worst-case hold, from a gait that includes it and proved."""
    from pmfsm.dsl.graph import trigger_text

    for a in ([gait] if gait else []) + analyses:
        if a is None or a.fsm is None:
            continue
        for ref_name, ref in (a.checked.included.items() if a.checked else []):
            if name not in (ref.file, ref_name) and ref.key != str(path.resolve()):
                continue
            for spec in a.checked.reflexes:
                if spec.source != ref.file:
                    continue
                reflex = next(r for r in a.fsm.reflexes if r.id == spec.reflex)
                hold = a.bounds.reflex_hold.get(reflex.id) if a.bounds is not None else None
                held = (f"{hold:g} control steps at the slowest f ({a.bounds.model.f:g} Hz)"
                        if hold is not None else "unknown (the model checker found no bound)")
                return (f"**reflex {reflex.id}** (code {reflex.code}), in {a.file}\n"
                        f"- on {trigger_text(reflex)}; resume {reflex.resume}\n"
                        f"- worst-case hold: {held}")
    return f"**reflex {name}**: open a gait that includes it to see its bounds"


def _num(value: float) -> str:
    """4 significant digits; float noise around zero (1.1e-16 from 0.9 - 1.5*0.6) is 0."""
    return "0" if abs(value) < 1e-12 else f"{value:.4g}"
