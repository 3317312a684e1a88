"""The training loop: collect -> advantage + PPO update -> log -> checkpoint, batch after
batch, until the frame budget is spent or a signal asks to stop.

`TrainState` is what a checkpoint restores besides the weights: the frame and iteration
counters and the wall-time split (seconds) into simulation (env stepping inside the
collector), policy (actor forward passes inside the collector) and update (GAE + gradient
steps).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import torch
from tensordict.nn import TensorDictModuleBase

from pmfsm import atomic
from pmfsm.errors import UserError
from pmfsm.train.checkpoint import LATEST, Checkpoint, payload, save_checkpoint
from pmfsm.train.progress import ProgressLog, batch_stats
from pmfsm.train.run import Session
from pmfsm.train.update import Learner, learning_rate, ppo_update

TIMERS = ("sim_s", "policy_s", "update_s")


@dataclass
class TrainState:
    frames: int = 0  # env steps collected, all robots together
    iteration: int = 0  # batches collected
    timers: dict[str, float] = field(default_factory=lambda: dict.fromkeys(TIMERS, 0.0))


class TimedPolicy(TensorDictModuleBase):
    """Wraps the actor so the collector's calls to it are timed (seconds in `.seconds`)."""

    def __init__(self, policy):
        super().__init__()
        self.policy = policy
        self.in_keys, self.out_keys = policy.in_keys, policy.out_keys
        self.seconds = 0.0

    def forward(self, td):
        t0 = time.perf_counter()
        out = self.policy(td)
        self.seconds += time.perf_counter() - t0
        return out


def restore(learner: Learner, ckpt: Checkpoint) -> TrainState:
    """Weights, optimiser, torch RNG and counters of a loaded checkpoint. Each part is
    checked as it is restored: a damaged one is a UserError naming it, not a traceback."""
    def damaged(part: str, exc: Exception):
        return UserError(f"the checkpoint's {part} is damaged ({type(exc).__name__}: "
                         f"{str(exc).splitlines()[0][:120] if str(exc) else '?'}); it cannot "
                         "be resumed", hint="resume from an earlier checkpoint (ckpt-*.pt in "
                         "the run folder), or start a fresh run in another folder")

    try:
        learner.bundle.load_state_dict(ckpt.model)
    except (RuntimeError, KeyError, TypeError, ValueError) as exc:
        raise damaged("network weights", exc) from None
    try:
        _check_optimizer_state(learner.optimizer, ckpt.optimizer)
        learner.optimizer.load_state_dict(ckpt.optimizer)
    except UserError:
        raise
    except (RuntimeError, KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
        raise damaged("optimiser state", exc) from None
    try:
        torch.set_rng_state(ckpt.rng["torch"])
    except (RuntimeError, TypeError, ValueError) as exc:
        raise damaged("random-number generator state", exc) from None
    timers = ckpt.timers
    state = TrainState(ckpt.frames, ckpt.iteration)
    if isinstance(timers, dict):
        state.timers.update({k: float(v) for k, v in timers.items()
                             if k in TIMERS and isinstance(v, (int, float)) and not isinstance(v, bool)})
    return state


def _check_optimizer_state(optimizer: torch.optim.Optimizer, saved: dict) -> None:
    """Adam's moments are stored by parameter position, not name: a checkpoint written by a
    version that listed the parameters in another order would load silently and crash at
    the first step. Refuse it here instead, with what still works."""
    params = [p for group in optimizer.param_groups for p in group["params"]]
    for index, moments in saved.get("state", {}).items():
        position = int(index)
        shape = tuple(moments["exp_avg"].shape) if "exp_avg" in moments else None
        if position >= len(params) or (shape is not None and shape != tuple(params[position].shape)):
            raise UserError(
                "this checkpoint's optimiser state does not match this version's parameters "
                f"(parameter {position}: saved {shape}, expected "
                f"{tuple(params[position].shape) if position < len(params) else 'none'}); "
                "it cannot be resumed",
                hint="its weights still load (`pmfsm eval` works on it); to train, start "
                     "a fresh run in another folder")


def check_finite(learner: Learner, losses: dict, state: TrainState, session: Session) -> None:
    """Stop training, before anything is saved, when an update left a non-finite loss or
    weight (a learning rate far too high, say): the last checkpoint stays the last good
    one. Weights: everything a checkpoint stores (the normaliser's statistics too)."""
    import math

    bad = [k for k, v in losses.items() if not math.isfinite(v)]
    saved = [t for t in learner.bundle.state_dict().values() if t.is_floating_point()]
    if not bad and bool(torch.stack([torch.isfinite(t).all() for t in saved]).all()):
        return
    what = f"the loss {', '.join(bad)} is not finite" if bad else "a weight is not finite"
    last = session.out / LATEST
    kept = (f"the last good checkpoint, {last}, is kept" if last.exists()
            else "no checkpoint was written")
    raise UserError(f"training diverged at batch {state.iteration} ({state.frames} frames): "
                    f"{what}; stopped without saving ({kept})",
                    hint=f"lower learning_rate (now {session.cfg.learning_rate:g}) or "
                         "max_grad_norm in the config, and start again or --resume")


def checkpoint(session: Session, learner: Learner, state: TrainState,
               tag: str | None = None) -> None:
    """`latest.pt`, or `ckpt-<tag>.pt` and a copy of it as `latest.pt`."""
    data = payload(session.run, session.specs, frames=state.frames,
                   iteration=state.iteration, obs_dim=session.obs_dim,
                   action_dim=session.action_dim,
                   model=learner.bundle.state_dict(),  # the normaliser is in "model"
                   optimizer=learner.optimizer.state_dict(),
                   rng={"torch": torch.get_rng_state()}, timers=dict(state.timers))
    saved = save_checkpoint(session.out / (f"ckpt-{tag}.pt" if tag else LATEST), data)
    if tag:  # serialised once, copied to latest
        atomic.copy_file(saved, session.out / LATEST, fsync=True)


def next_checkpoint(frames: int, every: int) -> int:
    return (frames // every + 1) * every


def collect(batches, timed: TimedPolicy):
    """The next batch [N, T] (a multi-process one [P, n, T] flattened to robots), with the
    seconds it took and the seconds of them spent in the policy; None when exhausted."""
    t0, p0 = time.perf_counter(), timed.seconds
    try:
        batch = next(batches)
    except StopIteration:
        return None
    return batch.reshape(-1, batch.shape[-1]), time.perf_counter() - t0, timed.seconds - p0


def log_row(state: TrainState, stats: dict, losses: dict, lr: float, wall: float,
            frames_run: int) -> dict:
    return {"iteration": state.iteration, "frames": state.frames, "wall_s": round(wall, 3),
            "fps": round(frames_run / max(wall, 1e-9), 1), **stats, **losses, "lr": lr,
            **{k: round(v, 3) for k, v in state.timers.items()}}


def train_loop(session: Session, learner: Learner, state: TrainState, collector,
               timed: TimedPolicy, log: ProgressLog, stop) -> tuple[float, int]:
    """Batches until the budget is spent or `stop.signum` is set, then `latest.pt`;
    returns (wall seconds, frames collected) of this session."""
    cfg = session.cfg
    upcoming = next_checkpoint(state.frames, cfg.checkpoint_every)
    t_start, frames_at_start = time.perf_counter(), state.frames
    batches = iter(collector)
    while state.frames < cfg.frames:
        collected = collect(batches, timed)
        if collected is None:
            break
        batch, t_collect, policy_s = collected
        lr = learning_rate(cfg, state.frames)
        state.frames += batch.numel()
        state.iteration += 1
        stats = batch_stats(batch, session.reward_terms)
        t_update = time.perf_counter()
        losses = ppo_update(learner, batch, cfg, lr)
        check_finite(learner, losses, state, session)  # before any checkpoint could save it
        collector.update_policy_weights_()
        state.timers["sim_s"] += t_collect - policy_s
        state.timers["policy_s"] += policy_s
        state.timers["update_s"] += time.perf_counter() - t_update
        wall = time.perf_counter() - t_start
        log.write(log_row(state, stats, losses, lr, wall, state.frames - frames_at_start),
                  batch.numel())
        if state.frames >= upcoming:
            checkpoint(session, learner, state, f"{state.frames:09d}")
            upcoming = next_checkpoint(state.frames, cfg.checkpoint_every)
        if stop.signum is not None:
            break
    checkpoint(session, learner, state)
    return time.perf_counter() - t_start, state.frames - frames_at_start
