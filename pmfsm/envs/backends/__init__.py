"""Physics backends behind the legged-robot env: one small interface, two engines.

`mujoco` (the default) is `pmfsm.envs.sim.BatchedSim`: CPU MuJoCo, float64, numpy. The
default `A1Env` reads it through numpy views (fastest on a CPU, docs/sim.md).
`warp` is `pmfsm.envs.backends.warp_sim.WarpSim`: MuJoCo Warp, float32, on a Warp device
(a CUDA GPU, or the CPU), every array a torch tensor on that device with no copy.

A backend with torch read-outs is a `Physics`; `DeviceEnv` (device_env.py) is the A1 env
that runs its whole step in torch on the physics device. `MujocoPhysics` (mujoco_physics.py) gives
`BatchedSim` the same interface, zero-copy over its numpy views, so the torch read-out
can be checked against the numpy one on the same physics (tests/envs/test_warp_seam.py).
Both gather their joint and foot read-outs with `TorchReadout` (readout.py).
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:  # no numpy at import: the CLI reads BACKENDS for its --help
    import numpy as np

BACKENDS = ("mujoco", "warp")


class Physics(Protocol):
    """N robots' physics with torch read-outs ([N, ...] tensors on `device`, live: they
    show the state after the last `step`/`reset`; index them, never keep a gather)."""

    num_envs: int
    control_dt: float  # s, one `step`
    physics_dt: float  # s, one physics substep
    leg_names: tuple[str, ...]
    model: object  # the host mujoco.MjModel the backend was built from (with the boxes)
    index: object  # pmfsm.envs.robot.RobotIndex of that model
    course: object  # pmfsm.envs.terrain.Courses, host copy of every robot's stairs

    def reset(self, mask: np.ndarray, rng: np.random.Generator, stairs: bool = False,
              com_offset_max: float = 0.0) -> None:
        """Home pose, zero velocity and time, a new course (random stairs when `stairs`,
        else flat) and trunk CoM offset (uniform, half-width com_offset_max m) for the
        robots where mask [N] bool; the others keep their state and read-outs."""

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
