"""pmfsm.runtime: batched torch executors of the priors the policy modulates.

* `FSMExecutor` runs a `pmfsm.dsl.compiled.CompiledFSM` (gait + reflexes) for N robots;
* `TrajectoryGenerator` is the PMTG baseline's TG, from a spec in `gaits/tg/*.yaml`;
* `ActionMap` turns the policy's 2L + 3 raw outputs (11 for four legs) into ρ = (f, A, h) and joint feedback;
* `LegKinematics` carries the robot's leg lengths, nominal pose and joint limits.

Both priors implement `pmfsm.runtime.prior.Prior`, the one interface the env calls:
`reset(mask)`, `step(rho, contacts, joint_pos, feedback) -> PriorOutput`, `observe()`,
`initial_features()`, `telemetry() -> PriorTelemetry`, `legs`, `reflex_ids`. This package imports torch; `pmfsm` and `pmfsm.dsl` do not import it.
See docs/runtime.md.
"""
from __future__ import annotations

from pmfsm.runtime.action import ActionMap
from pmfsm.runtime.executor import FSMExecutor
from pmfsm.runtime.kinematics import LegKinematics
from pmfsm.runtime.output import PriorOutput
from pmfsm.runtime.prior import Prior, PriorTelemetry
from pmfsm.runtime.tg import TGSpec, TrajectoryGenerator, load_tg_spec, offsets_from_gait

__all__ = [
    "ActionMap",
    "FSMExecutor",
    "LegKinematics",
    "Prior",
    "PriorOutput",
    "PriorTelemetry",
    "TGSpec",
    "TrajectoryGenerator",
    "load_tg_spec",
    "offsets_from_gait",
]
