"""`pmfsm experiment run`: train what is missing from the frozen commit, on Ray.

Each training runs as a Ray task (pmfsm.experiment.engine: one subprocess per run, a lock per
run folder, Ctrl-C checkpoints) inside a detached git worktree of the experiment's `code:`
commit, so later changes of this checkout never mix into its runs. Finished runs are
skipped; interrupted ones resume from their checkpoint.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

from pmfsm.envs.threads import SIM_THREADS_ENV
from pmfsm.errors import UserError
from pmfsm.experiment import runs as R
from pmfsm.experiment.spec import Experiment

CPUS_PER_RUN = 1  # a training's learner and MuJoCo threads; two runs on a 2-core machine


def repository(exp: Experiment) -> Path:
    root = R.results_root(exp).parents[2]
    if not (root / ".git").exists():
        raise UserError(f"{exp.source} is not inside a git checkout; an experiment trains "
                        "from a commit of one")
    return root


def _git(root: Path, *args: str) -> str:
    done = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True)
    if done.returncode != 0:
        raise UserError(f"git {' '.join(args)} failed in {root}: "
                        f"{(done.stderr.strip().splitlines() or ['?'])[-1][:200]}")
    return done.stdout.strip()


def changed(root: Path) -> str:
    """The tracked files that differ from HEAD, results/ left out: runs write their
    checkpoints and logs there while they train, and outputs are not code."""
    return _git(root, "status", "--porcelain", "--untracked-files=no", "--", ".", ":!results")


def planned_code(exp: Experiment) -> str:
    """The commit the runs train or trained from, for reading their state: `code:`, else
    HEAD, clean or not (`code_commit` refuses a changed checkout before training)."""
    return exp.code or _git(repository(exp), "rev-parse", "HEAD")


def code_commit(exp: Experiment) -> str:
    """The experiment's `code:`, or HEAD of a clean checkout."""
    root = repository(exp)
    if exp.code:
        return exp.code
    if changed(root):
        raise UserError("the checkout has uncommitted changes, and the experiment names no "
                        "`code:` commit", hint="commit them (the runs record HEAD), or write "
                        "`code: <commit>` in the experiment file")
    return _git(root, "rev-parse", "HEAD")


def frozen_worktree(exp: Experiment, commit: str) -> Path:
    """Where the code of `commit` is: the checkout itself when it is that commit with no
    change to a tracked file, else a detached worktree beside it (added once, reused)."""
    root = repository(exp)
    if _git(root, "rev-parse", "HEAD") == commit and not changed(root):
        return root  # the checkout is that commit, unchanged: run in place
    path = root.parent / f"frozen-{commit[:7]}"
    if not path.exists():
        _git(root, "cat-file", "-e", f"{commit}^{{commit}}")
        print(f"adding a worktree of {commit[:7]} at {path} (the code the runs train from)",
              file=sys.stderr)
        _git(root, "worktree", "add", "--detach", str(path), commit)
    head = _git(path, "rev-parse", "HEAD")
    if head != commit:
        raise UserError(f"{path} is at {head[:7]}, not at the experiment's code {commit[:7]}",
                        hint="remove that folder (`git worktree remove`) and run again")
    return path


def train_jobs(exp: Experiment, only: str | None = None) -> tuple[list, list]:
    """(jobs to run, runs refused) for the training stage."""
    code = code_commit(exp)
    root = R.results_root(exp)
    jobs, refused = [], []
    for run in R.plan_runs(exp, code):
        if only and run.arm != only:
            continue
        todo = R.state(root, run)
        if todo == "trained":
            continue
        if todo == "refused":
            refused.append((run, R.refusal(root, run)))
            continue
        jobs.append((run, todo))
    return jobs, refused


def run_training(exp: Experiment, address: str | None = None, only: str | None = None) -> int:
    """Train every missing run; exit code 0, 1 (a run failed or was refused) or 130."""
    from pmfsm.experiment.engine import stop_file

    jobs, refused = train_jobs(exp, only)
    for run, why in refused:
        print(f"[    refused] {run.name}: {why}", file=sys.stderr)
    if not jobs:
        print(f"{exp.name}: every training run is done", file=sys.stderr)
        return 1 if refused else 0
    root = R.results_root(exp)
    root.mkdir(parents=True, exist_ok=True)
    stop = stop_file(root)
    specs = []
    for run, todo in jobs:  # each run trains from its arm's commit (most: the file's code)
        folder = R.prepare(root, run, todo)
        specs.append(job(run.name, folder, todo, R.train_command(root, run, todo), {},
                         frozen_worktree(exp, run.code), stop))
    codes = ", ".join(sorted({run.code[:7] for run, _ in jobs}))
    print(f"{exp.name}: {len(jobs)} training run(s) to do, from {codes} "
          f"({sum(t == 'resume' for _, t in jobs)} resume)", file=sys.stderr)
    code = run_jobs(specs, address, stop)
    for run, _ in jobs:  # a finished run's log as the tree keeps it
        if R.state(root, run) == "trained":
            R.thin_progress(R.run_folder(root, run) / "progress.csv")
    return code if code else (1 if refused else 0)


_SESSION = False  # True while `session()` keeps one Ray for every stage of a command


@contextmanager
def session():
    """One Ray for the stages of one `pmfsm experiment run` (started by the first stage
    that has work, stopped at the end): starting a local Ray per stage costs seconds, and
    on a loaded machine its start can time out."""
    global _SESSION
    import ray

    from pmfsm.experiment.engine import ray_shutdown

    _SESSION = True
    try:
        yield
    finally:
        _SESSION = False
        if ray.is_initialized():
            ray_shutdown()


def job(name: str, folder: Path, todo: str, train_cmd: list, eval_cmds: dict, worktree: Path,
        stop: Path) -> dict:
    """A Ray task's description (pmfsm.experiment.engine.execute_run): its commands run with the
    code of `worktree`, one physics thread per run."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "PYTHONPATH": str(worktree),
           SIM_THREADS_ENV: str(CPUS_PER_RUN)}
    return {"name": name, "folder": str(folder.resolve()), "todo": todo, "train_cmd": train_cmd,
            "eval_cmds": eval_cmds, "env": env, "cwd": str(worktree), "python": sys.executable,
            "stop_file": str(stop.resolve())}


def run_jobs(specs: list[dict], address: str | None, stop: Path) -> int:
    """Run the jobs as Ray tasks, CPUS_PER_RUN each; print each state change. Exit code 0,
    1 (a job failed) or 130 (stopped: trainings checkpoint first)."""
    import ray

    from pmfsm.experiment.engine import (POLL_S, Board, Interrupts, drain_board, execute_run,
                                         ray_init, ray_shutdown, task_result)

    own = not ray.is_initialized()  # inside `session()`, Ray stays up for the next stage
    if own:
        ray_init(address, CPUS_PER_RUN)
    failed, stops = False, 0
    try:
        with Interrupts().installed() as interrupts:
            board = ray.remote(num_cpus=0)(Board).remote()
            task = ray.remote(execute_run).options(num_cpus=CPUS_PER_RUN, max_retries=0)
            pending = {task.remote(spec, board): spec for spec in specs}
            while pending:
                ready, _ = ray.wait(list(pending), num_returns=1, timeout=POLL_S)
                if interrupts.count > stops:
                    stops = interrupts.count
                    stop.write_text(str(stops))
                    print("stopping: running trainings checkpoint, then exit", file=sys.stderr)
                for name, state in drain_board(board):
                    if state != "finished":
                        print(f"[{state:>11}] {name}", file=sys.stderr, flush=True)
                for ref in ready:
                    spec = pending.pop(ref)
                    result = task_result(ref)  # a task that raised or died: failed, with why
                    status = result["status"]
                    detail = (time_text(result.get("seconds", 0)) if status == "done"
                              else result.get("reason", ""))
                    print(f"[{status:>11}] {spec['name']}  {detail}", file=sys.stderr, flush=True)
                    if status == "failed":
                        failed = True
                        if result.get("tail"):
                            print("\n".join(f"  | {line}" for line in result["tail"].splitlines()),
                                  file=sys.stderr)
    finally:
        if own and not _SESSION:
            ray_shutdown()
        stop.unlink(missing_ok=True)
    if stops:
        print("stopped: the interrupted runs checkpointed; run the same command again to "
              "resume them", file=sys.stderr)
        return 130
    return 1 if failed else 0


def time_text(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 120 else time.strftime("%H:%M:%S", time.gmtime(seconds))
