"""Which spec files a run uses (task, gait, reflexes), and their text for the checkpoint.

A checkpoint stores the TEXT of these files, so a run can be re-evaluated with exactly the
specs it was trained with even after the files on disk change: `materialize` writes the
stored text back out (to a temporary folder) when it differs from what is on disk.
"""
from __future__ import annotations

from pathlib import Path

from pmfsm.errors import UserError
from pmfsm.train.config import REPO_ROOT

STOCK_TASKS = ("vel", "per", "str", "train-flat", "train-stairs")
DEFAULT_GAIT = REPO_ROOT / "gaits" / "trot.fsm"  # FSM agents (the env's default)
DEFAULT_TG = REPO_ROOT / "gaits" / "tg" / "trot.yaml"  # PMTG agents
DEFAULT_REFLEXES = ("upstairs", "downstairs")


def task_path(task: str) -> Path:
    """A stock task name or a path to a task YAML -> the file."""
    p = Path(task)
    if p.suffix in (".yaml", ".yml") or p.exists():
        return p
    return REPO_ROOT / "envs" / f"{task}.yaml"


def _default_reflexes() -> list[Path]:
    found = []
    for name in DEFAULT_REFLEXES:
        for ext in (".fsm", ".yaml", ".yml"):
            p = REPO_ROOT / "reflexes" / f"{name}{ext}"
            if p.exists():
                found.append(p)
                break
    return found


def _entry(path: Path | None) -> dict | None:
    if path is None:
        return None
    try:
        return {"path": str(path), "name": path.name, "text": path.read_text()}
    except OSError:
        return {"path": str(path), "name": path.name, "text": None}  # e.g. not written yet


def collect_specs(task: str, agent: str, gait: str | None, reflexes: list[str] | None) -> dict:
    """The spec files this run reads, with their text, plus the arguments as given."""
    gait_path = Path(gait) if gait else (DEFAULT_GAIT if agent.startswith("pmfsm") else DEFAULT_TG)
    if reflexes:
        reflex_paths = [Path(r) for r in reflexes]
    else:
        reflex_paths = _default_reflexes() if agent == "pmfsm-reflex" else []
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
    if task in STOCK_TASKS:
        return
    if not Path(task).is_file():
        raise UserError(
            f"unknown task '{task}'",
            hint=f"a stock task ({', '.join(STOCK_TASKS)}) or the path to a task YAML",
        )
