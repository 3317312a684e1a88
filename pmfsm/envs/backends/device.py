"""`DeviceBackend`: a torch `Physics` (WarpSim, or MujocoPhysics) read on its device.

With the warp backend on a GPU the env's whole step stays on one device: the action, the
FSM runtime, the observation, the reward and the physics; no copy, no host round trip in
the step except one scalar sync (whether any robot blew up, as TorchRL's own done check
does). Resets draw courses and CoM offsets on the host with the env's numpy generator,
exactly as on the CPU backend, so both backends see the same episodes for the same seed.
"""
from __future__ import annotations

import numpy as np
import torch


class DeviceBackend:
    """A `PhysicsBackend` (pmfsm/envs/backends) over a torch `Physics` on `device`."""

    def __init__(self, name: str, physics, device, stairs: bool):
        self.name, self.sim, self.device, self._stairs = name, physics, torch.device(device), stairs

    # ---- live torch read-outs on the physics device -----------------------------------
    @property
    def qpos(self) -> torch.Tensor:  # [N, nq]
        return self.sim.qpos

    @property
    def qvel(self) -> torch.Tensor:  # [N, nv]
        return self.sim.qvel

    @property
    def joint_pos(self) -> torch.Tensor:  # [N, 3k] rad
        return self.sim.joint_pos

    @property
    def joint_torque(self) -> torch.Tensor:  # [N, 3k] N·m
        return self.sim.joint_torque

    @property
    def foot_contact(self) -> torch.Tensor:  # [N, k] bool
        return self.sim.foot_contact

    # ---- physics ---------------------------------------------------------------------
    def reset(self, mask: np.ndarray, courses=None, com_offset=None) -> None:
        self.sim.reset(mask, courses, com_offset)

    def step(self, ctrl: torch.Tensor, force: torch.Tensor | None) -> tuple[torch.Tensor, bool]:
        unstable = self.sim.step(ctrl, force).to(self.device)
        return unstable, bool(unstable.any())

    def ground_height(self, x: torch.Tensor):
        return self.sim.ground_height(x) if self._stairs else 0.0

    def per_robot_model_field(self, name: str):
        return self.sim.per_robot_model_field(name)

    # ---- tensors <-> env tensors -----------------------------------------------------
    def tensor(self, array) -> torch.Tensor:
        return torch.as_tensor(array).to(self.device, torch.float32)

    def flags(self, array) -> torch.Tensor:
        return torch.as_tensor(array).to(self.device)

    def to_physics(self, values: torch.Tensor) -> torch.Tensor:
        return values.to(self.device, self.sim.qpos.dtype)

    def concat(self, parts: list) -> torch.Tensor:
        return torch.cat([self.tensor(p) for p in parts], dim=1)
