"""Reading the A1 model: compile it (with the stairs boxes), and find its indices.

`load_model` compiles `envs/robots/a1.xml` through `mujoco.MjSpec`, adding a fixed number
of stairs boxes in one static body (rewritten per robot at reset, with their bounding
volumes: `pmfsm.envs.sim`), and optionally the slower contact settings the benchmark
compares against. `RobotIndex` gathers, in the
project's order (legs FL, FR, RL, RR; per leg abduction, hip, knee), every address the
simulation layer reads. Units: m, kg, rad.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from pmfsm import assets
from pmfsm.envs.terrain import HIDDEN_Z  # m: where unused stairs boxes wait

LEG_NAMES: tuple[str, ...] = ("FL", "FR", "RL", "RR")
JOINT_SUFFIXES: tuple[str, ...] = ("hip_joint", "thigh_joint", "calf_joint")  # abduction, hip, knee
DEFAULT_XML = assets.folder("robot") / f"{assets.DEFAULT_ROBOT}.xml"  # envs/robots/a1.xml
STEP_PREFIX = "terrain_step_"
STEPS_BODY = "terrain_steps"

CONTACT_MODES = ("fast", "legs", "all")  # fast: feet + trunk vs world; legs: also thighs
# and calves vs world (shins hit stair edges); all: every geom collides with everything
CONES = ("pyramidal", "elliptic")


def load_model(
    xml_path: str | Path = DEFAULT_XML,
    num_steps: int = 0,
    contacts: str = "fast",
    cone: str = "pyramidal",
    impratio: float = 1.0,
) -> mujoco.MjModel:
    """Compile the robot with `num_steps` hidden stairs boxes (one static body).

    `contacts="all"` makes every robot geom collide with the world and with the other
    legs (the published description's behaviour); `cone`/`impratio` set the friction
    cone. The defaults are the fast settings the project uses.
    """
    if contacts not in CONTACT_MODES:
        raise ValueError(f"contacts must be one of {CONTACT_MODES}, got {contacts!r}")
    if cone not in CONES:
        raise ValueError(f"cone must be one of {CONES}, got {cone!r}")
    spec = _read_model(xml_path)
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
        for geom in spec.geoms:
            if geom.type == mujoco.mjtGeom.mjGEOM_CAPSULE and \
                    geom.parent.name.endswith(("_thigh", "_calf")):
                geom.contype, geom.conaffinity = 1, 0
    try:
        model = spec.compile()
    except ValueError as exc:
        raise _model_error(xml_path, f"MuJoCo cannot compile it ({_first_line(exc)})") from None
    _check_a1(model, xml_path)
    return model


def _first_line(exc: Exception) -> str:
    return (str(exc).strip().splitlines() or [type(exc).__name__])[0][:160]


def _model_error(xml_path, why: str):
    from pmfsm.errors import UserError

    return UserError(f"robot model {xml_path}: {why}",
                     hint="pmfsm drives the Unitree A1 (envs/robots/a1.xml, or `robot: a1`)")


def _read_model(xml_path) -> mujoco.MjSpec:
    """The model's MjSpec, with a UserError naming the file when it is not a MuJoCo model."""
    path = Path(xml_path)
    if not path.is_file():
        raise _model_error(path, "a folder, not a file" if path.is_dir() else "no such file")
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except ValueError as exc:  # XML syntax, unknown elements, missing meshes
        raise _model_error(path, f"not a valid MuJoCo XML model ({_first_line(exc)})") from None
    if spec.geom("floor") is None:
        raise _model_error(path, "no geom named 'floor' (the ground the terrain copies)")
    return spec


def _check_a1(model: mujoco.MjModel, xml_path) -> None:
    """Every name RobotIndex reads must be in the model: another robot is refused here."""
    wanted = [(mujoco.mjtObj.mjOBJ_JOINT, f"{leg}_{suffix}")
              for leg in LEG_NAMES for suffix in JOINT_SUFFIXES]
    wanted += [(mujoco.mjtObj.mjOBJ_SENSOR, f"{leg}_touch") for leg in LEG_NAMES]
    wanted += [(mujoco.mjtObj.mjOBJ_GEOM, f"{leg}_foot") for leg in LEG_NAMES]
    wanted += [(mujoco.mjtObj.mjOBJ_BODY, "trunk"), (mujoco.mjtObj.mjOBJ_BODY, "FL_calf"),
               (mujoco.mjtObj.mjOBJ_KEY, "home")]
    missing = [name for kind, name in wanted if mujoco.mj_name2id(model, kind, name) < 0]
    if missing:
        shown = ", ".join(missing[:6]) + (f" and {len(missing) - 6} more" if len(missing) > 6 else "")
        raise _model_error(xml_path, f"not the A1 model pmfsm expects: it lacks {shown}")
    if model.nu != len(LEG_NAMES) * len(JOINT_SUFFIXES):
        raise _model_error(xml_path, f"{model.nu} actuators, the A1 has "
                           f"{len(LEG_NAMES) * len(JOINT_SUFFIXES)} (one per joint)")


@dataclass(frozen=True)
class RobotIndex:
    """Addresses into one compiled model, every per-joint array in the project's order."""

    qpos_adr: np.ndarray  # [12] int: joint angles in qpos
    dof_adr: np.ndarray  # [12] int: joint velocities in qvel
    actuator_ids: np.ndarray  # [12] int: position servo of each joint
    touch_adr: np.ndarray  # [4] int: touch sensor of each foot in sensordata
    foot_geom_ids: np.ndarray  # [4] int
    trunk_body_id: int
    step_geom_ids: np.ndarray  # [K] int: the stairs boxes, in course slot order
    step_bvh_nodes: np.ndarray  # [M] int: nodes of the boxes' body's bounding-volume tree
    step_bvh_members: np.ndarray  # [M, K] bool: which boxes lie under each node
    home_qpos: np.ndarray  # [nq] from the "home" keyframe
    home_ctrl: np.ndarray  # [12] in actuator order (= project order, checked)
    joint_lower: np.ndarray  # [12] rad
    joint_upper: np.ndarray  # [12] rad
    thigh_length: float  # m: hip joint -> knee joint
    calf_length: float  # m: knee joint -> foot centre
    foot_radius: float  # m
    total_mass: float  # kg

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> "RobotIndex":
        joints = [f"{leg}_{suffix}" for leg in LEG_NAMES for suffix in JOINT_SUFFIXES]
        jnt_ids = np.array([model.joint(name).id for name in joints])
        act_ids = np.array(
            [_actuator_of(model, jid) for jid in jnt_ids], dtype=np.int64
        )
        if not np.array_equal(act_ids, np.arange(12)):
            raise ValueError("a1.xml: actuators must be declared in the order FL, FR, RL, RR x (hip, thigh, calf)")
        touch_adr = np.array(
            [model.sensor_adr[model.sensor(f"{leg}_touch").id] for leg in LEG_NAMES]
        )
        foot_ids = np.array([model.geom(f"{leg}_foot").id for leg in LEG_NAMES])
        trunk = model.body("trunk").id
        step_geoms = np.array(
            [g for g in range(model.ngeom) if model.geom(g).name.startswith(STEP_PREFIX)], dtype=np.int64
        )
        nodes, members = _bvh_membership(model, step_geoms)
        key = model.keyframe("home")
        calf_body = model.body("FL_calf").id
        thigh = float(np.linalg.norm(model.body_pos[calf_body]))
        calf = float(np.linalg.norm(model.geom_pos[foot_ids[0]]))
        return cls(
            qpos_adr=model.jnt_qposadr[jnt_ids].copy(),
            dof_adr=model.jnt_dofadr[jnt_ids].copy(),
            actuator_ids=act_ids,
            touch_adr=touch_adr,
            foot_geom_ids=foot_ids,
            trunk_body_id=trunk,
            step_geom_ids=step_geoms,
            step_bvh_nodes=nodes,
            step_bvh_members=members,
            home_qpos=key.qpos.copy(),
            home_ctrl=key.ctrl.copy(),
            joint_lower=model.jnt_range[jnt_ids, 0].copy(),
            joint_upper=model.jnt_range[jnt_ids, 1].copy(),
            thigh_length=thigh,
            calf_length=calf,
            foot_radius=float(model.geom_size[foot_ids[0], 0]),
            total_mass=float(model.body_subtreemass[trunk]),
        )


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


def _actuator_of(model: mujoco.MjModel, joint_id: int) -> int:
    hits = np.flatnonzero(
        (model.actuator_trntype == mujoco.mjtTrn.mjTRN_JOINT) & (model.actuator_trnid[:, 0] == joint_id)
    )
    if len(hits) != 1:
        raise ValueError(f"a1.xml: joint {model.joint(joint_id).name} needs exactly one actuator")
    return int(hits[0])


def leg_kinematics(index: RobotIndex):
    """`pmfsm.runtime.LegKinematics` from the model: lengths, home pose, joint limits [4,3]."""
    import torch

    from pmfsm.runtime import LegKinematics

    def per_leg(values: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(values.reshape(len(LEG_NAMES), 3), dtype=torch.float32)

    return LegKinematics(
        thigh=index.thigh_length,
        calf=index.calf_length,
        nominal=per_leg(index.home_qpos[index.qpos_adr]),
        lower=per_leg(index.joint_lower),
        upper=per_leg(index.joint_upper),
    )
