"""Reading a robot's model: compile it (with the stairs boxes), and find its indices.

A robot is a file (`envs/robots/<name>.yaml`, `pmfsm.envs.robot_spec`) naming its MJCF
and, by MJCF name, its trunk, legs, joints, actuators, feet and touch sensors.
`load_model` compiles the MJCF through `mujoco.MjSpec`, adding a fixed number of stairs
boxes in one static body (rewritten per robot at reset, with their bounding volumes:
`pmfsm.envs.sim`), and optionally the slower contact settings the benchmark compares
against; then checks every name of the robot file against the model, each failure located
in the robot file. `RobotIndex` gathers, in the robot file's leg order (per leg abduction,
hip, knee), every address the simulation layer reads. Units: m, kg, rad.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from pmfsm import assets
from pmfsm.envs.robot_spec import STAIRS_WIDTH_PER_LEG_LENGTH, RobotSpec, load_robot
from pmfsm.envs.terrain import HIDDEN_Z  # m: where unused stairs boxes wait


def _no_log_file() -> None:
    """MuJoCo writes each warning to MUJOCO_LOG.TXT in the working folder by default: a
    file outside the run, in whatever folder pmfsm was started from (issue 22). The
    warnings still reach the console and the per-robot counters the simulator reads
    (`MjData.warning`, pmfsm.envs.sim); only the file is switched off."""
    config = getattr(mujoco, "MjLogConfig", None)
    if config is None:  # MuJoCo before 4: no log settings
        return
    current = config.get()
    current.logto_file = False
    current.set()


_no_log_file()  # on the first import of mujoco through pmfsm, before any model is built

STEP_PREFIX = "terrain_step_"
STEPS_BODY = "terrain_steps"
HOME_CLEARANCE = (-0.005, 0.03)  # m: lowest foot's bottom above the ground at the home pose

CONTACT_MODES = ("fast", "legs", "all")  # fast: feet + trunk vs world; legs: also thighs
# and calves vs world (shins hit stair edges); all: every geom collides with everything
CONES = ("pyramidal", "elliptic")


def as_robot(robot: RobotSpec | str | Path = assets.DEFAULT_ROBOT) -> RobotSpec:
    """A RobotSpec, or the robot file of a stock name / path (pmfsm.envs.robot_spec)."""
    return robot if isinstance(robot, RobotSpec) else load_robot(robot)


def load_model(
    robot: RobotSpec | str | Path = assets.DEFAULT_ROBOT,
    num_steps: int = 0,
    contacts: str = "fast",
    cone: str = "pyramidal",
    impratio: float = 1.0,
) -> mujoco.MjModel:
    """Compile the robot's MJCF with `num_steps` hidden stairs boxes (one static body).

    `contacts="all"` makes every robot geom collide with the world and with the other
    legs (the published description's behaviour); `cone`/`impratio` set the friction
    cone. The defaults are the fast settings the project uses.
    """
    if contacts not in CONTACT_MODES:
        raise ValueError(f"contacts must be one of {CONTACT_MODES}, got {contacts!r}")
    if cone not in CONES:
        raise ValueError(f"cone must be one of {CONES}, got {cone!r}")
    robot = as_robot(robot)
    xml_path = robot.mjcf_path()
    spec = _read_model(robot, xml_path)
    spec.option.cone = (
        mujoco.mjtCone.mjCONE_PYRAMIDAL if cone == "pyramidal" else mujoco.mjtCone.mjCONE_ELLIPTIC
    )
    spec.option.impratio = impratio
    floor = spec.geom("floor")
    if num_steps:
        # one static body holds every box: a body per box would cost ~25 % of the physics
        # rate in kinematics and broad phase (measured). Identity inertial frame at the
        # origin, so that the body's bounding-volume tree is in world coordinates.
        body = spec.worldbody.add_body(
            name=STEPS_BODY, pos=[0.0, 0.0, 0.0], mass=1.0, inertia=[1.0, 1.0, 1.0],
            explicitinertial=True,
        )
        for k in range(num_steps):  # laid out along x in slot order, as courses are
            body.add_geom(
                name=f"{STEP_PREFIX}{k}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                pos=[k + 0.5, 0.0, HIDDEN_Z],
                size=[0.5, 0.5, 0.05],  # rewritten per robot at reset
                contype=floor.contype,
                conaffinity=floor.conaffinity,
                condim=floor.condim,
                friction=floor.friction,
                material="step",
            )
    if contacts == "all":
        for geom in spec.geoms:
            geom.contype, geom.conaffinity = 1, 1
    elif contacts == "legs":  # the capsules of thighs and calves, like the trunk and feet
        leg_bodies = _leg_bodies(spec, robot)
        for geom in spec.geoms:
            if geom.type == mujoco.mjtGeom.mjGEOM_CAPSULE and geom.parent.name in leg_bodies:
                geom.contype, geom.conaffinity = 1, 0
    try:
        model = spec.compile()
    except ValueError as exc:
        raise _model_error(robot, f"MuJoCo cannot compile it ({_first_line(exc)})") from None
    check_model(model, robot)
    return model


def _leg_bodies(spec: mujoco.MjSpec, robot: RobotSpec) -> set[str]:
    """Names of the bodies that carry the legs' hip and knee joints (thighs and calves)."""
    names = set()
    for leg in robot.legs.values():
        for joint in (leg.joints.hip, leg.joints.knee):
            found = spec.joint(joint)
            if found is not None:
                names.add(found.parent.name)
    return names


def _first_line(exc: Exception) -> str:
    return (str(exc).strip().splitlines() or [type(exc).__name__])[0][:160]


def _model_error(robot: RobotSpec, why: str):
    """A located error at the robot file's `mjcf:` line."""
    return robot.error(f"robot model {robot.mjcf_path()}: {why}", "mjcf", code="E010",
                       hint="the MJCF beside the robot file (docs/robots.md)")


def _read_model(robot: RobotSpec, xml_path: Path) -> mujoco.MjSpec:
    """The model's MjSpec (from the robot's stored MJCF text if it has one, else the
    file), with a located error when it is not a MuJoCo model."""
    if not robot.mjcf_text and not xml_path.is_file():
        raise _model_error(robot, "a folder, not a file" if xml_path.is_dir() else "no such file")
    try:
        spec = (mujoco.MjSpec.from_string(robot.mjcf_text) if robot.mjcf_text
                else mujoco.MjSpec.from_file(str(xml_path)))
    except ValueError as exc:  # XML syntax, unknown elements, missing meshes
        raise _model_error(robot, f"not a valid MuJoCo XML model ({_first_line(exc)})") from None
    if spec.geom("floor") is None:
        raise _model_error(robot, "no geom named 'floor' (the ground the terrain copies)")
    return spec


_KINDS = {"joints": mujoco.mjtObj.mjOBJ_JOINT, "actuators": mujoco.mjtObj.mjOBJ_ACTUATOR,
          "foot": mujoco.mjtObj.mjOBJ_GEOM, "contact": mujoco.mjtObj.mjOBJ_SENSOR}


def check_model(model: mujoco.MjModel, robot: RobotSpec) -> None:
    """Every name of the robot file is in the model, of the right kind; each joint has
    one position actuator; the trunk is free; the feet reach the ground at home. All
    problems at once, each located at its key in the robot file."""
    from pmfsm.envs.robot_spec import RobotError

    problems = []

    def missing(kind, name, *loc, what):
        if mujoco.mj_name2id(model, kind, name) < 0:
            line, col, _ = robot.where(*loc, value=True)
            problems.append((line, col, f"the model {robot.mjcf} has no {what} {name!r}", "E009",
                             None))
            return True
        return False

    trunk_missing = missing(mujoco.mjtObj.mjOBJ_BODY, robot.trunk, "trunk", what="body")
    missing(mujoco.mjtObj.mjOBJ_SITE, robot.imu, "imu", what="site")
    missing(mujoco.mjtObj.mjOBJ_KEY, robot.home, "home", what="keyframe")
    for leg, parts in robot.legs.items():
        for role, name in zip(("abduction", "hip", "knee"), parts.joints.ordered()):
            if not missing(_KINDS["joints"], name, "legs", leg, "joints", role, what="joint") \
                    and parts.actuators is None:
                _actuator_of(model, model.joint(name).id, robot, ("legs", leg, "joints", role),
                             problems)
        if parts.actuators is not None:
            for role, name in zip(("abduction", "hip", "knee"), parts.actuators.ordered()):
                missing(_KINDS["actuators"], name, "legs", leg, "actuators", role,
                        what="actuator")
        missing(_KINDS["foot"], parts.foot, "legs", leg, "foot", what="geom")
        missing(_KINDS["contact"], parts.contact, "legs", leg, "contact", what="sensor")
    if not trunk_missing:
        trunk = model.body(robot.trunk).id
        free = model.body_jntadr[trunk]
        if free < 0 or model.jnt_type[free] != mujoco.mjtJoint.mjJNT_FREE or \
                model.jnt_qposadr[free] != 0:
            line, col, _ = robot.where("trunk")
            problems.append((line, col, f"body {robot.trunk!r} must hold the model's first "
                             "joint, a free joint", "E010", None))
    if problems:
        raise RobotError("robot", robot.source, sorted(set(problems)), robot.text)
    _check_home(model, robot)


def _check_home(model: mujoco.MjModel, robot: RobotSpec) -> None:
    """At the home keyframe the lowest foot's bottom is on the ground (HOME_CLEARANCE):
    a robot spawned in the air drops, one spawned in the floor explodes."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.keyframe(robot.home).id)
    mujoco.mj_kinematics(model, data)
    feet = [model.geom(leg.foot).id for leg in robot.legs.values()]
    bottom = float(np.min(data.geom_xpos[feet, 2] - model.geom_size[feet, 0]))
    lo, hi = HOME_CLEARANCE
    if not lo <= bottom <= hi:
        raise robot.error(f"at keyframe {robot.home!r} the lowest foot's bottom is {bottom:+.3f} m "
                          f"above the ground; it must lie in [{lo:+.3f}, {hi:+.3f}] m", "home",
                          hint="set the keyframe's trunk height (qpos[2]) so the feet touch")


@dataclass(frozen=True)
class RobotIndex:
    """Addresses into one compiled model, every per-joint array in the robot file's order
    (k legs x (abduction, hip, knee)), every per-leg array in its leg order."""

    leg_names: tuple[str, ...]  # [k]
    joint_names: tuple[str, ...]  # [3k] MJCF joint names
    qpos_adr: np.ndarray  # [3k] int: joint angles in qpos
    dof_adr: np.ndarray  # [3k] int: joint velocities in qvel
    actuator_ids: np.ndarray  # [3k] int: position servo of each joint
    touch_adr: np.ndarray  # [k] int: touch sensor of each foot in sensordata
    foot_geom_ids: np.ndarray  # [k] int
    trunk_body_id: int
    home_key: int  # the home keyframe's id
    step_geom_ids: np.ndarray  # [K] int: the stairs boxes, in course slot order
    step_bvh_nodes: np.ndarray  # [M] int: nodes of the boxes' body's bounding-volume tree
    step_bvh_members: np.ndarray  # [M, K] bool: which boxes lie under each node
    home_qpos: np.ndarray  # [nq] from the home keyframe
    home_ctrl: np.ndarray  # [nu] the keyframe's, in the model's actuator order
    joint_lower: np.ndarray  # [3k] rad
    joint_upper: np.ndarray  # [3k] rad
    thigh_length: float  # m: hip joint -> knee joint
    calf_length: float  # m: knee joint -> foot centre
    total_mass: float  # kg
    contact_force: float  # N: contact flag threshold on the touch sensors

    @property
    def num_legs(self) -> int:
        return len(self.leg_names)

    @property
    def actuators_in_order(self) -> bool:
        """The actuators are the model's all, declared in the robot's joint order (the
        A1's): ctrl is then written whole, with no scatter."""
        return bool(np.array_equal(self.actuator_ids, np.arange(len(self.home_ctrl))))

    @classmethod
    def from_model(cls, model: mujoco.MjModel, robot: RobotSpec | str | Path = assets.DEFAULT_ROBOT
                   ) -> "RobotIndex":
        robot = as_robot(robot)
        legs = list(robot.legs.values())
        jnt_ids = np.array([model.joint(name).id for name in robot.joint_names])
        if any(leg.actuators is None for leg in legs):
            by_joint = [_actuator_of(model, j, robot) for j in jnt_ids]
        act_ids = np.array([
            model.actuator(name).id if leg.actuators is not None else by_joint[3 * i + r]
            for i, leg in enumerate(legs)
            for r, name in enumerate(leg.actuators.ordered() if leg.actuators else ("",) * 3)
        ], dtype=np.int64)
        touch_adr = np.array([model.sensor_adr[model.sensor(leg.contact).id] for leg in legs])
        foot_ids = np.array([model.geom(leg.foot).id for leg in legs])
        trunk = model.body(robot.trunk).id
        step_geoms = np.array(
            [g for g in range(model.ngeom) if model.geom(g).name.startswith(STEP_PREFIX)], dtype=np.int64
        )
        nodes, members = _bvh_membership(model, step_geoms)
        key = model.keyframe(robot.home)
        thigh, calf = _leg_lengths(model, robot, jnt_ids, foot_ids)
        return cls(
            leg_names=robot.leg_names,
            joint_names=robot.joint_names,
            qpos_adr=model.jnt_qposadr[jnt_ids].copy(),
            dof_adr=model.jnt_dofadr[jnt_ids].copy(),
            actuator_ids=act_ids,
            touch_adr=touch_adr,
            foot_geom_ids=foot_ids,
            trunk_body_id=trunk,
            home_key=int(key.id),
            step_geom_ids=step_geoms,
            step_bvh_nodes=nodes,
            step_bvh_members=members,
            home_qpos=key.qpos.copy(),
            home_ctrl=key.ctrl.copy(),
            joint_lower=model.jnt_range[jnt_ids, 0].copy(),
            joint_upper=model.jnt_range[jnt_ids, 1].copy(),
            thigh_length=thigh,
            calf_length=calf,
            total_mass=float(model.body_subtreemass[trunk]),
            contact_force=robot.contact_force,
        )


def _leg_lengths(model, robot: RobotSpec, jnt_ids: np.ndarray, foot_ids: np.ndarray
                 ) -> tuple[float, float]:
    """(thigh, calf) m: declared in the robot file, else from the model at qpos0 (hip
    joint -> knee joint, knee joint -> foot centre), which must agree on every leg (the
    kinematics take one pair)."""
    thighs, calves = [], []
    for leg in range(len(foot_ids)):
        hip, knee = jnt_ids[3 * leg + 1], jnt_ids[3 * leg + 2]
        knee_body, hip_body = model.jnt_bodyid[knee], model.jnt_bodyid[hip]
        if model.body_parentid[knee_body] != hip_body or model.geom_bodyid[foot_ids[leg]] != knee_body:
            thighs.append(np.nan), calves.append(np.nan)  # not a chain: must be declared
            continue
        # in the thigh body's frame (identity joint frames at qpos0, as MJCF writes legs)
        thighs.append(float(np.linalg.norm(model.body_pos[knee_body] + model.jnt_pos[knee]
                                           - model.jnt_pos[hip])))
        calves.append(float(np.linalg.norm(model.geom_pos[foot_ids[leg]] - model.jnt_pos[knee])))
    out = []
    for name, declared, measured in (("thigh", robot.geometry.thigh, thighs),
                                     ("calf", robot.geometry.calf, calves)):
        if declared is not None:
            out.append(float(declared))
            continue
        if not np.isfinite(measured).all() or np.ptp(measured) > 1e-6:
            raise robot.error(
                f"cannot read one {name} length from the model (per leg: "
                + ", ".join(f"{v:.4f}" for v in measured) + " m)", "legs",
                hint=f"declare it: `geometry: {{{name}: LENGTH_M}}` (the kinematics take one "
                     "thigh and one calf length for every leg)")
        out.append(measured[0])
    return out[0], out[1]


def _bvh_membership(model: mujoco.MjModel, step_geoms: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Global indices of the stairs body's tree nodes, and for each node the boxes (slots)
    of its subtree: a node's box must bound theirs (pmfsm.envs.sim rewrites them)."""
    if len(step_geoms) == 0:
        return np.zeros(0, dtype=np.int64), np.zeros((0, 0), dtype=bool)
    body = model.body(STEPS_BODY).id
    adr, num = int(model.body_bvhadr[body]), int(model.body_bvhnum[body])
    slot = {int(g): k for k, g in enumerate(step_geoms)}
    members = np.zeros((num, len(step_geoms)), dtype=bool)
    for node in range(num - 1, -1, -1):  # children come after their parent
        left, right = model.bvh_child[adr + node]
        if left < 0 and right < 0:
            members[node, slot[int(model.bvh_nodeid[adr + node])]] = True
        for child in (left, right):
            if child >= 0:
                members[node] |= members[child]
    return np.arange(adr, adr + num, dtype=np.int64), members


def _actuator_of(model: mujoco.MjModel, joint_id: int, robot: RobotSpec,
                 loc: tuple | None = None, problems: list | None = None) -> int:
    """The one actuator that drives joint `joint_id` (robot files that leave `actuators`
    out); a located problem when there is none or several."""
    hits = np.flatnonzero(
        (model.actuator_trntype == mujoco.mjtTrn.mjTRN_JOINT) & (model.actuator_trnid[:, 0] == joint_id)
    )
    if len(hits) != 1:
        message = (f"joint {model.joint(joint_id).name!r} needs exactly one actuator, the model "
                   f"has {len(hits)}")
        if problems is None:
            raise robot.error(message, "legs")
        problems.append((*robot.where(*loc)[:2], message, "E010",
                         "name it: `actuators: {abduction: ..., hip: ..., knee: ...}`"))
        return -1
    return int(hits[0])


def stairs_width(terrain, index: RobotIndex) -> float:
    """m across y of a stairs course: the task's (`terrain.stairs.width`), else
    STAIRS_WIDTH_PER_LEG_LENGTH leg lengths of this robot (A1: 10 x 0.4 = 4 m)."""
    width = getattr(terrain, "width", None)
    if width is not None:
        return float(width)
    return STAIRS_WIDTH_PER_LEG_LENGTH * (index.thigh_length + index.calf_length)


def leg_kinematics(index: RobotIndex):
    """`pmfsm.runtime.LegKinematics` from the model: lengths, home pose, joint limits [k,3]."""
    import torch

    from pmfsm.runtime import LegKinematics

    def per_leg(values: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(values.reshape(index.num_legs, 3), dtype=torch.float32)

    return LegKinematics(
        thigh=index.thigh_length,
        calf=index.calf_length,
        nominal=per_leg(index.home_qpos[index.qpos_adr]),
        lower=per_leg(index.joint_lower),
        upper=per_leg(index.joint_upper),
    )
