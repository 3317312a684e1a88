"""`A1Env`: N legged robots (the task's robot file, the Unitree A1 by default) on MuJoCo
as one TorchRL `EnvBase` (batch size [N]).

One control step (40 Hz, or 20 Hz if the task says so) is, for all N robots at once, for a
robot of k legs (the A1: k = 4, an 11-number action, 12 joints):

    action [N,2k+3] in [-1,1] --ActionMap.split--> rho [N,3] (f, A, h), u_fb [N,k,3]
    prior.step(rho, contacts, joint_pos, feedback, body) -> targets [N,k,3]   (FSM or TG)
    ActionMap.compose(targets, u_fb)      -> joint targets, clipped to the joint limits
    dropped control steps hold the previous targets; pushes from the episode's schedule
    (both, and every other random draw of an episode: pmfsm.envs.randomization)
    physics.step(ctrl [N,3k], force [N,3]) -> substeps of MuJoCo on both cores
    observation, reward, fall and truncation as batched tensors

The physics is a `PhysicsBackend` (pmfsm/envs/backends), chosen by name at construction
(`backend`: "mujoco", CPU MuJoCo read through numpy, the default; "warp", MuJoCo Warp read
through torch on `device`); the env calls only it for the physics, and its read-out code
(`_observe`) runs on whichever array type the backend reads out (numpy or torch).

An input "joint_targets" [N,3k] (rad), when the step's tensordict has one, replaces the
composed targets: an exported bundle's controller drives the robots (`pmfsm eval --bundle`).
No per-robot Python loop and no `.item()` in the step or the reset. A robot whose physics
blows up (NaN, runaway velocity, MuJoCo warning) is reset alone, reported as truncated and
counted in `env.blowups` and `("info", "blowups")`.

The robot is `env.robot` (pmfsm.envs.robot_spec.RobotSpec: `leg_names`, `joint_names` in
the action's and the joint tensors' order, the file's `text`).

Keys (docs/architecture.md): "observation" [N,D] float32, "action" [N,2k+3], "reward" [N,1],
"done"/"terminated"/"truncated" [N,1] bool, and under "info" ([N,1] float32 each):
forward_velocity (m/s, world +x, the course direction), target_velocity (m/s: the command,
the profile plus the task's distance feedback where it has one), distance
(m along +x since reset), fell (0/1), blowups (robot's count since construction), reflex
(the active reflex's code, 0 for none), nonfinite (1 on the step a non-finite action,
observation or reward ended the episode: a broken policy, counted as a fall). With reflexes, also ("info", "reflex_firings", ID)
and ("info", "reflex_steps", ID) [N,1]: firings of reflex ID and control steps spent in it
since the robot's reset. The reward's named terms are ("reward_terms", name) [N,1] float32,
name in the task's `reward.term_names()` (speed, distance where the task has it, torque,
fall: signed, they sum to "reward").
"""
from __future__ import annotations

import math

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from pmfsm.envs.agents import AgentSpec, build_prior
from pmfsm.envs.backends import make_backend
from pmfsm.envs.robot import as_robot
from pmfsm.envs.rewards import reward_terms, total_reward
from pmfsm.envs.randomization import Randomization
from pmfsm.envs.task import TaskSpec

INFO_KEYS = ("forward_velocity", "target_velocity", "distance", "fell", "blowups", "reflex",
             "nonfinite")


# The per-step arithmetic runs in numpy on the simulator's float64 arrays (see
# pmfsm.envs.rewards); the results become tensors once, at the end of the read-out.
def body_z_axis(quat):
    """[N,3]: the body frame's z axis in world coordinates, from quaternions (w,x,y,z)
    [N,4] (numpy, or torch on a device backend)."""
    w, x, y, z = quat[:, 0], quat[:, 1], quat[:, 2], quat[:, 3]
    stack = torch.stack if isinstance(quat, torch.Tensor) else np.stack
    return stack((2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)), -1)


def body_roll_pitch(quat):
    """[N,2] rad: the trunk's (roll, pitch), ZYX Euler angles of (w,x,y,z) body -> world
    quaternions [N,4] (numpy, or torch for a device backend): roll > 0 when the left side is up,
    pitch > 0 when the nose is down (right-hand rule about the body's x / y axes, world z
    up). They need no yaw: they are the world's up axis seen from the body."""
    w, x, y, z = quat[:, 0], quat[:, 1], quat[:, 2], quat[:, 3]
    lib = torch if isinstance(quat, torch.Tensor) else np
    roll = lib.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = lib.arcsin(lib.clip(2 * (w * y - x * z), -1.0, 1.0))
    return lib.stack((roll, pitch), -1)


class A1Env(EnvBase):
    batch_locked = True

    def __init__(self, task: TaskSpec, agent: AgentSpec, num_envs: int = 16, seed: int = 0,
                 run=None, device="cpu", nthread: int | None = None, robot=None,
                 backend: str = "mujoco"):
        """run: the resolved run (pmfsm.envs.run_spec.RunSpec) whose prior this env runs;
        None = the agent's stock specs. backend: the physics (pmfsm.envs.backends
        BACKENDS, or the test reference "mujoco-torch"); nthread: CPU MuJoCo's threads."""
        super().__init__(device=device, batch_size=torch.Size([num_envs]))
        if run is None:
            from pmfsm.envs.run_spec import resolve_run

            run = resolve_run(agent.name, None)
        if run.agent != agent.name:
            raise ValueError(f"the run is for agent {run.agent}, not {agent.name}")  # a bug
        self.run = run
        self.task, self.agent, self.num_envs = task, agent, num_envs
        # robot: a RobotSpec, a robot file's stock name or path (`--robot`), else the task's
        self.robot = as_robot(task.robot_path() if robot is None else robot)
        fall = task.fall.over(self.robot.fall)
        self.fall = fall  # the fall test in force: the robot's, with the task's figures
        self._max_tilt_cos = math.cos(math.radians(fall.max_tilt_deg))
        self.backend = backend
        self.physics = make_backend(backend, task, self.robot, num_envs, self.device, nthread)
        self.sim = self.physics.sim  # the engine itself (render, tools, tests)
        k = self.num_legs = self.sim.index.num_legs
        self.obs_dim = agent.obs_dim(k)
        self._feature_widths = agent.feature_widths(k)
        self.kinematics = self.sim.kinematics.to(self.device)
        self.prior, self.action_map = build_prior(agent, num_envs, task.control_dt,
                                                  self.kinematics, self.device, run,
                                                  self.robot, task.leg_map)
        # every random draw (courses, CoM, friction, velocity profiles, pushes, drops)
        self.randomization = Randomization(task, num_envs, self.physics, self.device)
        self.scenario = self.randomization.scenario  # the episodes' schedule (eval, tools)
        n, dev = num_envs, self.device
        self._steps = torch.zeros(n, dtype=torch.long, device=dev)
        self._start_x = torch.zeros(n, device=dev)
        self._target_x = torch.zeros(n, device=dev)  # m: the profile's integral since reset
        self._blowups = torch.zeros(n, device=dev)
        self._home = self.kinematics.nominal.reshape(1, 3 * k).to(dev)  # rad
        self._prev_ctrl = self._home.expand(n, 3 * k).clone()  # [N,3k] last joint targets, rad
        # [N,k,2] rad: what the last command added to the prior's hip/knee targets (feedback,
        # clipping, a dropped step); the FSM judges "reached" against the command
        self._feedback = torch.zeros(n, k, 2, device=dev)
        # the reflexes' ids in code order (the telemetry's keys); () without reflexes
        self.reflex_ids = self.prior.reflex_ids
        self._features = self._initial_features(torch.ones(n, dtype=torch.bool, device=dev), {})
        self.last_prior_output = None  # the prior's last PriorOutput (demo, eval)
        self._state = self._prior_inputs(self.physics.foot_contact)
        self._make_specs()
        self._set_seed(seed)

    # ---- specs (declared once, batch dim first) -------------------------------------
    def _make_specs(self) -> None:
        n, dev = self.num_envs, self.device
        col = (n, 1)
        self.observation_spec = Composite(
            observation=Unbounded((n, self.obs_dim), dtype=torch.float32, device=dev),
            info=Composite({**{k: Unbounded(col, dtype=torch.float32, device=dev)
                               for k in INFO_KEYS}, **self._reflex_specs()}, shape=(n,), device=dev),
            reward_terms=Composite({k: Unbounded(col, dtype=torch.float32, device=dev)
                                    for k in self.task.reward.term_names()}, shape=(n,), device=dev),
            shape=(n,), device=dev)
        self.action_spec = Bounded(-1.0, 1.0, (n, self.action_map.action_dim),  # 2k + 3
                                   dtype=torch.float32, device=dev)
        self.reward_spec = Unbounded(col, dtype=torch.float32, device=dev)
        self.done_spec = Composite(
            {k: Categorical(2, col, dtype=torch.bool, device=dev)
             for k in ("done", "terminated", "truncated")}, shape=(n,), device=dev)

    def _reflex_specs(self) -> dict:
        """Per-reflex telemetry specs (none for agents without reflexes)."""
        if not self.reflex_ids:
            return {}
        n, dev = self.num_envs, self.device
        per_id = lambda: Composite({r: Unbounded((n, 1), dtype=torch.float32, device=dev)  # noqa: E731
                                    for r in self.reflex_ids}, shape=(n,), device=dev)
        return {"reflex_firings": per_id(), "reflex_steps": per_id()}

    def _set_seed(self, seed: int | None) -> None:
        self.randomization.seed(seed)

    # ---- state read-out (arrays: the backend's numpy or torch) -------------------------
    @property
    def blowups(self) -> int:
        """Robots reset after a physics blow-up since construction, all robots together."""
        return int(self._blowups.sum())

    def _prior_inputs(self, contacts) -> dict[str, torch.Tensor]:
        """What the prior reads each step: contacts [N,k] bool, joint angles [N,k,3] rad,
        body [N,2] the trunk's (roll, pitch) rad."""
        ph = self.physics
        joint_pos = ph.tensor(ph.joint_pos).reshape(self.num_envs, self.num_legs, 3)
        return {"contacts": ph.flags(contacts), "joint_pos": joint_pos,
                "body": ph.tensor(body_roll_pitch(ph.qpos[:, 3:7]))}

    def _observe(self, v_target: torch.Tensor, contacts=None) -> dict[str, torch.Tensor]:
        """What the step reports from the physics' current state (backend arrays, then
        tensors once): "observation", "reward" [N,1] and its "reward_terms", "fell"
        (termination), and for "info" "v_fwd" and "distance". Reads only; contacts [N,k]
        bool (default: the physics')."""
        ph = self.physics
        qpos, qvel = ph.qpos, ph.qvel  # live [N, nq], [N, nv] views
        contacts = ph.foot_contact if contacts is None else contacts
        z_axis = body_z_axis(qpos[:, 3:7])
        v_fwd = qvel[:, 0]  # m/s, world +x (the course direction)
        v_t = ph.to_physics(v_target)
        fell = self._fallen(qpos, z_axis)
        walked = self._walked()  # [N] m: read by the observation's info and the distance term
        terms = self._reward_terms(v_fwd, v_t, fell, walked)
        return {"observation": self._observation(z_axis, v_fwd, v_t, contacts),
                "reward": ph.tensor(total_reward(terms))[:, None],
                "reward_terms": {k: ph.tensor(v)[:, None] for k, v in terms.items()},
                "fell": ph.flags(fell), "v_fwd": ph.tensor(v_fwd),
                "distance": walked}

    def _fallen(self, qpos, z_axis):
        """[N] bool: trunk below the fall test's height over the ground, or tilted too far."""
        height = qpos[:, 2] - self.physics.ground_height(qpos[:, 0])
        return (height < self.fall.min_height) | (z_axis[:, 2] < self._max_tilt_cos)

    def _reward_terms(self, v_fwd, v_t, fell, walked) -> dict:
        rw, ph = self.task.reward, self.physics
        # m: how far the robot is behind the profile (only the distance term reads it)
        error = None if rw.distance is None else ph.to_physics(self._target_x - walked)
        return reward_terms(v_fwd, v_t, ph.to_physics(self.scenario.v_max),
                            ph.joint_torque, fell, rw.c_tau, rw.fall_penalty, rw.speed_sigma,
                            error, rw.distance)

    def _observation(self, z_axis, v_fwd, v_t, contacts) -> torch.Tensor:
        """[N, D] float32: body z axis, forward and angular velocity, target velocity, then
        the agent's features (contacts and/or the prior's)."""
        parts = [z_axis, v_fwd[:, None], self.physics.qvel[:, 3:6], v_t[:, None]]
        for name, _ in self._feature_widths:
            parts.append(contacts if name == "contacts" else self._features[name])
        return self.physics.concat(parts)

    def _read_out(self, v_target: torch.Tensor) -> dict[str, torch.Tensor]:
        """`_observe` plus v_target, and the next step's prior inputs kept in `self._state`."""
        contacts = self.physics.foot_contact  # [N, k] bool
        self._state = self._prior_inputs(contacts)
        seen = self._observe(v_target, contacts)
        seen["v_target"] = v_target
        self._command_seen = v_target  # [N] m/s: what the next step's stand mode reads
        return seen

    def _initial_features(self, mask: torch.Tensor, old: dict) -> dict[str, torch.Tensor]:
        """The prior's observed features right after a reset (where mask), else `old`."""
        n, dev = self.num_envs, self.device
        fresh = self.prior.initial_features()
        out = {}
        for name, width in self._feature_widths:
            if name == "contacts":
                continue
            value = fresh.get(name)
            if value is None:
                value = torch.zeros(n, width, device=dev)
            value = value.reshape(n, width).to(dev, torch.float32)
            out[name] = torch.where(mask[:, None], value, old[name]) if name in old else value
        return out

    def _pack(self, seen: dict, terminated, truncated) -> TensorDict:
        col = lambda x: x.to(torch.float32)[:, None]  # noqa: E731
        told = self.prior.telemetry()  # the Prior protocol (pmfsm.runtime.prior)
        info = TensorDict({
            "forward_velocity": col(seen["v_fwd"]),
            "target_velocity": col(seen["v_target"]),
            "distance": col(seen["distance"]),
            "fell": col(seen["fell"]),
            "blowups": self._blowups[:, None].clone(),
            "reflex": told.code.to(torch.float32).reshape(self.num_envs, 1),
            "nonfinite": col(seen.get("nonfinite", torch.zeros_like(seen["fell"]))),
        }, batch_size=self.batch_size, device=self.device)
        if self.reflex_ids:
            for key, table in (("reflex_firings", told.firings), ("reflex_steps", told.steps)):
                info[key] = TensorDict({r: table[:, i:i + 1].clone()
                                        for i, r in enumerate(self.reflex_ids)},
                                       batch_size=self.batch_size, device=self.device)
        terms = TensorDict(seen["reward_terms"], batch_size=self.batch_size, device=self.device)
        return TensorDict({
            "observation": seen["observation"], "reward": seen["reward"], "info": info,
            "reward_terms": terms,
            "terminated": terminated[:, None], "truncated": truncated[:, None],
            "done": (terminated | truncated)[:, None],
        }, batch_size=self.batch_size, device=self.device)

    # ---- reset ------------------------------------------------------------------------
    def _reset_robots(self, mask: torch.Tensor) -> None:
        """Fresh episode for the masked robots ([N] bool); the others are untouched."""
        self.randomization.reset(mask)  # new physics draws and episode schedule, applied
        self.prior.reset(mask)
        self._steps = torch.where(mask, 0, self._steps)
        self._start_x = torch.where(mask, self.physics.tensor(self.physics.qpos[:, 0]),
                                    self._start_x)
        self._target_x = torch.where(mask, 0.0, self._target_x)
        self._prev_ctrl = torch.where(mask[:, None], self._home, self._prev_ctrl)
        self._feedback = torch.where(mask[:, None, None], 0.0, self._feedback)
        self._features = self._initial_features(mask, self._features)

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDict:
        n = self.num_envs
        mask = None if tensordict is None else tensordict.get("_reset", None)
        if mask is None:
            mask = torch.ones(n, dtype=torch.bool, device=self.device)
        mask = mask.reshape(n).to(self.device)
        self._reset_robots(mask)
        v_target = self._command(self.scenario.target_velocity(self._steps * self.task.control_dt))
        seen = self._read_out(v_target)
        seen["fell"] = seen["fell"] & ~mask
        out = self._pack(seen, torch.zeros(n, dtype=torch.bool, device=self.device),
                         torch.zeros(n, dtype=torch.bool, device=self.device))
        del out["reward"]
        return out

    # ---- step -------------------------------------------------------------------------
    def _step(self, tensordict: TensorDictBase) -> TensorDict:
        n, task, st = self.num_envs, self.task, self._state
        action = tensordict.get("action").to(self.device)
        # a non-finite action (a broken policy, e.g. NaN weights) ends that robot's episode
        # as a failure; the physics gets 0 in its place, so no NaN reaches MuJoCo
        nonfinite = ~torch.isfinite(action).all(-1)  # [N]
        action = torch.where(nonfinite[:, None], 0.0, action)
        rho, u_fb = self.action_map.split(action)  # clamps the raw action to [-1, 1]
        rho, u_fb = self._stand_when_told(rho, u_fb)
        out = self.prior.step(rho, st["contacts"], st["joint_pos"], self._feedback, st["body"])
        self.last_prior_output = out
        for name, _ in self.agent.features:
            if name != "contacts":
                self._features[name] = out.features[name].reshape(n, -1).to(torch.float32)
        k = self.num_legs
        given = tensordict.get("joint_targets", None)  # [N,3k] rad from an outside controller
        if given is None:
            ctrl = self.action_map.compose(out.targets, u_fb).reshape(n, 3 * k)
        else:  # a bundle's own prior (pmfsm eval --bundle); ours runs beside it for telemetry
            ctrl = given.to(self.device, torch.float32).reshape(n, 3 * k)
        # dropped control steps: those robots keep their previous targets
        ctrl = self.randomization.hold_dropped(ctrl, self._prev_ctrl)
        self._prev_ctrl = ctrl
        self._feedback = (ctrl.view(n, k, 3) - out.targets)[..., 1:3]
        force = self.randomization.push_force(self._steps * task.control_dt)
        blown, any_blown = self.physics.step(ctrl, force)
        self._steps = self._steps + 1
        if any_blown:  # rare: reset only those robots so every output stays finite
            self._blowups += blown.to(torch.float32)
            self._reset_robots(blown)
        v_profile = self.scenario.target_velocity(self._steps * task.control_dt)  # [N] m/s
        # summed as pmfsm.evaluate.metrics.target_distances sums it: after each step
        self._target_x = self._target_x + v_profile * task.control_dt
        seen = self._read_out(self._command(v_profile))
        nonfinite = self._finite_or_failed(seen, nonfinite)
        terminated = (seen["fell"] & ~blown) | nonfinite
        truncated = ((self._steps >= task.max_steps) | blown) & ~nonfinite
        return self._pack(seen, terminated, truncated)

    def _command(self, v_profile: torch.Tensor) -> torch.Tensor:
        """[N] m/s: the target velocity the robot observes and the reward tracks: the
        profile's v_profile [N], plus the task's distance feedback where it has one
        (velocity.distance_feedback: gain * (profile's distance so far - distance walked),
        clipped to [floor, v_max + headroom])."""
        feedback = self.task.velocity.distance_feedback
        if feedback is None:
            return v_profile
        command = v_profile + feedback.gain * (self._target_x - self._walked())
        top = self.scenario.v_max + feedback.headroom  # [N] m/s
        return torch.minimum(command.clamp_min(feedback.floor), top)

    def applied_rho(self, action: torch.Tensor) -> torch.Tensor:
        """[N,3] the ρ (f Hz, A rad, h m) the next step applies for the raw action [N, 2k+3]
        (eval's action telemetry)."""
        return self._stand_when_told(*self.action_map.split(action.to(self.device)))[0]

    def _stand_when_told(self, rho: torch.Tensor,
                         u_fb: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The task's stand mode: for the robots whose last observed command is at or below
        velocity.stand_below (m/s), ρ [N,3] (f, A, h) with A at the low end of its range and
        the joint feedback u_fb [N,L,3] rad at 0, each where velocity.stand_holds names it;
        (rho, u_fb) unchanged without a stand mode. The prior's own targets are untouched."""
        velocity = self.task.velocity
        if velocity.stand_below is None:
            return rho, u_fb
        stand = self._command_seen <= velocity.stand_below  # [N], read once for both holds
        return self.action_map.hold_for_stand(rho, u_fb, stand, velocity.stand_holds)

    def _walked(self) -> torch.Tensor:
        """[N] float32 m: the distance along +x each robot walked since its reset."""
        return self.physics.tensor(self.physics.qpos[:, 0]) - self._start_x

    @staticmethod
    def _finite_or_failed(seen: dict, nonfinite: torch.Tensor) -> torch.Tensor:
        """[N] bool: robots whose action, observation or reward is not finite; those
        read 0 instead, and count as fallen (`seen` is changed in place)."""
        obs, reward = seen["observation"], seen["reward"]
        nonfinite = nonfinite | ~torch.isfinite(obs).all(-1) | ~torch.isfinite(reward).all(-1)
        seen["observation"] = torch.where(nonfinite[:, None], 0.0, obs)
        seen["reward"] = torch.where(nonfinite[:, None], 0.0, reward)
        seen["fell"] = seen["fell"] | nonfinite
        seen["nonfinite"] = nonfinite
        return nonfinite

