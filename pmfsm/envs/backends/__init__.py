"""Physics backends behind the legged-robot env: one interface the env calls, two engines.

`A1Env` (pmfsm/envs/env.py) is one class; at construction it builds a `PhysicsBackend`
(`make_backend`, from the `backend` name the config or `make_env` gives) and calls only
it for the physics: reset, step, the state read-outs, the ground height, and the
conversions between the env's tensors and the read-out's arrays. Two implementations:

* `HostBackend` (host.py), backend `mujoco` (the default): CPU MuJoCo
  (`pmfsm.envs.sim.BatchedSim`, float64) read through numpy views, the fastest path on a
  CPU (pmfsm/envs/rewards.py); the env's tensors may live on any device.
* `DeviceBackend` (device.py): a torch `Physics` (below) read on its own device, so that
  the action, the prior, the observation, the reward and the physics share one device.
  Backend `warp` is MuJoCo Warp (`WarpSim`, warp_sim.py, float32, on a Warp device: a CUDA
  GPU or the CPU); `mujoco-torch` is `BatchedSim` seen through torch (`MujocoPhysics`,
  mujoco_physics.py, float64 zero-copy views), the reference that checks the torch
  read-out against the numpy one on the same physics (tests/envs/test_warp_seam.py). It
  is for tests, not a `--backend` choice.

Both `Physics` engines gather their joint and foot read-outs with `TorchReadout`
(readout.py).
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:  # no numpy or torch at import: the CLI reads BACKENDS for its --help
    import numpy as np
    import torch

BACKENDS = ("mujoco", "warp")  # the user's choices (make_env, --backend)
REFERENCE_BACKENDS = ("mujoco-torch",)  # also accepted by A1Env / make_backend


class PhysicsBackend(Protocol):
    """The env's only door to the physics of N robots. "Array" below is the backend's
    read-out type: numpy float64 (HostBackend) or a torch tensor on the physics device
    (DeviceBackend); the env's read-out arithmetic (rewards.py, `body_z_axis`) takes
    either. Env tensors are on the env's device."""

    name: str  # the backend's name, e.g. "mujoco"
    sim: object  # the engine (BatchedSim, WarpSim, MujocoPhysics): `env.sim`, for tools
    # live read-outs of the state after the last step/reset (index them, never keep them)
    qpos: object  # array [N, nq] (m, quaternion w x y z, rad)
    qvel: object  # array [N, nv] (m/s world, rad/s body, rad/s)
    joint_pos: object  # array [N, 3k] rad, the robot's joint order
    joint_torque: object  # array [N, 3k] N·m, servo output of the last substep
    foot_contact: object  # array [N, k] bool

    def reset(self, mask: np.ndarray, courses=None, com_offset: np.ndarray | None = None) -> None:
        """The engine's `reset` for the robots where mask [N] bool (numpy) is set, with the
        draws of pmfsm.envs.randomization: courses (n rows, None: flat), CoM offsets
        [n, 3] m (None: none)."""

    def step(self, ctrl: torch.Tensor, force: torch.Tensor | None) -> tuple[torch.Tensor, bool]:
        """One control step: ctrl [N,3k] rad, force [N,3] N (world, on the trunk's CoM) or
        None. Returns ([N] bool "unstable" on the env's device, whether any robot is):
        the one host sync of a step."""

    def ground_height(self, x):
        """[N] m: the terrain height under x [N] m (array); 0.0 on flat ground."""

    def tensor(self, array) -> torch.Tensor:
        """An array (or a tensor) as a float32 tensor on the env's device."""

    def flags(self, array) -> torch.Tensor:
        """A bool array as a bool tensor on the env's device."""

    def to_physics(self, values: torch.Tensor):
        """An env tensor in the read-out's array type (and the physics' dtype on a device)."""

    def concat(self, parts: list) -> torch.Tensor:
        """[N, sum of widths] float32 on the env's device: parts ([N, w] arrays or env
        tensors, bool or float) side by side, in order."""

    def per_robot_model_field(self, name: str):
        """[N, ...] writable per-robot values of a model field (e.g. geom_friction)."""


class Physics(Protocol):
    """A physics engine with torch read-outs ([N, ...] tensors on `device`, live: they
    show the state after the last `step`/`reset`; index them, never keep a gather), the
    engine under a `DeviceBackend`."""

    num_envs: int
    control_dt: float  # s, one `step`
    physics_dt: float  # s, one physics substep
    leg_names: tuple[str, ...]
    model: object  # the host mujoco.MjModel the backend was built from (with the boxes)
    index: object  # pmfsm.envs.robot.RobotIndex of that model
    course: object  # pmfsm.envs.terrain.Courses, host copy of every robot's stairs

    def reset(self, mask: np.ndarray, courses=None, com_offset: np.ndarray | None = None) -> None:
        """Home pose, zero velocity and time for the robots where mask [N] bool is set, on
        `courses` (a pmfsm.envs.terrain.Courses of n = mask.sum() rows; None: flat) with the
        trunk's CoM shifted by com_offset [n, 3] m (None: none); the others keep their
        state and read-outs. Draws nothing (pmfsm.envs.randomization does)."""

    def step(self, ctrl, force=None):
        """ctrl [N,3k] joint targets (rad, the robot's joint order), force [N,3] world-frame push on the trunk's
        CoM (N) or None; one control step. Returns [N] bool "unstable" (non-finite or
        runaway state, an engine warning or overflow): the env resets those robots."""

    def ground_height(self, x):
        """[N] m: the terrain height under x [N] m (0 on flat ground), on `device`."""

    def per_robot_model_field(self, name: str):
        """[N, ...] writable per-robot values of a model field (e.g. geom_friction)."""

    qpos: object  # [N, nq] (m, quaternion w x y z, rad)
    qvel: object  # [N, nv] (m/s world, rad/s body, rad/s)
    joint_pos: object  # [N, 3k] rad, the robot's joint order
    joint_torque: object  # [N, 3k] N·m, servo output of the last substep
    foot_contact: object  # [N, k] bool
    foot_force: object  # [N, k] N


def check_backend(name: str) -> str:
    """`name` if it is a backend, else a UserError listing them."""
    if name not in BACKENDS:
        from pmfsm.errors import UserError

        raise UserError(f"unknown physics backend {name!r}",
                        hint=f"choose one of {', '.join(BACKENDS)}")
    return name


def make_backend(name: str, task, robot, num_envs: int, device,
                 nthread: int | None = None) -> PhysicsBackend:
    """The `PhysicsBackend` called `name` (BACKENDS or REFERENCE_BACKENDS) for N robots of
    `robot` (a RobotSpec) on `task`'s terrain and rates; `device` is the env's (the warp
    backend's physics runs there too). nthread: CPU MuJoCo's threads (None: its default)."""
    if name not in BACKENDS + REFERENCE_BACKENDS:
        raise ValueError(f"unknown physics backend {name!r}")  # make_env checks the user's
    stairs = task.terrain.kind == "stairs"
    terrain = task.terrain.stairs if stairs else None  # the course's boxes, None on flat
    geometry = dict(control_dt=task.control_dt, physics_dt=task.physics_dt, terrain=terrain,
                    leg_collisions=task.terrain.leg_collisions)
    if name == "warp":
        from pmfsm.envs.backends.device import DeviceBackend
        from pmfsm.envs.backends.warp_sim import WarpSim

        return DeviceBackend(name, WarpSim(robot, num_envs, device=device, **geometry),
                             device, stairs)
    from pmfsm.envs.sim import BatchedSim

    from pmfsm.envs import physics

    sim = BatchedSim(robot, num_envs, nthread=nthread, task=task, **geometry,
                     **physics.overrides(task))
    if name == "mujoco":
        from pmfsm.envs.backends.host import HostBackend

        return HostBackend(name, sim, device, stairs)
    from pmfsm.envs.backends.device import DeviceBackend
    from pmfsm.envs.backends.mujoco_physics import MujocoPhysics

    return DeviceBackend(name, MujocoPhysics(sim), device, stairs)
