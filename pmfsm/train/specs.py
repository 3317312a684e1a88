"""Which spec files a run uses (task, gait, reflexes, robot), and their text for the
checkpoint.

A checkpoint stores the TEXT of these files, so a run can be re-evaluated or resumed with
exactly the specs it was trained with even after the files on disk change: `materialize`
writes the stored texts into a private temporary folder, under sanitized names.
"""
from __future__ import annotations

import os
import re
from pathlib import Path

from pmfsm import assets
from pmfsm.assets import STOCK_TASKS
from pmfsm.envs.robot_spec import load_robot
from pmfsm.errors import UserError


def task_path(task: str) -> Path:
    """A stock task name or a path to a task YAML -> the file."""
    return assets.resolve(task, "task")


def _entry(path: Path | None) -> dict | None:
    if path is None:
        return None
    from pmfsm.dsl.limits import MAX_FILE_BYTES
    from pmfsm.inputs import read_capped

    try:  # a regular file, read to the spec-file limit (the env's parser refuses more)
        text = read_capped(path, MAX_FILE_BYTES)[:MAX_FILE_BYTES + 1].decode("utf-8", "replace")
    except OSError:
        text = None  # e.g. not written yet; the env's loader says what is wrong
    return {"path": str(path), "name": path.name, "text": text}


def collect_specs(task: str, agent: str, gait: str | None, reflexes: list[str] | None,
                  robot: str | None = None) -> dict:
    """The spec files this run reads, with their text, plus the arguments as given. The
    robot: `robot` (--robot) or the task's, its robot file and its MJCF."""
    if reflexes and agent != "pmfsm-reflex":  # it would record reflexes it never runs
        raise UserError(f"reflexes need the agent pmfsm-reflex; agent {agent} runs none and "
                        "does not observe a reflex state")
    # the files the env reads: the same defaults and stock names (pmfsm.assets)
    fsm = agent.startswith("pmfsm")
    gait_path = assets.resolve(gait or (assets.DEFAULT_GAIT if fsm else assets.DEFAULT_TG),
                               "gait" if fsm else "tg")
    names = reflexes or (assets.DEFAULT_REFLEXES if agent == "pmfsm-reflex" else ())
    reflex_paths = [assets.resolve(name, "reflex") for name in names]
    robot_path = _robot_path(task, robot)
    return {
        "task": _entry(task_path(task)),
        "gait": _entry(gait_path),
        "reflexes": [_entry(p) for p in reflex_paths],
        "gait_arg": gait,
        "reflexes_arg": list(reflexes) if reflexes else None,
        "robot": _entry(robot_path),
        "robot_mjcf": _entry(load_robot(robot_path).mjcf_path()),
        "robot_arg": robot,
    }


def _robot_path(task: str, robot: str | None) -> Path:
    """The robot file of a run: `robot` (a stock name or path), else the task's."""
    if robot is not None:
        return Path(load_robot(robot).source)  # validated: a bad robot file fails here
    from pmfsm.envs.task import load_task

    return load_task(task).robot_path()


def restore_robot(specs: dict):
    """The robot a checkpoint was trained on (a RobotSpec compiled from its stored robot
    file and MJCF texts: no file opened), or None for a checkpoint older than robot files
    (its task's robot, the A1)."""
    entry, mjcf = (specs.get("robot"), specs.get("robot_mjcf")) if isinstance(specs, dict) \
        else (None, None)
    if entry is None:
        return None
    if not all(isinstance(e, dict) and isinstance(e.get("text"), str) for e in (entry, mjcf)):
        raise UserError("the checkpoint's robot texts are damaged")
    from pmfsm.envs.robot_spec import parse_robot

    where = entry.get("path") if isinstance(entry.get("path"), str) else "<robot>"
    return parse_robot(entry["text"], f"{where} (stored in the checkpoint)", mjcf["text"])


SPEC_SUFFIXES = (".fsm", ".yaml", ".yml")
SAFE_CHARS = re.compile(r"[^A-Za-z0-9_-]+")


def _safe_name(stored: object, role: str) -> str:
    """A file name for a spec text restored from a checkpoint: `<role>-<stem><suffix>`
    with only [A-Za-z0-9_-] in the stem. Nothing of the stored name is used as a path."""
    name = stored if isinstance(stored, str) else ""
    suffix = next((s for s in SPEC_SUFFIXES if name.lower().endswith(s)), None)
    if suffix is None:
        raise UserError(f"the checkpoint names its {role} spec {name[:60]!r}: not a spec file "
                        f"name (expected {', '.join(SPEC_SUFFIXES)})")
    stem = SAFE_CHARS.sub("_", name[: -len(suffix)]).strip("_")[:60] or "spec"
    return f"{role}-{stem}{suffix}"


def _restore(entry: object, role: str, folder: Path) -> str:
    """Write one stored spec text into `folder` (never over an existing file or through a
    link: O_EXCL) and return its path."""
    if not isinstance(entry, dict) or not isinstance(entry.get("text"), str):
        raise UserError(f"the checkpoint does not hold the text of its {role} spec",
                        hint="a checkpoint written by `pmfsm train` always does: is it damaged?")
    path = folder / _safe_name(entry.get("name"), role)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0), 0o666)
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        f.write(entry["text"])
    return str(path)


def materialize(specs: dict, folder: Path) -> tuple[str | None, list[str] | None]:
    """(gait, reflexes) arguments for make_env that reproduce the stored specs exactly.

    Every stored spec text is written into `folder`, which must be a fresh private folder
    (a `tempfile.TemporaryDirectory`), under a sanitized name; the paths and names stored
    in the checkpoint are never used as paths (a checkpoint is untrusted input). A run
    that used the env's default reflexes gets them passed explicitly: the same texts.
    """
    if not isinstance(specs, dict):
        raise UserError("the checkpoint's spec texts are damaged (specs is not a table)")
    folder = Path(folder)
    folder.mkdir(mode=0o700, parents=True, exist_ok=True)
    gait = specs.get("gait")
    gait_path = None if gait is None else _restore(gait, "gait", folder)
    entries = specs.get("reflexes") or []
    if not isinstance(entries, list):
        raise UserError("the checkpoint's spec texts are damaged (reflexes is not a list)")
    reflexes = [_restore(e, f"reflex{i + 1}", folder) for i, e in enumerate(entries)]
    return gait_path, (reflexes or None)


def warn_if_task_changed(specs: dict, task: str | None = None) -> None:
    """The task YAML is read from disk (its robot path is relative to it): say if the file
    differs from the text stored at training. `task` is the task as the user names it now
    (a stock name or a path); without it only a stock task is compared. The stored path is
    never opened (it comes from the checkpoint)."""
    import sys

    entry = specs.get("task") if isinstance(specs, dict) else None
    if not isinstance(entry, dict) or not isinstance(entry.get("text"), str):
        return
    if task is None:
        name = entry.get("name") if isinstance(entry.get("name"), str) else ""
        task = name.removesuffix(".yaml")
        if task not in STOCK_TASKS:
            return
    path = task_path(task)
    try:
        changed = path.is_file() and path.read_text(encoding="utf-8") != entry["text"]
    except (OSError, UnicodeDecodeError):
        return  # loading the task reports it
    if changed:
        print(f"warning: {path} changed since the checkpoint was written; using the file as it "
              "is now (the stored text is in the checkpoint's specs.task)", file=sys.stderr)


def check_task_name(task: str) -> None:
    """A stock task or an existing file, else a UserError naming the stock tasks."""
    assets.find(task, "task")
