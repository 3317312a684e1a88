"""`DeviceEnv`: the legged-robot env with its whole step in torch on the physics device.

`A1Env` reads CPU MuJoCo through numpy (fastest there: pmfsm/envs/rewards.py). This
subclass reads a `Physics` (pmfsm/envs/backends) through torch instead, so that with the
warp backend on a GPU the action, the FSM runtime, the observation, the reward and the
physics all stay on one device: no copy, no host round trip in the step (one scalar sync:
whether any robot blew up, as TorchRL's own done check does). Resets draw courses and CoM
offsets on the host with the env's numpy generator, exactly as `A1Env` does, so that both
backends see the same episodes for the same seed.

Everything else (specs, the prior, scenario, packing, partial resets) is `A1Env`'s.
"""
from __future__ import annotations

import torch

from pmfsm.envs.agents import AgentSpec
from pmfsm.envs.env import A1Env, _course_spec
from pmfsm.envs.task import TaskSpec


class DeviceEnv(A1Env):
    """`A1Env` on a torch `Physics`: backend "warp" (MuJoCo Warp on `device`), or
    "mujoco" (CPU MuJoCo through `MujocoPhysics`, the reference the tests compare with)."""

    def __init__(self, task: TaskSpec, agent: AgentSpec, num_envs: int = 16, seed: int = 0,
                 run=None, device="cpu", nthread: int | None = None,
                 backend: str = "warp", robot=None):
        self.backend = backend
        super().__init__(task, agent, num_envs=num_envs, seed=seed, run=run, device=device,
                         nthread=nthread, robot=robot)

    def _make_sim(self, nthread: int | None):
        task = self.task
        if self.backend == "mujoco":
            from pmfsm.envs.backends.mujoco_physics import MujocoPhysics

            return MujocoPhysics(super()._make_sim(nthread))
        from pmfsm.envs.backends.warp_sim import WarpSim

        return WarpSim(self.robot, self.num_envs, control_dt=task.control_dt,
                       physics_dt=task.physics_dt, terrain=_course_spec(task),
                       leg_collisions=task.terrain.leg_collisions, device=self.device)

    # ---- torch read-out: A1Env's `_observe` and `_reward_terms` on these hooks -----------
    def _tensor(self, array) -> torch.Tensor:
        return torch.as_tensor(array).to(self.device, torch.float32)

    def _ground_height(self, x: torch.Tensor):
        if self.task.terrain.kind != "stairs":
            return 0.0
        return self.sim.ground_height(x)

    def _prior_inputs(self, contacts: torch.Tensor) -> dict[str, torch.Tensor]:
        joint_pos = self._tensor(self.sim.joint_pos).reshape(self.num_envs, self.num_legs, 3)
        return {"contacts": contacts.to(self.device), "joint_pos": joint_pos}

    def _to_physics(self, values: torch.Tensor) -> torch.Tensor:
        return values.to(self.device, self.sim.qpos.dtype)

    def _observation(self, z_axis, v_fwd, v_t, contacts) -> torch.Tensor:
        """[N, D] float32: body z axis, forward and angular velocity, target velocity, then
        the agent's features (contacts and/or the prior's)."""
        parts = [z_axis, v_fwd[:, None], self.sim.qvel[:, 3:6], v_t[:, None]]
        parts = [self._tensor(p) for p in parts]
        for name, _ in self.agent.features:
            parts.append(self._tensor(contacts) if name == "contacts" else self._features[name])
        return torch.cat(parts, dim=1)

    def _physics_step(self, ctrl: torch.Tensor, force: torch.Tensor | None):
        unstable = self.sim.step(ctrl, force).to(self.device)
        return unstable, bool(unstable.any())
