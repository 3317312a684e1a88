"""Where a result came from: the code's commit and the library versions, for every run
folder (`run.json`) and every eval JSON, so a figure can be traced to the code that made it
and a difference between machines to the versions and the CPU (bit-for-bit reproduction
holds only for the same platform, versions and CPU: libm and the SIMD kernels torch and
MuJoCo pick round differently on another CPU, even one of the same vector unit, and a 25 s
closed loop amplifies the last bit into centimetres of D). `cpu` records the CPU model
(vendor, family, model, stepping, name) and torch's vector unit (capability).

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


CPUINFO_KEYS = {"vendor_id": "vendor", "cpu family": "family", "model": "model",
                "stepping": "stepping", "model name": "name"}


@cache
def cpu_model() -> dict:
    """The CPU's identity: from /proc/cpuinfo's first processor on Linux (vendor, family,
    model, stepping, name), else the platform's processor string."""
    info: dict = {}
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            for line in f:
                if not line.strip():
                    break  # the first processor's block only
                key, _, value = line.partition(":")
                if key.strip() in CPUINFO_KEYS:
                    info[CPUINFO_KEYS[key.strip()]] = value.strip()[:100]
    except OSError:
        pass
    return info or {"name": platform.processor() or None}


def cpu() -> dict:
    """The CPU model, and torch's vector unit (`get_cpu_capability()`, which
    ATEN_CPU_CAPABILITY can lower) when torch is imported (None otherwise: no torch here)."""
    torch = sys.modules.get("torch")
    capability = None
    if torch is not None:
        try:
            capability = torch.backends.cpu.get_cpu_capability()
        except (AttributeError, RuntimeError):
            pass
    return {**cpu_model(), "capability": capability}


def provenance() -> dict:
    """Code version, Python, platform, CPU and library versions (a JSON-ready dict)."""
    return {**_static(), "cpu": cpu()}


@cache
def _static() -> dict:
    return {**code_version(), "python": sys.version.split()[0],
            "platform": platform.platform(), "machine": platform.machine(),
            **{lib: _version(lib) for lib in LIBRARIES}}
