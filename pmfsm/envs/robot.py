"""Reading a robot's model: compile it (with the stairs boxes), and find its indices.

A robot is a file (`envs/robots/<name>.yaml`, `pmfsm.envs.robot_spec`) naming its MJCF
and, by MJCF name, its trunk, legs, joints, actuators and feet (touch sensors optional).
`load_model` compiles the model's self-contained text (`pmfsm.envs.mjcf`: includes
inlined, assets stored) through `mujoco.MjSpec`, and adds pmfsm's own parts, every one
named `pmfsm_*` and depending on no name of the user's model: a fixed number of stairs
boxes in one static body (rewritten per robot at reset, with their bounding volumes:
`pmfsm.envs.sim`) with pmfsm's own material, and for each leg without a touch sensor the
contact sensors that read its foot geom's contacts with the terrain (the floor's body and
the stairs body). A compile error that comes from these additions says so. Then every
name is checked against the model (`pmfsm.envs.robot_checks`), each failure located in the
robot file, and the home keyframe is settled on the ground. `RobotIndex` gathers, in the
robot file's leg order (per leg abduction, hip, knee), every address the simulation layer
reads. Units: m, kg, rad, N.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from pmfsm import assets
from pmfsm.envs.mjcf import MjcfBundle, MjcfFileError, read_mjcf
from pmfsm.envs.robot_checks import (HOME_CLEARANCE, actuator_of, check_model, foot_geom,  # noqa: F401
                                     leg_lengths, settle_home)
from pmfsm.envs.robot_joints import JointMap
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

PMFSM_PREFIX = "pmfsm_"  # every name pmfsm adds to a model
STEP_PREFIX = "pmfsm_step_"
STEPS_BODY = "pmfsm_terrain_steps"
STEP_MATERIAL = "pmfsm_step"
STEP_RGBA = (0.55, 0.5, 0.45, 1.0)  # the stairs' colour
CONTACT_SENSOR = "pmfsm_contact_"  # + leg + "_floor" / "_stairs"
CONTACT_SLOTS = 4  # contacts one foot sensor reports (a sphere on a box edge has 2-3)

CONTACT_MODES = ("fast", "legs", "all")  # fast: feet + trunk vs world; legs: also thighs
# and calves vs world (shins hit stair edges); all: every geom collides with everything
CONES = ("pyramidal", "elliptic")
_CONE = {"pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL, "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC}


def as_robot(robot: RobotSpec | str | Path = assets.DEFAULT_ROBOT) -> RobotSpec:
    """A RobotSpec, or the robot file of a stock name / path (pmfsm.envs.robot_spec)."""
    return robot if isinstance(robot, RobotSpec) else load_robot(robot)


def model_bundle(robot: RobotSpec) -> MjcfBundle:
    """The robot's model as one text and its assets: stored ones (a checkpoint's), else
    read from `mjcf:` (checked before reading, pmfsm.envs.mjcf); a located error if not."""
    if robot.mjcf_text:
        return MjcfBundle(robot.mjcf_text, dict(robot.mjcf_assets))
    try:
        return read_mjcf(robot.mjcf_path())
    except MjcfFileError as exc:
        raise _model_error(robot, exc.why if exc.path == str(robot.mjcf_path())
                           else f"{exc.path}: {exc.why}") from None


def model_spec(robot: RobotSpec) -> mujoco.MjSpec:
    """The user's model as an MjSpec, nothing of pmfsm's added (`pmfsm robot init`)."""
    bundle = model_bundle(robot)
    try:
        return mujoco.MjSpec.from_string(bundle.text, assets=bundle.assets or None)
    except ValueError as exc:  # unknown elements, bad values, missing meshes
        raise _model_error(robot, f"not a valid MuJoCo model ({_first_line(exc)})") from None


def load_model(
    robot: RobotSpec | str | Path = assets.DEFAULT_ROBOT,
    num_steps: int = 0,
    contacts: str = "fast",
    cone: str | None = None,
    impratio: float | None = None,
) -> mujoco.MjModel:
    """Compile the robot's model with `num_steps` hidden stairs boxes (one static body).

    `contacts="all"` makes every robot geom collide with the world and with the other
    legs (the published description's behaviour); `cone`/`impratio` set the friction
    cone (None: the model's own, pmfsm.envs.physics).
    """
    if contacts not in CONTACT_MODES:
        raise ValueError(f"contacts must be one of {CONTACT_MODES}, got {contacts!r}")
    if cone is not None and cone not in CONES:
        raise ValueError(f"cone must be one of {CONES}, got {cone!r}")
    robot = as_robot(robot)
    spec = model_spec(robot)
    floor = spec.geom("floor")
    if floor is None:
        raise _model_error(robot, "no geom named 'floor' (the ground the terrain copies)")
    clash = [n for n in _names(spec) if n.startswith(PMFSM_PREFIX)]
    if clash:
        raise _model_error(robot, f"names starting {PMFSM_PREFIX!r} are pmfsm's own: the model "
                           f"has {clash[0]!r}")
    if cone is not None:
        spec.option.cone = _CONE[cone]
    if impratio is not None:
        spec.option.impratio = impratio
    if num_steps:
        _add_stairs(spec, floor, num_steps)
    _add_contact_sensors(spec, robot, floor, bool(num_steps))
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
        try:  # the user's model alone compiles: the fault is in what pmfsm added
            model_spec(robot).compile()
            ours = True
        except ValueError:
            ours = False
        if ours:
            raise _model_error(robot, "the model compiles, but not with pmfsm's additions (stairs "
                               f"boxes, contact sensors): {_first_line(exc)}") from None
        raise _model_error(robot, f"MuJoCo cannot compile it ({_first_line(exc)})") from None
    check_model(model, robot)
    feet = np.array([foot_geom(model, leg) for leg in robot.legs.values()])
    leg_lengths(model, robot, np.array([model.joint(n).id for n in robot.joint_names]), feet)
    settle_home(model, robot, feet)
    return model


def _names(spec: mujoco.MjSpec):
    for group in (spec.bodies, spec.geoms, spec.sites, spec.sensors, spec.materials):
        for element in group:
            if element.name:
                yield element.name


def _add_stairs(spec: mujoco.MjSpec, floor, num_steps: int) -> None:
    """`num_steps` boxes in one static body, with pmfsm's own material; they collide as
    the floor does (its contype, conaffinity, condim, friction)."""
    spec.add_material(name=STEP_MATERIAL, rgba=list(STEP_RGBA))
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
            material=STEP_MATERIAL,
        )


def _add_contact_sensors(spec: mujoco.MjSpec, robot: RobotSpec, floor, stairs: bool) -> None:
    """For each leg without a touch sensor: MuJoCo contact sensors on its foot geom against
    the floor's body (and the stairs body), each reporting the contact-frame forces of up
    to CONTACT_SLOTS contacts; their normal components sum to the foot's normal force."""
    floor_body = floor.parent.name or "world"
    for name, leg in robot.legs.items():
        if leg.contact is not None:
            continue
        geom = _spec_foot(spec, name, leg)
        if geom is None:
            continue  # check_model names it
        for what, body in (("floor", floor_body), ("stairs", STEPS_BODY if stairs else None)):
            if body is None:
                continue
            sensor = spec.add_sensor(
                name=f"{CONTACT_SENSOR}{name}_{what}", type=mujoco.mjtSensor.mjSENS_CONTACT,
                objtype=mujoco.mjtObj.mjOBJ_GEOM, objname=geom.name,
                reftype=mujoco.mjtObj.mjOBJ_BODY, refname=body)
            sensor.intprm[0] = 1 << int(mujoco.mjtConDataField.mjCONDATA_FORCE)  # data="force"
            sensor.intprm[1] = 0  # no reduction: the first contacts found
            sensor.intprm[2] = CONTACT_SLOTS


def _spec_foot(spec: mujoco.MjSpec, leg_name: str, leg):
    """The foot geom in the spec (named `pmfsm_foot_<leg>` when the model left it unnamed)."""
    from pmfsm.envs.robot_spec import FootBody

    if not isinstance(leg.foot, FootBody):
        return spec.geom(leg.foot)
    body = spec.body(leg.foot.body)
    if body is None:
        return None
    spheres = [g for g in body.geoms if g.type == mujoco.mjtGeom.mjGEOM_SPHERE
               and (g.contype or g.conaffinity)]
    if len(spheres) != 1:
        return None
    if not spheres[0].name:
        spheres[0].name = f"{PMFSM_PREFIX}foot_{leg_name}"
    return spheres[0]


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


@dataclass(frozen=True)
class RobotIndex:
    """Addresses into one compiled model, every per-joint array in the robot file's order
    (k legs x (abduction, hip, knee)), every per-leg array in its leg order."""

    leg_names: tuple[str, ...]  # [k]
    joint_names: tuple[str, ...]  # [3k] MJCF joint names
    qpos_adr: np.ndarray  # [3k] int: joint angles in qpos
    dof_adr: np.ndarray  # [3k] int: joint velocities in qvel
    actuator_ids: np.ndarray  # [3k] int: position servo of each joint
    # [k, M] int / float: each foot's normal force is sum_m sensordata[contact_adr] *
    # contact_weight: a touch sensor (M = 1, weight 1), or the normal components of its
    # contact sensors' slots (weight 1; a touch leg's padding has weight 0)
    contact_adr: np.ndarray
    contact_weight: np.ndarray
    foot_geom_ids: np.ndarray  # [k] int
    trunk_body_id: int
    home_key: int  # the home keyframe's id
    step_geom_ids: np.ndarray  # [K] int: the stairs boxes, in course slot order
    step_bvh_nodes: np.ndarray  # [M] int: nodes of the boxes' body's bounding-volume tree
    step_bvh_members: np.ndarray  # [M, K] bool: which boxes lie under each node
    home_qpos: np.ndarray  # [nq] from the home keyframe (its trunk settled on the ground)
    home_ctrl: np.ndarray  # [nu] the keyframe's, in the model's actuator order
    joint_lower: np.ndarray  # [3k] rad, the model's convention
    joint_upper: np.ndarray  # [3k] rad, the model's convention
    # the model's joint angles <-> pmfsm's (the robot file's sign and offset per joint)
    joint_map: JointMap
    thigh_length: float  # m: hip joint -> knee joint
    calf_length: float  # m: knee joint -> foot centre
    total_mass: float  # kg
    contact_force: float  # N: contact flag threshold on the foot's normal force

    @property
    def num_legs(self) -> int:
        return len(self.leg_names)

    @property
    def actuators_in_order(self) -> bool:
        """The actuators are the model's all, declared in the robot's joint order (the
        A1's): ctrl is then written whole, with no scatter."""
        return bool(np.array_equal(self.actuator_ids, np.arange(len(self.home_ctrl))))

    @property
    def touch_only(self) -> bool:
        """Every foot reads one touch sensor: contact_adr[:, 0] is the whole read-out."""
        return self.contact_adr.shape[1] == 1

    @classmethod
    def from_model(cls, model: mujoco.MjModel, robot: RobotSpec | str | Path = assets.DEFAULT_ROBOT
                   ) -> "RobotIndex":
        robot = as_robot(robot)
        legs = list(robot.legs.values())
        jnt_ids = np.array([model.joint(name).id for name in robot.joint_names])
        if any(leg.actuators is None for leg in legs):
            by_joint = [actuator_of(model, j, robot) for j in jnt_ids]
        act_ids = np.array([
            model.actuator(name).id if leg.actuators is not None else by_joint[3 * i + r]
            for i, leg in enumerate(legs)
            for r, name in enumerate(leg.actuators.ordered() if leg.actuators else ("",) * 3)
        ], dtype=np.int64)
        contact_adr, contact_weight = _contact_readout(model, robot)
        foot_ids = np.array([foot_geom(model, leg) for leg in legs])
        trunk = model.body(robot.trunk).id
        step_geoms = np.array(
            [g for g in range(model.ngeom) if model.geom(g).name.startswith(STEP_PREFIX)], dtype=np.int64
        )
        nodes, members = _bvh_membership(model, step_geoms)
        key = model.keyframe(robot.home)
        thigh, calf = leg_lengths(model, robot, jnt_ids, foot_ids)
        return cls(
            leg_names=robot.leg_names,
            joint_names=robot.joint_names,
            qpos_adr=model.jnt_qposadr[jnt_ids].copy(),
            dof_adr=model.jnt_dofadr[jnt_ids].copy(),
            actuator_ids=act_ids,
            contact_adr=contact_adr,
            contact_weight=contact_weight,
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
            joint_map=JointMap.of(robot),
            thigh_length=thigh,
            calf_length=calf,
            total_mass=float(model.body_subtreemass[trunk]),
            contact_force=robot.contact_force,
        )


def _contact_readout(model: mujoco.MjModel, robot: RobotSpec) -> tuple[np.ndarray, np.ndarray]:
    """(contact_adr [k, M], contact_weight [k, M]) of RobotIndex."""
    rows = []
    for name, leg in robot.legs.items():
        if leg.contact is not None:
            rows.append([int(model.sensor_adr[model.sensor(leg.contact).id])])
            continue
        adr = []
        for what in ("floor", "stairs"):
            sensor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR,
                                       f"{CONTACT_SENSOR}{name}_{what}")
            if sensor >= 0:  # force (normal, tangent 1, tangent 2) per slot: the normals
                adr += [int(model.sensor_adr[sensor]) + 3 * s for s in range(CONTACT_SLOTS)]
        rows.append(adr)
    width = max(len(r) for r in rows)
    adr = np.array([r + [r[0]] * (width - len(r)) for r in rows], dtype=np.int64)
    weight = np.array([[1.0] * len(r) + [0.0] * (width - len(r)) for r in rows])
    return adr, weight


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


def stairs_width(terrain, index: RobotIndex) -> float:
    """m across y of a stairs course: the task's (`terrain.stairs.width`), else
    STAIRS_WIDTH_PER_LEG_LENGTH leg lengths of this robot (A1: 10 x 0.4 = 4 m)."""
    width = getattr(terrain, "width", None)
    if width is not None:
        return float(width)
    return STAIRS_WIDTH_PER_LEG_LENGTH * (index.thigh_length + index.calf_length)


def leg_kinematics(index: RobotIndex):
    """`pmfsm.runtime.LegKinematics` from the model: lengths, home pose, joint limits [k,3],
    angles in pmfsm's convention (`index.joint_map`)."""
    import torch

    from pmfsm.runtime import LegKinematics

    def per_leg(values: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(values.reshape(index.num_legs, 3), dtype=torch.float32)

    joints = index.joint_map
    lower, upper = joints.limits_from_model(index.joint_lower, index.joint_upper)
    return LegKinematics(
        thigh=index.thigh_length,
        calf=index.calf_length,
        nominal=per_leg(joints.from_model(index.home_qpos[index.qpos_adr])),
        lower=per_leg(lower),
        upper=per_leg(upper),
    )
