"""The sweep's driver: plan every run, send the unfinished ones to Ray, follow them.

Finished runs are skipped, interrupted ones resumed, folders holding other parameters
refused (pmfsm/sweep/runs.py). After every finished run the aggregate is rewritten, so a
sweep stopped halfway leaves a valid partial one. Ctrl-C (or SIGTERM) asks every running
training to checkpoint and waits for it (exit 130); a second one makes the trainings stop
at once; a third leaves without waiting.
"""
from __future__ import annotations

import os
import sys
import time
import uuid
from contextlib import contextmanager
from pathlib import Path

from pmfsm.envs.threads import SIM_THREADS_ENV
from pmfsm.signals import handling
from pmfsm.atomic import write_text
from pmfsm.sweep import aggregate
from pmfsm.sweep.engine import POLL_S, Board, execute_run, ray_init, ray_shutdown
from pmfsm.sweep.progress import Progress
from pmfsm.sweep.runs import CONFIG, Planned, eval_json, plan, prepare_folder, spec_files, tests_for
from pmfsm.sweep.spec import SweepSpec, grid


def job_for(p: Planned, spec: SweepSpec, stop: Path) -> dict:
    """What a Ray task needs to run p: the commands (after `python`), env and cwd of this
    driver, so the runs execute the code this driver imports, and this driver's stop file."""
    folder = p.folder.resolve()
    r = p.run
    gait, reflexes = spec_files(r)
    train = ["-m", "pmfsm", "train", "--agent", r.agent, "--task", r.task, "--seed", str(r.seed),
             "--frames", str(p.params["frames"]), "--out", str(folder),
             "--config", str(folder / CONFIG), "--no-progress"]
    train += ["--gait", gait] if gait else []
    for reflex in reflexes:
        train += ["--reflex", reflex]
    train += ["--resume"] if p.todo == "resume" else []
    evals = {test: ["-m", "pmfsm", "eval", str(folder / "latest.pt"), "--task", test,
                    "--episodes", str(spec.episodes), "--json", str(eval_json(folder, test))]
             for test in p.tests}
    return {"name": r.name, "folder": str(folder), "todo": p.todo, "train_cmd": train,
            # the run's physics threads match the CPUs Ray reserved for it
            "eval_cmds": evals, "env": {**os.environ, "PYTHONUNBUFFERED": "1",
                                        SIM_THREADS_ENV: str(max(1, int(spec.cpus_per_run)))},
            "cwd": os.getcwd(), "python": sys.executable,
            "stop_file": str(stop.resolve())}


def stop_file(out: Path) -> Path:
    """Where a new driver counts its stop requests for its tasks (engine.stop_requests): one
    file per driver, since two sweeps may share OUT (more seeds, another arm): a stop file
    per folder made a Ctrl-C of one sweep interrupt the other's runs, and the first to exit
    deleted it while the other's were still to start (seen on this project's sweeps)."""
    return out / f".stop-{uuid.uuid4().hex[:12]}"


class Interrupts:
    """Counts SIGINT/SIGTERM; the third raises KeyboardInterrupt (leave without waiting)."""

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


def run_sweep(spec: SweepSpec, out: Path) -> int:
    """Exit code: 0 all runs finished, 1 a run failed or was refused, 130 interrupted."""
    planned = [plan(out, spec, r, tests_for(spec, r.train_task)) for r in grid(spec)]
    progress = Progress([p.run.name for p in planned])
    failed = False
    for p in planned:
        if p.todo == "done":
            progress.set(p.run.name, "skipped", p.folder, "finished already", quiet=True)
        elif p.todo == "refused":
            progress.failed(p.run.name, p.folder, p.reason)
            failed = True
    todo = [p for p in planned if p.todo in ("train", "resume", "eval")]
    aggregate.write(out, planned, spec)
    if not todo:
        progress.overall()
        return 1 if failed else 0
    for p in todo:
        prepare_folder(p)
    stop = stop_file(out)
    cpus = ray_init(spec.address, spec.cpus_per_run)
    progress.slots = max(1, int(cpus // spec.cpus_per_run))
    try:
        with Interrupts().installed() as interrupts:
            outcome = _follow(todo, spec, out, stop, planned, progress, interrupts)
    finally:
        ray_shutdown()
        stop.unlink(missing_ok=True)
    if outcome == "interrupted":
        print("sweep stopped: the interrupted runs checkpointed; run the same command again "
              "to resume them", file=sys.stderr)
        return 130
    return 1 if failed or outcome == "failed" else 0


def _follow(todo: list[Planned], spec, out, stop: Path, planned, progress: Progress,
            interrupts) -> str:
    """Submit the runs, print their state changes, aggregate after each; the outcome is
    'ok', 'failed' or 'interrupted'."""
    import ray

    board = ray.remote(num_cpus=0)(Board).remote()
    task = ray.remote(execute_run).options(num_cpus=spec.cpus_per_run, max_retries=0)
    refs = {}
    for p in todo:
        refs[task.remote(job_for(p, spec, stop), board)] = p
        progress.set(p.run.name, "queued", p.folder,
                     {"resume": "resumes its checkpoint", "eval": "trained; evaluates"}.get(p.todo, ""),
                     quiet=True)
    progress.overall()
    by_name = {p.run.name: p for p in todo}
    ref_of = {p.run.name: ref for ref, p in refs.items()}
    pending, outcome, stops = set(refs), "ok", 0
    unreported: dict = {}  # ref -> polls since it was ready without its 'finished' event
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=len(pending), timeout=POLL_S)
        if interrupts.count > stops:
            stops = interrupts.count
            write_text(stop, str(stops))
            print("stopping: running trainings checkpoint, then exit (Ctrl-C again: stop at "
                  "once, a third time: leave without waiting)" if stops == 1 else
                  "stopping at once", file=sys.stderr, flush=True)
        # events in the order each task sent them, its last one 'finished'; the runs that
        # finished first (a finishing task frees its CPUs just before its last report)
        events = drain_board(board)
        ending = {name for name, state in events if state == "finished"}
        finished = [ref_of[name] for name in ending]
        for ref in ready:  # a task whose worker died never reports: give it two polls
            if ref not in finished:
                unreported[ref] = unreported.get(ref, 0) + 1
                if unreported[ref] > 2:
                    events.append((refs[ref].run.name, "finished"))
        for name, state in sorted(events, key=lambda e: e[0] not in ending):
            ref = ref_of[name]
            if state != "finished":
                progress.set(name, state, by_name[name].folder)
            elif ref in pending:
                pending.discard(ref)
                outcome = _report(refs[ref], task_result(ref), progress, outcome)
                if progress.state[name] == "done":
                    aggregate.write(out, planned, spec)
    return "interrupted" if stops else outcome


def drain_board(board) -> list[tuple[str, str]]:
    """The board's new events ([] if its actor died: the runs' results still arrive)."""
    import ray

    try:
        return ray.get(board.drain.remote())
    except ray.exceptions.RayError:
        return []


def task_result(ref) -> dict:
    import ray

    try:
        return ray.get(ref)
    except ray.exceptions.RayError as exc:  # the task raised, or Ray killed its worker
        first = next((line for line in str(exc).strip().splitlines() if line.strip()), repr(exc))
        return {"status": "failed", "reason": f"{type(exc).__name__}: {first[:300]}"}


def _report(p: Planned, result: dict, progress: Progress, outcome: str) -> str:
    status = result["status"]
    if status == "done":
        progress.set(p.run.name, "done", p.folder, f"{time_text(result.get('seconds', 0))}")
        return outcome
    if status == "failed":
        progress.failed(p.run.name, p.folder, result.get("reason", "?"), result.get("log", ""),
                        result.get("tail", ""))
        return "failed"
    detail = ("checkpointed; resumes on the next run of the sweep" if status == "interrupted"
              else "")
    progress.set(p.run.name, "interrupted" if status == "interrupted" else "not started",
                 p.folder, detail)
    return outcome


def time_text(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 120 else time.strftime("%H:%M:%S", time.gmtime(seconds))
