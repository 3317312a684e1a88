"""`pmfsm experiment status`: each training run's state and frames, and an ETA (no torch)."""
from __future__ import annotations

import time

from pmfsm.experiment import runs as R
from pmfsm.experiment.driver import CPUS_PER_RUN, planned_code
from pmfsm.experiment.spec import Experiment


def _running(folder) -> bool:
    """A live training holds the run folder's lock (pmfsm.experiment.engine._lock)."""
    import fcntl
    import os

    lock = folder / ".lock"
    if not lock.exists():
        return False
    fd = os.open(lock, os.O_RDWR)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)
    return False


def print_status(exp: Experiment) -> int:
    import os

    root = R.results_root(exp)
    runs = R.plan_runs(exp, planned_code(exp))
    from pmfsm.experiment.evals import run_evals, stored_evals

    left_frames, rates, counts, evals_done, evals_all = 0, [], {}, 0, 0
    for run in runs:
        folder = R.run_folder(root, run)
        state = R.state(root, run)
        frames, fps = R.last_progress(folder)
        if state != "trained" and state != "refused" and _running(folder):
            state = "training"
        counts[state] = counts.get(state, 0) + 1
        if state != "trained":
            left_frames += run.config.frames - (frames if state != "train" else 0)
        if fps > 0:
            rates.append(fps)
        done = f"{frames / 1e6:.2f}/{run.config.frames / 1e6:.2f} M" if frames else "-"
        wanted = [e.out.stem for e in run_evals(exp, root, run)]
        have = stored_evals(folder) if state == "trained" else {}
        scored = sum(k in have for k in wanted)
        evals_done, evals_all = evals_done + scored, evals_all + len(wanted)
        print(f"{state:>9}  {run.name:<44} {done:>14}  evals {scored:>2}/{len(wanted):<2}  {folder}")
    slots = max(1, int((os.cpu_count() or 1) // CPUS_PER_RUN))
    eta = ""
    if rates and left_frames:
        seconds = left_frames / (sum(rates) / len(rates)) / slots
        eta = f"; ETA {time.strftime('%H:%M', time.gmtime(seconds))} h of training at " \
              f"{sum(rates) / len(rates):.0f} frames/s per run, {slots} side by side"
    summary = ", ".join(f"{n} {s}" for s, n in sorted(counts.items()))
    print(f"{exp.name}: {len(runs)} training runs: {summary}{eta}")
    print(f"{exp.name}: {evals_done} of {evals_all} evaluations done")
    return 0
