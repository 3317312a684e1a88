"""The bundle's manifest.json: what `pmfsm export` writes and `pmfsm.deploy` reads.

Everything robot-specific comes from the env the run was trained in (its robot model: leg
and joint names in actuator order, leg lengths, home pose, joint limits, the position
servos' gains), never from constants here. docs/deploy.md describes every field.
"""
from __future__ import annotations

import platform

import numpy as np

from pmfsm.deploy.bundle import BUNDLE_FORMAT, BUNDLE_VERSION  # the reader's, one definition

ONNX_OPSET = 17  # the opset pmfsm.export.bundle writes the controller graph with

# the 8 observations every agent shares (pmfsm.envs.agents.COMMON_OBS), in order
COMMON_LAYOUT = (
    ("body_z_axis", 3, "1", "the body frame's z axis in world coordinates (unit vector; "
     "from the orientation quaternion: third column of the body-to-world rotation)"),
    ("forward_velocity", 1, "m/s", "trunk velocity along world +x (the walking direction)"),
    ("angular_velocity", 3, "rad/s", "trunk angular velocity in the body frame (gyro)"),
    ("target_velocity", 1, "m/s", "the commanded forward velocity"),
)
FEATURE_LAYOUT = {
    "leg_states": ("1", "each leg's sub-automaton state in leg order: 0 extension, "
                   "1 retraction, 2 support (the controller's own FSM)"),
    "reflex": ("1", "the active reflex's code, 0 for none (the controller's own FSM)"),
    "phase": ("1", "(cos, sin) of the trajectory generator's phase (the controller's own TG)"),
    "contacts": ("1", "foot contacts in leg order, 0 or 1 (sensors)"),
}


def _observation_layout(agent, num_legs: int) -> list[dict]:
    layout, start = [], 0
    rows = [(n, w, u, d) for n, w, u, d in COMMON_LAYOUT]
    rows += [(name, width, *FEATURE_LAYOUT[name])
             for name, width in agent.feature_widths(num_legs)]
    for name, width, unit, doc in rows:
        layout.append({"name": name, "start": start, "size": width, "unit": unit, "doc": doc})
        start += width
    return layout


def _action_layout(action_map, legs) -> list[dict]:
    low, span = action_map.low.tolist(), action_map.span.tolist()
    units = {"f": "Hz", "A": "rad", "h": "m"}
    rows = [{"name": name, "index": i, "raw": [-1.0, 1.0], "maps_to": [low[i], low[i] + span[i]],
             "unit": units[name], "doc": "raw -1 -> min, +1 -> max, linear"}
            for i, name in enumerate(("f", "A", "h"))]
    for k, (leg, joint) in enumerate((leg, j) for leg in legs for j in ("hip", "knee")):
        rows.append({"name": f"{leg}_{joint}_feedback", "index": 3 + k, "raw": [-1.0, 1.0],
                     "scale": action_map.feedback_scale, "unit": "rad",
                     "doc": "added to the prior's target: raw x feedback_scale"})
    return rows


def _robot(env) -> dict:
    """Legs, joints (the env's joint order), geometry, limits and servo gains of the env's
    robot (its robot file, pmfsm.envs.robot_spec, and the MJCF it names)."""
    sim, kin, robot = env.sim, env.kinematics, env.robot
    model, index = sim.model, sim.index
    k = robot.num_legs
    per_leg = lambda t: np.asarray(t, dtype=float).reshape(k, 3).tolist()  # noqa: E731
    return {
        "name": robot.name,
        "legs": list(robot.leg_names),
        "joints_per_leg": ["abduction", "hip", "knee"],
        "joints": list(robot.joint_names),  # MJCF joint names, the order of joint_pos/targets
        "thigh_length": float(kin.thigh), "calf_length": float(kin.calf),  # m
        "nominal": per_leg(kin.nominal), "lower": per_leg(kin.lower),
        "upper": per_leg(kin.upper),  # rad, [L][3]
        # m per leg: the foot's depth below the hip at the home pose (a pose's lift is above it)
        "nominal_depth": kin.nominal_depth().tolist(),
        # the robot file's joint convention (docs/robots.md): every angle in this bundle is
        # pmfsm's; the robot's own joint angle is sign * pmfsm angle + offset
        "joint_map": {"rule": "model angle = sign * pmfsm angle + offset",
                      "sign": per_leg(robot.joint_signs), "offset": per_leg(robot.joint_offsets)},
        "pd": {
            "kind": "position servo: torque = kp (target - q) - kd dq, clipped to force_limit",
            "kp": model.actuator_gainprm[index.actuator_ids, 0].tolist(),  # N·m/rad
            "kd": model.dof_damping[index.dof_adr].tolist(),  # N·m·s/rad (joint damping)
            "force_limit": model.actuator_forcerange[index.actuator_ids].tolist(),  # N·m
        },
    }


def _versions() -> dict:
    import onnx
    import torch

    import pmfsm

    return {"pmfsm": pmfsm.__version__, "torch": torch.__version__, "onnx": onnx.__version__,
            "onnx_opset": ONNX_OPSET, "python": platform.python_version()}


def _graph(path, step) -> dict:
    """The graph's file, opset and declared inputs and outputs (read back from the written
    model: name, shape with "batch" first, dtype), and which of them are the state."""
    import onnx

    model = onnx.load(str(path))
    kinds = {onnx.TensorProto.FLOAT: "float32", onnx.TensorProto.DOUBLE: "float64",
             onnx.TensorProto.BOOL: "bool", onnx.TensorProto.INT64: "int64"}

    def spec(value) -> dict:
        tensor = value.type.tensor_type
        dims = [d.dim_param or d.dim_value for d in tensor.shape.dim]
        return {"name": value.name, "shape": ["batch", *dims[1:]], "dtype": kinds[tensor.elem_type]}

    return {"file": path.name, "opset": ONNX_OPSET,
            "inputs": [spec(v) for v in model.graph.input],
            "outputs": [spec(v) for v in model.graph.output],
            "state": step.state_layout(),
            "doc": "one control step for a batch of robots; feed next_<dtype> back as "
                   "state_<dtype>; reset true starts a robot afresh (docs/deploy.md)"}


def manifest(ckpt, env, step, control_hz: float, checkpoint_sha: str,
             checkpoint_name: str, graph_path) -> dict:
    """The bundle's manifest.json for a loaded Checkpoint (pmfsm.train.checkpoint), the env
    and controller step built from it, and the written graph."""
    from pmfsm.deploy.bundle import manifest_digest, sha256_file

    task, agent = env.task, env.agent
    legs = list(env.prior.legs)
    prior = {"kind": agent.prior}
    if agent.prior == "fsm":
        prior.update(states=list(step.prior.state_names), reflexes=list(step.prior.reflex_ids),
                     uses_body=step.uses_body)
    data = {
        "format": BUNDLE_FORMAT,
        "version": BUNDLE_VERSION,
        "agent": agent.name,
        "prior": prior,
        "graph": _graph(graph_path, step),
        "policy": {"obs_dim": int(ckpt.obs_dim), "action_dim": int(ckpt.action_dim),
                   "deterministic": "tanh of the Gaussian mean (what pmfsm eval runs)"},
        "robot": _robot(env),
        "control": {"hz": float(control_hz), "dt": 1.0 / float(control_hz),
                    "trained_hz": float(task.control_hz),
                    "physics_dt": float(task.physics_dt),
                    # m/s: the task's stand mode (velocity.stand_below), None without one
                    "stand_below": task.velocity.stand_below,
                    # what it holds at that speed (velocity.stand_holds): amplitude, feedback
                    "stand_holds": list(task.velocity.stand_holds)},
        "observation": _observation_layout(agent, env.robot.num_legs),
        "action": _action_layout(env.action_map, legs),
        "feedback_scale": float(env.action_map.feedback_scale),
        "joint_targets": {"order": "robot.joints", "unit": "rad",
                          "doc": "prior + feedback, clipped to robot.lower/upper"},
        # the spec texts the run used, as the checkpoint stores them (task, gait, reflexes):
        # `pmfsm eval --bundle` builds its env from them
        "specs": ckpt.specs,
        "source": {"checkpoint": checkpoint_name, "sha256": checkpoint_sha,
                   "task": ckpt.run.task, "frames": int(ckpt.frames),
                   "seed": int(ckpt.run.seed)},
        "versions": _versions(),
        "files": {graph_path.name: sha256_file(graph_path)},  # name -> sha256
    }
    data["digest"] = manifest_digest(data)  # over every field above
    return data
