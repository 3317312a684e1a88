"""Where a result came from: the code's commit and the library versions, for every run
folder (`run.json`) and every eval JSON, so a figure can be traced to the code that made it
and a difference between machines to the versions (bit-for-bit reproduction holds only for
the same platform and versions).

Light: no torch import (versions come from the installed distributions' metadata).
"""
from __future__ import annotations

import platform
import subprocess
import sys
from functools import cache
from importlib import metadata
from pathlib import Path

LIBRARIES = ("torch", "torchrl", "tensordict", "mujoco", "numpy", "pydantic", "lark")


def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def _git(args: list[str], cwd: Path) -> str | None:
    try:
        r = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return r.stdout.strip() if r.returncode == 0 else None


@cache
def code_version() -> dict:
    """The commit of the checkout this pmfsm was imported from (None from a wheel) and
    whether its tracked files differ from that commit (`dirty`)."""
    from pmfsm import __version__

    root = Path(__file__).resolve().parent.parent
    commit = _git(["rev-parse", "HEAD"], root) if (root / ".git").exists() else None
    dirty = None
    if commit is not None:
        status = _git(["status", "--porcelain", "--untracked-files=no", "--", "pmfsm"], root)
        dirty = bool(status) if status is not None else None
    return {"pmfsm": __version__, "commit": commit, "dirty": dirty, "source": str(root)}


@cache
def provenance() -> dict:
    """Code version, Python, platform and library versions (a JSON-ready dict)."""
    return {**code_version(), "python": sys.version.split()[0],
            "platform": platform.platform(), "machine": platform.machine(),
            **{lib: _version(lib) for lib in LIBRARIES}}
