"""The JSON Schema of the YAML form of gait and reflex specs (`pmfsm schema`).

It is also the single list of keys: `pmfsm.dsl.build` takes the allowed and required keys
of every mapping from here, so the schema an editor validates against and the keys the
compiler accepts cannot drift apart.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

from pmfsm.dsl import ir

SCHEMA_ID = "https://github.com/pmfsm/pmfsm/spec.schema.json"


def _num(description: str, **extra: Any) -> dict:
    return {"type": "number", "description": description, **extra}


def _obj(properties: dict, required: tuple[str, ...] = (), description: str = "") -> dict:
    out = {"type": "object", "properties": properties, "additionalProperties": False}
    if required:
        out["required"] = list(required)
    if description:
        out["description"] = description
    return out


def _enum(values: tuple[str, ...], description: str) -> dict:
    return {"type": "string", "enum": list(values), "description": description}


_NAME = {"type": "string", "pattern": "^[A-Za-z_][A-Za-z0-9_]*$"}
_NAMES = {"oneOf": [{"type": "array", "items": _NAME, "minItems": 1}, _NAME]}
_EXPR = {"type": ["string", "number"],
         "description": "an expression of f (Hz), A (rad), h (m) and named constants"}
_RANGE = {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2}
# what the compiler rejects, flagged by an editor as typed (the compiler stays the judge:
# min <= max, durations summing to 1, ... are its checks)
_POSITIVE = {"exclusiveMinimum": 0}
_FRACTION = {"exclusiveMinimum": 0, "exclusiveMaximum": 1}
_ROW = "^ *[ST]( +[ST])* *$"  # one S or T per leg, separated by spaces
_READS = ("; an expression of f, A, h, the body's roll and pitch (rad), the leg's side "
          "and fore (+1/-1) and named constants")
_POSE = _obj({
    "hip": {**_EXPR, "description": "hip target, rad" + _READS},
    "knee": {**_EXPR, "description": "knee target, rad (or give lift)" + _READS},
    "lift": {**_EXPR, "description": "foot height above the nominal stance, m (or give knee)"
             + _READS},
})
_POSES = _obj({state: _POSE for state in ir.SUB_STATES})


@dataclass(frozen=True)
class ScalarKey:
    """A number of the gait spec that is a field of the same name of both `ir.GaitSpec`
    and `compiled.CompiledFSM` (with its default in `ir`)."""

    unit: str | None  # what a `.fsm` file may write after it (None: no unit)
    strict: bool  # > 0 (True) or >= 0 (False), else E113
    description: str


# The scalar gait keys, in one place: `build` reads each one's unit, `validate` its bound,
# `compile` copies it into the CompiledFSM, the schema below describes it. A new one is
# an entry here, its field in ir.GaitSpec and its field in compiled.CompiledFSM.
GAIT_SCALARS: dict[str, ScalarKey] = {
    "feedback_scale": ScalarKey("rad", False, "rad per unit of feedback action"),
    "tolerance": ScalarKey("rad", True, "target tolerance delta, rad"),
    "timeout": ScalarKey(None, True, "a state times out after this many times its ideal steps"),
}

GAIT = _obj(
    {
        "gait": {**_NAME, "description": "the gait's name"},
        "description": {"type": "string"},
        "legs": {"type": "array", "items": _NAME, "minItems": 1,
                 "description": "leg names, in order"},
        "matrix": {
            "type": "array",
            "minItems": 1,
            "description": "gait matrix: one row per gait state (cyclic), S support, "
            "T transfer, one cell per leg",
            "items": {"oneOf": [
                {"type": "string", "pattern": _ROW},
                {"type": "array", "items": {"enum": ["S", "T"]}, "minItems": 1},
            ]},
        },
        "durations": _obj({s: _num(f"fraction of the cycle in {s}", **_FRACTION)
                           for s in ir.SUB_STATES},
                          description="duration distribution tau; sums to 1"),
        "modulation": _obj({
            "f": {**_RANGE, "items": {"type": "number", **_POSITIVE},
                  "description": "frequency range, Hz"},
            "A": {**_RANGE, "description": "amplitude range, rad"},
            "h": {**_RANGE, "description": "foot lift range, m"},
        }),
        **{name: _num(key.description, **(_POSITIVE if key.strict else {"minimum": 0}))
           for name, key in GAIT_SCALARS.items()},
        "constants": {"type": "object", "additionalProperties": _EXPR,
                      "propertyNames": _NAME},
        "poses": _POSES,
        "pose_overrides": {"type": "object", "additionalProperties": _POSES,
                           "description": "per leg group or leg: poses that replace the "
                           "gait's"},
        "groups": {"type": "object", "additionalProperties": {"type": "array", "items": _NAME}},
        "reflexes": {"type": "array", "items": {"type": "string"},
                     "description": "reflex spec paths (relative to this file or reflexes/)"},
        "require": _obj({"support": {
            "type": "integer", "minimum": 0,
            "description": "at least this many legs in support in every reachable "
            "configuration, reflexes included (proved by pmfsm compile --check)"}},
            description="invariants the model checker proves"),
    },
    required=("gait", "legs", "matrix"),
)

ACTION = _obj(
    {
        "do": _enum(ir.ACTIONS, "what to do"),
        "legs": {**_NAMES, "description": "self, others, swing, stance, all, a group or legs"},
        "by": _num("amount: m (lift, extend, bend, lower_torso) or rad (swing)"),
    },
    required=("do", "legs"),
)
# a distance is > 0 (the action gives the direction); a swing's angle may be negative
ACTION["if"] = {"properties": {"do": {"not": {"const": "swing"}}}}
ACTION["then"] = {"properties": {"by": _POSITIVE}}
STEP = _obj(
    {
        "number": {"type": "integer", "minimum": 1},
        "actions": {"type": "array", "items": ACTION, "minItems": 1},
        "exit": _enum(ir.STEP_EXITS, "when the step ends"),
        "steps": {"type": "integer", "minimum": 1,
                  "description": "control steps, for exit: steps"},
        "timeout": {"type": "integer", "minimum": 1,
                    "description": "control steps before giving up"},
    },
    required=("actions",),
)
TRIGGER = _obj(
    {
        "event": _enum(ir.EVENTS, "what the leg senses"),
        "state": _enum(ir.SUB_STATES, "the sub-automaton state watched"),
        "when": _enum(ir.WHENS, "relative to the state's targets"),
        "airborne": {"type": "number", "minimum": 0,
                     "description": "s the leg must have been off the ground before a contact counts"},
        "dwell": {"type": "integer", "minimum": 1,
                  "description": "control steps the event must hold before the reflex fires"},
        "within": {"type": "number", "exclusiveMinimum": 0,
                   "description": "rad: tolerance of at/before targets (default: the gait's)"},
    },
    required=("event", "state"),
)
TRIGGER["allOf"] = [  # airborne is for contact events; within for before/at targets
    {"if": {"properties": {"event": {"const": "no_contact"}}, "required": ["event"]},
     "then": {"properties": {"airborne": {"maximum": 0}}}},
    {"if": {"anyOf": [{"not": {"required": ["when"]}}, {"properties": {"when": {"const": "any"}}}]},
     "then": {"not": {"required": ["within"]}}},
]
REFLEX = _obj(
    {
        "reflex": {**_NAME, "description": "the reflex id, e.g. UR"},
        "description": {"type": "string"},
        "code": {"type": "integer", "minimum": 1,
                 "description": "observed reflex state (default: include order)"},
        "trigger": TRIGGER,
        "steps": {"type": "array", "items": STEP, "minItems": 1},
        "resume": _enum(ir.RESUMES, "where the FSM resumes"),
    },
    required=("reflex", "trigger", "steps", "resume"),
)

# mapping name -> (allowed keys, required keys), for pmfsm.dsl.build
KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    name: (tuple(schema["properties"]), tuple(schema.get("required", ())))
    for name, schema in {
        "gait": GAIT, "reflex": REFLEX, "trigger": TRIGGER, "step": STEP, "action": ACTION,
        "durations": GAIT["properties"]["durations"],
        "modulation": GAIT["properties"]["modulation"], "pose": _POSE,
        "require": GAIT["properties"]["require"],
        "poses": _POSES,
    }.items()
}


def json_schema(kind: str = "any") -> dict:
    """The JSON Schema of a YAML gait spec, reflex spec, or either ("any")."""
    top = {"$schema": "https://json-schema.org/draft/2020-12/schema", "$id": SCHEMA_ID}
    if kind == "gait":
        return {**top, "title": "pmfsm gait spec", **GAIT}
    if kind == "reflex":
        return {**top, "title": "pmfsm reflex spec", **REFLEX}
    return {**top, "title": "pmfsm spec (gait or reflex)",
            "oneOf": [{"$ref": "#/$defs/gait"}, {"$ref": "#/$defs/reflex"}],
            "$defs": {"gait": GAIT, "reflex": REFLEX}}


def dumps(kind: str = "any") -> str:
    return json.dumps(json_schema(kind), indent=2)
