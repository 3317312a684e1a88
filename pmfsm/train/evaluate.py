"""Evaluate a checkpoint on a test task: E_v (VEL) or D (PER, STR), a video, the FR foot plot.

Episodes run side by side (one robot per episode in one batched env) with the policy's
deterministic action (tanh of the Gaussian mean). Scenarios come from the env seeded with
SCENARIO_SEED_BASE + seed, never a training seed (training seeds are small integers).
Each episode is scored up to and including its first done step (fall or the 25 s end):
  E_v = mean over those steps of |v_R - v_T| (m/s);   D = distance at that step (m).
"""
from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path

import torch

from pmfsm.errors import UserError
from pmfsm.train.checkpoint import load_checkpoint
from pmfsm.train.config import PPOConfig
from pmfsm.train.networks import ModelBundle, build_modules
from pmfsm.train.specs import materialize, warn_if_task_changed

SCENARIO_SEED_BASE = 10_000
METRIC = {"vel": ("E_v", "m/s"), "per": ("D", "m"), "str": ("D", "m")}
MAX_STEPS = 100_000  # safety cap; the stock tasks truncate at 1000 steps
VIDEO_EVERY = 2  # render every 2nd control step: 20 fps at 40 Hz (software GL is slow)
FR = 1  # leg index of the front-right leg in FL, FR, RL, RR


def load_policy(ckpt: dict):
    """The actor (with its normaliser) of a loaded checkpoint, in eval mode."""
    cfg = PPOConfig.model_validate(ckpt["config"])
    normalizer, actor, critic = build_modules(cfg, ckpt["obs_dim"], ckpt["action_dim"])
    bundle = ModelBundle(normalizer, actor, critic)
    try:
        bundle.load_state_dict(ckpt["model"])
    except RuntimeError as exc:
        raise UserError(f"checkpoint weights do not fit its own config: {str(exc)[:200]}") from None
    return actor.eval()


def _renderer(env):
    """A function index -> [H, W, 3] uint8 frame, from the env's BatchedSim."""
    sim = getattr(env, "sim", None)
    render = getattr(sim, "render", None) or getattr(env, "render_robot", None)
    if render is None:
        raise UserError("this environment offers no offscreen rendering (env.sim.render)")

    def frame(index: int):
        try:
            return render(index, width=480, height=360)
        except Exception as exc:  # GL context errors come as various exception types
            raise UserError(
                f"offscreen rendering failed ({type(exc).__name__}: {str(exc)[:160]})",
                hint="set MUJOCO_GL=egl (default here) or MUJOCO_GL=osmesa "
                     "(apt-get install -y libosmesa6) before running pmfsm eval",
            ) from None

    return frame


def _fr_foot(env) -> tuple[float, float, int, int] | None:
    """(thigh, calf, hip joint column, knee joint column) for the FR leg, if available."""
    sim = getattr(env, "sim", None)
    kin = getattr(sim, "kinematics", None)
    if sim is None or not hasattr(sim, "joint_pos"):
        return None
    thigh = float(getattr(kin, "thigh", 0.2))
    calf = float(getattr(kin, "calf", 0.2))
    return thigh, calf, 3 * FR + 1, 3 * FR + 2


def evaluate(checkpoint: str | Path, task: str, episodes: int = 10, seed: int = 0,
             video: str | Path | None = None, plot_feet: str | Path | None = None,
             json_path: str | Path | None = None, make_env=None) -> dict:
    from tensordict.nn import InteractionType, set_interaction_type
    from torchrl.envs.utils import step_mdp

    if task not in METRIC:
        raise UserError(f"unknown test task '{task}'", hint="one of vel, per, str")
    if make_env is None:
        from pmfsm.envs import make_env
    ckpt = load_checkpoint(checkpoint)
    torch.set_num_threads(ckpt["config"].get("torch_threads", 1))
    actor = load_policy(ckpt)
    scenario_seed = SCENARIO_SEED_BASE + seed
    with tempfile.TemporaryDirectory(prefix="pmfsm-specs-") as tmp:
        gait, reflexes = materialize(ckpt["specs"], Path(tmp))
        warn_if_task_changed(ckpt["specs"])
        env = make_env(task, ckpt["agent"], num_envs=episodes, seed=scenario_seed,
                       gait=gait, reflexes=reflexes)
    obs_dim = env.observation_spec["observation"].shape[-1]
    if obs_dim != ckpt["obs_dim"]:
        raise UserError(f"checkpoint expects {ckpt['obs_dim']} observations, the '{task}' env "
                        f"for agent {ckpt['agent']} gives {obs_dim}")

    frames, feet = [], []
    frame = _renderer(env) if video else None
    foot = _fr_foot(env) if plot_feet else None
    if plot_feet and foot is None:
        raise UserError("this environment does not expose joint angles (env.sim.joint_pos)")
    torch.manual_seed(scenario_seed)
    score = EpisodeScore(episodes)
    td = env.reset()
    with torch.no_grad(), set_interaction_type(InteractionType.DETERMINISTIC):
        for t in range(MAX_STEPS):
            td = env.step(actor(td))
            nxt = td["next"]
            first_alive = bool(score.alive[0])
            score.update(nxt["info"], nxt["done"])
            if frame is not None and first_alive and t % VIDEO_EVERY == 0:
                frames.append(frame(0))
            if foot is not None and first_alive:
                q = env.sim.joint_pos[0]
                feet.append((float(q[foot[2]]), float(q[foot[3]])))
            if not bool(score.alive.any()):
                break
            td = step_mdp(td)
    e_v, dist, fell, steps = score.e_v(), score.distance.tolist(), score.fell, score.steps
    name, unit = METRIC[task]
    values = e_v if name == "E_v" else dist
    mean = sum(values) / len(values)
    std = math.sqrt(sum((v - mean) ** 2 for v in values) / len(values))
    result = {
        "checkpoint": str(checkpoint), "agent": ckpt["agent"], "train_task": ckpt["task"],
        "trained_frames": ckpt["frames"], "budget_frames": ckpt["config"].get("frames"),
        "train_seed": ckpt["seed"],
        "task": task, "episodes": episodes, "seed": seed,
        "scenario_seed": scenario_seed, "metric": name, "unit": unit,
        "mean": mean, "std": std, "per_episode": values,
        "E_v_per_episode": e_v, "distance_per_episode": dist,
        "falls": int(fell.sum()), "steps_per_episode": steps.tolist(),
    }
    if video:
        _write_video(Path(video), frames, fps=max(1, round(1 / (_control_dt(env) * VIDEO_EVERY))))
        result["video"] = str(video)
    if plot_feet:
        _plot_feet(Path(plot_feet), feet, foot[0], foot[1], ckpt, task)
        result["plot_feet"] = str(plot_feet)
    if json_path:
        _atomic_write(Path(json_path), json.dumps(result, indent=2))
    return result


class EpisodeScore:
    """Per-episode E_v and D, each episode counted up to and including its first done step.

    update() takes the step's ("next", "info") entries ([N, 1] each) and ("next", "done").
    """

    def __init__(self, episodes: int):
        self.alive = torch.ones(episodes, dtype=torch.bool)
        self.abs_err_sum = torch.zeros(episodes)  # sum over steps of |v_R - v_T| (m/s)
        self.steps = torch.zeros(episodes)
        self.distance = torch.zeros(episodes)  # m, at the last counted step
        self.fell = torch.zeros(episodes)

    def update(self, info, done) -> None:
        alive = self.alive
        err = (info["forward_velocity"] - info["target_velocity"]).abs().view(-1)
        self.abs_err_sum += torch.where(alive, err, 0.0)
        self.steps += alive.float()
        self.distance = torch.where(alive, info["distance"].view(-1), self.distance)
        self.fell = torch.where(alive, info["fell"].view(-1), self.fell)
        self.alive = alive & ~done.view(-1)

    def e_v(self) -> list[float]:
        return (self.abs_err_sum / self.steps.clamp_min(1)).tolist()


def _control_dt(env) -> float:
    for owner in (env, getattr(env, "sim", None)):
        dt = getattr(owner, "control_dt", None)
        if dt:
            return float(dt)
    return 0.025


def _atomic_write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _write_video(path: Path, frames: list, fps: int) -> None:
    import imageio.v2 as imageio

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".tmp-{path.name}")  # keeps the suffix imageio picks a writer by
    with imageio.get_writer(tmp, fps=fps, codec="libx264", quality=7, macro_block_size=8) as w:
        for f in frames:
            w.append_data(f)
    os.replace(tmp, path)


def foot_xz(hip, knee, thigh: float, calf: float):
    """Foot position relative to the hip joint (m), x forward, z up (docs/architecture.md)."""
    x = -thigh * math.sin(hip) - calf * math.sin(hip + knee)
    z = -thigh * math.cos(hip) - calf * math.cos(hip + knee)
    return x, z


def _plot_feet(path: Path, angles, thigh, calf, ckpt, task, start_s=5.0, seconds=2.0, dt=0.025):
    """FR foot x-z in the hip frame: a point per control step, dashed lines between."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    a, b = int(start_s / dt), int((start_s + seconds) / dt)
    window = angles[a:b] if len(angles) > a else angles[-int(seconds / dt):]
    xz = [foot_xz(h, k, thigh, calf) for h, k in window]
    fig, ax = plt.subplots(figsize=(4.5, 4))
    ax.plot([p[0] for p in xz], [p[1] for p in xz], "--", color="0.6", lw=0.8)
    ax.plot([p[0] for p in xz], [p[1] for p in xz], "o", ms=3, color="C3")
    ax.set_xlabel("x (m, forward)")
    ax.set_ylabel("z (m, up)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(f"FR foot, {ckpt['agent']} on {task}, {len(xz)} steps", fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".tmp-{path.name}")
    fig.savefig(tmp, dpi=120, format=path.suffix.lstrip(".") or "png")
    plt.close(fig)
    os.replace(tmp, path)
