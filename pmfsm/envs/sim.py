"""Batched MuJoCo simulation of N legged robots: the physics layer under the TorchRL env.

One `mujoco.batch.Batch` holds every robot as a row of integration state and steps them on
its own thread pool (GIL released, results bit-identical at any thread count). Per-robot
model fields (the stairs boxes' poses, sizes and bounding volumes, the trunk's centre of
mass) are `Batch.expand`ed, so each robot gets its own course and CoM offset at every
reset with no recompilation. `benchmarks/bench_physics.py --backends` measured this against
`mujoco.rollout.Rollout` and a thread pool around `mj_step` (docs/sim.md).

Everything here is numpy, batch first, float64. Units: m, s, rad, N, N·m. Derived
quantities MuJoCo computes inside a step (contacts, actuator torques, foot positions) are
those of the last physics substep (at most `physics_dt` old); base and joint state are
current.
"""
from __future__ import annotations

import os

if not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")  # headless offscreen rendering; before mujoco

from pathlib import Path

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from pmfsm import assets
from pmfsm.envs.robot import RobotIndex, as_robot, leg_kinematics, load_model, stairs_width
from pmfsm.envs.robot_spec import RobotSpec
from pmfsm.envs.task import StairsSpec
from pmfsm.envs.terrain import Courses, box_geometry, num_boxes

MAX_QVEL = 100.0  # m/s or rad/s: any generalised velocity above this is a runaway


class BatchedSim:
    """N robots, each on its own copy of the model's per-robot fields."""

    def __init__(
        self,
        robot: RobotSpec | str | Path = assets.DEFAULT_ROBOT,
        num_envs: int = 16,
        control_dt: float = 0.025,
        physics_dt: float = 0.005,
        nthread: int | None = None,
        terrain: StairsSpec | None = None,
        contacts: str = "fast",
        cone: str | None = None,
        impratio: float | None = None,
        leg_collisions: bool = False,
        solver: str | None = None,
        iterations: int | None = None,
        task=None,
    ):
        substeps = round(control_dt / physics_dt)
        if substeps < 1 or abs(substeps * physics_dt - control_dt) > 1e-9:
            raise ValueError(
                f"control_dt ({control_dt} s) must be a whole multiple of physics_dt ({physics_dt} s)"
            )
        self.num_envs = int(num_envs)
        self.substeps = substeps
        self.control_dt, self.physics_dt = control_dt, physics_dt
        self.robot = as_robot(robot)  # the robot file (names, lengths, defaults)
        self.leg_names: tuple[str, ...] = self.robot.leg_names
        self.terrain = terrain
        # leg_collisions: thighs and calves collide with the world too (contacts "legs")
        contacts = "legs" if leg_collisions and contacts == "fast" else contacts
        self.model = load_model(
            self.robot, num_terrain_boxes(terrain), contacts=contacts, cone=cone, impratio=impratio
        )
        self.model.opt.timestep = physics_dt
        if solver is not None:
            self.model.opt.solver = getattr(mujoco.mjtSolver, f"mjSOL_{solver.upper()}")
        if iterations is not None:
            self.model.opt.iterations = iterations
        # what the model's own physics settings were and which ones are replaced
        # (pmfsm.envs.physics; recorded in eval JSONs), said once per process
        self.physics_settings = None
        if task is not None:
            from pmfsm.envs import physics
            from pmfsm.envs.robot import model_spec

            self.physics_settings = physics.settings(task, model_spec(self.robot).compile())
            physics.say(self.robot.name, self.physics_settings)
        self.index = RobotIndex.from_model(self.model, self.robot)
        self.nthread = default_nthread() if nthread is None else int(nthread)
        self._batch = mjbatch.Batch(self.model, self.num_envs, nthread=self.nthread)
        self._home_key = self.index.home_key
        # joint targets go to the actuators by id; written whole when they are in order
        self._scatter_ctrl = not self.index.actuators_in_order
        b = self._batch
        # live (N, ...) views of state rows (writable) and of outputs (refreshed each call)
        self._qpos, self._qvel, self._ctrl = b.bind("qpos"), b.bind("qvel"), b.bind("ctrl")
        self._xfrc, self._time = b.bind("xfrc_applied"), b.bind("time")
        self._sensordata = b.bind("sensordata")
        self._actuator_force = b.bind("actuator_force")
        self._geom_xpos = b.bind("geom_xpos")
        self._warning_count = b.warning[:, :, 1]  # [N, mjNWARNING] live counters
        # per-robot model fields
        self._body_ipos = b.expand("body_ipos")
        self._trunk_ipos0 = self.model.body_ipos[self.index.trunk_body_id].copy()
        if len(self.index.step_geom_ids):
            self._geom_pos = b.expand("geom_pos")
            self._geom_size = b.expand("geom_size")
            self._geom_aabb = b.expand("geom_aabb")
            self._geom_rbound = b.expand("geom_rbound")
            self._bvh_aabb = b.expand("bvh_aabb")
            self._bvh_gather, self._bvh_starts = node_ranges(self.index.step_bvh_members)
        nb = len(self.index.step_geom_ids)
        self.course = Courses.flat(self.num_envs, nb)
        self.com_offset = np.zeros((self.num_envs, 3))  # m, trunk CoM shift from the published one
        self.blowups = 0  # robots found unstable since construction
        self._kinematics = None
        self._renderer: mujoco.Renderer | None = None
        self._render_model: mujoco.MjModel | None = None
        self._render_data: mujoco.MjData | None = None
        self.reset(np.ones(self.num_envs, dtype=bool))

    # ------------------------------------------------------------------ reset / step
    def reset(self, mask: np.ndarray, courses: Courses | None = None,
              com_offset: np.ndarray | None = None) -> None:
        """Home pose, zero velocity and time for the robots where mask [N] bool is set, on
        the given courses (`Courses` of n = mask.sum() rows; None: flat) with the trunk's
        centre of mass shifted by com_offset [n, 3] m (None: no shift). Draws nothing:
        pmfsm.envs.randomization draws both (`physics_draws`)."""
        mask = np.asarray(mask, dtype=bool)
        ids = np.flatnonzero(mask).astype(np.int32)
        n = len(ids)
        if n == 0:
            return
        if courses is not None and self.terrain is None:
            raise ValueError("reset(courses=...) needs BatchedSim(terrain=StairsSpec(...))")
        b = self._batch
        b.reset(ids, keyframe=self._home_key, stage=mujoco.mjtStage.mjSTAGE_NONE)
        self._xfrc[ids] = 0.0
        # terrain: write the new (or flat) courses' boxes into these robots' models
        if len(self.index.step_geom_ids):
            courses = Courses.flat(n, self.course.x0.shape[1]) if courses is None else courses
            self.course.assign(mask, courses)
            self._write_boxes(ids, courses)
        offset = np.zeros((n, 3)) if com_offset is None else np.asarray(com_offset, dtype=float)
        self.com_offset[ids] = offset
        self._body_ipos[ids, self.index.trunk_body_id] = self._trunk_ipos0 + offset
        b.set_const(ids)  # invweights follow the new inertia; cheap (~30 µs a robot)
        b.forward(ids)  # derived fields (contacts, foot positions) at the new state

    def _write_boxes(self, ids: np.ndarray, courses: Courses) -> None:
        """Write the boxes of `courses` into robots `ids`' models, with bounding volumes
        that stay valid: each box's own (centred, half-sizes, radius) and, for every node
        of the boxes' tree, the union of the boxes under it (world frame)."""
        centre, size = box_geometry(courses, stairs_width(self.terrain, self.index))
        geoms, rows = self.index.step_geom_ids, ids[:, None]
        self._geom_pos[rows, geoms] = centre
        self._geom_size[rows, geoms] = size
        self._geom_aabb[rows, geoms, :3] = 0.0
        self._geom_aabb[rows, geoms, 3:] = size
        self._geom_rbound[rows, geoms] = np.linalg.norm(size, axis=-1)
        # per node, min/max over its boxes: the boxes gathered node after node, then one
        # reduceat (~40x cheaper than a masked [n, M, K, 3] min/max at N = 64, same values:
        # results/bench/reset.txt)
        lo = np.minimum.reduceat((centre - size)[:, self._bvh_gather], self._bvh_starts, axis=1)
        hi = np.maximum.reduceat((centre + size)[:, self._bvh_gather], self._bvh_starts, axis=1)
        nodes = self.index.step_bvh_nodes
        self._bvh_aabb[rows, nodes, :3] = 0.5 * (lo + hi)
        self._bvh_aabb[rows, nodes, 3:] = 0.5 * (hi - lo)

    def step(self, ctrl: np.ndarray, force: np.ndarray | None = None) -> np.ndarray:
        """Advance every robot one control step (`substeps` physics steps).

        ctrl: [N, 3k] joint position targets (rad) in the robot's joint order and pmfsm's
        convention (mapped to the model's by `index.joint_map`), clamped by MuJoCo to the
        joint ranges.
        force: [N, 3] world-frame force (N) on the trunk's centre of mass, held over the step.
        Returns [N] bool "unstable": NaN/inf state, runaway velocity, a MuJoCo warning or
        error this step. Those robots are left as MuJoCo left them (the env resets them).
        """
        ctrl = self.index.joint_map.to_model(ctrl)
        if self._scatter_ctrl:
            self._ctrl[:, self.index.actuator_ids] = ctrl
        else:
            self._ctrl[:] = ctrl
        trunk_force = self._xfrc[:, self.index.trunk_body_id, :3]
        trunk_force[:] = 0.0 if force is None else force
        warnings_before = self._warning_count.sum(axis=1)
        failed = np.zeros(self.num_envs, dtype=bool)
        try:
            self._batch.step(nstep=self.substeps)
        except mjbatch.SimulationError as err:  # those robots kept their previous state
            failed[err.ids] = True
        unstable = failed | (self._warning_count.sum(axis=1) > warnings_before)
        qvel = self._qvel
        unstable |= ~np.isfinite(self._qpos).all(axis=1) | ~np.isfinite(qvel).all(axis=1)
        with np.errstate(invalid="ignore"):
            unstable |= (np.abs(qvel) > MAX_QVEL).any(axis=1)
        self.blowups += int(unstable.sum())
        return unstable

    # ------------------------------------------------------------------ state (copies)
    @property
    def base_pos(self) -> np.ndarray:  # [N, 3] m, world
        return self._qpos[:, 0:3].copy()

    @property
    def base_quat(self) -> np.ndarray:  # [N, 4] (w, x, y, z), body -> world
        return self._qpos[:, 3:7].copy()

    @property
    def base_linvel(self) -> np.ndarray:  # [N, 3] m/s, world frame (free joint's qvel)
        return self._qvel[:, 0:3].copy()

    @property
    def base_angvel(self) -> np.ndarray:  # [N, 3] rad/s, body frame (free joint's qvel)
        return self._qvel[:, 3:6].copy()

    @property
    def joint_pos(self) -> np.ndarray:  # [N, 3k] rad, robot joint order, pmfsm's convention
        return self.index.joint_map.from_model(self._qpos[:, self.index.qpos_adr])

    @property
    def joint_torque(self) -> np.ndarray:  # [N, 3k] N·m, servo output of the last substep
        return self.index.joint_map.torque_from_model(self._actuator_force[:, self.index.actuator_ids])

    @property
    def foot_contact(self) -> np.ndarray:  # [N, k] bool, robot leg order
        return self.foot_force > self.index.contact_force

    @property
    def foot_force(self) -> np.ndarray:  # [N, k] N, normal force on each foot
        index = self.index
        if index.touch_only:  # one touch sensor per foot
            return self._sensordata[:, index.contact_adr[:, 0]]
        # the foot geom's contacts with the terrain: [N, k, M] slots' normals, summed
        return (self._sensordata[:, index.contact_adr] * index.contact_weight).sum(axis=-1)

    @property
    def foot_pos(self) -> np.ndarray:  # [N, k, 3] m, world, foot sphere centres
        return self._geom_xpos[:, self.index.foot_geom_ids]

    @property
    def time(self) -> np.ndarray:  # [N] s since each robot's reset
        return self._time.copy()

    @property
    def kinematics(self):
        """`pmfsm.runtime.LegKinematics` read from the model (imports torch on first use)."""
        if self._kinematics is None:
            self._kinematics = leg_kinematics(self.index)
        return self._kinematics

    # live, writable views for tests and tools: write, then call forward()
    @property
    def state(self) -> np.ndarray:
        """[N, nstate] every robot's full integration state row (mjSTATE_INTEGRATION)."""
        return self._batch.state

    @property
    def qpos(self) -> np.ndarray:  # [N, nq] live view
        return self._qpos

    @property
    def qvel(self) -> np.ndarray:  # [N, nv] live view
        return self._qvel

    @property
    def ctrl(self) -> np.ndarray:  # [N, nu] live view, the model's actuator order
        return self._ctrl

    def per_robot_model_field(self, name: str) -> np.ndarray:
        """[N, ...] writable per-robot values of an MjModel field (`Batch.expand`), e.g.
        "geom_friction"; fields mj_setConst reads take effect at the next reset."""
        return self._batch.expand(name)

    def forward(self, mask: np.ndarray | None = None) -> None:
        """Recompute derived quantities (contacts, foot positions) after writing state."""
        self._batch.forward(None if mask is None else np.flatnonzero(mask).astype(np.int32))

    # ------------------------------------------------------------------ rendering
    def render(self, index: int, width: int = 640, height: int = 480, camera: str | int | None = "track") -> np.ndarray:
        """[H, W, 3] uint8 offscreen image of robot `index` with its own course."""
        # one model and data reused across frames, overwritten with robot `index`'s
        if self._render_model is None:
            self._render_model = self._batch.get_model(index)
            self._render_data = mujoco.MjData(self._render_model)
        model = self._batch.get_model(index, self._render_model)
        data = self._batch.get_data(index, self._render_data)
        mujoco.mj_forward(model, data)
        r = self._renderer
        if r is None or r.width != width or r.height != height:
            if r is not None:
                r.close()
            try:
                r = self._renderer = mujoco.Renderer(model, height, width)
            except Exception as exc:  # no GL platform: say how to get one
                raise RuntimeError(
                    f"offscreen rendering failed ({exc}); set MUJOCO_GL=egl or osmesa before starting Python"
                ) from exc
        r._model = model  # the renderer's scene follows this robot's model (its stairs)
        r.update_scene(data, camera=-1 if camera is None else camera)
        return r.render().copy()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def node_ranges(members: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For members [M, K] (box k lies under tree node m): the box indices node after node
    (`gather`, [sum of members]) and where each node's run starts in it (`starts`, [M]),
    for `np.minimum.reduceat(x[:, gather], starts, axis=1)`. Every node holds a box."""
    counts = members.sum(axis=1)
    if counts.min(initial=1) < 1:
        raise ValueError("a bounding-volume node of the stairs body holds no box")
    _, gather = np.nonzero(members)  # row-major: node 0's boxes, then node 1's, ...
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    return gather, starts


def num_terrain_boxes(terrain: StairsSpec | None) -> int:
    return 0 if terrain is None else num_boxes(terrain)


def default_nthread() -> int:
    """Threads for the batch: $PMFSM_SIM_THREADS if set (an experiment's Ray task sets it
    to the CPUs it reserved for the run), else the CPUs this process may use."""
    from pmfsm.envs.threads import sim_threads_from_env

    threads = sim_threads_from_env()
    if threads is not None:
        return threads
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)
