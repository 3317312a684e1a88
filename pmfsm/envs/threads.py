"""How many physics threads a process may use, as set by whoever started it (no imports of
torch or mujoco here: the experiment driver sets it for its runs)."""
from __future__ import annotations

import os

SIM_THREADS_ENV = "PMFSM_SIM_THREADS"  # a positive integer; unset: every CPU the process has


def sim_threads_from_env() -> int | None:
    """The thread count in $PMFSM_SIM_THREADS, or None when unset or not a positive int."""
    value = os.environ.get(SIM_THREADS_ENV, "").strip()
    return int(value) if value.isdigit() and int(value) > 0 else None
