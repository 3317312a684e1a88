"""`MujocoPhysics`: CPU MuJoCo (`BatchedSim`, unchanged) behind the torch `Physics`
interface. Read-outs are float64 CPU tensors sharing memory with the batch's numpy views
(`torch.from_numpy`, no copy); `step` converts ctrl/force to numpy as `A1Env` does.
"""
from __future__ import annotations

import warnings

import numpy as np
import torch

from pmfsm.envs.backends.course_tensors import CourseTensors
from pmfsm.envs.backends.readout import TorchReadout
from pmfsm.envs.sim import BatchedSim


class MujocoPhysics(TorchReadout):
    """A `BatchedSim` seen through torch (attributes it lacks are the simulator's)."""

    device = torch.device("cpu")

    def __init__(self, sim: BatchedSim):
        self.sim = sim
        with warnings.catch_warnings():  # read-only outputs (sensordata, actuator_force)
            warnings.simplefilter("ignore", UserWarning)
            self.qpos, self.qvel = torch.from_numpy(sim.qpos), torch.from_numpy(sim.qvel)
            self._sensordata = torch.from_numpy(sim._sensordata)
            self._actuator_force = torch.from_numpy(sim._actuator_force)
        self._bind_index(sim.index, self.device)
        self._course = CourseTensors(sim.course, self.device, torch.float64)

    def __getattr__(self, name):  # num_envs, model, index, course, kinematics, ...
        return getattr(self.sim, name)

    def reset(self, mask: np.ndarray, courses=None, com_offset=None) -> None:
        self.sim.reset(mask, courses, com_offset)
        self._course = CourseTensors(self.sim.course, self.device, torch.float64)

    def step(self, ctrl: torch.Tensor, force: torch.Tensor | None = None) -> torch.Tensor:
        unstable = self.sim.step(ctrl.detach().cpu().numpy(),
                                 None if force is None else force.cpu().numpy())
        return torch.from_numpy(unstable)

    def ground_height(self, x: torch.Tensor) -> torch.Tensor:
        return self._course.height_at(x)
