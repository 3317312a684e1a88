"""The DSL -> runtime boundary: a compiled FSM's JSON data decoded into a `CompiledFSM`,
validated once, so the runtime can trust what it runs.

Below pmfsm.dsl.compiled, which calls it (`CompiledFSM.from_dict` passes the class and
its format version: no import cycle). Two layers: the types (pydantic's `TypeAdapter`
over the dataclasses of pmfsm.dsl.compiled: every `Literal` field, missing fields, wrong
types), then the consistency of the FSM (`consistency_problems`: states referenced and defined, a phase and
a pose per leg, every pose a well-formed expression (`expression_problem`: known nodes,
variables and functions, finite numbers), modulation ranges with min <= max, positive
durations, tolerance and timeout, reflexes with steps). That is the integrity check of a
table read from disk, not a validation of the spec it came from: the runtime trusts a
`CompiledFSM` (one compiled from a validated spec, or one that passed here). The adapter
is built on first use (it costs ~100 ms), so `pmfsm compile --check` never pays for it.
"""
from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

from pmfsm.dsl.operators import BINARY, FUNCTIONS
from pmfsm.dsl.vocab import BODY_VARIABLES, SUB_STATES, VARIABLES
from pmfsm.errors import UserError

MAX_LISTED = 5  # problems listed in one message


class CompiledFSMError(UserError):
    """A compiled FSM (JSON data) that is not one pmfsm can run."""


@lru_cache(maxsize=1)
def _adapter(cls: type):
    from pydantic import TypeAdapter

    return TypeAdapter(cls)


def _where(loc) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(top level)"


def decode(data: Any, cls: type, version: int, source: str = ""):
    """A `cls` (CompiledFSM: this module is below pmfsm.dsl.compiled, which passes it and
    its format `version`) from JSON data; CompiledFSMError naming each bad field."""
    from pydantic import ValidationError


    name = source or (data.get("source") or data.get("gait") if isinstance(data, dict) else "")
    name = name if isinstance(name, str) and name else "compiled FSM"
    if not isinstance(data, dict):
        raise CompiledFSMError(f"{name}: a compiled FSM is a JSON object, not {type(data).__name__}")
    if data.get("version", version) != version:
        raise CompiledFSMError(f"{name}: compiled FSM format version {data.get('version')!r:.20} "
                               f"is not {version}", hint="recompile it with `pmfsm compile`")
    try:
        fsm = _adapter(cls).validate_python(data)
    except ValidationError as exc:
        errors = exc.errors(include_url=False)
        lines = [f"  {_where(e['loc'])}: {e['msg']}" for e in errors[:MAX_LISTED]]
        more = f"\n  ... and {len(errors) - MAX_LISTED} more" if len(errors) > MAX_LISTED else ""
        raise CompiledFSMError(f"{name}: not a valid compiled FSM ({len(errors)} problem(s)):\n"
                               + "\n".join(lines) + more,
                               hint="recompile it with `pmfsm compile`") from None
    check_consistent(fsm)
    return fsm


def consistency_problems(fsm) -> list[str]:
    """What makes a well-typed CompiledFSM unrunnable (empty if nothing)."""
    problems = []
    if fsm.tolerance <= 0 or fsm.timeout <= 0:
        problems.append("tolerance and timeout must be positive")
    if not fsm.states:
        problems.append("the gait has no states")
    names = [s.name for s in fsm.states]
    for name in [fsm.start] + [s.next for s in fsm.states]:
        if name not in names:
            problems.append(f"state {name!r} is referenced but not defined")
    for state in fsm.states:
        missing = set(fsm.legs) - set(state.phases)
        if missing:
            problems.append(f"state {state.name} gives no phase for {sorted(missing)}")
    for sub in SUB_STATES:
        if fsm.durations.get(sub, 0) <= 0:
            problems.append(f"the duration of {sub} must be positive")
    for leg in fsm.legs:
        for sub in SUB_STATES:
            pose = fsm.poses.get(leg, {}).get(sub)
            if pose is None:
                problems.append(f"leg {leg} has no {sub} pose")
            elif (pose.knee is None) == (pose.lift is None):
                problems.append(f"the {sub} pose of leg {leg} must set exactly one of knee and lift")
            else:
                problems += [f"the {sub} {name} of leg {leg}: {why}" for name in ("hip", "knee", "lift")
                             if getattr(pose, name) is not None
                             and (why := expression_problem(getattr(pose, name)))]
    for name, rng in fsm.modulation.items():
        if not (math.isfinite(rng.min) and math.isfinite(rng.max) and rng.min <= rng.max):
            problems.append(f"the modulation range of {name} is [{rng.min:g}, {rng.max:g}]")
    if len(set(fsm.legs)) != len(fsm.legs):
        problems.append(f"a leg is listed twice in {' '.join(fsm.legs)}")
    problems += [f"reflex {r.id!r} has no steps" for r in fsm.reflexes if not r.steps]
    return problems


def expression_problem(ast: Any) -> str | None:
    """Why `ast` is not a folded expression the runtime can evaluate, or None. Iterative:
    a hand-made table may nest deeper than the stack."""
    todo = [ast]
    while todo:
        node = todo.pop()
        if not (isinstance(node, list) and node and isinstance(node[0], str)):
            return f"{node!r:.40} is no expression node"
        op, args = node[0], node[1:]
        if op == "num":
            if not (len(args) == 1 and isinstance(args[0], (int, float))
                    and not isinstance(args[0], bool) and math.isfinite(args[0])):
                return f"{node!r:.40}: a num node holds one finite number"
        elif op == "var":
            if len(args) != 1 or args[0] not in (*VARIABLES, *BODY_VARIABLES):
                return f"{node!r:.40}: variables are {', '.join((*VARIABLES, *BODY_VARIABLES))}"
        elif op in ("neg", *BINARY):
            if len(args) != (1 if op == "neg" else 2):
                return f"{node!r:.40}: {op} takes {1 if op == 'neg' else 2} operand(s)"
            todo += args
        elif op == "call":
            fn = FUNCTIONS.get(args[0]) if len(args) == 2 and isinstance(args[0], str) else None
            if fn is None or not isinstance(args[1], list) or len(args[1]) < fn.min_args or (
                    fn.max_args is not None and len(args[1]) > fn.max_args):
                return f"{node!r:.40}: not a call of {', '.join(FUNCTIONS)} with its arguments"
            todo += args[1]
        else:
            return f"{node!r:.40}: unknown node {op!r:.20}"
    return None


def check_consistent(fsm) -> None:
    """CompiledFSMError listing what makes `fsm` (a CompiledFSM) unrunnable, if anything."""
    problems = consistency_problems(fsm)
    if problems:
        where = fsm.source or fsm.gait
        raise CompiledFSMError(f"{where}: {problems[0]}" + "".join(
            f"\n{where}: {p}" for p in problems[1:MAX_LISTED]))
