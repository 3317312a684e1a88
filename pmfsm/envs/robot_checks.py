"""The checks of a robot file against its compiled model, each located in the robot file.

`check_model` gathers every problem at once: a name the model lacks (with "did you mean",
by kind: a site where a geom was asked for is named as such), a part bound to two legs,
an actuator that is not a position servo of its joint, an IMU site off the trunk, a touch
sensor that cannot read (its site inside the foot geom, where contacts never reach), a
trunk without the free joint. Then the leg lengths (`leg_lengths`: declared ones must
agree with the model within GEOMETRY_TOLERANCE) and the spawn pose (`settle_home`: the
home keyframe's trunk lifted or lowered so the lowest foot rests on the ground, said once).
Units: m, rad.
"""
from __future__ import annotations

import sys

import mujoco
import numpy as np

from pmfsm.envs.robot_spec import FootBody, RobotError, RobotSpec

HOME_CLEARANCE = (-0.005, 0.03)  # m: a lowest foot's bottom here is left where it is
GEOMETRY_TOLERANCE = 0.10  # a declared or per-leg length within 10 % of the model's
ROLES = ("abduction", "hip", "knee")

_OBJ = mujoco.mjtObj
_KINDS = {  # what a robot file names -> (MuJoCo kind, word)
    "body": (_OBJ.mjOBJ_BODY, "body"), "site": (_OBJ.mjOBJ_SITE, "site"),
    "keyframe": (_OBJ.mjOBJ_KEY, "keyframe"), "joint": (_OBJ.mjOBJ_JOINT, "joint"),
    "actuator": (_OBJ.mjOBJ_ACTUATOR, "actuator"), "geom": (_OBJ.mjOBJ_GEOM, "geom"),
    "sensor": (_OBJ.mjOBJ_SENSOR, "sensor"),
}
_SAID: set = set()  # spawn-pose notes already printed in this process


def names_of(model: mujoco.MjModel, kind: str) -> list[str]:
    obj = _KINDS[kind][0]
    count = {"body": model.nbody, "site": model.nsite, "keyframe": model.nkey,
             "joint": model.njnt, "actuator": model.nu, "geom": model.ngeom,
             "sensor": model.nsensor}[kind]
    return [n for n in (mujoco.mj_id2name(model, obj, i) for i in range(count)) if n]


def foot_geom(model: mujoco.MjModel, leg) -> int:
    """The foot geom's id (-1: none): by name, or the body's one colliding sphere."""
    if not isinstance(leg.foot, FootBody):
        return mujoco.mj_name2id(model, _OBJ.mjOBJ_GEOM, leg.foot)
    body = mujoco.mj_name2id(model, _OBJ.mjOBJ_BODY, leg.foot.body)
    hits = [g for g in range(model.ngeom) if model.geom_bodyid[g] == body and body >= 0
            and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE
            and (model.geom_contype[g] or model.geom_conaffinity[g])]
    return hits[0] if len(hits) == 1 else -1


def check_model(model: mujoco.MjModel, robot: RobotSpec) -> None:
    """Every problem of the robot file against the model, at once (RobotError)."""
    problems: list[tuple] = []

    def add(loc, message, code="E010", hint=None, value=True):
        line, col, _ = robot.where(*loc, value=value)
        problems.append((line, col, message, code, hint))

    def find(kind, name, *loc) -> int:
        found = mujoco.mj_name2id(model, _KINDS[kind][0], name)
        if found < 0:
            add(loc, f"the model {robot.mjcf} has no {kind} {name!r}{_as_other(model, kind, name)}",
                "E009", _suggest(model, kind, name))
        return found

    trunk = find("body", robot.trunk, "trunk")
    if robot.imu is not None:
        site = find("site", robot.imu, "imu")
        if site >= 0 and trunk >= 0 and model.site_bodyid[site] != trunk:
            add(("imu",), f"site {robot.imu!r} is on body "
                f"{model.body(model.site_bodyid[site]).name!r}, not on the trunk {robot.trunk!r}")
    find("keyframe", robot.home, "home")
    owner: dict[tuple, str] = {}  # (kind, id) -> the leg that named it first

    def once(kind, ident, leg, loc, name):
        first = owner.setdefault((kind, ident), leg)
        if first != leg:
            add(loc, f"{kind} {name!r} is bound to leg {first} already: one {kind} per leg")

    for leg, parts in robot.legs.items():
        joints = []
        for role, name in zip(ROLES, parts.joints.ordered()):
            jnt = find("joint", name, "legs", leg, "joints", role)
            joints.append(jnt)
            if jnt >= 0:
                once("joint", jnt, leg, ("legs", leg, "joints", role), name)
        if parts.actuators is not None:
            for role, name, jnt in zip(ROLES, parts.actuators.ordered(), joints):
                act = find("actuator", name, "legs", leg, "actuators", role)
                if act >= 0:
                    once("actuator", act, leg, ("legs", leg, "actuators", role), name)
                    _check_servo(model, act, jnt, ("legs", leg, "actuators", role), add)
        else:
            for role, jnt in zip(ROLES, joints):
                if jnt >= 0:
                    act = actuator_of(model, jnt, robot, ("legs", leg, "joints", role), add)
                    if act >= 0:
                        _check_servo(model, act, jnt, ("legs", leg, "joints", role), add)
        foot = _find_foot(model, robot, leg, parts, find, add)
        if foot >= 0:
            once("foot geom", foot, leg, ("legs", leg, "foot"), model.geom(foot).name or leg)
        if parts.contact is not None:
            sensor = find("sensor", parts.contact, "legs", leg, "contact")
            if sensor >= 0:
                once("sensor", sensor, leg, ("legs", leg, "contact"), parts.contact)
                if foot >= 0:
                    _check_touch(model, robot, sensor, foot, ("legs", leg, "contact"), add)
    if trunk >= 0:
        free = model.body_jntadr[trunk]
        if free < 0 or model.jnt_type[free] != mujoco.mjtJoint.mjJNT_FREE or \
                model.jnt_qposadr[free] != 0:
            add(("trunk",), f"body {robot.trunk!r} must hold the model's first joint, a free "
                "joint", value=False)
    if problems:
        raise RobotError("robot", robot.source, sorted(set(problems)), robot.text)


def _find_foot(model, robot, leg, parts, find, add) -> int:
    if not isinstance(parts.foot, FootBody):
        return find("geom", parts.foot, "legs", leg, "foot")
    if find("body", parts.foot.body, "legs", leg, "foot", "body") < 0:
        return -1
    foot = foot_geom(model, parts)
    if foot < 0:
        add(("legs", leg, "foot", "body"), f"body {parts.foot.body!r} needs exactly one "
            "sphere geom that collides (the foot)", hint="name the foot geom: `foot: NAME`")
    return foot


def _as_other(model, kind: str, name: str) -> str:
    """", but a site of that name" when the name is another kind's."""
    others = [k for k in _KINDS if k != kind and mujoco.mj_name2id(model, _KINDS[k][0], name) >= 0]
    if not others:
        return ""
    extra = ""
    if kind == "geom" and others[0] == "site":  # the published go2's FL_foot
        body = model.site_bodyid[model.site(name).id]
        geoms = [model.geom(g).name for g in range(model.ngeom)
                 if model.geom_bodyid[g] == body and model.geom(g).name]
        extra = f"; the named geoms of its body {model.body(body).name!r}: {', '.join(geoms) or 'none'}"
    return f" ({name!r} is a {others[0]}, not a {kind}{extra})"


def _suggest(model, kind: str, name: str) -> str | None:
    import difflib

    close = difflib.get_close_matches(name, names_of(model, kind), n=3, cutoff=0.5)
    if close:
        return "did you mean " + " or ".join(repr(c) for c in close) + f" (a {kind})?"
    if kind == "geom":
        return "a foot geom without a name: name its body, `foot: {body: BODY}`"
    return f"`pmfsm robot init {robot_model_hint()}` proposes the names from the model"


def robot_model_hint() -> str:
    return "MODEL.xml"


def actuator_of(model: mujoco.MjModel, joint_id: int, robot: RobotSpec, loc=None, add=None) -> int:
    """The one actuator that drives joint `joint_id` (robot files that leave `actuators`
    out); a located problem (or error) when there is none or several."""
    hits = np.flatnonzero((model.actuator_trntype == mujoco.mjtTrn.mjTRN_JOINT)
                          & (model.actuator_trnid[:, 0] == joint_id))
    if len(hits) != 1:
        message = (f"joint {model.joint(joint_id).name!r} needs exactly one actuator, the model "
                   f"has {len(hits)}")
        if add is None:
            raise robot.error(message, "legs")
        add(loc, message, hint="name it: `actuators: {abduction: ..., hip: ..., knee: ...}`")
        return -1
    return int(hits[0])


def _check_servo(model, act: int, jnt: int, loc, add) -> None:
    """A position servo of joint `jnt`: force = kp (ctrl - q) - kv qdot, kp > 0."""
    name = model.actuator(act).name
    if model.actuator_trntype[act] != mujoco.mjtTrn.mjTRN_JOINT or \
            (jnt >= 0 and model.actuator_trnid[act, 0] != jnt):
        add(loc, f"actuator {name!r} does not drive joint {model.joint(jnt).name!r}")
        return
    gain, bias = model.actuator_gainprm[act], model.actuator_biasprm[act]
    kp = float(gain[0])
    servo = (model.actuator_gaintype[act] == mujoco.mjtGain.mjGAIN_FIXED
             and model.actuator_biastype[act] == mujoco.mjtBias.mjBIAS_AFFINE and kp > 0
             and abs(bias[0]) <= 1e-9 * kp and abs(bias[1] + kp) <= 1e-9 * kp and bias[2] <= 0)
    if not servo:
        add(loc, f"actuator {name!r} is not a position servo (gain kp > 0, bias 0, -kp, -kv): "
            f"gain {gain[0]:g}, bias {bias[0]:g} {bias[1]:g} {bias[2]:g}",
            hint="pmfsm writes joint angle targets: the model's actuators must be position servos")


def _check_touch(model, robot, sensor: int, foot: int, loc, add) -> None:
    """A touch sensor on the foot's body whose site reaches past the foot's bottom, where
    the foot's contacts with the ground lie."""
    name = model.sensor(sensor).name
    if model.sensor_type[sensor] != mujoco.mjtSensor.mjSENS_TOUCH:
        add(loc, f"sensor {name!r} is not a touch sensor",
            hint="leave `contact:` out: pmfsm reads the foot geom's contacts with the terrain")
        return
    site = int(model.sensor_objid[sensor])
    if model.site_bodyid[site] != model.geom_bodyid[foot]:
        add(loc, f"touch sensor {name!r}: its site is not on the foot's body")
        return
    # measured, not guessed from shapes: the robot stands 0.3 s from its home keyframe
    # (soft feet sink, and contact points lie between the surfaces), then the foot
    # geom's contact normal forces are compared with the sensor's reading
    data = mujoco.MjData(model)
    key = mujoco.mj_name2id(model, _OBJ.mjOBJ_KEY, robot.home)
    if key >= 0:
        mujoco.mj_resetDataKeyframe(model, data, key)
    while data.time < 0.3:
        mujoco.mj_step(model, data)
    force, wrench = 0.0, np.zeros(6)
    for i in range(data.ncon):  # a check at load, not the step: contacts one by one
        if foot in (data.contact.geom1[i], data.contact.geom2[i]):
            mujoco.mj_contactForce(model, data, i, wrench)
            force += wrench[0]
    reading = float(data.sensordata[model.sensor_adr[sensor]])
    if force > robot.contact_force and reading < 0.5 * force:
        add(loc, f"touch sensor {name!r} cannot read: standing, the foot geom's contacts carry "
            f"{force:.1f} N and the sensor reads {reading:.1f} N (its site "
            f"{model.site(site).name!r}, {model.site_size[site, 0] * 1000:.1f} mm, lies inside "
            f"the foot geom, {model.geom_size[foot, 0] * 1000:.1f} mm, where contacts never reach)",
            hint="leave `contact:` out (pmfsm reads the foot geom's contacts), or make the "
                 "site larger than the foot")


def _inside_site(kind: int, size: np.ndarray, p: np.ndarray) -> bool:
    g = mujoco.mjtGeom
    kind = mujoco.mjtGeom(int(kind))
    if kind == g.mjGEOM_SPHERE:
        return bool(np.linalg.norm(p) <= size[0])
    if kind == g.mjGEOM_BOX:
        return bool((np.abs(p) <= size).all())
    if kind == g.mjGEOM_ELLIPSOID:
        return bool(np.sum((p / size) ** 2) <= 1)
    if kind == g.mjGEOM_CYLINDER:
        return bool(np.hypot(p[0], p[1]) <= size[0] and abs(p[2]) <= size[1])
    if kind == g.mjGEOM_CAPSULE:
        z = np.clip(p[2], -size[1], size[1])
        return bool(np.linalg.norm(p - np.array([0, 0, z])) <= size[0])
    return True


def leg_lengths(model, robot: RobotSpec, jnt_ids: np.ndarray, foot_ids: np.ndarray
                ) -> tuple[float, float]:
    """(thigh, calf) m for the sagittal kinematics. Measured per leg at qpos0 in the
    thigh's frame, across the hip's and the knee's axes (hip joint -> knee joint, knee
    joint -> foot centre); NaN where the leg is not such a chain. A declared length must
    lie within GEOMETRY_TOLERANCE of every measured one; a length left out is the
    model's, which must agree across legs within 1e-6 m."""
    thighs, calves = [], []
    for leg in range(len(foot_ids)):
        hip, knee = jnt_ids[3 * leg + 1], jnt_ids[3 * leg + 2]
        knee_body, hip_body = model.jnt_bodyid[knee], model.jnt_bodyid[hip]
        if model.body_parentid[knee_body] != hip_body or model.geom_bodyid[foot_ids[leg]] != knee_body:
            thighs.append(np.nan), calves.append(np.nan)
            continue
        thighs.append(_across(model.body_pos[knee_body] + model.jnt_pos[knee] - model.jnt_pos[hip],
                              model.jnt_axis[hip]))
        calves.append(_across(model.geom_pos[foot_ids[leg]] - model.jnt_pos[knee],
                              model.jnt_axis[knee]))
    out = []
    for name, declared, measured in (("thigh", robot.geometry.thigh, thighs),
                                     ("calf", robot.geometry.calf, calves)):
        measured = np.asarray(measured)
        per_leg = ", ".join(f"{leg} {v:.4f}" for leg, v in zip(robot.leg_names, measured))
        known = measured[np.isfinite(measured)]
        if declared is not None:
            off = np.abs(known - declared) > GEOMETRY_TOLERANCE * known
            if off.any():
                raise robot.error(f"declared {name} {declared:.4g} m disagrees with the model "
                                  f"(per leg: {per_leg} m) by more than "
                                  f"{GEOMETRY_TOLERANCE:.0%}", "geometry", name)
            out.append(float(declared))
            continue
        if len(known) == len(measured) and np.ptp(known) <= 1e-6:
            out.append(float(known[0]))
            continue
        mid = float(np.mean(known)) if len(known) else None
        if mid is not None and (np.abs(known - mid) > GEOMETRY_TOLERANCE * known).any():
            raise robot.error(f"uneven legs: no one {name} length lies within "
                              f"{GEOMETRY_TOLERANCE:.0%} of every leg's (per leg: {per_leg} m)",
                              "legs", hint=f"the kinematics take one {name} length for every "
                              "leg: this robot's legs are too different for them")
        raise robot.error(f"cannot read one {name} length from the model (per leg: {per_leg} m)",
                          "legs", hint=f"declare it: `geometry: {{{name}: "
                          f"{'LENGTH_M' if mid is None else f'{mid:.4f}'}}}` (within "
                          f"{GEOMETRY_TOLERANCE:.0%} of each leg's)")
    return out[0], out[1]


def _across(offset: np.ndarray, axis: np.ndarray) -> float:
    """|offset| without its component along the joint axis (m)."""
    axis = axis / np.linalg.norm(axis)
    return float(np.linalg.norm(offset - np.dot(offset, axis) * axis))


def settle_home(model: mujoco.MjModel, robot: RobotSpec, foot_ids: np.ndarray) -> None:
    """At the home keyframe the lowest foot's bottom must rest on the ground: beyond
    HOME_CLEARANCE the keyframe's trunk height (key_qpos[2], in `model`) is moved so that
    it does, and that is said once per process. Refused: feet not below the trunk."""
    key = model.keyframe(robot.home).id
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, key)
    mujoco.mj_kinematics(model, data)
    bottoms = data.geom_xpos[foot_ids, 2] - model.geom_size[foot_ids, 0]
    bottom = float(np.min(bottoms))
    trunk_z = float(model.key_qpos[key, 2])
    if not bottom < trunk_z:
        raise robot.error(f"at keyframe {robot.home!r} the feet are not below the trunk (lowest "
                          f"foot {bottom:+.3f} m, trunk {trunk_z:+.3f} m): it cannot stand", "home",
                          hint="a keyframe of the robot standing upright")
    lo, hi = HOME_CLEARANCE
    if lo <= bottom <= hi:
        return
    model.key_qpos[key, 2] = trunk_z - bottom
    said = (robot.source, robot.home, round(bottom, 6))
    if said not in _SAID:
        _SAID.add(said)
        verb = "lowered" if bottom > 0 else "lifted"
        print(f"robot {robot.name}: keyframe {robot.home!r} puts the lowest foot "
              f"{abs(bottom):.3f} m {'above' if bottom > 0 else 'below'} the ground; the trunk "
              f"is {verb} to {trunk_z - bottom:.3f} m so that it rests on the ground",
              file=sys.stderr)
