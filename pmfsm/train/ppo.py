"""PPO on a pmfsm environment, top to bottom in the manner of CleanRL, with TorchRL parts.

    build (pmfsm.train.run: the run, its envs, the collector; pmfsm.train.update: the
    networks, optimiser, ClipPPOLoss and GAE)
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
from pmfsm.train.checkpoint import LATEST
from pmfsm.train.config import PPOConfig
from pmfsm.train.loop import TimedPolicy, TrainState, restore, train_loop
from pmfsm.train.progress import CSV_NAME, ProgressLog, read_summary, truncate_csv, write_summary
from pmfsm.train.run import Run, build_collector, open_run, write_run_file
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


def train(agent: str, task: str, cfg: PPOConfig, out: Path, seed: int | None = None,
          resume: bool = False,
          gait: str | None = None, reflexes: list[str] | None = None, progress: bool = True,
          make_env=None, resume_frames: int | None = None,
          resume_envs: int | None = None, resume_config: PPOConfig | None = None,
          robot: str | None = None, device: str = "cpu") -> dict:
    """Train one agent; returns the run summary (also written to out/summary.json).

    seed None: 0 for a new run. On --resume the stored config, seed and specs are used; a
    `seed`, `gait` or `reflexes` that differ from the stored ones are refused,
    `resume_frames` (--frames) may raise the budget, `resume_envs` (--envs) must equal the
    stored number of envs, `resume_config` (--config) must hold the stored
    hyper-parameters. `robot` (--robot): a robot file in place of the task's (stored
    in the checkpoint; a resumed run keeps its own). device: the envs' and the learner's
    torch device. SIGINT/SIGTERM: during set-up the process stops at once, nothing
    written (`Interrupted`); once the run folder is written, a checkpoint after the batch.
    """
    stop = StopFlag()
    with stop.installed():
        run = open_run(agent, task, cfg, out, seed=seed, resume=resume, gait=gait,
                       reflexes=reflexes, make_env=make_env, resume_frames=resume_frames,
                       resume_envs=resume_envs, resume_config=resume_config,
                       robot=robot, device=device)
        return _train(run, progress, stop)


def _train(run: Run, progress: bool, stop: StopFlag) -> dict:
    cfg = run.cfg
    torch.set_num_threads(cfg.torch_threads)
    torch.manual_seed(run.seed)

    from pmfsm.envs.agents import agent_spec

    learner = build_learner(cfg, run.obs_dim, run.action_dim,
                            cfg.initial_log_std(agent_spec(run.agent).prior), device=run.device)
    state = TrainState() if run.resume_from is None else restore(learner, run.resume_from)
    if state.frames >= cfg.frames:
        fields = ProgressLog.fields_for(run.reward_terms, run.action_dim)
        truncate_csv(run.out / CSV_NAME, state.frames, fields)
        print(f"{run.out}: already trained for {state.frames} frames (budget {cfg.frames})")
        # keep the summary of the session that trained
        return read_summary(run.out) or _summary(run, state, [])

    timed = TimedPolicy(learner.actor)
    # whole batches: the budget is rounded up to a multiple of frames_per_batch
    remaining = -(-(cfg.frames - state.frames) // cfg.frames_per_batch) * cfg.frames_per_batch
    # the envs are built here, once, before anything is written: a bad task or robot
    # leaves no folder behind, and a signal during the build stops at once
    collector = build_collector(cfg, run.make, timed, remaining, run.seed + state.iteration)
    try:
        run.out.mkdir(parents=True, exist_ok=True)
        stop.arm()  # from here a signal ends in a checkpoint
        if run.resume_from is None:
            write_run_file(run)  # the run has started: a failed set-up leaves no run.json
        fields = ProgressLog.fields_for(run.reward_terms, run.action_dim)
        truncate_csv(run.out / CSV_NAME, state.frames, fields)
        log = ProgressLog(run.out, cfg, f"{run.agent}/{run.task}", state.frames,
                          run.reward_terms, progress, run.action_dim)
        try:
            wall, frames_run = train_loop(run, learner, state, collector, timed, log, stop)
        finally:
            log.close()
    finally:
        collector.shutdown()
    summary = _summary(run, state, log.rows, wall, frames_run)
    if stop.signum is not None:
        print(f"stopped at {state.frames} frames; checkpoint {run.out / LATEST}; continue "
              "with --resume", file=sys.stderr)
        summary["interrupted"] = signal.Signals(stop.signum).name
    return summary


def _summary(run: Run, state: TrainState, rows, wall: float = 0.0, frames_run: int = 0) -> dict:
    return write_summary(run.out, run.agent, run.task, run.seed, state.frames, state.timers,
                         run.cfg, rows, wall, frames_run)
