"""The Ray run engine of `pmfsm experiment run`: runs as Ray tasks, each one a sequence of
`pmfsm train` / `pmfsm eval` commands in subprocesses.

Ray tasks, not Ray Tune trials: a run here is a whole `pmfsm train` (its own process, log,
checkpoints and --resume), and an experiment is a fixed set of runs that is never searched
or stopped early, so Tune's trial scheduler, searchers and result reporting add nothing
that a task with `num_cpus` does not already give, and a subprocess isolates crashes.

A task never kills its training: the driver writes the number of stop requests to its own
stop file (`stop_file`: the results folder is shared by every node; the token keeps two
drivers in one folder apart), each task forwards a first request to its subprocess as
SIGINT (the trainer then checkpoints and exits 130) and a second as a second SIGINT (the
trainer stops at once). A task makes no blocking Ray call: Ray lends the CPUs of a task
blocked in `ray.get` to other tasks, which would run more trainings side by side than the
cores allow. Its state changes (training / evaluating / finished) go to the driver through
a `Board` actor, fire and forget (Ray keeps one caller's calls in order).
"""
from __future__ import annotations

import fcntl
import os
import shlex
import signal
import subprocess
import sys
import time
import uuid
from contextlib import contextmanager
from pathlib import Path

from pmfsm.signals import handling

START_TRIES = 3  # local Ray starts tried before giving up (each waits 30 s for its node)
POLL_S = 0.5  # how often a task looks at the stop flag, the driver at the board
LOG_TAIL = 15  # lines of a failed run's log shown to the user
INTERRUPTED = (130, 143)  # a pmfsm command stopped by SIGINT / SIGTERM (128 + signal)


def stop_file(out: Path) -> Path:
    """Where a new driver counts its stop requests for its tasks (`stop_requests`): one file
    per driver, since two drivers may share a results folder (another arm, another stage):
    a stop file per folder made a Ctrl-C of one interrupt the other's runs, and the first to
    exit deleted it while the other's were still to start."""
    return out / f".stop-{uuid.uuid4().hex[:12]}"


class Interrupts:
    """The driver's SIGINT/SIGTERM count; the third raises KeyboardInterrupt (leave
    without waiting)."""

    def __init__(self):
        self.count = 0

    def __call__(self, signum, frame):
        self.count += 1
        if self.count >= 3:
            raise KeyboardInterrupt

    @contextmanager
    def installed(self):
        with handling(self):
            yield self


class Board:
    """A Ray actor (num_cpus=0): the tasks' state changes, in the order they were sent."""

    def __init__(self):
        self.events: list[tuple[str, str]] = []

    def report(self, name: str, state: str) -> None:
        self.events.append((name, state))

    def drain(self) -> list[tuple[str, str]]:
        events, self.events = self.events, []
        return events


def drain_board(board) -> list[tuple[str, str]]:
    """The board's new events ([] if its actor died: the runs' results still arrive)."""
    import ray

    try:
        return ray.get(board.drain.remote())
    except ray.exceptions.RayError:
        return []


def task_result(ref) -> dict:
    """A finished task's result; a task that raised, or whose worker Ray killed, failed."""
    import ray

    try:
        return ray.get(ref)
    except ray.exceptions.RayError as exc:
        first = next((line for line in str(exc).strip().splitlines() if line.strip()), repr(exc))
        return {"status": "failed", "reason": f"{type(exc).__name__}: {first[:300]}"}


def stop_requests(stop_file: str) -> int:
    """How many times the driver asked the runs to stop (0: the file is absent)."""
    try:
        return int(Path(stop_file).read_text() or 0)
    except (OSError, ValueError):
        return 0


def tail(path: Path, lines: int = LOG_TAIL) -> str:
    try:
        return "\n".join(path.read_text(errors="replace").splitlines()[-lines:])
    except OSError:
        return "(no log)"


def _child(cmd: list[str], log_path: Path, job: dict, keep_fd: int) -> int:
    """Run one pmfsm command (through pmfsm.cli.child: it dies with this process), its
    output appended to log_path; forward stop requests as SIGINT. Returns its exit code."""
    log_path.parent.mkdir(parents=True, exist_ok=True)
    python, _, _, *args = cmd  # [python, "-m", "pmfsm", ...]: the command to run by hand
    tied = [python, "-m", "pmfsm.cli.child", str(os.getpid()), *args]
    with log_path.open("a") as log:
        log.write(f"$ {shlex.join(cmd)}\n")
        log.flush()
        proc = subprocess.Popen(tied, stdout=log, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, env=job["env"], cwd=job["cwd"],
                                pass_fds=(keep_fd,))  # the run's lock lives as long as the child
        forwarded = 0
        try:
            while True:
                try:
                    return proc.wait(timeout=POLL_S)
                except subprocess.TimeoutExpired:
                    pass
                stops = stop_requests(job["stop_file"])
                while forwarded < min(stops, 2):
                    proc.send_signal(signal.SIGINT)
                    forwarded += 1
        except BaseException:  # the task itself cancelled: the child must not outlive it
            proc.send_signal(signal.SIGINT)
            proc.wait()
            raise


def _lock(folder: Path) -> int | None:
    """An exclusive lock on the run folder (None: another process holds it)."""
    folder.mkdir(parents=True, exist_ok=True)
    fd = os.open(folder / ".lock", os.O_CREAT | os.O_RDWR, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return None
    return fd


def execute_run(job: dict, board) -> dict:
    """The body of one Ray task: train (unless trained), then evaluate on each test task.
    It blocks on nothing of Ray's until its work is done (see the module's docstring).

    job: name, folder, todo ('train' | 'resume' | 'eval'), train_cmd, eval_cmds
    {test: cmd}, env, cwd, python, stop_file. Returns {status: done | failed | interrupted | stopped,
    reason, log, seconds}.
    """
    result = _execute(job, board)
    # the last event of the run, the driver reads the result when it sees it. Waited for
    # (the one blocking call): it must reach the board before the next task's first event
    import ray

    try:
        ray.get(board.report.remote(job["name"], "finished"))
    except ray.exceptions.RayError:  # the board is gone: the driver reads the result anyway
        pass
    return result


def _execute(job: dict, board) -> dict:
    python = job["python"] if Path(job["python"]).exists() else sys.executable
    job = {**job, "cwd": job["cwd"] if Path(job["cwd"]).is_dir() else os.getcwd()}
    if stop_requests(job["stop_file"]):
        return {"status": "stopped"}
    folder = Path(job["folder"])
    fd = _lock(folder)
    if fd is None:
        return {"status": "failed", "reason": f"another process is running this run "
                f"(lock {folder / '.lock'})", "log": ""}
    t0 = time.monotonic()
    try:
        steps = [] if job["todo"] == "eval" else [("training", job["train_cmd"], folder / "train.log")]
        steps += [("evaluating", cmd, folder / "eval" / f"{test}.log")
                  for test, cmd in job["eval_cmds"].items()]
        for i, (state, cmd, log) in enumerate(steps):
            if i == 0 or steps[i - 1][0] != state:
                board.report.remote(job["name"], state)
            rc = _child([python, *cmd], log, job, fd)
            if rc in INTERRUPTED or stop_requests(job["stop_file"]):
                return {"status": "interrupted", "log": str(log), "rc": rc}
            if rc != 0:
                return {"status": "failed", "log": str(log), "rc": rc,
                        "reason": f"`pmfsm {cmd[2]}` exited with code {rc}", "tail": tail(log)}
    finally:
        os.close(fd)
    return {"status": "done", "seconds": time.monotonic() - t0}


def ray_init(address: str | None, cpus_per_run: float) -> float:
    """Start a local Ray sized to this machine's cores, or join `address` / $RAY_ADDRESS.
    Returns the cluster's CPUs."""
    import ray

    from pmfsm.errors import UserError

    global _watchdog
    address = address or os.environ.get("RAY_ADDRESS") or None
    quiet = {"log_to_driver": False, "configure_logging": False}
    if address is None:
        # Ray's memory monitor kills workers when the *machine* is short of memory, whoever
        # uses it; a run's memory is its subprocess's, left to the kernel like any process
        os.environ.setdefault("RAY_memory_monitor_refresh_ms", "0")
        # the local Ray is ours: a watchdog ends what of it outlives this process, even
        # after a SIGKILL (pmfsm.experiment.reaper); a cluster's processes are never ours
        from pmfsm.experiment import reaper

        for attempt in range(START_TRIES):
            _watchdog = reaper.start()
            try:
                # address="local": a new Ray of our own even when `ray start` left one on
                # this machine (a bare ray.init() would join it, and refuse num_cpus)
                ray.init(address="local", num_cpus=os.cpu_count(), include_dashboard=False, **quiet)
                break
            except Exception as exc:  # Ray raises a bare Exception when its node times out
                ray_shutdown()  # Ray waits 30 s for its node, a fixed time a loaded machine
                if attempt + 1 < START_TRIES:  # can pass: try again, then give up
                    continue
                first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
                raise UserError(f"could not start a local Ray ({START_TRIES} tries): {first[:200]}",
                                hint="a busy machine can make Ray's start time out; run the "
                                     "same command again (finished runs are skipped)") from None
    else:
        try:
            ray.init(address=address, **quiet)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            raise UserError(f"cannot reach the Ray cluster at {address}: {exc}",
                            hint="start it with `ray start --head`; check --address / RAY_ADDRESS") from None
    cpus = float(ray.cluster_resources().get("CPU", 0))
    if cpus < cpus_per_run:
        ray_shutdown()
        raise UserError(f"a run takes {cpus_per_run:g} CPUs (--cpus-per-run) but the Ray "
                        f"cluster has {cpus:g}", hint="lower --cpus-per-run")
    return cpus


_watchdog: int | None = None  # the write end of the local Ray's watchdog pipe


def ray_shutdown() -> None:
    """ray.shutdown(), then let the watchdog reap what of the local Ray is left and exit."""
    import ray

    global _watchdog
    try:
        ray.shutdown()
    finally:
        if _watchdog is not None:
            os.close(_watchdog)
            _watchdog = None
