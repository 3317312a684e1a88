"""A watchdog that ends the local Ray of `pmfsm experiment run` when its driver dies,
however it dies.

Ray 2.x ties the head processes it starts (GCS, raylet, log monitor, dashboard) to the
driver with the kernel (prctl PR_SET_PDEATHSIG), and the task workers exit when their
raylet goes. Its dashboard agent and runtime-env agent do not: they are the raylet's
children, notice its death, log "SystemExit" and stay alive (measured: > 8 minutes after
a SIGKILL of the driver, until killed; ray-project/ray#52385). A SIGKILL runs none of the
driver's own clean-up, so the clean-up lives in another process:

    python -m pmfsm.experiment.reaper DRIVER_PID     (stdin: the read end of a pipe)

The driver keeps the pipe's write end; the watchdog, in its own session (a Ctrl-C or a
kill of the driver's process group does not reach it), records the driver's descendants
every POLL_S, and when the pipe closes (the driver has exited, in any way) it sends
SIGTERM to those still alive, then SIGKILL after GRACE_S. A process is matched by pid and
start time, so a pid the system has since reused is never touched; processes that were
never the driver's descendants (another driver's Ray) are never seen. The runs' own
commands (`pmfsm.cli.child` and what they start) are left alone: they already get
SIGTERM when their Ray worker dies, and checkpoint on it (a second signal would stop
them before they save). Linux only (/proc); elsewhere the driver starts no watchdog.
"""
from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

POLL_S = 0.5  # s between scans of the driver's descendants
GRACE_S = 5.0  # s from SIGTERM to SIGKILL
OWN_FATE = "pmfsm.cli.child"  # a run's command: it has its own parent-death signal


def _stat(pid: int) -> tuple[int, int] | None:
    """(ppid, start time in clock ticks since boot) of a live process, else None."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    if fields[0] in ("Z", "X"):  # a zombie is dead already
        return None
    return int(fields[1]), int(fields[19])


def _argv(pid: int) -> list[str]:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace").split("\0")
    except OSError:
        return []


def descendants(root: int, skip: int | None = None, runs: bool = False) -> dict[int, int]:
    """{pid: start time} of root's live descendants, without the subtrees of `skip` (the
    watchdog itself) and, unless `runs`, of a run's command (OWN_FATE)."""
    children: dict[int, list[int]] = {}
    starts: dict[int, int] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            st = _stat(int(entry))
            if st is not None:
                children.setdefault(st[0], []).append(int(entry))
                starts[int(entry)] = st[1]
    found, todo = {}, [root]
    while todo:
        for pid in children.get(todo.pop(), []):
            if pid == skip or (not runs and OWN_FATE in _argv(pid)):  # `-m pmfsm.cli.child`
                continue
            found[pid] = starts[pid]
            todo.append(pid)
    return found


def _alive(seen: dict[int, int]) -> dict[int, int]:
    return {pid: start for pid, start in seen.items()
            if (st := _stat(pid)) is not None and st[1] == start}


def reap(seen: dict[int, int], grace: float = GRACE_S) -> list[int]:
    """SIGTERM the recorded processes still alive (same pid, same start time), SIGKILL
    those left after `grace` s. Returns the pids it signalled."""
    left = _alive(seen)
    for pid in left:
        try:
            os.kill(pid, signal.SIGTERM)
        except OSError:
            pass
    deadline = time.monotonic() + grace
    while _alive(left) and time.monotonic() < deadline:
        time.sleep(0.1)
    for pid in _alive(left):
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass
    return sorted(left)


def watch(driver: int, pipe_fd: int = 0, poll: float = POLL_S, grace: float = GRACE_S) -> int:
    """The watchdog's loop: record the driver's descendants until pipe_fd reads EOF,
    then reap them. Returns how many it signalled."""
    seen: dict[int, int] = {}
    me = os.getpid()
    while True:
        seen.update(descendants(driver, skip=me))
        ready, _, _ = select.select([pipe_fd], [], [], poll)
        if ready and not os.read(pipe_fd, 4096):  # EOF: the driver is gone
            break
    return len(reap(seen, grace))


def start(driver: int | None = None) -> int | None:
    """Start the watchdog of this process (the driver); returns the pipe's write end, to
    keep open for the driver's whole life (None where there is no /proc)."""
    if not Path("/proc/self/stat").exists():
        return None
    driver = os.getpid() if driver is None else driver
    read_end, write_end = os.pipe()  # both non-inheritable: Ray's processes never hold them
    subprocess.Popen([sys.executable, "-m", "pmfsm.experiment.reaper", str(driver)],
                     stdin=read_end, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                     start_new_session=True, close_fds=True)
    os.close(read_end)
    return write_end


if __name__ == "__main__":
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # it ends when the driver does, not before
    sys.exit(0 if watch(int(sys.argv[1])) >= 0 else 1)
