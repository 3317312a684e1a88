"""The four agents of the paper: which prior each runs and what each observes.

All agents share 8 observations: the body z-axis in the world frame (3), the
forward velocity (1), the body angular velocity (3) and the target velocity (1). On top,
for a robot with k legs (D for the A1's k = 4 in brackets):

| agent          | prior                          | extra observations               | D        |
|----------------|--------------------------------|----------------------------------|----------|
| `pmtg`         | trajectory generator (PMTG)    | TG phase (cos, sin)         (2)  | 10 (10)  |
| `pmtg-contact` | trajectory generator (PMTG)    | TG phase (2) + foot contacts (k) | 10+k (14)|
| `pmfsm`        | FSM from a gait spec           | the k legs' sub-automaton states | 8+k (12) |
| `pmfsm-reflex` | FSM from a gait + reflex specs | k leg states + reflex state (1)  | 9+k (13) |

Every agent acts with 2k + 3 numbers in [-1, 1] (11 for k = 4): the prior's (f, A, h) and
the feedback for the 2k pitch joints (pmfsm.runtime.ActionMap). Gaits and reflexes are
spec files: any file the DSL compiles plugs in, no Python per gait.
"""
from __future__ import annotations

from dataclasses import dataclass

from pmfsm import assets
from pmfsm.errors import UserError

COMMON_OBS = 8  # z-axis (3), forward velocity (1), angular velocity (3), target velocity (1)
PER_LEG = "legs"  # a feature width of one number per leg (k)


@dataclass(frozen=True)
class AgentSpec:
    name: str
    prior: str  # "tg" (PMTG trajectory generator) or "fsm" (compiled gait FSM)
    # observed features after the 8 common ones, in order: (name, width), a width being a
    # count or PER_LEG; "contacts" comes from the simulator, the others from the prior's
    # PriorOutput.features
    features: tuple[tuple[str, int | str], ...]
    reflexes: bool = False  # compile the reflex specs into the FSM

    def feature_widths(self, num_legs: int) -> tuple[tuple[str, int], ...]:
        """(name, width) of each observed feature for a robot with `num_legs` legs."""
        return tuple((name, num_legs if width == PER_LEG else int(width))
                     for name, width in self.features)

    def obs_dim(self, num_legs: int) -> int:
        """D: the observation's width for a robot with `num_legs` legs."""
        return COMMON_OBS + sum(width for _, width in self.feature_widths(num_legs))


AGENTS: dict[str, AgentSpec] = {
    "pmtg": AgentSpec("pmtg", "tg", (("phase", 2),)),
    "pmtg-contact": AgentSpec("pmtg-contact", "tg", (("phase", 2), ("contacts", PER_LEG))),
    "pmfsm": AgentSpec("pmfsm", "fsm", (("leg_states", PER_LEG),)),
    "pmfsm-reflex": AgentSpec("pmfsm-reflex", "fsm", (("leg_states", PER_LEG), ("reflex", 1)),
                              reflexes=True),
}


def agent_spec(name: str) -> AgentSpec:
    if name not in AGENTS:
        raise UserError(f"unknown agent {name!r}", hint=f"one of: {', '.join(AGENTS)}")
    return AGENTS[name]


def build_prior(agent: AgentSpec, num_envs: int, dt: float, kinematics, device, run,
                robot_legs: tuple[str, ...] | None = None, leg_map: dict | None = None):
    """The agent's prior (FSMExecutor or TrajectoryGenerator) and its ActionMap.

    run: the resolved run (`pmfsm.envs.run_spec.RunSpec`): the FSM agents' gait compiled
    with every reflex it runs, or the PMTG agents' TG spec, from the run's texts.
    robot_legs: the robot (a RobotSpec: its legs, and located binding errors) or its leg
    names in its joint order (default the stock robot's);
    the spec's legs are bound to them by name, or by `leg_map` (spec leg -> robot leg,
    the task's `leg_map:`), never by column position.
    """
    from pmfsm import runtime

    where = (run.gait_label(), run.gait.text)  # the spec as binding errors show it
    if agent.prior == "fsm":
        compiled = _bound(run.compiled(), where, robot_legs, leg_map)
        prior = runtime.FSMExecutor(compiled, num_envs, dt, kinematics, device=device)
        modulation, scale = compiled.modulation, compiled.feedback_scale
    else:
        spec = _bound_tg(run.tg_spec(), where, robot_legs, leg_map)
        prior = runtime.TrajectoryGenerator(spec, num_envs, dt, kinematics, device=device)
        modulation, scale = spec.modulation, spec.feedback_scale
    action_map = runtime.ActionMap(modulation, scale, kinematics)
    return prior, action_map


def _robot_legs(robot_legs) -> tuple[str, ...]:
    if robot_legs is None:  # the stock robot's
        from pmfsm.envs.robot_spec import load_robot

        return load_robot(assets.DEFAULT_ROBOT).leg_names
    return tuple(getattr(robot_legs, "leg_names", robot_legs))


def _binding_error(where, exc: ValueError, spec_legs, robot_legs) -> UserError:
    """Located in the spec's and the robot file's `legs` when the robot is a RobotSpec.
    where: (the spec as messages name it, its text)."""
    path, text = where
    if hasattr(robot_legs, "leg_names"):
        from pmfsm.envs.binding import binding_error

        return binding_error(path, spec_legs, robot_legs, str(exc), spec_text=text)
    from pmfsm.envs.binding import BINDING_HINT

    return UserError(f"{path}: {exc}", hint=BINDING_HINT)


def _bound(compiled, where, robot_legs, leg_map):
    """The compiled gait with its legs bound to the robot's by name (CompiledFSM.bound_to)."""
    try:
        return compiled.bound_to(_robot_legs(robot_legs), leg_map)
    except ValueError as exc:
        raise _binding_error(where, exc, compiled.legs, robot_legs) from None


def _bound_tg(spec, where, robot_legs, leg_map):
    """A TG spec with legs (and per-leg offsets) renamed and ordered as the robot's."""
    from pmfsm.dsl.compiled import bind_legs

    legs = _robot_legs(robot_legs)
    try:
        to = bind_legs(spec.legs, legs, leg_map)
    except ValueError as exc:
        raise _binding_error(where, exc, spec.legs, robot_legs) from None
    offsets = spec.offsets
    if isinstance(offsets, dict):
        offsets = {to[leg]: value for leg, value in offsets.items()}
    return spec.model_copy(update={"legs": legs, "offsets": offsets})
