"""Tasks as data: the typed schema of `envs/*.yaml` and its loader.

A task declares everything an episode needs: the robot model, the control rate, the
terrain (flat or a random stairs course), the target velocity profile, pushes, the reward
weights, the fall condition and the domain randomization. Code is generic: a new task is a
new YAML file. Unknown keys are rejected (pydantic `extra="forbid"`) and every error names
file:line:col with the offending line and a caret, like the spec language.

No torch and no mujoco here: `load_task` can run in `pmfsm compile --check`-style tools.
Units: s, Hz, m, m/s, N.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Literal

from pydantic import Field, ValidationInfo, field_validator, model_validator

from pmfsm import assets
from pmfsm.dsl.limits import (MAX_EPISODE_SECONDS, MAX_PUSHES, MAX_STAIR_STEPS, MIN_PHYSICS_DT,
                              MIN_V_MAX)
from pmfsm.errors import UserError
from pmfsm.assets import STOCK_TASKS  # noqa: F401  (re-exported: pmfsm.envs.STOCK_TASKS)
from pmfsm.envs.robot_spec import FallSpec, robot_file
from pmfsm.typed_yaml import Interval, Strict, TypedYAMLError, load_model, parse_model


class StairsSpec(Strict):
    """The stairs course along +x: flat run-up, random steps, flat to the end (m). The one
    description of a course: the simulator builds it (`pmfsm.envs.terrain`) and the
    benchmarks time the `str` task's."""

    flat_before: float = Field(3.0, gt=0)  # run-up on the floor before the first step
    zone_length: float = Field(8.0, gt=0)  # the steps fill at most this length
    max_rise: float = Field(0.05, ge=0, le=0.2)  # |height difference| of neighbouring steps
    min_tread: float = Field(0.3, gt=0)  # step length along x
    max_tread: float = Field(1.0, gt=0)
    flat_after: float = Field(4.0, gt=0)  # at least this much flat after the zone
    # across y: every step spans the full terrain width; left out, the robot's size sets
    # it (robot_spec.STAIRS_WIDTH_PER_LEG_LENGTH leg lengths: 4 m for the A1)
    width: float | None = Field(None, gt=0)

    @model_validator(mode="after")
    def _treads(self) -> "StairsSpec":
        if self.min_tread > self.max_tread:
            raise ValueError("min_tread must not exceed max_tread")
        steps = self.zone_length / self.min_tread  # each step is one box geom
        if steps > MAX_STAIR_STEPS:
            raise ValueError(f"min_tread {self.min_tread:g} m fills zone_length "
                             f"{self.zone_length:g} m with up to {steps:.3g} steps; at most "
                             f"{MAX_STAIR_STEPS} (one box each): raise min_tread")
        return self

    @property
    def length(self) -> float:
        """m: from the start (x = 0) to the end of the final flat."""
        return self.flat_before + self.zone_length + self.flat_after


class PhysicsSpec(Strict):
    """The model's physics settings this task replaces; each one left out is the model's
    own (pmfsm.envs.physics: printed at start, recorded in run.json and eval JSONs)."""

    impratio: float | None = Field(None, ge=1, le=1000)  # frictional-to-normal impedance
    cone: Literal["pyramidal", "elliptic"] | None = None  # friction cone
    solver: Literal["PGS", "CG", "Newton"] | None = None
    iterations: int | None = Field(None, ge=1, le=1000)  # solver iterations per step


class TerrainSpec(Strict):
    kind: Literal["flat", "stairs"] = "flat"
    # sliding friction of every geom (the ground's and the robot's); left out: the model's
    friction: float | None = Field(None, gt=0)
    leg_collisions: bool = False  # thighs and calves collide with the terrain (stairs tests)
    stairs: StairsSpec | None = None

    @model_validator(mode="after")
    def _stairs_given(self) -> "TerrainSpec":
        if self.kind == "stairs" and self.stairs is None:
            raise ValueError("terrain kind 'stairs' needs a 'stairs:' block")
        if self.kind == "flat" and self.stairs is not None:
            raise ValueError("a 'stairs:' block needs terrain kind 'stairs'")
        return self


class DistanceFeedback(Strict):
    """The command carries the distance error (off unless a task sets it; the paper's robot
    is told the profile alone): v_cmd = clip(v_T + gain * (x_T - D), floor, v_max + headroom),
    with x_T the distance the profile has integrated to so far and D the distance walked
    (m). The robot observes v_cmd and the speed term rewards tracking it; the metrics still
    score D and E_v against the profile itself."""

    gain: float = Field(gt=0, le=10)  # 1/s: a 1 m deficit asks for `gain` m/s more
    headroom: float = Field(0.2, ge=0, le=10)  # m/s: how far above v_max the command may go
    # m/s: the lowest command. At 0 a robot past its target is asked to stand; below 0 to
    # step back, so creeping on past it costs the speed term more
    floor: float = Field(0.0, ge=-10, le=0)


class VelocitySpec(Strict):
    """Target forward velocity: ramp 0 -> v_max, hold, ramp v_max -> 0, then 0 (m/s, s)."""

    v_max: Interval  # m/s, drawn per episode
    ramp_up: Interval  # s
    hold: Interval  # s
    ramp_down: Interval  # s
    distance_feedback: DistanceFeedback | None = None  # None: the command is the profile
    # m/s: where the command the robot observed is at or below this, the prior's amplitude A
    # is held at the low end of its range whatever the policy asks (an FSM steps in place, a
    # TG at A = 0 stands): the stand mode of a walking controller, the same for every agent
    # and prior. None: the policy alone sets A (the paper's).
    stand_below: float | None = Field(None, ge=-10, le=10)
    # what the stand mode holds: "amplitude" (A at its range's low end) and/or "feedback"
    # (the policy's joint feedback at 0, so a standing robot cannot walk on residuals alone)
    stand_holds: tuple[Literal["amplitude", "feedback"], ...] = ("amplitude",)

    @field_validator("stand_holds")
    @classmethod
    def _each_once(cls, holds: tuple[str, ...], info: ValidationInfo) -> tuple[str, ...]:
        if not holds or len(set(holds)) != len(holds):
            raise ValueError("must name amplitude and/or feedback, each once")
        if info.data.get("stand_below", 0.0) is None:  # given only; absent: stand_below is bad
            raise ValueError("needs stand_below (the speed at which the robot stands)")
        return holds

    @model_validator(mode="after")
    def _positive(self) -> "VelocitySpec":
        if self.v_max.min <= 0:
            raise ValueError("v_max must be positive (the reward divides by it)")
        if self.v_max.min < MIN_V_MAX:
            raise ValueError(f"v_max must be at least {MIN_V_MAX:g} m/s (the reward divides "
                             f"by v_max², {self.v_max.min:g} would make it overflow)")
        for name in ("ramp_up", "hold", "ramp_down"):
            if getattr(self, name).min < 0:
                raise ValueError(f"{name} must be non-negative")
        return self


class PushSpec(Strict):
    """Random pushes on the trunk: count per episode, start times, durations, forces.

    Horizontal force: a uniform direction and magnitude in [0, f_xy_max]; vertical force
    uniform in [-f_z_max, f_z_max] (down and up). Pushes may overlap; their forces add.
    """

    count: tuple[int, int] = (0, 0)  # inclusive range of pushes per episode
    window: Interval = Interval(min=2.0, max=23.0)  # s: when a push may start
    duration: Interval = Interval(min=0.1, max=0.5)  # s
    f_xy_max: float = Field(0.0, ge=0)  # N
    f_z_max: float = Field(0.0, ge=0)  # N
    # magnitude floors (N): |F_xy| is uniform in [f_xy_min, f_xy_max] and |F_z| in
    # [f_z_min, f_z_max] with a random sign; min = max gives pushes of one exact size
    f_xy_min: float = Field(0.0, ge=0)
    f_z_min: float = Field(0.0, ge=0)

    @model_validator(mode="after")
    def _count(self) -> "PushSpec":
        lo, hi = self.count
        if not 0 <= lo <= hi:
            raise ValueError("count must be [min, max] with 0 <= min <= max")
        if hi > MAX_PUSHES:
            raise ValueError(f"count: at most {MAX_PUSHES} pushes per episode, not {hi}")
        if self.window.min < 0 or self.duration.min <= 0:
            raise ValueError("push window must be >= 0 s and durations > 0 s")
        return self

    @field_validator("f_xy_min", "f_z_min")
    @classmethod
    def _floor_below_max(cls, value: float, info: ValidationInfo) -> float:
        top = info.field_name.replace("_min", "_max")  # declared above, so validated first
        if top in info.data and value > info.data[top]:
            raise ValueError(f"{info.field_name} {value:g} N exceeds {top} {info.data[top]:g} N")
        return value


class DistanceTerm(Strict):
    """A reward term for being where the profile is: weight * exp(-(x_T - D)^2 / (2 sigma^2))
    per step, with x_T the distance the profile has integrated to so far and D the distance
    walked (m). Unlike the speed term it charges an error that has built up: a robot that
    creeps on after the profile stops loses more of it with every step."""

    weight: float = Field(gt=0, le=10)  # per step, in the speed term's units (its height is v_max)
    sigma: float = Field(gt=0, le=100)  # m: the error at which the term is down to 61 %


class RewardSpec(Strict):
    """r = v_max*exp(-(v_R - v_T)^2 / (2 sigma^2)) [+ distance] - c_tau*||tau||^2
    - fall_penalty*[fell], sigma = speed_sigma, or v_max (the paper's PMTG term) where it is
    left out; the distance term only where the task has one."""

    c_tau: float = Field(ge=0)  # per (N*m)^2
    fall_penalty: float = Field(0.5, ge=0)
    # m/s: the speed term's width. v_max = 0.6 makes a 0.09 m/s error cost about 1 % of it;
    # a narrower one rewards holding the target speed (and so the target distance) closely.
    speed_sigma: float | None = Field(None, gt=0, le=10)
    distance: DistanceTerm | None = None  # None: the paper's reward, no distance term

    def term_names(self) -> tuple[str, ...]:
        """The reward's named terms for this task, in the order they are added."""
        from pmfsm.envs.rewards import REWARD_TERMS  # here: pmfsm.envs.rewards imports torch

        return tuple(n for n in REWARD_TERMS if n != "distance" or self.distance is not None)


class FallOverride(Strict):
    """The fall test's figures for this task; each one left out is the robot file's
    (`fall:` there; pmfsm.envs.robot_spec.FallSpec)."""

    min_height: float | None = Field(None, gt=0)  # m, trunk origin above the terrain
    max_tilt_deg: float | None = Field(None, gt=0, le=180)  # angle between body z and world z

    def over(self, defaults: FallSpec) -> FallSpec:
        """The robot's fall test with this task's figures in place of its own."""
        given = {k: v for k, v in self.model_dump().items() if v is not None}
        return defaults.model_copy(update=given)


class MetricSpec(Strict):
    """How `pmfsm eval` scores an episode of this task (docs/training.md, "Metrics")."""

    # the headline: "distance" = D capped at the target profile's integral (m, higher is
    # better); "velocity_error" = E_v on the stride-averaged velocity (m/s, lower is better)
    kind: Literal["distance", "velocity_error"] = "distance"
    success_margin: float = Field(0.5, gt=0)  # m: reached_end = alive and |D - target| <= it
    stride_seconds: float = Field(0.5, gt=0)  # s: moving-average window of the stride E_v


class RandomizationSpec(Strict):
    drop_probability: float = Field(0.0, ge=0, lt=1)  # per control step: hold last target
    com_offset_max: float = Field(0.0, ge=0, le=0.05)  # m, per axis, trunk CoM shift


class _Info:
    """What a field validator reads of `ValidationInfo` (`data`), for calling it by hand."""

    def __init__(self, data: dict):
        self.data = data


class TaskSpec(Strict):
    name: str
    description: str = ""
    # the robot file: a stock name (`a1`) or a path relative to the task file; a relative
    # path not beside the task falls back to the stock folder (robot_path). An MJCF path
    # (`robots/a1.xml`) stands for the robot file beside it. `--robot` overrides it.
    robot: str = assets.DEFAULT_ROBOT
    # gait/TG leg -> robot leg, for specs whose legs are not named after the robot's
    leg_map: dict[str, str] | None = None
    control_hz: Literal[20, 40] = 40
    physics_dt: float = Field(0.005, ge=MIN_PHYSICS_DT, le=0.01)  # s, replaces the model's
    physics: PhysicsSpec = PhysicsSpec()  # the model's other settings it replaces
    episode_seconds: float = Field(25.0, gt=0)  # at most MAX_EPISODE_SECONDS (below)
    terrain: TerrainSpec = TerrainSpec()
    velocity: VelocitySpec
    pushes: PushSpec = PushSpec()
    reward: RewardSpec
    fall: FallOverride = FallOverride()  # left out: the robot's
    randomization: RandomizationSpec = RandomizationSpec()
    metric: MetricSpec = MetricSpec()
    source: str = Field("", exclude=True)  # the file it came from (filled by the loader)

    @model_validator(mode="after")
    def _substeps(self) -> "TaskSpec":
        ratio = 1.0 / (self.control_hz * self.physics_dt)
        if abs(ratio - round(ratio)) > 1e-6:
            raise ValueError(
                f"physics_dt {self.physics_dt} s does not divide the control period "
                f"1/{self.control_hz} s into whole substeps"
            )
        return self

    @field_validator("metric")
    @classmethod
    def _stride_fits(cls, metric: MetricSpec, info: ValidationInfo) -> MetricSpec:
        # a window shorter than a control step or longer than the episode would silently
        # make the stride E_v the instantaneous one (pmfsm.evaluate.metrics.EpisodeScore)
        hz, seconds = info.data.get("control_hz"), info.data.get("episode_seconds")
        if hz and seconds and not 1.0 / hz <= metric.stride_seconds <= seconds:
            raise ValueError(f"stride_seconds {metric.stride_seconds:g} s must lie between "
                             f"one control step ({1.0 / hz:g} s) and the episode ({seconds:g} s)")
        return metric

    @field_validator("episode_seconds")
    @classmethod
    def _one_step_at_least(cls, seconds: float, info: ValidationInfo) -> float:
        hz = info.data.get("control_hz")
        if math.isfinite(seconds) and seconds > MAX_EPISODE_SECONDS:  # inf: E012 instead
            raise ValueError(f"{seconds:g} s is longer than {MAX_EPISODE_SECONDS:g} s (the "
                             "episode's buffers grow with its steps)")
        if hz and round(seconds * hz) < 1:
            raise ValueError(f"{seconds:g} s is shorter than one control step ({1 / hz:g} s)")
        return seconds

    @model_validator(mode="after")
    def _default_stride_fits(self) -> "TaskSpec":
        # pydantic does not validate a default: the default metric block's window is
        # checked against the episode here
        if "metric" not in self.model_fields_set:
            self._stride_fits(self.metric, _Info({"control_hz": self.control_hz,
                                                   "episode_seconds": self.episode_seconds}))
        return self

    @model_validator(mode="after")
    def _leg_map_one_to_one(self) -> "TaskSpec":
        if self.leg_map is not None and len(set(self.leg_map.values())) != len(self.leg_map):
            raise ValueError("leg_map must map each leg onto a different robot leg")
        return self

    # ---- derived quantities ------------------------------------------------------
    @property
    def control_dt(self) -> float:
        return 1.0 / self.control_hz

    @property
    def max_steps(self) -> int:  # control steps per episode (25 s at 40 Hz -> 1000)
        return int(round(self.episode_seconds * self.control_hz))

    def robot_path(self) -> Path:
        """The robot file: a stock name (`a1`), else the path relative to the task file,
        else (a relative path copied along without its robot) the same path under the
        stock tasks' folder; an MJCF path means the robot file beside it (same stem).
        UserError naming every path tried when none is a file."""
        if assets.is_bare_name(self.robot):
            return assets.find(self.robot, "robot").resolve()
        robot = robot_file(self.robot)
        source = Path(self.source) if self.source else None
        tried = [robot] if robot.is_absolute() else [
            base / robot for base in ((source.parent,) if source is not None else ())
            + (assets.folder("task"),)]
        for path in tried:
            if path.is_file():
                return path.resolve()
        where = f"{self.source}: " if self.source else ""
        raise UserError(f"{where}robot model {self.robot!r} not found; tried "
                        + ", ".join(f"{p} (a folder)" if p.is_dir() else str(p)
                            for p in dict.fromkeys(tried)),
                        hint=f"a stock robot ({', '.join(assets.stock_names('robot'))}) or a "
                             "path relative to the task file")


# ---- errors with file:line:col -------------------------------------------------------
TASK_HINT = "see docs/environments.md for the task schema"


class TaskError(TypedYAMLError):
    """A bad task file: every problem as a spec-language diagnostic."""


def parse_task(text: str, path: str = "<task>") -> TaskSpec:
    """Parse and validate a task from YAML text; raise TaskError with positions."""
    return parse_model(TaskSpec, text, path, "task", TASK_HINT, set_fields={"source": path},
                       error=TaskError)


def load_task(task: str | Path) -> TaskSpec:
    """A stock task name (`vel`, `per`, `str`, `train-flat`, `train-stairs`) or a path."""
    path = assets.find(task, "task")
    # read as every typed file is (a regular file, capped, UTF-8 checked), then parsed
    return load_model(TaskSpec, path, "task", TASK_HINT, set_fields={"source": str(path)},
                      error=TaskError)
