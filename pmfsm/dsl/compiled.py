"""The compiler's output: a `CompiledFSM`, plain data that the runtime executes.

This module is the contract between `pmfsm.dsl` (which builds it) and `pmfsm.runtime`
(which runs it). It imports neither torch nor lark; it round-trips through JSON
(`to_dict` / `from_dict`, `to_json` / `from_json`); `from_dict` checks the data's
integrity once (pmfsm.dsl.decode: version, types, consistency, well-formed poses), so the
runtime trusts what it is given; a table compiled from a validated spec is trusted as built.

Conventions
-----------
* Legs are named; `legs` fixes their order, and every per-leg array downstream
  ([N, legs, ...] tensors) follows it.
* Each leg has three sub-automaton states: ``extension`` (s1), ``retraction`` (s2),
  ``support`` (s3); `SUB_STATES` gives their integer codes 0, 1, 2.
* A target pose is (hip, knee) in rad, or (hip, lift) where ``lift`` is the foot's height
  in m above its nominal standing height, solved for the knee through the leg's
  kinematics with the hip fixed. Abduction is not part of a pose: it is held nominal.
* Expressions are small ASTs as nested lists, with every named constant already folded in,
  so the runtime needs no parser. Variables are the modulation parameters ``f`` (Hz),
  ``A`` (rad) and ``h`` (m), and the body inputs ``roll`` and ``pitch`` (rad, the trunk's
  ZYX Euler angles: roll > 0 left side up, pitch > 0 nose down; `vocab.BODY_VARIABLES`).
  The per-leg constants ``side`` and ``fore`` are folded in per leg, never left::

      ["num", 0.9]            a number
      ["var", "A"]            one of f, A, h, roll, pitch
      ["neg", x]              -x
      ["add"|"sub"|"mul"|"div"|"pow", x, y]
      ["call", "min"|"max"|"abs"|"clip"|"sin"|"cos"|"sqrt", [x, ...]]
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, replace
from typing import Any

from pmfsm.dsl.vocab import (  # noqa: F401  (SUB_STATE_CODE, VARIABLES: re-exported)
    BODY_VARIABLES, SUB_STATE_CODE, SUB_STATES, VARIABLES, ActionKind, ExitCondition, Resume, SelectorKind,
    StepExit, SubState, TriggerEvent, TriggerWhen)

Expr = list  # nested-list AST, see the module docstring
FORMAT_VERSION = 1


@dataclass(frozen=True)
class Range:
    """A closed interval [min, max] that a modulation parameter is mapped into."""

    min: float
    max: float


@dataclass(frozen=True)
class Pose:
    """Target of one leg in one sub-automaton state. Exactly one of knee / lift is set."""

    hip: Expr
    knee: Expr | None = None
    lift: Expr | None = None


@dataclass(frozen=True)
class State:
    """One FSM state: row `row` of the gait matrix in its extension or retraction half."""

    name: str  # "<row>.extension" or "<row>.retraction"
    row: int
    phases: dict[str, SubState]  # leg -> sub-automaton state of that leg
    exit: ExitCondition  # extension: targets_reached; retraction: swing_contact
    next: str
    swing_legs: tuple[str, ...]  # legs whose phase is extension or retraction


@dataclass(frozen=True)
class Selector:
    """Which legs a reflex action applies to.

    kind: "self" (the leg that fired the trigger), "others" (every other leg),
    "swing" / "stance" (legs currently in transfer / support, other than self),
    "all", or "legs" (a fixed list, groups already resolved at compile time).
    """

    kind: SelectorKind
    legs: tuple[str, ...] = ()


@dataclass(frozen=True)
class Action:
    """One action of a reflex step, applied to the selected legs' targets.

    kind:
      "lift"    add `amount` m to the foot lift (foot higher; knee re-solved)
      "extend"  lower the foot by `amount` m (leg longer; reach a lower step)
      "bend"    raise the foot by `amount` m on a support leg (lowers that side of the body)
      "lower_torso"  bend every selected support leg by `amount` m
      "swing"   add `amount` rad to the hip target (negative = forward)
      "retract" move the leg's target to its retraction (s2) pose
      "hold"    freeze the leg at its current target
    """

    kind: ActionKind
    selector: Selector
    amount: float = 0.0


@dataclass(frozen=True)
class ReflexStep:
    actions: tuple[Action, ...]
    # "targets_reached": every leg the step moves is within the tolerance of its target;
    # "contact": the trigger leg touches down; "steps": after `steps` control steps.
    exit: StepExit
    # exit "steps": the step's length; otherwise its timeout in control steps, where 0 means
    # the frozen FSM state's own ideal duration (T·d_state steps)
    steps: int = 0


@dataclass(frozen=True)
class Trigger:
    """When a reflex fires, per leg.

    event "contact" + state "extension" + when "before_targets": the leg touches
    something while extending, before its s1 targets are reached (upstairs).
    event "no_contact" + state "retraction" + when "at_targets": the leg reached its s2
    targets and still has no contact (downstairs).
    """

    event: TriggerEvent
    state: SubState
    when: TriggerWhen
    # guards (spec data, docs/runtime.md): a contact counts only after the leg was off the
    # ground for `airborne` s; the event must hold `dwell` consecutive control steps;
    # "targets" are judged within `within` rad of the commanded target (0: the gait's δ)
    airborne: float = 0.0
    dwell: int = 1
    within: float = 0.0


@dataclass(frozen=True)
class Reflex:
    id: str
    code: int  # 1-based; 0 means "no reflex active" in the observed reflex state
    trigger: Trigger
    steps: tuple[ReflexStep, ...]
    # "retry": re-enter the FSM state the trigger happened in; "next": go to its successor;
    # "continue": resume that state where it was.
    resume: Resume


@dataclass(frozen=True)
class CompiledFSM:
    gait: str
    legs: tuple[str, ...]
    start: str
    states: tuple[State, ...]
    durations: dict[SubState, float]  # tau: fractions of the cycle, sum to 1
    modulation: dict[str, Range]  # "f" (Hz), "A" (rad), "h" (m) -> range
    feedback_scale: float  # rad; u_fb = feedback_scale * raw action in [-1, 1]
    poses: dict[str, dict[SubState, Pose]]  # leg -> sub-state -> target pose
    tolerance: float  # delta, rad: "targets reached" when every joint is within it
    timeout: float  # a state times out after timeout * (its ideal steps)
    groups: dict[str, tuple[str, ...]] = field(default_factory=dict)
    reflexes: tuple[Reflex, ...] = ()
    source: str = ""  # the spec file it came from, for messages
    version: int = FORMAT_VERSION

    # ---- lookups -------------------------------------------------------------------
    def state_index(self, name: str) -> int:
        for i, state in enumerate(self.states):
            if state.name == name:
                return i
        raise KeyError(name)

    # ---- serialization -------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        data["legs"] = list(self.legs)
        return json.loads(json.dumps(data))  # tuples -> lists, deterministic types

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(self.to_dict(), indent=indent, sort_keys=False)

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "") -> "CompiledFSM":
        """Decode and validate (pmfsm.dsl.decode): a `CompiledFSMError` (a UserError)
        names every bad field or inconsistency."""
        from pmfsm.dsl.decode import decode

        return decode(data, cls, FORMAT_VERSION, source)

    @classmethod
    def from_json(cls, text: str, source: str = "") -> "CompiledFSM":
        """`from_dict` of JSON text; a text that is no JSON (truncated, hand-edited) is a
        `CompiledFSMError` naming where it stops being JSON. `source`: the file, for it."""
        try:
            data = json.loads(text)
        except ValueError as err:  # json.JSONDecodeError, or a byte that is no text
            from pmfsm.dsl.decode import CompiledFSMError

            where = f"line {err.lineno}, column {err.colno}" if hasattr(err, "lineno") else "its text"
            raise CompiledFSMError(f"{source or 'compiled FSM'}: not JSON at {where} "
                                   f"({getattr(err, 'msg', err)}); truncated or edited?",
                                   hint="recompile it with `pmfsm compile`") from None
        return cls.from_dict(data, source)

    # ---- binding to a robot ----------------------------------------------------------
    def bound_to(self, robot_legs: tuple[str, ...],
                 leg_map: dict[str, str] | None = None) -> "CompiledFSM":
        """The same FSM with each gait leg renamed to the robot leg it drives (by name, or
        by `leg_map` gait leg -> robot leg) and `legs` in the robot's order, so that every
        per-leg tensor of the runtime lines up with the robot's joints. Raises ValueError
        when the legs do not correspond."""
        to = bind_legs(self.legs, robot_legs, leg_map)
        if tuple(robot_legs) == self.legs and all(k == v for k, v in to.items()):
            return self
        names = lambda legs: tuple(to[leg] for leg in legs)  # noqa: E731
        states = tuple(replace(s, phases={to[leg]: sub for leg, sub in s.phases.items()},
                               swing_legs=names(s.swing_legs)) for s in self.states)
        reflexes = tuple(replace(r, steps=tuple(replace(step, actions=tuple(
            replace(a, selector=replace(a.selector, legs=names(a.selector.legs)))
            for a in step.actions)) for step in r.steps)) for r in self.reflexes)
        return replace(self, legs=tuple(robot_legs), states=states, reflexes=reflexes,
                       poses={to[leg]: by_sub for leg, by_sub in self.poses.items()},
                       groups={g: names(legs) for g, legs in self.groups.items()})


def bind_legs(spec_legs, robot_legs, leg_map: dict[str, str] | None = None) -> dict[str, str]:
    """spec leg -> robot leg: through `leg_map` when the spec's legs are its keys, else by
    name; ValueError if they do not correspond."""
    spec_legs, robot_legs = tuple(spec_legs), tuple(robot_legs)
    robot = " ".join(robot_legs)
    if leg_map and set(leg_map) == set(spec_legs):
        if sorted(leg_map.values()) != sorted(robot_legs):
            raise ValueError(f"leg_map must map onto the robot's legs {robot}, each once; it "
                             f"maps onto {' '.join(leg_map.values())}")
        return dict(leg_map)
    if set(spec_legs) != set(robot_legs):
        keys = f" nor the leg_map's {' '.join(leg_map)}" if leg_map else ""
        raise ValueError(f"the gait's legs {' '.join(spec_legs)} are not the robot's legs "
                         f"{robot}{keys}")
    return {leg: leg for leg in spec_legs}
