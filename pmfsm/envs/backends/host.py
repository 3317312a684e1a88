"""`HostBackend`: CPU MuJoCo (`BatchedSim`) read through numpy, the default `mujoco`
backend of the env.

The env's per-step read-out arithmetic runs in numpy on the simulator's float64 views (on
[N, <=3k] arrays a numpy op costs about 1 us against 3-5 us for a torch op:
pmfsm/envs/rewards.py); the results become float32 tensors on the env's device once, at
the end of the read-out (`tensor`, `flags`, `concat`).
"""
from __future__ import annotations

import numpy as np
import torch

from pmfsm.envs.sim import BatchedSim


class HostBackend:
    """A `PhysicsBackend` (pmfsm/envs/backends) over a `BatchedSim`."""

    def __init__(self, name: str, sim: BatchedSim, device, stairs: bool):
        self.name, self.sim, self.device, self._stairs = name, sim, torch.device(device), stairs

    # ---- live numpy read-outs (views or fresh arrays, float64) ---------------------------
    @property
    def qpos(self) -> np.ndarray:  # [N, nq]
        return self.sim.qpos

    @property
    def qvel(self) -> np.ndarray:  # [N, nv]
        return self.sim.qvel

    @property
    def joint_pos(self) -> np.ndarray:  # [N, 3k] rad
        return self.sim.joint_pos

    @property
    def joint_torque(self) -> np.ndarray:  # [N, 3k] N·m
        return self.sim.joint_torque

    @property
    def foot_contact(self) -> np.ndarray:  # [N, k] bool
        return self.sim.foot_contact

    # ---- physics ---------------------------------------------------------------------
    def reset(self, mask: np.ndarray, courses=None, com_offset=None) -> None:
        self.sim.reset(mask, courses, com_offset)

    def step(self, ctrl: torch.Tensor, force: torch.Tensor | None) -> tuple[torch.Tensor, bool]:
        unstable = self.sim.step(ctrl.detach().cpu().numpy(),
                                 None if force is None else force.cpu().numpy())
        return torch.from_numpy(unstable).to(self.device), bool(unstable.any())

    def ground_height(self, x: np.ndarray):
        return self.sim.course.height_at(x) if self._stairs else 0.0

    def per_robot_model_field(self, name: str) -> np.ndarray:
        return self.sim.per_robot_model_field(name)

    # ---- arrays <-> env tensors ------------------------------------------------------
    def tensor(self, array) -> torch.Tensor:
        return torch.from_numpy(np.asarray(array, dtype=np.float32)).to(self.device)

    def flags(self, array: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(array).to(self.device)

    def to_physics(self, values: torch.Tensor) -> np.ndarray:
        return values.cpu().numpy()

    def concat(self, parts: list) -> torch.Tensor:
        """One float32 numpy array filled column block by column block, then one tensor."""
        widths = [p.shape[1] for p in parts]
        out = np.empty((parts[0].shape[0], sum(widths)), dtype=np.float32)
        col = 0
        for part, width in zip(parts, widths):
            out[:, col:col + width] = part.cpu().numpy() if isinstance(part, torch.Tensor) else part
            col += width
        return self.tensor(out)
