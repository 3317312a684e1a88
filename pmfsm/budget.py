"""What a command will cost, checked before it starts: the physics work of a batch of
episodes (control steps x physics substeps x robots x runs) is announced on stderr when it
is long and refused when it is absurd, and a number of robots whose memory cannot fit on
this machine is refused with the estimate, instead of failing after minutes with "can't
allocate memory". No heavy imports.
"""
from __future__ import annotations

import os
import sys

from pmfsm.errors import UsageError, UserError

# robot-substeps (one MuJoCo step of one robot, with its share of the env's work): `pmfsm
# demo --num-envs 16` (25 s, flat) took 250 us each on this project's 2-core machine at load
# 11, so about 100 us idle. LONG_WORK is then about a minute, MAX_WORK about four months:
# more is a typo (an hour-long episode at 1e-4 s physics on 10 000 robots), not a run
LONG_WORK = 5e5
MAX_WORK = 1e11
SECONDS_PER_SUBSTEP = 1e-4  # s per robot-substep, for the estimate's wording only
# bytes one simulated robot holds: its MuJoCo model copy and data arena (measured 320 KB
# of address space per robot on a stairs course, 2026-12, /tmp/mem2.py in the report) and
# its share of the env's tensors, rounded up
BYTES_PER_ROBOT = 512 << 10


def substeps_of(task) -> int:
    """MuJoCo steps per control step of a TaskSpec (its physics_dt divides the period)."""
    return max(1, round(1.0 / (task.control_hz * task.physics_dt)))


def check_work(what: str, steps: int, substeps: int, robots: int, runs: int = 1,
               show: bool = True) -> float:
    """The work of `runs` batches of `robots` robots for `steps` control steps of
    `substeps` physics steps: refused (a UserError) beyond MAX_WORK, announced on stderr
    beyond LONG_WORK when `show`. Returns the robot-substeps."""
    work = float(steps) * substeps * robots * runs
    shape = (f"{steps} control steps x {substeps} substeps x {robots} robots"
             + (f" x {runs} runs" if runs != 1 else ""))
    if work > MAX_WORK:
        raise UserError(f"{what}: {shape} = {work:.3g} physics steps, about "
                        f"{_duration(work)} of simulation; at most {MAX_WORK:.0e}",
                        hint="shorten episode_seconds, raise physics_dt, or run fewer "
                        "robots or episodes")
    if work > LONG_WORK and show:
        print(f"{what}: {shape} = {work:.3g} physics steps, roughly {_duration(work)} "
              "on one core", file=sys.stderr)
    return work


def _duration(work: float) -> str:
    s = work * SECONDS_PER_SUBSTEP
    for unit, size in (("days", 86400), ("hours", 3600), ("minutes", 60)):
        if s >= size:
            return f"{s / size:.1f} {unit}"
    return f"{s:.0f} s"


def available_bytes() -> int | None:
    """Memory this process may still take: MemAvailable (Linux), else free pages."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, AttributeError):
        return None


def check_memory(flag: str, robots: int, extra_bytes: int = 0, what: str = "") -> int:
    """Refuse (a UsageError naming `flag`) `robots` robots plus `extra_bytes` (say a
    training batch) that cannot fit in this machine's available memory. Returns the
    estimate in bytes."""
    need = robots * BYTES_PER_ROBOT + extra_bytes
    have = available_bytes()
    if have is not None and need > have:
        parts = f"{robots} robots x {BYTES_PER_ROBOT >> 10} KiB" + (
            f" + {extra_bytes / 2**30:.1f} GiB {what}" if extra_bytes else "")
        raise UsageError(f"{flag} {robots}: needs about {need / 2**30:.1f} GiB ({parts}); "
                         f"this machine has {have / 2**30:.1f} GiB available",
                         hint=f"lower {flag}" + ("" if extra_bytes else
                                                 f" (to at most about {have // BYTES_PER_ROBOT})")
                         + ", or use a machine with more memory")
    return need
