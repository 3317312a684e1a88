"""What a training run logs: one CSV row per batch, the same scalars in TensorBoard, a tqdm
bar, and `summary.json` at the end.

`progress.csv` has the fixed columns `CSV_FIELDS` (the experiment report and the tests
read them), then one `reward/<name>` column per reward term of the env (the batch's mean
per step of that term, before `reward_scale`; the terms sum to `reward_per_step`), then
three columns per action dimension (`action_columns`: did the policy use its actions?). The
episode statistics come from TorchRL's `RewardSum` and `StepCounter` transforms
(`EPISODE_TRANSFORMS`), read where an episode ended in the batch.
"""
from __future__ import annotations

import csv
import json
from pathlib import Path

import torch

from torchrl.envs.transforms import Compose, RewardSum, StepCounter
from torchrl.record.loggers import TensorboardLogger

from pmfsm.train.config import PPOConfig

CSV_NAME = "progress.csv"
SUMMARY_NAME = "summary.json"
CSV_FIELDS = (
    "iteration", "frames", "wall_s", "fps", "reward_per_step", "episode_return",
    "episode_length", "episodes", "falls", "loss_objective", "loss_critic", "loss_entropy",
    "kl_approx", "clip_fraction", "explained_variance", "lr", "sim_s", "policy_s", "update_s",
)
REWARD_TERMS_KEY = "reward_terms"  # the env's per-step reward terms, [N, 1] each
EPISODE_RETURN, EPISODE_LENGTH = "episode_reward", "step_count"  # the transforms' keys


def episode_transforms() -> Compose:
    """Running return and length of each robot's episode (reset with the episode)."""
    return Compose(RewardSum(in_keys=["reward"], out_keys=[EPISODE_RETURN]), StepCounter(step_count_key=EPISODE_LENGTH))


def reward_columns(terms) -> tuple[str, ...]:
    return tuple(f"reward/{name}" for name in terms)


def action_names(action_dim: int) -> tuple[str, ...]:
    """The action dimensions' names: the prior's (f, A, h), then the 2k feedback terms in
    the robot's joint order (leg by leg: hip pitch, knee), fb0 ... fb<2k-1>."""
    return ("f", "A", "h") + tuple(f"fb{i}" for i in range(action_dim - 3))


ACTION_STATS = ("mean", "abs", "std")  # per dimension, raw action units in [-1, 1]


def action_columns(action_dim: int) -> tuple[str, ...]:
    """`action/<dim>/mean` and `/abs`: the mean and mean |.| of the policy's deterministic
    action tanh(loc) over the batch (0 = the prior's nominal rho and no feedback);
    `action/<dim>/std`: the mean exploration std (the TanhNormal's scale)."""
    if action_dim <= 0:
        return ()
    return tuple(f"action/{name}/{stat}" for name in action_names(action_dim)
                 for stat in ACTION_STATS)


def action_stats(batch) -> dict:
    """The batch's action usage (`action_columns`); {} when it holds no policy outputs."""
    if "loc" not in batch.keys() or "scale" not in batch.keys():
        return {}
    mean_action = batch["loc"].tanh().reshape(-1, batch["loc"].shape[-1])  # [N*T, A]
    scale = batch["scale"].reshape(-1, batch["scale"].shape[-1])
    values = torch.stack([mean_action.mean(0), mean_action.abs().mean(0), scale.mean(0)], -1)
    return dict(zip(action_columns(mean_action.shape[-1]), values.reshape(-1).tolist()))


def batch_stats(batch, terms) -> dict:
    """The batch's [N, T] episode statistics and reward means (before `reward_scale`)."""
    nxt = batch["next"]
    done = nxt["done"].squeeze(-1).T  # [T, N]: episodes listed step by step, as they end
    returns = nxt[EPISODE_RETURN].squeeze(-1).T[done]
    lengths = nxt[EPISODE_LENGTH].squeeze(-1).T[done]
    n = int(returns.numel())
    stats = {
        "reward_per_step": float(nxt["reward"].mean()),
        "episodes": n,
        "episode_return": float(returns.mean()) if n else float("nan"),
        "episode_length": float(lengths.float().mean()) if n else float("nan"),
        "falls": int(nxt["terminated"].sum()),
    }
    for name, column in zip(terms, reward_columns(terms)):
        stats[column] = float(nxt[REWARD_TERMS_KEY, name].mean())
    stats.update(action_stats(batch))
    return stats


def truncate_csv(path: Path, frames: int, fields) -> None:
    """Drop CSV rows logged after the checkpoint we resume from (they will be redone);
    the header becomes `fields` (columns a row lacks stay empty)."""
    if not path.exists():
        return
    with path.open() as f:
        rows = [r for r in csv.DictReader(f) if int(r["frames"]) <= frames]
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)


class _ResumedTensorboardLogger(TensorboardLogger):
    """TorchRL's TensorBoard logger writing into `log_dir` itself, with the events at steps
    >= `purge_step` dropped (a resumed run redoes the batches after its checkpoint)."""

    def __init__(self, log_dir: Path, purge_step: int):
        self._purge_step = purge_step
        super().__init__(exp_name="", log_dir=str(log_dir))

    def _create_experiment(self):
        from torch.utils.tensorboard import SummaryWriter

        return SummaryWriter(self.log_dir, purge_step=self._purge_step)


class ProgressLog:
    """The CSV, TensorBoard and tqdm outputs of one training session."""

    def __init__(self, out: Path, cfg: PPOConfig, desc: str, frames: int, terms=(),
                 progress: bool = True, action_dim: int = 0):
        from tqdm import tqdm

        self.fields = self.fields_for(terms, action_dim)
        self.tb = _ResumedTensorboardLogger(out / "tb", purge_step=frames + 1)  # step = frames
        self.csv_file = (out / CSV_NAME).open("a", newline="")
        self.csv = csv.DictWriter(self.csv_file, fieldnames=self.fields)
        if self.csv_file.tell() == 0:
            self.csv.writeheader()
        from pmfsm.progress import enabled

        # off with --no-progress and when stderr is no terminal (a log file, a sweep's child)
        self.bar = tqdm(total=cfg.frames, initial=frames, unit="frame", unit_scale=True,
                        disable=not (progress and enabled()), dynamic_ncols=True, desc=desc)
        self.rows: list[dict] = []

    @staticmethod
    def fields_for(terms, action_dim: int = 0) -> tuple[str, ...]:
        """The CSV columns: the fixed ones, one per reward term, three per action dim."""
        return CSV_FIELDS + reward_columns(terms) + action_columns(action_dim)

    def write(self, row: dict, batch_frames: int) -> None:
        self.csv.writerow(row)
        self.csv_file.flush()
        self.rows.append(row)
        for k, v in row.items():
            if k not in ("iteration", "frames") and v == v:  # skip NaN
                self.tb.log_scalar(k, v, step=row["frames"])
        self.bar.update(batch_frames)
        from pmfsm.progress import value

        # ret is NaN until the first episode ends: shown as "-", never "nan"
        self.bar.set_postfix(fps=value(row["fps"], ".0f"),
                             reward=value(row["reward_per_step"], ".3f"),
                             ret=value(row["episode_return"], ".1f"))

    def close(self) -> None:
        self.bar.close()
        self.csv_file.close()
        self.tb.experiment.close()


def write_summary(out: Path, agent: str, task: str, seed: int, frames: int, timers: dict,
                  cfg: PPOConfig, rows: list[dict], wall: float = 0.0,
                  frames_run: int = 0) -> dict:
    """The run's `summary.json` (also returned)."""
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
    (out / SUMMARY_NAME).write_text(json.dumps(summary, indent=2))
    return summary


def read_summary(out: Path) -> dict | None:
    from pmfsm.inputs import json_object

    return json_object(out / SUMMARY_NAME)  # None if missing or damaged

