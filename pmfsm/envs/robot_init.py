"""`pmfsm robot init`: a robot file proposed from a MuJoCo model, every guess marked.

The model is walked as pmfsm reads it (`pmfsm.envs.mjcf`: includes and assets too): the
trunk is the body of the free joint; each child body of the trunk whose subtree holds
hinge joints is a leg, followed down its chain (abduction, hip, knee: the first three
hinges) to the last body's colliding sphere, the foot. Each joint's actuator is the one
that drives it; its sign against pmfsm's joint convention is proposed from its axis and the
home keyframe (`joint_binding`). Legs are named from their positions at the home keyframe in the trunk's
frame (front/rear by x, left/right by y: FL FR RL RR, the stock gaits' names; a middle
pair ML MR for six legs), with the model's own name for the leg beside it in a comment.
The file is then loaded as any robot file is (every check of `pmfsm.envs.robot_checks`),
and its header lists what was guessed and what was checked. Units: m.
"""
from __future__ import annotations

import json
import re
from pathlib import Path

import mujoco
import numpy as np

from pmfsm.envs.mjcf import MjcfFileError, read_mjcf
from pmfsm.errors import UserError

_HINGE = mujoco.mjtJoint.mjJNT_HINGE


def _q(text: str) -> str:
    """A YAML scalar for any name (JSON strings are YAML; escapes kept)."""
    return text if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_.\-]*", text) else json.dumps(text)


def propose(model_path: Path, out_path: Path) -> tuple[str, list[str]]:
    """(robot file text, the guesses made) for the model at `model_path`, its `mjcf:`
    relative to `out_path`'s folder. UserError when the model has no robot pmfsm can drive."""
    try:
        bundle = read_mjcf(model_path)
        model = mujoco.MjSpec.from_string(bundle.text, assets=bundle.assets or None).compile()
    except MjcfFileError as exc:
        raise UserError(f"{exc.path}: {exc.why}") from None
    except ValueError as exc:
        raise UserError(f"{model_path}: MuJoCo cannot compile it "
                        f"({str(exc).strip().splitlines()[0][:160]})") from None
    guesses: list[str] = []
    free = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
    if len(free) != 1:
        raise UserError(f"{model_path}: the model has {len(free)} free joints; a robot has one, "
                        "on its trunk")
    trunk = int(model.jnt_bodyid[free[0]])
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor") < 0:
        raise UserError(f"{model_path}: no geom named 'floor'",
                        hint="give the scene file that includes the robot (e.g. scene.xml)")
    key, key_name = _keyframe(model, guesses)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, key)
    mujoco.mj_kinematics(model, data)
    legs = _legs(model, data, trunk, model_path)
    names = _leg_names(model, data, trunk, legs, guesses)
    imu = _imu(model, trunk, guesses)
    height = float(data.xpos[trunk, 2] - min(data.geom_xpos[f, 2] - model.geom_size[f, 0]
                                             for _, _, f in legs))
    min_height = round(0.45 * height, 3)
    guesses.append(f"fall.min_height {min_height} m: 45 % of the trunk's height at home "
                   f"({height:.3f} m), the A1's ratio")
    name = re.sub(r"[^a-z0-9]+", "_", (model.names[:model.names.index(b"\0")].decode(
        "utf-8", "replace") or model_path.stem).lower()).strip("_") or "robot"
    rel = Path(_relpath(model_path, out_path.parent))
    lines = [f"# Robot file proposed by `pmfsm robot init {model_path.name}` (docs/robots.md).",
             f"# Model: {rel.as_posix()}, unedited. Guesses (check them):"]
    lines += [f"#   - {g}" for g in guesses]
    lines += ["# Contact: the foot geoms' contacts with the terrain (no touch sensor named).",
              f"name: {_q(name)}", f"mjcf: {_q(rel.as_posix())}",
              f"trunk: {_q(model.body(trunk).name)}          # the body of the free joint"]
    if imu:
        lines.append(f"imu: {_q(imu)}")
    lines.append(f"home: {_q(key_name)}")
    lines.append("legs:")
    order = sorted(range(len(legs)), key=lambda i: _ORDER.index(names[i][0]))
    for i in order:
        joints, acts, foot = legs[i]
        leg_name, own = names[i]
        lines.append(f"  {leg_name}:" + (f"            # the model's {own}" if own else ""))
        lines.append("    joints: {" + ", ".join(
            f"{role}: {_q(model.joint(j).name)}" for role, j in zip(_ROLES, joints)) + "}")
        if all(model.actuator(a).name for a in acts):
            lines.append("    actuators: {" + ", ".join(
                f"{role}: {_q(model.actuator(a).name)}" for role, a in zip(_ROLES, acts)) + "}")
        foot_name = model.geom(foot).name
        lines.append(f"    foot: {_q(foot_name)}" if foot_name else
                     f"    foot: {{body: {_q(model.body(model.geom_bodyid[foot]).name)}}}"
                     "   # its one colliding sphere (the geom has no name)")
        signs, offsets, why = joint_binding(model, data, trunk, joints)
        if why:
            if any(s != 1 for s in signs):
                lines.append("    sign: {" + ", ".join(
                    f"{role}: {s}" for role, s in zip(_ROLES, signs) if s != 1) + "}")
            if any(offsets):
                lines.append("    offset: {" + ", ".join(
                    f"{role}: {o}" for role, o in zip(_ROLES, offsets) if o) + "}   # rad")
            guesses.append(f"{leg_name} joint sign {signs}, offset {offsets}: {why}")
    lines += ["fall:", f"  min_height: {min_height}   # m, guessed (see above)",
              "  max_tilt_deg: 60"]
    return "\n".join(lines) + "\n", guesses


_ROLES = ("abduction", "hip", "knee")
_ORDER = ("FL", "FR", "ML", "MR", "RL", "RR")


# pmfsm's joint axes in the trunk's frame (pmfsm.envs.robot_joints): abduction, hip, knee
_AXES = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0]])
# rad: the A1's home hip, around which the stock gaits write their poses (gaits/trot.fsm
# `const hip_nom = 0.9`); a home hip this close to it is left as it is
GAIT_HIP, HIP_TOLERANCE = 0.9, 0.05


def joint_binding(model, data, trunk: int, joints: list[int]
                  ) -> tuple[list[int], list[float], str]:
    """(sign, offset rad, why; "" when the identity) per joint of one leg, proposed from
    the model at home (LegSpec.sign/offset: model = sign * pmfsm + offset):
      * sign -1 for a joint whose axis points against pmfsm's in the trunk's frame;
      * a hip offset that makes the home hip read as GAIT_HIP, so the stock gaits' poses
        are centred on the model's home pose (the leg's frame turned about the hip);
      * a knee ahead of its hip (a positive knee angle in pmfsm's sense) with knee sign -1
        and offset -2 GAIT_HIP - hip offset: pmfsm's knee-behind solution then maps onto
        the model's knee-forward one exactly at the nominal hip (off it, by twice the hip's
        departure), and the hip keeps its turning sense, so the foot swings forward where
        the gaits swing it forward."""
    rot = data.xmat[trunk].reshape(3, 3)
    axes = [rot.T @ data.xaxis[j] for j in joints]  # [3] each, trunk frame
    signs = [1 if float(a @ want) >= 0 else -1 for a, want in zip(axes, _AXES)]
    home = [signs[r] * float(data.qpos[model.jnt_qposadr[j]]) for r, j in enumerate(joints)]
    offsets = [0.0, 0.0, 0.0]
    why = []
    flipped = [r for r, s in zip(_ROLES, signs) if s < 0]
    if flipped:
        why.append(f"the {'/'.join(flipped)} axis points against the trunk's "
                   + "/".join("+x" if r == "abduction" else "+y" for r in flipped))
    if abs(home[1] - GAIT_HIP) > HIP_TOLERANCE:
        offsets[1] = round(signs[1] * (home[1] - GAIT_HIP), 3)  # to 1 mrad, as written
        why.append(f"the home hip {home[1]:+.3f} rad reads as the stock gaits' {GAIT_HIP}")
    if home[2] > 0:  # the knee ahead of the hip
        hip_offset = offsets[1] * signs[1]  # in the joint's own turning sense
        offsets[2] = round(signs[2] * (-2 * GAIT_HIP - hip_offset), 3)
        signs[2] = -signs[2]
        why.append(f"its knee is ahead of the hip at home ({home[2]:+.3f} rad): bound "
                   "reversed, exact at the nominal hip")
    return signs, offsets, "; ".join(why)


def _relpath(path: Path, start: Path) -> str:
    import os

    return os.path.relpath(path.resolve(), start.resolve())


def _keyframe(model, guesses) -> tuple[int, str]:
    if model.nkey == 0:
        raise UserError("the model has no keyframe: pmfsm spawns the robot at one (its "
                        "standing pose)", hint="a published model usually has one ('home')")
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home")
    if key < 0:
        key = 0
        guesses.append(f"home keyframe {model.keyframe(0).name!r}: the model has no 'home', "
                       f"this is its first of {model.nkey}")
    return key, model.keyframe(key).name


def _legs(model, data, trunk: int, where) -> list[tuple[list[int], list[int], int]]:
    """Per leg: its three hinge joints, their actuators, the foot geom."""
    legs = []
    for child in range(model.nbody):
        if model.body_parentid[child] != trunk or child == trunk:
            continue
        chain, body = [], child
        while body >= 0:
            chain.append(body)
            kids = [b for b in range(model.nbody) if model.body_parentid[b] == body and b != body]
            kids = [b for b in kids if _has_hinge(model, b)] or kids
            body = kids[0] if len(kids) == 1 else -1
        joints = [j for b in chain for j in range(model.njnt)
                  if model.jnt_bodyid[j] == b and model.jnt_type[j] == _HINGE]
        if not joints:
            continue
        feet = [g for g in range(model.ngeom) if model.geom_bodyid[g] == chain[-1]
                and (model.geom_contype[g] or model.geom_conaffinity[g])]
        spheres = [g for g in feet if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE]
        # the foot: the lowest sphere at home (a named one when the model names it)
        spheres.sort(key=lambda g: data.geom_xpos[g, 2] - model.geom_size[g, 0])
        if len(spheres) > 1 and model.geom(spheres[0]).name:
            spheres = spheres[:1]
        if len(joints) != 3 or len(spheres) != 1:
            raise UserError(f"{where}: the limb from body {model.body(child).name!r} has "
                            f"{len(joints)} hinge joints and {len(spheres)} colliding spheres at "
                            "its end; pmfsm's legs have 3 joints and one sphere foot")
        acts = []
        for j in joints:
            hits = np.flatnonzero((model.actuator_trntype == mujoco.mjtTrn.mjTRN_JOINT)
                                  & (model.actuator_trnid[:, 0] == j))
            if len(hits) != 1:
                raise UserError(f"{where}: joint {model.joint(j).name!r} has {len(hits)} "
                                "actuators; pmfsm drives each joint with one position servo")
            acts.append(int(hits[0]))
        legs.append((joints, acts, spheres[0]))
    if len(legs) not in (4, 6):
        raise UserError(f"{where}: {len(legs)} legs found from the trunk "
                        f"{model.body(trunk).name!r}; `robot init` proposes 4 or 6")
    return legs


def _has_hinge(model, body: int) -> bool:
    todo = [body]
    while todo:
        b = todo.pop()
        if any(model.jnt_bodyid[j] == b and model.jnt_type[j] == _HINGE for j in range(model.njnt)):
            return True
        todo += [c for c in range(model.nbody) if model.body_parentid[c] == b and c != b]
    return False


def _leg_names(model, data, trunk, legs, guesses) -> list[tuple[str, str]]:
    """(pmfsm name from the position, the model's own name or "") per leg."""
    rot = data.xmat[trunk].reshape(3, 3)
    where = [rot.T @ (data.xpos[model.jnt_bodyid[joints[0]]] - data.xpos[trunk])
             for joints, _, _ in legs]
    xs = sorted(p[0] for p in where)
    rows = ("F", "R") if len(legs) == 4 else ("F", "M", "R")
    per_row = 2
    out = []
    for (joints, _, _), p in zip(legs, where):
        row = rows[sum(p[0] < x for x in xs) // per_row]  # rank from the front
        side = "L" if p[1] > 0 else "R"
        own = _own_name(model.body(model.jnt_bodyid[joints[0]]).name)
        out.append((row + side, own if own and own != row + side else ""))
    if len({n for n, _ in out}) != len(out):
        raise UserError("the legs' positions do not split into front/rear and left/right pairs")
    guesses.append("leg names from positions at home (x forward, y left in the trunk's frame)"
                   + ("; the model's names in comments" if any(o for _, o in out) else ""))
    return out


def _own_name(body_name: str) -> str:
    match = re.match(r"([A-Za-z]{2})(?:[_\-]|$)", body_name)
    return match.group(1).upper() if match else ""


def _imu(model, trunk: int, guesses) -> str | None:
    sites = [model.site(s).name for s in range(model.nsite) if model.site_bodyid[s] == trunk
             and model.site(s).name]
    named = [s for s in sites if "imu" in s.lower()]
    if named:
        return named[0]
    if sites:
        guesses.append(f"imu site {sites[0]!r}: the trunk's first site (none is named imu)")
        return sites[0]
    guesses.append("no imu: the trunk has no named site (its own frame is used)")
    return None
