"""Checkpoints: one `torch.save`d dict per file, written atomically, validated on load.

A checkpoint carries everything needed to resume or re-evaluate a run without the files it
was trained with: the config, the agent and task names, the TEXT of the spec files (task,
gait, reflexes), the network and optimiser states, the observation normaliser, the frame
counter and the RNG state. Only tensors, numbers, strings, lists and dicts are stored, so
it loads with `torch.load(weights_only=True)` (no pickled code is ever executed).
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import torch

from pmfsm.errors import UserError

FORMAT = "pmfsm-checkpoint"
FORMAT_VERSION = 1
REQUIRED_KEYS = (
    "format", "version", "agent", "task", "config", "specs", "frames", "iteration",
    "seed", "obs_dim", "action_dim", "model", "optimizer", "normalizer", "rng",
)
LATEST = "latest.pt"  # name of the newest checkpoint in a run's folder


def save_checkpoint(path: str | Path, payload: dict[str, Any]) -> Path:
    """Write `payload` to `path` atomically (temp file in the same folder + os.replace)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {"format": FORMAT, "version": FORMAT_VERSION, **payload}
    missing = [k for k in REQUIRED_KEYS if k not in data]
    if missing:  # a bug in the caller, not a user error
        raise ValueError(f"checkpoint payload lacks {missing}")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            torch.save(data, f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def load_checkpoint(path: str | Path, agent: str | None = None, task: str | None = None) -> dict:
    """Load and validate a checkpoint; refuse (UserError) a corrupt, foreign or mismatched one.

    `agent` / `task`, when given, must match what the checkpoint was trained with.
    """
    path = Path(path)
    if not path.is_file():
        raise UserError(f"no checkpoint at {path}")
    try:
        data = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # zip/pickle/EOF errors: all mean "not a readable checkpoint"
        text = str(exc).strip()
        reason = text.splitlines()[0].split(". ")[0] if text else type(exc).__name__
        raise UserError(
            f"{path} is not a readable checkpoint (corrupt or truncated file: {reason[:120]})",
            hint="delete it, or resume from an earlier checkpoint (ckpt-*.pt in the same folder)",
        ) from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise UserError(f"{path} is not a pmfsm checkpoint (no '{FORMAT}' marker)")
    if data.get("version") != FORMAT_VERSION:
        raise UserError(
            f"{path} has checkpoint format version {data.get('version')}; "
            f"this pmfsm reads version {FORMAT_VERSION}"
        )
    missing = [k for k in REQUIRED_KEYS if k not in data]
    if missing:
        raise UserError(f"{path} is an incomplete checkpoint: it lacks {', '.join(missing)}")
    if agent is not None and data["agent"] != agent:
        raise UserError(
            f"{path} was trained for agent '{data['agent']}', not '{agent}'",
            hint="pass the same --agent, or a different --out for a new run",
        )
    if task is not None and data["task"] != task:
        raise UserError(
            f"{path} was trained on task '{data['task']}', not '{task}'",
            hint="pass the same --task, or a different --out for a new run",
        )
    return data


def latest_checkpoint(run_dir: str | Path) -> Path | None:
    path = Path(run_dir) / LATEST
    return path if path.exists() else None
