"""PPO on a pmfsm environment, top to bottom in the manner of CleanRL, with TorchRL parts.

    the run (pmfsm.train.resolved.ResolvedRun: one object, resolved once)
    -> build (pmfsm.train.run: the session, its envs, the collector; pmfsm.train.update:
       the networks, optimiser, ClipPPOLoss and GAE)
    -> per batch (pmfsm.train.loop): collect -> GAE + `epochs` passes of shuffled
       minibatches -> update the observation normaliser -> log (pmfsm.train.progress:
       tqdm, CSV, TensorBoard) -> checkpoint.

Determinism on CPU: torch.manual_seed(seed), the env's own generator seeded through
make_env/Collector.set_seed; minibatch shuffles use the global torch RNG. A resumed run
restores the torch RNG, and its envs start fresh episodes seeded with seed + iteration.
"""
from __future__ import annotations

import signal
import sys
from contextlib import contextmanager
from pathlib import Path

import torch

from pmfsm.errors import Interrupted
from pmfsm.signals import handling
from pmfsm.train.checkpoint import LATEST, Checkpoint
from pmfsm.train.loop import TimedPolicy, TrainState, restore, train_loop
from pmfsm.train.progress import CSV_NAME, ProgressLog, read_summary, truncate_csv, write_summary
from pmfsm.train.resolved import ResolvedRun
from pmfsm.train.run import Session, build_collector, open_run, write_run_file
from pmfsm.train.update import build_learner


class StopFlag:
    """SIGINT/SIGTERM handling in two phases.

    Set-up (loading specs, building envs): a signal stops the process at once with
    `Interrupted` (exit 128 + signal number), nothing written. Training (from `arm()`,
    once the run folder is being written): the flag is set and the loop checkpoints and
    exits after the current batch; a second signal stops at once.
    """

    def __init__(self):
        self.signum: int | None = None
        self.armed = False  # True once a signal should end in a checkpoint

    def arm(self) -> None:
        self.armed = True

    def __call__(self, signum, frame):
        name = signal.Signals(signum).name
        if not self.armed or self.signum is not None:
            raise Interrupted(signum, "before training started, nothing written"
                              if not self.armed else "a second time: stopped without a checkpoint")
        self.signum = signum
        print(f"\nsignal {name}: checkpointing after this batch, then exiting",
              file=sys.stderr)

    @contextmanager
    def installed(self):
        with handling(self):
            yield self


def train(run: ResolvedRun, out: Path, *, progress: bool = True,
          resume: Checkpoint | None = None, make_env=None, device: str = "cpu") -> dict:
    """Train `run` (a ResolvedRun: `ResolvedRun.resolve(...)` for a new run) in the folder
    `out`; returns the run summary (also written to out/summary.json).

    resume: the checkpoint in `out` to continue (pmfsm.train.resume.resume_checkpoint,
    which also gives the run to pass: the stored one, its budget raised or not; the flags
    that ask for another run are refused there). None: a new run, in a folder that holds
    none. make_env: pmfsm.make_env or a stand-in with its signature (a backend, a timer).
    device: the envs' and the learner's torch device. SIGINT/SIGTERM: during set-up the
    process stops at once, nothing written (`Interrupted`); once the run folder is
    written, a checkpoint after the batch.
    """
    stop = StopFlag()
    with stop.installed():
        session = open_run(run, out, resume=resume, make_env=make_env, device=device)
        return _train(session, progress, stop)


def _train(session: Session, progress: bool, stop: StopFlag) -> dict:
    cfg = session.cfg
    torch.set_num_threads(cfg.torch_threads)
    torch.manual_seed(session.seed)

    from pmfsm.envs.agents import agent_spec

    learner = build_learner(cfg, session.obs_dim, session.action_dim,
                            cfg.initial_log_std(agent_spec(session.agent).prior),
                            device=session.device)
    resumed = session.resume_from
    state = TrainState() if resumed is None else restore(learner, resumed)
    if state.frames >= cfg.frames:
        fields = ProgressLog.fields_for(session.reward_terms, session.action_dim)
        truncate_csv(session.out / CSV_NAME, state.frames, fields)
        print(f"{session.out}: already trained for {state.frames} frames (budget {cfg.frames})")
        # keep the summary of the session that trained
        return read_summary(session.out) or _summary(session, state, [])

    timed = TimedPolicy(learner.actor)
    # whole batches: the budget is rounded up to a multiple of frames_per_batch
    remaining = -(-(cfg.frames - state.frames) // cfg.frames_per_batch) * cfg.frames_per_batch
    # the envs are built here, once, before anything is written: a bad task or robot
    # leaves no folder behind, and a signal during the build stops at once
    collector = build_collector(cfg, session.make, timed, remaining,
                                session.seed + state.iteration)
    try:
        session.out.mkdir(parents=True, exist_ok=True)
        stop.arm()  # from here a signal ends in a checkpoint
        if session.resume_from is None:
            write_run_file(session)  # the run has started: a failed set-up leaves no run.json
        fields = ProgressLog.fields_for(session.reward_terms, session.action_dim)
        truncate_csv(session.out / CSV_NAME, state.frames, fields)
        log = ProgressLog(session.out, cfg, f"{session.agent}/{session.task}", state.frames,
                          session.reward_terms, progress, session.action_dim)
        try:
            wall, frames_run = train_loop(session, learner, state, collector, timed, log, stop)
        finally:
            log.close()
    finally:
        collector.shutdown()
    summary = _summary(session, state, log.rows, wall, frames_run)
    if stop.signum is not None:
        print(f"stopped at {state.frames} frames; checkpoint {session.out / LATEST}; continue "
              "with --resume", file=sys.stderr)
        summary["interrupted"] = signal.Signals(stop.signum).name
    return summary


def _summary(session: Session, state: TrainState, rows, wall: float = 0.0,
             frames_run: int = 0) -> dict:
    return write_summary(session.out, session.agent, session.task, session.seed, state.frames,
                         state.timers, session.cfg, rows, wall, frames_run)
