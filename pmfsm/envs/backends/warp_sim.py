"""`WarpSim`: N legged robots on MuJoCo Warp (`mujoco_warp`), the `warp` physics backend.

The same compiled model as `BatchedSim` (`pmfsm.envs.robot.load_model`: the A1 and the
stairs boxes) is put on a Warp device once (`mjw.put_model`, `mjw.make_data(nworld=N)`).
State and model arrays are exposed as torch tensors sharing the Warp memory
(`wp.to_torch`), so ctrl, pushes and per-robot geometry are written, and state read, on
the physics device with no copy and no host round trip. The substeps of a control step are
one captured Warp graph (a CUDA graph on a GPU, ordered against torch's stream by events).

Per-robot terrain and CoM: MuJoCo Warp takes per-world model fields (`put_model`'s
`batch_sizes`: fields whose leading dimension is `*` get one row per world). The stairs
boxes' `geom_pos`, `geom_size`, `geom_aabb`, `geom_rbound` (the broad phase reads the last
two per world) and the trunk's `body_ipos` are batched, as `BatchedSim` expands them;
`mjw.set_const` refreshes the invweights after a CoM change as `mj_setConst` does.
MuJoCo Warp computes the world pose of geoms welded to the world once, in `make_data`, so
the boxes' `geom_xpos` rows are written too.

Differences from `BatchedSim` (docs/scaling.md): float32; no MuJoCo warnings, an
overflow of the contact/constraint buffers (`d.overflow`) counts as unstable instead;
`forward` recomputes every robot (a reset keeps the other robots' read-outs as they were).
"""
from __future__ import annotations

import contextlib

import numpy as np
import torch

from pmfsm import assets
from pmfsm.envs.backends.course_tensors import CourseTensors
from pmfsm.envs.backends.readout import TorchReadout
from pmfsm.envs.robot import RobotIndex, as_robot, leg_kinematics, load_model, stairs_width
from pmfsm.envs.sim import MAX_QVEL, num_terrain_boxes
from pmfsm.envs.task import StairsSpec
from pmfsm.envs.terrain import Courses, box_geometry

# per-robot model fields: the trunk's CoM and what set_const derives from it, friction
BODY_FIELDS = ("body_ipos", "body_invweight0", "dof_invweight0", "actuator_acc0", "geom_friction")
BOX_FIELDS = ("geom_pos", "geom_size", "geom_aabb", "geom_rbound")  # the stairs boxes
NCONMAX = 64  # contacts per robot: feet and trunk (and shins) on the floor and step edges
NJMAX = 192  # constraint rows per robot: 4 per pyramidal contact, plus joint limits


def import_warp():
    """(warp, mujoco_warp), Warp initialised quietly; a UserError when not installed."""
    try:
        import warp as wp
    except ImportError:
        from pmfsm.errors import UserError

        raise UserError("the warp backend needs MuJoCo Warp, which is not installed",
                        hint="pip install 'pmfsm[warp]'  (mujoco-warp and warp-lang)") from None
    # no banner or per-module compile lines on stdout (warp >= 1.10: log_level)
    wp.config.quiet = True
    if hasattr(wp, "LOG_WARNING"):
        wp.config.log_level = wp.LOG_WARNING
    import mujoco_warp as mjw

    wp.init()
    return wp, mjw


class WarpSim(TorchReadout):
    """N robots on one Warp device; read-outs are live [N, ...] float32 torch tensors."""

    def __init__(self, robot=assets.DEFAULT_ROBOT, num_envs: int = 16,
                 control_dt: float = 0.025, physics_dt: float = 0.005,
                 terrain: StairsSpec | None = None, leg_collisions: bool = False,
                 device: str | torch.device = "cpu"):
        substeps = round(control_dt / physics_dt)
        if substeps < 1 or abs(substeps * physics_dt - control_dt) > 1e-9:
            raise ValueError(f"control_dt ({control_dt} s) must be a whole multiple of "
                             f"physics_dt ({physics_dt} s)")
        self._wp, self._mjw = import_warp()
        self.num_envs, self.substeps = int(num_envs), substeps
        self.control_dt, self.physics_dt = control_dt, physics_dt
        self.robot = as_robot(robot)  # a RobotSpec, or a robot file's stock name / path
        self.leg_names, self.terrain = self.robot.leg_names, terrain
        self.model = load_model(self.robot, num_terrain_boxes(terrain),
                                contacts="legs" if leg_collisions else "fast")
        self.model.opt.timestep = physics_dt
        self.index = RobotIndex.from_model(self.model, self.robot)
        self.device = torch.device(device)
        self._wp_device = self._wp.device_from_torch(self.device)
        self._has_boxes = len(self.index.step_geom_ids) > 0
        self._batched = BODY_FIELDS + (BOX_FIELDS if self._has_boxes else ())
        with self._wp.ScopedDevice(self._wp_device):
            self._m = self._mjw.put_model(self.model, batch_sizes={f: self.num_envs for f in self._batched})
            self._d = self._mjw.make_data(self.model, nworld=self.num_envs, nconmax=NCONMAX, njmax=NJMAX)
        self._bind_views()
        self._graph = None  # the substeps of a control step, captured at the first step
        self._stream = self._wp.Stream(self._wp_device) if self._wp_device.is_cuda else None
        with self._on_warp_stream():  # compile (or load) every kernel before any capture
            self._mjw.step(self._m, self._d)
        self.course = Courses.flat(self.num_envs, len(self.index.step_geom_ids))
        self._course = CourseTensors(self.course, self.device)
        self.com_offset = np.zeros((self.num_envs, 3))  # m, trunk CoM shift
        self._blowups = torch.zeros((), dtype=torch.long, device=self.device)
        self._kinematics = None
        self.reset(np.ones(self.num_envs, dtype=bool))

    def _bind_views(self) -> None:
        """Torch views (shared memory) of the Warp arrays the env reads and writes."""
        t, d, m, idx, dev = self._wp.to_torch, self._d, self._m, self.index, self.device
        self.qpos, self.qvel, self._ctrl = t(d.qpos), t(d.qvel), t(d.ctrl)  # [N,nq] [N,nv] [N,nu]
        self._xfrc = t(d.xfrc_applied)  # [N, nbody, 6]: force (N), then torque (N·m), world
        self._sensordata, self._actuator_force = t(d.sensordata), t(d.actuator_force)
        self._geom_xpos, self._time, self._overflow = t(d.geom_xpos), t(d.time), t(d.overflow)
        self._fields = {name: t(getattr(m, name)) for name in self._batched}  # [N, ...]
        self._bind_index(idx, dev)
        as_index = lambda a: torch.as_tensor(np.asarray(a), dtype=torch.long, device=dev)  # noqa: E731
        self._foot_geoms, self._step_geoms = as_index(idx.foot_geom_ids), as_index(idx.step_geom_ids)
        self._trunk_ipos0 = torch.as_tensor(self.model.body_ipos[idx.trunk_body_id],
                                            dtype=torch.float32, device=dev)
        self._home_key = idx.home_key
        self._actuators = None if idx.actuators_in_order else as_index(idx.actuator_ids)

    @contextlib.contextmanager
    def _on_warp_stream(self):
        """Warp calls on the physics device (the default one may be another). CUDA: on
        Warp's own stream, after torch's pending work and before torch's next (events, no
        host sync). CPU: nothing to order."""
        if self._stream is None:
            with self._wp.ScopedDevice(self._wp_device):
                yield
            return
        torch_stream = self._wp.stream_from_torch(self.device)
        self._stream.wait_stream(torch_stream)
        with self._wp.ScopedDevice(self._wp_device), self._wp.ScopedStream(self._stream):
            yield
        torch_stream.wait_stream(self._stream)

    # ------------------------------------------------------------------ reset / step
    def reset(self, mask: np.ndarray, courses: Courses | None = None,
              com_offset: np.ndarray | None = None) -> None:
        """Home pose, zero velocity and time for masked robots, on `courses` (n rows, None:
        flat) with trunk CoM offsets com_offset [n, 3] m (None: none), as `BatchedSim.reset`."""
        mask = np.asarray(mask, dtype=bool)
        ids = np.flatnonzero(mask)
        if len(ids) == 0:
            return
        if courses is not None and self.terrain is None:
            raise ValueError("reset(courses=...) needs WarpSim(terrain=StairsSpec(...))")
        dev = self.device
        ids_t, mask_t = torch.as_tensor(ids, device=dev), torch.as_tensor(mask, device=dev)
        kept = [t.clone() for t in self._readouts()]  # the other robots' outputs, restored below
        key = torch.where(mask_t, self._home_key, -1).to(torch.int32)
        with self._on_warp_stream():
            self._mjw.reset_data_keyframe(self._m, self._d, self._wp.from_torch(key))
        self._xfrc[ids_t] = 0.0
        if self._has_boxes:
            n_box = len(self.index.step_geom_ids)
            courses = Courses.flat(len(ids), n_box) if courses is None else courses
            self.course.assign(mask, courses)
            self._course.assign(ids_t, courses)
            self._write_boxes(ids_t, courses)
        offset = np.zeros((len(ids), 3)) if com_offset is None else np.asarray(com_offset, dtype=float)
        refresh_const = com_offset is not None or bool(self.com_offset[ids].any())
        self.com_offset[ids] = offset
        trunk = self.index.trunk_body_id
        self._fields["body_ipos"][ids_t, trunk] = self._trunk_ipos0 + torch.as_tensor(
            offset, dtype=torch.float32, device=dev)
        with self._on_warp_stream():
            if refresh_const:  # invweights at qpos0 for the new inertia (every robot)
                self._mjw.set_const(self._m, self._d, groups=self._mjw.SetConstGroup.INERT0,
                                    restore=False)
            self._mjw.forward(self._m, self._d)
        for now, before in zip(self._readouts(), kept):
            now.copy_(torch.where(mask_t.view(-1, *[1] * (now.dim() - 1)), now, before))

    def _readouts(self) -> tuple[torch.Tensor, ...]:
        """The derived outputs the env reads (touch sensors, servo torques, geom poses)."""
        return self._sensordata, self._actuator_force, self._geom_xpos

    def _write_boxes(self, ids: torch.Tensor, courses: Courses) -> None:
        """The courses' boxes into robots `ids`' rows of the batched geom fields, with
        their bounds (centred box, half-sizes, bounding radius: the broad phase's)."""
        centre, size = box_geometry(courses, stairs_width(self.terrain, self.index))
        as_t = lambda a: torch.as_tensor(a, dtype=torch.float32, device=self.device)  # noqa: E731
        centre, size = as_t(centre), as_t(size)
        rows, geoms, f = ids[:, None], self._step_geoms[None, :], self._fields
        f["geom_pos"][rows, geoms] = centre
        f["geom_size"][rows, geoms] = size
        f["geom_aabb"][rows, geoms, 0] = 0.0
        f["geom_aabb"][rows, geoms, 1] = size
        f["geom_rbound"][rows, geoms] = torch.linalg.vector_norm(size, dim=-1)
        # MuJoCo Warp places geoms welded to the world once (make_data), never in a step:
        # the boxes' world positions are written here (their body sits at the origin,
        # unrotated, so world = local; geom_xmat stays the identity)
        self._geom_xpos[rows, geoms] = centre

    def step(self, ctrl: torch.Tensor, force: torch.Tensor | None = None) -> torch.Tensor:
        """One control step (`substeps` physics steps); returns [N] bool "unstable"
        (non-finite or runaway state, a buffer overflow). ctrl [N,3k] rad in the robot's joint
        order and pmfsm's convention (mapped to the model's: `index.joint_map`), force [N,3] N."""
        ctrl = self.index.joint_map.to_model(ctrl.detach())
        if self._actuators is None:
            self._ctrl.copy_(ctrl.detach())
        else:
            self._ctrl.index_copy_(1, self._actuators, ctrl.detach().to(self._ctrl.dtype))
        trunk_force = self._xfrc[:, self.index.trunk_body_id, :3]
        if force is None:
            trunk_force.zero_()
        else:
            trunk_force.copy_(force)
        with self._on_warp_stream():
            self._advance()
        qpos, qvel = self.qpos, self.qvel
        unstable = ~(torch.isfinite(qpos).all(1) & torch.isfinite(qvel).all(1))
        unstable |= (qvel.abs() > MAX_QVEL).any(1) | (self._overflow != 0)
        self._blowups += unstable.sum()
        return unstable

    def _advance(self) -> None:
        """`substeps` physics steps, replayed from one captured Warp graph (CUDA and CPU:
        on the CPU replaying measured 2.4x the rate of launching kernels from Python, with
        the same results)."""
        if self._graph is None:
            with self._wp.ScopedCapture(device=self._wp_device, stream=self._stream) as capture:
                for _ in range(self.substeps):
                    self._mjw.step(self._m, self._d)
            self._graph = capture.graph
        self._wp.capture_launch(self._graph, stream=self._stream)

    def forward(self, mask=None) -> None:
        """Recompute derived quantities of every robot after writing state (`mask` is
        accepted for BatchedSim's signature; Warp recomputes all worlds)."""
        with self._on_warp_stream():
            self._mjw.forward(self._m, self._d)

    # ------------------------------------------------------------------ read-outs
    def ground_height(self, x: torch.Tensor) -> torch.Tensor:  # [N] m
        return self._course.height_at(x)

    def per_robot_model_field(self, name: str) -> torch.Tensor:
        """[N, ...] writable per-robot rows of a batched model field (BODY_FIELDS, and
        BOX_FIELDS on stairs); read by the next step."""
        if name not in self._fields:
            raise ValueError(f"{name} is not a per-robot field of the warp backend "
                             f"(those are {', '.join(self._fields)})")
        return self._fields[name]

    @property
    def foot_pos(self) -> torch.Tensor:  # [N, k, 3] m, world
        return self._geom_xpos.index_select(1, self._foot_geoms)

    @property
    def time(self) -> torch.Tensor:  # [N] s since each robot's reset
        return self._time

    @property
    def blowups(self) -> int:
        return int(self._blowups)

    @property
    def kinematics(self):
        if self._kinematics is None:
            self._kinematics = leg_kinematics(self.index)
        return self._kinematics

    def render(self, *args, **kwargs):
        from pmfsm.errors import UserError

        raise UserError("rendering needs the mujoco backend", hint="drop --backend warp to record video")

    def close(self) -> None:
        pass
