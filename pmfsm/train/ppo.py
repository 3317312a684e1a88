"""PPO on a pmfsm environment, top to bottom in the manner of CleanRL, with TorchRL parts.

collect a batch (Collector) -> GAE -> `epochs` passes of shuffled minibatches through
ClipPPOLoss -> update the observation normaliser -> log (tqdm, CSV, TensorBoard) ->
checkpoint. Wall time is split into simulation (env stepping inside the collector), policy
(actor forward passes inside the collector) and update (GAE + gradient steps).

Determinism on CPU: torch.manual_seed(seed), the env's own generator seeded through
make_env/Collector.set_seed; minibatch shuffles use the global torch RNG. A resumed run
restores the torch RNG, and its envs start fresh episodes seeded with seed + iteration.
"""
from __future__ import annotations

import atexit
import csv
import json
import shutil
import signal
import sys
import tempfile
import time
from contextlib import contextmanager
from functools import partial
from pathlib import Path

import torch
from tensordict.nn import TensorDictModuleBase
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE

from pmfsm import atomic
from pmfsm.errors import Interrupted, UserError
from pmfsm.train.checkpoint import (LATEST, check_resume_conflicts, latest_checkpoint,
                                    load_checkpoint, save_checkpoint)
from pmfsm.train.config import PPOConfig
from pmfsm.train.networks import ModelBundle, build_modules
from pmfsm.train.specs import collect_specs, materialize, warn_if_task_changed

CSV_NAME = "progress.csv"
RUN_FILE = "run.json"
CSV_FIELDS = (
    "iteration", "frames", "wall_s", "fps", "reward_per_step", "episode_return",
    "episode_length", "episodes", "falls", "loss_objective", "loss_critic", "loss_entropy",
    "kl_approx", "clip_fraction", "explained_variance", "lr", "sim_s", "policy_s", "update_s",
)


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
        old = {s: signal.signal(s, self) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            yield self
        finally:
            for s, handler in old.items():
                signal.signal(s, handler)


def build_collector(cfg: PPOConfig, make, policy, total_frames: int, seed: int):
    """The configured TorchRL collector; `make(num_envs, seed)` builds one batched env."""
    from torchrl.collectors import Collector, MultiSyncCollector

    fpb = cfg.frames_per_batch
    c = cfg.collector
    if c.backend == "ray":
        from pmfsm.train.distributed import build_ray_collector

        return build_ray_collector(cfg, make, policy, total_frames, seed)
    if c.processes == 1:
        collector = Collector(make(cfg.num_envs, seed), policy, frames_per_batch=fpb,
                              total_frames=total_frames, auto_register_policy_transforms=False)
    else:
        from torchrl.envs import EnvCreator
        from torchrl.weight_update import SharedMemWeightSyncScheme

        per = cfg.num_envs // c.processes
        fns = [EnvCreator(partial(make, per, seed + 1000 * i)) for i in range(c.processes)]
        # atomic: workers see new weights only at update_policy_weights_(), never mid-update
        collector = MultiSyncCollector(
            fns, policy, frames_per_batch=fpb, total_frames=total_frames, cat_results="stack",
            weight_sync_schemes={"policy": SharedMemWeightSyncScheme(atomic=True)})
    collector.set_seed(seed)
    return collector


def _prepare_out(out: Path, agent: str, task: str, resume: bool) -> Path | None:
    """Check --out: refuse one that holds another run; return the checkpoint to resume."""
    ckpt = latest_checkpoint(out)
    run_file = out / RUN_FILE
    if resume:
        if ckpt is None:
            raise UserError(f"--resume: no checkpoint ({LATEST}) in {out}",
                            hint="drop --resume to start a new run there")
        return ckpt
    if ckpt is not None or run_file.exists():
        other = json.loads(run_file.read_text()) if run_file.exists() else {}
        what = f" (agent {other.get('agent')}, task {other.get('task')})" if other else ""
        raise UserError(f"--out {out} already holds a run{what}",
                        hint="pass --resume to continue it, or choose another --out")
    return None


def _episode_stats(batch, ep_return, ep_length):
    """Running per-robot return/length over the batch [N, T]; stats of episodes that ended."""
    reward = batch["next", "reward"].squeeze(-1)  # [N, T]
    done = batch["next", "done"].squeeze(-1)
    terminated = batch["next", "terminated"].squeeze(-1)
    finished_returns, finished_lengths = [], []
    falls = 0
    for t in range(reward.shape[1]):  # T steps of batched ops (not per robot)
        ep_return += reward[:, t]
        ep_length += 1
        d = done[:, t]
        finished_returns.append(ep_return[d])
        finished_lengths.append(ep_length[d])
        falls += int(terminated[:, t].sum())
        ep_return[d] = 0.0
        ep_length[d] = 0
    rets, lens = torch.cat(finished_returns), torch.cat(finished_lengths)
    n = int(rets.numel())
    return {
        "episodes": n,
        "episode_return": float(rets.mean()) if n else float("nan"),
        "episode_length": float(lens.float().mean()) if n else float("nan"),
        "falls": falls,
    }


def _truncate_csv(path: Path, frames: int) -> None:
    """Drop CSV rows logged after the checkpoint we resume from (they will be redone)."""
    if not path.exists():
        return
    with path.open() as f:
        rows = [r for r in csv.DictReader(f) if int(r["frames"]) <= frames]
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_FIELDS)
        w.writeheader()
        w.writerows(rows)


def train(agent: str, task: str, cfg: PPOConfig, out: Path, seed: int | None = None,
          resume: bool = False,
          gait: str | None = None, reflexes: list[str] | None = None, progress: bool = True,
          make_env=None, resume_frames: int | None = None,
          resume_envs: int | None = None) -> dict:
    """Train one agent; returns the run summary (also written to out/summary.json).

    seed None: 0 for a new run. On --resume the stored config, seed and specs are used; a
    `seed`, `gait` or `reflexes` that differ from the stored ones are refused,
    `resume_frames` (--frames) may raise the budget, `resume_envs` (--envs) must equal the
    stored number of envs. SIGINT/SIGTERM: during set-up the process stops at once, nothing
    written (`Interrupted`); once the run folder is written, a checkpoint after the batch.
    """
    stop = StopFlag()
    with stop.installed():
        return _train(agent, task, cfg, out, seed, resume, gait, reflexes, progress, make_env,
                      resume_frames, resume_envs, stop)


def _train(agent, task, cfg, out, seed, resume, gait, reflexes, progress, make_env,
           resume_frames, resume_envs, stop: StopFlag) -> dict:
    from tqdm import tqdm

    if make_env is None:
        from pmfsm.envs import make_env
    out = Path(out)
    ckpt_path = _prepare_out(out, agent, task, resume)
    state = None
    if ckpt_path is not None:
        state = load_checkpoint(ckpt_path, agent=agent, task=task)
        stored = PPOConfig.model_validate(state["config"])
        if resume_envs is not None and resume_envs != stored.num_envs:
            raise UserError(f"--resume: the run in {out} uses {stored.num_envs} envs, not "
                            f"{resume_envs}", hint="drop --envs when resuming")
        check_resume_conflicts(state, out, seed, gait, reflexes, resume_frames)
        cfg = stored.model_copy(update={"frames": resume_frames or stored.frames})
        seed, specs = state["seed"], state["specs"]
        # the gait/reflex texts the run started with, even if the files changed since; in a
        # private folder (a checkpoint is untrusted input: nothing of it becomes a path)
        spec_dir = tempfile.mkdtemp(prefix="pmfsm-specs-")
        atexit.register(shutil.rmtree, spec_dir, True)
        gait, reflexes = materialize(specs, Path(spec_dir))
        warn_if_task_changed(specs, task)
    else:
        seed = 0 if seed is None else seed
        specs = collect_specs(task, agent, gait, reflexes)

    torch.set_num_threads(cfg.torch_threads)
    torch.manual_seed(seed)

    def make(num_envs, env_seed):
        return make_env(task, agent, num_envs=num_envs, seed=env_seed, gait=gait, reflexes=reflexes)

    probe = make(1, seed)  # specs only: dims and action bounds
    obs_dim = probe.observation_spec["observation"].shape[-1]
    action_dim = probe.action_spec.shape[-1]
    del probe
    out.mkdir(parents=True, exist_ok=True)  # only once the env could be built
    stop.arm()  # from here a signal ends in a checkpoint

    from pmfsm.envs.agents import agent_spec

    normalizer, actor, critic = build_modules(
        cfg, obs_dim, action_dim, init_log_std=cfg.initial_log_std(agent_spec(agent).prior))
    bundle = ModelBundle(normalizer, actor, critic)
    optimizer = torch.optim.Adam(bundle.parameters(), lr=cfg.learning_rate, eps=1e-5)
    frames, iteration = 0, 0
    timers = {"sim_s": 0.0, "policy_s": 0.0, "update_s": 0.0}
    if state is not None:
        bundle.load_state_dict(state["model"])
        optimizer.load_state_dict(state["optimizer"])
        torch.set_rng_state(state["rng"]["torch"])
        frames, iteration = state["frames"], state["iteration"]
        timers.update(state.get("timers", {}))
    else:
        (out / RUN_FILE).write_text(json.dumps(
            {"agent": agent, "task": task, "seed": seed, "config": cfg.model_dump(mode="json"),
             "command": " ".join(sys.argv)}, indent=2))
    _truncate_csv(out / CSV_NAME, frames)

    loss_module = ClipPPOLoss(
        actor, critic, clip_epsilon=cfg.clip_epsilon, entropy_bonus=cfg.entropy_coeff > 0,
        entropy_coeff=cfg.entropy_coeff or None, critic_coeff=cfg.critic_coeff,
        loss_critic_type=cfg.loss_critic_type, normalize_advantage=cfg.normalize_advantage,
    )
    advantage = GAE(gamma=cfg.gamma, lmbda=cfg.gae_lambda, value_network=critic)

    def payload():
        return {
            "agent": agent, "task": task, "config": cfg.model_dump(mode="json"), "specs": specs,
            "frames": frames, "iteration": iteration, "seed": seed, "obs_dim": obs_dim,
            "action_dim": action_dim, "model": bundle.state_dict(),
            "optimizer": optimizer.state_dict(),  # the normaliser is in "model"
            "rng": {"torch": torch.get_rng_state()}, "timers": dict(timers),
        }

    def checkpoint(tag: str | None = None):
        saved = save_checkpoint(out / (f"ckpt-{tag}.pt" if tag else LATEST), payload())
        if tag:  # serialised once, copied to latest
            atomic.copy_file(saved, out / LATEST, fsync=True)

    remaining = cfg.frames - frames
    if remaining <= 0:
        print(f"{out}: already trained for {frames} frames (budget {cfg.frames})")
        if (out / "summary.json").exists():  # keep the summary of the session that trained
            return json.loads((out / "summary.json").read_text())
        return _summary(out, agent, task, seed, frames, timers, cfg, [])

    timed = TimedPolicy(actor)
    # whole batches: the budget is rounded up to a multiple of frames_per_batch
    remaining = -(-remaining // cfg.frames_per_batch) * cfg.frames_per_batch
    collector = build_collector(cfg, make, timed, remaining, seed + iteration)
    from torch.utils.tensorboard import SummaryWriter

    writer = SummaryWriter(str(out / "tb"), purge_step=iteration)
    csv_file = (out / CSV_NAME).open("a", newline="")
    csv_writer = csv.DictWriter(csv_file, fieldnames=CSV_FIELDS)
    if csv_file.tell() == 0:
        csv_writer.writeheader()
    ep_return = torch.zeros(cfg.num_envs)
    ep_length = torch.zeros(cfg.num_envs, dtype=torch.long)
    next_ckpt = (frames // cfg.checkpoint_every + 1) * cfg.checkpoint_every
    bar = tqdm(total=cfg.frames, initial=frames, unit="frame", unit_scale=True,
               disable=not progress, dynamic_ncols=True, desc=f"{agent}/{task}")
    rows = []
    t_start = time.perf_counter()
    frames_at_start = frames
    try:
        batches = iter(collector)
        while frames < cfg.frames:
            # --- collect -------------------------------------------------------------
            t0, p0 = time.perf_counter(), timed.seconds
            try:
                batch = next(batches)
            except StopIteration:
                break
            t_collect = time.perf_counter() - t0
            policy_s = timed.seconds - p0
            batch = batch.reshape(-1, batch.shape[-1])  # [N, T] (MultiSync: [P, n, T])
            frames += batch.numel()
            iteration += 1
            stats = _episode_stats(batch, ep_return, ep_length)
            reward_per_step = float(batch["next", "reward"].mean())

            # --- update --------------------------------------------------------------
            t1 = time.perf_counter()
            lr = cfg.learning_rate * (1 - (frames - batch.numel()) / cfg.frames) \
                if cfg.anneal_lr else cfg.learning_rate
            for group in optimizer.param_groups:
                group["lr"] = lr
            if cfg.reward_scale != 1.0:
                batch["next", "reward"] = batch["next", "reward"] * cfg.reward_scale
            with torch.no_grad():
                advantage(batch)
            flat = batch.reshape(-1)
            losses = {"loss_objective": 0.0, "loss_critic": 0.0, "loss_entropy": 0.0,
                      "kl_approx": 0.0, "clip_fraction": 0.0, "explained_variance": 0.0}
            steps = 0
            for _ in range(cfg.epochs):
                order = torch.randperm(flat.numel())
                for idx in order.split(cfg.minibatch_size):
                    out_td = loss_module(flat[idx])
                    loss = sum(v for k, v in out_td.items() if k.startswith("loss_"))
                    optimizer.zero_grad()
                    loss.backward()
                    torch.nn.utils.clip_grad_norm_(bundle.parameters(), cfg.max_grad_norm)
                    optimizer.step()
                    for k in losses:
                        if k in out_td.keys():
                            losses[k] += float(out_td[k].detach())
                    steps += 1
            losses = {k: v / steps for k, v in losses.items()}
            normalizer.update(batch["observation"])  # frozen during the update above
            collector.update_policy_weights_()
            t_update = time.perf_counter() - t1

            # --- log -----------------------------------------------------------------
            timers["sim_s"] += t_collect - policy_s
            timers["policy_s"] += policy_s
            timers["update_s"] += t_update
            wall = time.perf_counter() - t_start
            row = {"iteration": iteration, "frames": frames, "wall_s": round(wall, 3),
                   "fps": round((frames - frames_at_start) / max(wall, 1e-9), 1),
                   "reward_per_step": reward_per_step, **stats, **losses, "lr": lr,
                   **{k: round(v, 3) for k, v in timers.items()}}
            csv_writer.writerow(row)
            csv_file.flush()
            rows.append(row)
            for k, v in row.items():
                if k not in ("iteration", "frames") and v == v:  # skip NaN
                    writer.add_scalar(k, v, frames)
            bar.update(batch.numel())
            bar.set_postfix(fps=f"{row['fps']:.0f}", reward=f"{reward_per_step:.3f}",
                            ret=f"{stats['episode_return']:.1f}")
            if frames >= next_ckpt:
                checkpoint(f"{frames:09d}")
                next_ckpt = (frames // cfg.checkpoint_every + 1) * cfg.checkpoint_every
            if stop.signum is not None:
                break
        checkpoint()
    finally:
        bar.close()
        csv_file.close()
        writer.close()
        collector.shutdown()
    summary = _summary(out, agent, task, seed, frames, timers, cfg, rows,
                       wall=time.perf_counter() - t_start, frames_run=frames - frames_at_start)
    if stop.signum is not None:
        print(f"stopped at {frames} frames; checkpoint {out / LATEST}; continue with --resume",
              file=sys.stderr)
        summary["interrupted"] = signal.Signals(stop.signum).name
    return summary


def _summary(out, agent, task, seed, frames, timers, cfg, rows, wall=0.0, frames_run=0):
    total = sum(timers.values()) or 1e-9
    summary = {
        "agent": agent, "task": task, "seed": seed, "frames": frames,
        "frames_this_session": frames_run, "wall_s_this_session": round(wall, 2),
        "fps_this_session": round(frames_run / wall, 1) if wall else None,
        "time_split_s": {k: round(v, 2) for k, v in timers.items()},
        "time_split_pct": {k: round(100 * v / total, 1) for k, v in timers.items()},
        "final_reward_per_step": rows[-1]["reward_per_step"] if rows else None,
        "frames_per_batch": cfg.frames_per_batch, "num_envs": cfg.num_envs,
        "processes": cfg.collector.processes,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    return summary
