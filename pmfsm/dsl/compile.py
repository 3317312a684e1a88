"""Validated IR -> `CompiledFSM`, the table the runtime executes (see compiled.py).

Each gait row i becomes two FSM states (docs/spec-language.md, "Expansion"): `i.extension` (the row's
T legs in s1, the others in s3), exiting when every swing leg reaches its targets, and
`i.retraction` (T legs in s2), exiting when every swing leg touches down; rows are cyclic
and the start state is `0.extension`. Reflexes become `Reflex` records with their leg
selectors resolved (groups -> leg lists). Call only on specs that passed validation: the
constants, groups and poses come from what validation resolved (`resolve.Resolved`,
`loader.Checked.resolved`), so nothing is checked or folded a second time.
"""
from __future__ import annotations

from pmfsm.dsl import compiled as c
from pmfsm.dsl import ir
from pmfsm.dsl.resolve import Resolved
from pmfsm.dsl.schema import GAIT_SCALARS
from pmfsm.dsl.validate import assign_codes


def states(spec: ir.GaitSpec) -> tuple[c.State, ...]:
    legs = [leg.value for leg in spec.legs]
    n = len(spec.matrix)
    out = []
    for i, row in enumerate(spec.matrix):
        swing = tuple(leg for leg, cell in zip(legs, row.cells) if cell.symbol == "T")
        for half, nxt, exit_ in (
            ("extension", f"{i}.retraction", "targets_reached"),
            ("retraction", f"{(i + 1) % n}.extension", "swing_contact"),
        ):
            phases = {leg: (half if leg in swing else "support") for leg in legs}
            out.append(c.State(name=f"{i}.{half}", row=i, phases=phases, exit=exit_,
                               next=nxt, swing_legs=swing))
    return tuple(out)


def selector(names: list[str], known: dict[str, tuple[str, ...]], legs: list[str]) -> c.Selector:
    if len(names) == 1 and names[0] in ir.SELECTOR_WORDS:
        return c.Selector(kind=names[0])  # type: ignore[arg-type]
    chosen: list[str] = []
    for name in names:
        for leg in known.get(name, (name,)):
            if leg not in chosen:
                chosen.append(leg)
    return c.Selector(kind="legs", legs=tuple(leg for leg in legs if leg in chosen))


def reflex(spec: ir.ReflexSpec, code: int, known: dict[str, tuple[str, ...]],
           legs: list[str]) -> c.Reflex:
    steps = []
    for step in spec.steps:
        actions = tuple(
            c.Action(kind=a.do, selector=selector([n.value for n in a.legs], known, legs),
                     amount=float(a.by or 0.0))  # type: ignore[arg-type]
            for a in step.actions
        )
        # 0: no declared timeout; the runtime bounds the step by the frozen state's ideal duration
        count = step.steps if step.exit == "steps" else (step.timeout or 0)
        steps.append(c.ReflexStep(actions=actions, exit=step.exit, steps=int(count or 0)))  # type: ignore[arg-type]
    return c.Reflex(
        id=spec.reflex,
        code=code,
        trigger=c.Trigger(event=spec.trigger.event, state=spec.trigger.state,  # type: ignore[arg-type]
                          when=spec.trigger.when, airborne=float(spec.trigger.airborne),  # type: ignore[arg-type]
                          dwell=int(spec.trigger.dwell),
                          within=float(spec.trigger.within or 0.0)),
        steps=tuple(steps),
        resume=spec.resume,  # type: ignore[arg-type]
    )


def compile_gait(spec: ir.GaitSpec, reflexes: list[ir.ReflexSpec] = (),
                 resolved: Resolved | None = None) -> c.CompiledFSM:
    """The table of a validated gait. `resolved`: what its validation resolved (the
    loader's `Checked.resolved`); None, for an IR that did not come through the loader,
    validates it here first."""
    if resolved is None:
        from pmfsm.dsl.validate import validate_gait

        resolved = validate_gait(spec, spec.source)[0]
    legs = [leg.value for leg in spec.legs]
    known = resolved.groups
    poses = {
        leg: {state: c.Pose(**fields) for state, fields in by_state.items()}
        for leg, by_state in resolved.poses.items()
    }
    table = states(spec)
    codes = assign_codes(list(reflexes))
    return c.CompiledFSM(
        gait=spec.gait,
        legs=tuple(legs),
        start=table[0].name,
        states=table,
        durations={s: getattr(spec.durations, s) for s in ir.SUB_STATES},  # type: ignore[misc]
        modulation={k: c.Range(getattr(spec.modulation, k).min, getattr(spec.modulation, k).max)
                    for k in ir.VARIABLES},
        poses=poses,  # type: ignore[arg-type]
        **{name: getattr(spec, name) for name in GAIT_SCALARS},  # feedback_scale, ...
        groups=dict(known),
        reflexes=tuple(reflex(r, code, known, legs) for r, code in zip(reflexes, codes)),
        source=spec.source,
    )
