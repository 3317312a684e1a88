"""Which of the model's physics settings a task overrides: declared, printed, recorded.

A robot's MJCF has its own timestep, friction cone, impratio, solver and friction. A task
keeps each one unless it declares its own (`physics:` and `terrain.friction` in the task
file, pmfsm.envs.task): the timestep is always the task's `physics_dt` (the control step
must be a whole number of physics steps), everything else is the model's where the task
says nothing. `settings` lists, per setting, the value used, the model's and where the
used one comes from; it is printed once per process when a simulation is built and
recorded in run.json and in every eval JSON (`physics`). No torch here.
"""
from __future__ import annotations

import sys

import mujoco

_SOLVERS = {0: "PGS", 1: "CG", 2: "Newton"}
_CONES = {0: "pyramidal", 1: "elliptic"}
_SAID: set = set()


def model_values(model: mujoco.MjModel) -> dict:
    """The model's own settings (of a model compiled with no override)."""
    friction = model.geom_friction[:, 0]
    return {"timestep": float(model.opt.timestep), "impratio": float(model.opt.impratio),
            "cone": _CONES[int(model.opt.cone)], "solver": _SOLVERS[int(model.opt.solver)],
            "iterations": int(model.opt.iterations),
            "friction": float(friction[0]) if len(set(friction.tolist())) == 1
            else f"per geom ({friction.min():g} to {friction.max():g})"}


def settings(task, model: mujoco.MjModel) -> dict:
    """{setting: {"used", "model", "from"}} for `task` on the robot's own `model`."""
    own = model_values(model)
    declared = task.physics.model_dump(exclude_none=True)
    declared["timestep"] = task.physics_dt
    if task.terrain.friction is not None:
        declared["friction"] = task.terrain.friction
    out = {}
    for name, value in own.items():
        if name in declared:
            why = ("task (physics_dt)" if name == "timestep" and "physics_dt" in task.model_fields_set
                   else "pmfsm's default physics_dt" if name == "timestep" else "task")
            out[name] = {"used": declared[name], "model": value, "from": why}
        else:
            out[name] = {"used": value, "model": value, "from": "model"}
    return out


def overrides(task) -> dict:
    """The keyword arguments a simulator takes for the task's declared settings."""
    return task.physics.model_dump(exclude_none=True)


def say(robot_name: str, record: dict) -> None:
    """One line on stderr, once per process and robot/settings, naming every override."""
    parts = []
    for name, row in record.items():
        if row["from"] == "model":
            parts.append(f"{name} {row['used']} (model's)")
        elif row["used"] != row["model"]:
            parts.append(f"{name} {row['used']} ({row['from']}; the model's {row['model']})")
        else:
            parts.append(f"{name} {row['used']} ({row['from']}, as the model)")
    line = f"physics of robot {robot_name}: " + ", ".join(parts)
    if line not in _SAID:
        _SAID.add(line)
        print(line, file=sys.stderr)


def record_from_specs(specs: dict) -> dict | None:
    """`settings` for a run's stored texts (run.json), None without a stored robot/task."""
    from pmfsm.envs.robot import model_spec
    from pmfsm.envs.run_spec import restore_robot
    from pmfsm.envs.task import parse_task

    try:
        robot = restore_robot(specs)
        task = specs.get("task") if isinstance(specs, dict) else None
        if robot is None or not isinstance(task, dict):
            return None
        return settings(parse_task(task["text"], task.get("name", "task")),
                        model_spec(robot).compile())
    except Exception:  # noqa: BLE001  (a record, never a reason for a run to fail)
        return None
