"""What a gait's names mean: its constants, its groups and every leg's poses, resolved once.

`validate.validate_gait` runs these resolvers while it checks a gait and returns what they
resolved as a `Resolved`; `pmfsm.dsl.compile` builds the table from that `Resolved` and
checks nothing again. Each resolver reports what it cannot resolve on a `Checker`.
"""
from __future__ import annotations

from dataclasses import dataclass

from pmfsm.dsl import ir
from pmfsm.dsl.diagnostics import Diagnostic, Span, did_you_mean
from pmfsm.dsl.expr import box_points, names_in, parse_expression
from pmfsm.dsl.pose_inputs import check_finite, fold_leg_constants

Ast = list  # a folded expression (the nested lists of pmfsm.dsl.compiled)


@dataclass(frozen=True)
class Resolved:
    """What validating a gait resolved, and all that compiling it needs besides the IR."""

    constants: dict[str, float]  # name -> value: the defaults, then the spec's, in order
    groups: dict[str, tuple[str, ...]]  # group -> its legs: derived (front, ...), declared
    poses: dict[str, dict[str, dict[str, Ast]]]  # leg -> sub-state -> hip, knee|lift -> AST


class Checker:
    def __init__(self, file: str):
        self.file = file
        self.diagnostics: list[Diagnostic] = []

    def emit(self, code: str, message: str, span: Span | None, hint: str | None = None,
             also: tuple[Span, ...] = ()) -> None:
        self.diagnostics.append(Diagnostic(code, message, self.file, span, hint, also=also))


def constants(spec: ir.GaitSpec, out: Checker) -> dict[str, float]:
    """Default constants, then the spec's in order (each may use the ones before it)."""
    values = dict(ir.DEFAULT_CONSTANTS)
    for const in spec.constants:
        if const.name in ir.VARIABLES:
            out.emit("E010", f"constant '{const.name}' would hide the modulation parameter "
                     f"{const.name}", const.span, "choose another name")
            continue
        if const.name in ir.BODY_VARIABLES or const.name in ir.LEG_CONSTANTS:
            kind = "body input" if const.name in ir.BODY_VARIABLES else "per-leg constant"
            out.emit("E010", f"constant '{const.name}' would hide the {kind} {const.name}",
                     const.span, "choose another name")
            continue
        ast, diags = parse_expression(const.expr, values, out.file, variables=(),
                                      what=f"constant {const.name}")
        out.diagnostics.extend(diags)
        if ast is not None:
            values[const.name] = ast[1]
    return values


def derived_groups(legs: list[str]) -> dict[str, tuple[str, ...]]:
    """front/rear/left/right from leg names like FL, RR (F*/R* prefix, *L/*R suffix)."""
    if not legs or not all(len(n) >= 2 and n[0] in "FR" and n[-1] in "LR" for n in legs):
        return {}
    groups = {
        "front": tuple(n for n in legs if n[0] == "F"),
        "rear": tuple(n for n in legs if n[0] == "R"),
        "left": tuple(n for n in legs if n[-1] == "L"),
        "right": tuple(n for n in legs if n[-1] == "R"),
    }
    return {k: v for k, v in groups.items() if v}


def groups(spec: ir.GaitSpec, out: Checker) -> dict[str, tuple[str, ...]]:
    legs = [leg.value for leg in spec.legs]
    result = derived_groups(legs)
    for group in spec.groups:
        members = []
        for leg in group.legs:
            if leg.value in legs:
                members.append(leg.value)
            else:
                out.emit("E122", f"group '{group.name}' names the unknown leg '{leg.value}'",
                         leg.span, did_you_mean(leg.value, legs) or f"legs: {' '.join(legs)}")
        if group.name in legs or group.name in ir.SELECTOR_WORDS:
            out.emit("E010", f"group name '{group.name}' is already a leg or a selector word",
                     group.span, "choose another name")
        result[group.name] = tuple(members)
    return result


def leg_poses(spec: ir.GaitSpec, consts: dict[str, float], known: dict[str, tuple[str, ...]],
              out: Checker) -> dict[str, dict[str, dict[str, list]]]:
    """leg -> sub-state -> {"hip": ast, "knee" or "lift": ast}: defaults, the gait's poses,
    then the overrides in order (a later one wins; knee replaces lift and vice versa)."""
    def parse(pose: ir.Pose, state: str) -> dict[str, list]:
        """The pose's fields as ASTs; its diagnostics are emitted once, here."""
        if pose.knee is not None and pose.lift is not None:
            out.emit("E120", f"the {state} pose gives both knee and lift", pose.at("lift"),
                     "give the knee angle (rad) or the foot lift (m), not both")
        parsed = {}
        for name in ir.POSE_FIELDS:
            expr = getattr(pose, name)
            if expr is None:
                continue
            ast, diags = parse_expression(expr, consts, out.file, variables=ir.POSE_VARIABLES,
                                          what=f"the {state} {name}")
            out.diagnostics.extend(diags)
            if ast is not None:
                parsed[name] = ast
                spans[id(ast)] = (f"the {state} {name}", expr.span or spec.at("modulation"))
                if names_in(ast) & set(ir.LEG_CONSTANTS):
                    continue  # checked per leg, once side and fore are known (below)
                key = (repr(ast), expr.span)  # a default pose is checked once, not per use
                if ast[0] != "num" and key not in box_checked:  # a number was checked folding
                    box_checked.add(key)
                    check_finite(ast, f"the {state} {name}", expr.span or spec.at("modulation"),
                                  body_points if names_in(ast) & set(ir.BODY_VARIABLES)
                                  else points, out)
        return parsed

    box_ok = all(getattr(spec.modulation, v).min <= getattr(spec.modulation, v).max
                 for v in ir.VARIABLES)
    points = box_points(spec.modulation) if box_ok else []
    body_points = box_points(spec.modulation, body=True) if box_ok else []
    box_checked: set[tuple] = set()
    spans: dict[int, tuple[str, Span | None]] = {}  # id(ast) -> (what, where) of a parsed field

    def merge(base: dict[str, list], parsed: dict[str, list]) -> dict[str, list]:
        """`parsed` over `base`: a knee replaces a lift and vice versa."""
        result = dict(base)
        for name, ast in parsed.items():
            if name in ("knee", "lift"):
                result.pop("knee", None)
                result.pop("lift", None)
            result[name] = ast
        return result

    def fold(pose: ir.Pose, state: str, base: dict[str, list]) -> dict[str, list]:
        return merge(base, parse(pose, state))

    base: dict[str, dict[str, list]] = {}
    for state in ir.SUB_STATES:
        default = ir.Pose.of(**{k: ir.Expression.of(text=v)
                                for k, v in ir.DEFAULT_POSES[state].items()})
        base[state] = fold(default, state, {})
        if state in spec.poses:
            base[state] = fold(spec.poses[state], state, base[state])
    legs = [leg.value for leg in spec.legs]
    per_leg = {leg: {s: dict(p) for s, p in base.items()} for leg in legs}
    for over in spec.overrides:
        target = over.target.value
        members = known.get(target, (target,) if target in legs else None)
        if members is None:
            out.emit("E121", f"poses for unknown group or leg '{target}'", over.target.span,
                     did_you_mean(target, [*known, *legs])
                     or f"groups: {', '.join(known) or 'none'}; legs: {' '.join(legs)}")
            continue
        parsed = parse(over.pose, over.state)  # once per override, not once per member leg
        for leg in members:
            per_leg[leg][over.state] = merge(per_leg[leg][over.state], parsed)
    fold_leg_constants(per_leg, known, spans, lambda ast: body_points if
                        names_in(ast) & set(ir.BODY_VARIABLES) else points, out)
    return per_leg
