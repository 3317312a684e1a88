"""Which spec files a run uses (task, gait, reflexes), and their text for the checkpoint.

A checkpoint stores the TEXT of these files, so a run can be re-evaluated with exactly the
specs it was trained with even after the files on disk change: `materialize` writes the
stored text back out (to a temporary folder) when it differs from what is on disk.
"""
from __future__ import annotations

from pathlib import Path

from pmfsm import assets
from pmfsm.assets import STOCK_TASKS
from pmfsm.errors import UserError


def task_path(task: str) -> Path:
    """A stock task name or a path to a task YAML -> the file."""
    return assets.resolve(task, "task")


def _entry(path: Path | None) -> dict | None:
    if path is None:
        return None
    try:
        return {"path": str(path), "name": path.name, "text": path.read_text()}
    except OSError:
        return {"path": str(path), "name": path.name, "text": None}  # e.g. not written yet


def collect_specs(task: str, agent: str, gait: str | None, reflexes: list[str] | None) -> dict:
    """The spec files this run reads, with their text, plus the arguments as given."""
    # the files the env reads: the same defaults and stock names (pmfsm.assets)
    fsm = agent.startswith("pmfsm")
    gait_path = assets.resolve(gait or (assets.DEFAULT_GAIT if fsm else assets.DEFAULT_TG),
                               "gait" if fsm else "tg")
    names = reflexes or (assets.DEFAULT_REFLEXES if agent == "pmfsm-reflex" else ())
    reflex_paths = [assets.resolve(name, "reflex") for name in names]
    return {
        "task": _entry(task_path(task)),
        "gait": _entry(gait_path),
        "reflexes": [_entry(p) for p in reflex_paths],
        "gait_arg": gait,
        "reflexes_arg": list(reflexes) if reflexes else None,
    }


def materialize(specs: dict, folder: Path) -> tuple[str | None, list[str] | None]:
    """(gait, reflexes) arguments for make_env that reproduce the stored specs.

    A spec whose stored text equals the file on disk is passed by its path (or left to the
    env's default when the run used the default); one that differs is written to `folder`.
    """

    def resolve(entry: dict | None, given) -> str | None:
        if entry is None or entry.get("text") is None:
            return given
        on_disk = Path(entry["path"])
        if on_disk.exists() and on_disk.read_text() == entry["text"]:
            return given if given is None else str(on_disk)
        folder.mkdir(parents=True, exist_ok=True)
        out = folder / entry["name"]
        out.write_text(entry["text"])
        return str(out)

    gait = resolve(specs.get("gait"), specs.get("gait_arg"))
    reflex_entries = specs.get("reflexes") or []
    reflex_args = specs.get("reflexes_arg")
    paths = [resolve(e, e["path"] if reflex_args else None) for e in reflex_entries]
    if reflex_args is None and all(p is None for p in paths):
        return gait, None
    # one reflex differs from disk: pass them all explicitly
    return gait, [p if p is not None else e["path"] for p, e in zip(paths, reflex_entries)]


def warn_if_task_changed(specs: dict) -> None:
    """The task YAML is read from disk (its robot path is relative to it): say if it changed."""
    import sys

    entry = specs.get("task") or {}
    path = Path(entry.get("path", ""))
    if entry.get("text") is not None and path.is_file() and path.read_text() != entry["text"]:
        print(f"warning: {path} changed since the checkpoint was written; using the file as it "
              "is now (the stored text is in the checkpoint's specs.task)", file=sys.stderr)


def check_task_name(task: str) -> None:
    """A stock task or an existing file, else a UserError naming the stock tasks."""
    assets.find(task, "task")
