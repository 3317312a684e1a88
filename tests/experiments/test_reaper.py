"""The experiment driver's watchdog (pmfsm.experiment.reaper): when the driver dies by SIGKILL, the
processes it started that outlive it (Ray's agents do) are ended; a run's own command
(pmfsm.cli.child, which checkpoints on its own parent-death signal) and processes that
were never the driver's are not."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pmfsm.experiment import reaper

REPO = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="Linux /proc")

# A stand-in for Ray's process tree, real processes: the driver starts its watchdog, a
# "raylet" tied to it by the kernel (as Ray ties its head processes) whose children are an
# "agent" that survives it, one that also ignores SIGTERM, and a run's command.
DRIVER = r"""
import ctypes, os, signal, subprocess, sys, time
from pmfsm.experiment import reaper
keep = reaper.start()
RAYLET = r'''
import ctypes, signal, subprocess, sys, time
ctypes.CDLL(None).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG: dies with the driver
sleep = [sys.executable, "-c", "import signal, time; signal.signal(signal.SIGTERM, "
         "signal.SIG_IGN if 'stubborn' in __import__('sys').argv else signal.SIG_DFL); "
         "time.sleep(120)"]
procs = [subprocess.Popen(sleep + ["agent"]), subprocess.Popen(sleep + ["stubborn"]),
         subprocess.Popen(sleep + ["pmfsm.cli.child"])]
print(*[p.pid for p in procs], flush=True)
time.sleep(120)
'''
raylet = subprocess.Popen([sys.executable, "-c", RAYLET], stdout=subprocess.PIPE, text=True)
print(raylet.pid, raylet.stdout.readline().strip(), flush=True)
time.sleep(120)
"""


def _alive(pid: int) -> bool:
    st = reaper._stat(pid)
    return st is not None


def _wait_gone(pids, timeout):
    deadline = time.monotonic() + timeout
    while any(_alive(p) for p in pids) and time.monotonic() < deadline:
        time.sleep(0.1)
    return [p for p in pids if _alive(p)]


def test_a_sigkilled_drivers_orphans_are_reaped_and_a_runs_command_is_left_alone():
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    driver = subprocess.Popen([sys.executable, "-c", DRIVER], stdout=subprocess.PIPE,
                              text=True, env=env, cwd=REPO)
    raylet, agent, stubborn, run = map(int, driver.stdout.readline().split())
    try:
        time.sleep(4 * reaper.POLL_S + 1)  # the watchdog has seen the whole tree
        driver.kill()
        driver.wait()
        assert _wait_gone([raylet], 10) == []  # the kernel's fate-sharing
        assert _wait_gone([agent], 10) == []  # SIGTERM from the watchdog
        assert _wait_gone([stubborn], reaper.GRACE_S + 10) == []  # SIGKILL after the grace
        assert _alive(run)  # a run's command is left to its own parent-death signal
    finally:
        for pid in (raylet, agent, stubborn, run):
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)


def test_reap_never_signals_a_reused_pid():
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        start = reaper._stat(sleeper.pid)[1]
        assert reaper.descendants(os.getpid())[sleeper.pid] == start
        # the same pid with another start time: a different process, untouched
        assert reaper.reap({sleeper.pid: start + 1}, grace=0.1) == []
        assert sleeper.poll() is None
        assert reaper.reap({sleeper.pid: start}, grace=2.0) == [sleeper.pid]
        assert sleeper.wait(timeout=5) == -signal.SIGTERM
    finally:
        sleeper.kill()


# a driver as `pmfsm experiment run` is one (pmfsm.experiment.driver.run_jobs on a local
# Ray), with one training job that runs long enough to be killed mid-way
RUN_JOBS = r"""
import sys
from pathlib import Path
from pmfsm.experiment.driver import job, run_jobs
from pmfsm.experiment.engine import stop_file
out, repo, config = map(Path, sys.argv[1:])
train = ["-m", "pmfsm", "train", "--agent", "pmfsm", "--task", "train-flat", "--seed", "0",
         "--frames", "100000", "--config", str(config), "--out", str(out / "run"), "--no-progress"]
stop = stop_file(out)
sys.exit(run_jobs([job("run", out / "run", "train", train, {}, repo, stop)], None, stop))
"""


@pytest.mark.slow
def test_nothing_of_a_real_drivers_ray_outlives_a_sigkill_of_it(tmp_path):
    """The issue-22 reproduction: a training on a local Ray, its driver SIGKILLed while the
    run trains; every process of that Ray (found as the driver's descendants, so another
    driver's Ray is never looked at) is gone soon after, the agents included."""
    out = tmp_path / "out"
    out.mkdir()
    cmd = [sys.executable, "-c", RUN_JOBS, str(out), str(REPO), str(REPO / "configs" / "smoke.yaml")]
    with (tmp_path / "driver.log").open("w") as log:
        driver = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, cwd=REPO,
                                  env={**os.environ, "PYTHONPATH": str(REPO)})
    tree: dict[int, int] = {}
    try:
        deadline = time.monotonic() + 300
        while not any(reaper.OWN_FATE in " ".join(reaper._argv(p)) for p in tree):
            assert driver.poll() is None, (tmp_path / "driver.log").read_text()[-2000:]
            assert time.monotonic() < deadline, "the run never started"
            time.sleep(0.5)
            tree = reaper.descendants(driver.pid, runs=True)
        time.sleep(2 * reaper.POLL_S + 1)
        tree = reaper.descendants(driver.pid, runs=True)
        agents = [p for p in tree if "Agent" in " ".join(reaper._argv(p))]
        assert agents, {p: " ".join(reaper._argv(p))[:60] for p in tree}  # Ray's agents were there
        driver.kill()
        driver.wait()
        deadline = time.monotonic() + 60  # the run's command checkpoints on its SIGTERM
        while reaper._alive(tree) and time.monotonic() < deadline:
            time.sleep(0.5)
        assert reaper._alive(tree) == {}, {p: " ".join(reaper._argv(p))[:60] for p in reaper._alive(tree)}
    finally:
        if driver.poll() is None:
            driver.kill()
        for pid in reaper._alive(tree):
            os.kill(pid, signal.SIGKILL)
