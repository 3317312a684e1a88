"""Evaluate a checkpoint on a test task, a video, a foot plot (the quadrupeds' FR).

Episodes run side by side (one robot per episode in one batched env) with the policy's
deterministic action (tanh of the Gaussian mean), or, as a diagnostic (`stochastic`), with
actions sampled from its Gaussian as in training (seeded by the scenario seed); Table I
scores the deterministic policy. Scenarios come from the env seeded with
SCENARIO_SEED_BASE + seed, never a training seed (training seeds are small integers), by
scenario scheme 2: episode k's scenario is drawn from (scenario seed, k) alone
(pmfsm.envs.keyed_draws), so evals of different lengths share their first episodes; the
JSON records `scenario_scheme` (older JSONs, without it, are scheme 1).
The task file declares its metric (`metric:` in the task YAML); the scores per episode
(capped distance, falls, success, both E_v readings, reflex telemetry) are those of
pmfsm.evaluate.metrics, and `--json` writes the contract of docs/training.md.
"""
from __future__ import annotations

import json
from pathlib import Path

import torch

from pmfsm import atomic
from pmfsm.errors import UserError
from pmfsm.provenance import provenance
from pmfsm.train.checkpoint import Checkpoint, load_checkpoint
from pmfsm.envs.keyed_draws import SCENARIO_SCHEME
from pmfsm.evaluate.metrics import (HEADLINE, ActionUsage, EpisodeScore, summarize,
                                    target_distances, target_profile)
from pmfsm.train.networks import ModelBundle, build_modules

SCENARIO_SEED_BASE = 10_000
VIDEO_EVERY = 2  # render every 2nd control step: 20 fps at 40 Hz (software GL is slow)
PLOT_LEG = 1  # the robot file's second leg (the quadrupeds' FR) for --plot-feet


def load_policy(ckpt: Checkpoint):
    """The actor (with its normaliser) of a loaded checkpoint, in eval mode."""
    normalizer, actor, critic = build_modules(ckpt.run.config, ckpt.obs_dim, ckpt.action_dim)
    bundle = ModelBundle(normalizer, actor, critic)
    try:
        bundle.load_state_dict(ckpt.model)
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


def task_work(task, robots: int, what: str, runs: int = 1, show: bool = True) -> float:
    """The physics work of `runs` batches of `robots` episodes of `task` (a TaskSpec):
    refused when absurd, announced when long (pmfsm.budget.check_work)."""
    from pmfsm.budget import check_work, substeps_of

    return check_work(what, task.max_steps + 1, substeps_of(task), robots, runs, show)


def run_episodes(env, policy=None, on_step=None, after_reset=None,
                 scenario_scheme: int = 1, bar=None) -> EpisodeScore:
    """Run one episode per robot of `env` (from a reset) until each has ended once.

    policy: a TensorDict module writing "action" (None: action 0, the prior's nominal ρ
    and no feedback). on_step(t, score_before_update) is called after every env step
    (videos, foot plots); after_reset() right after the reset (e.g. to set the pushes).
    Returns the episodes' scores (E_v over the task's whole horizon, pmfsm.evaluate.metrics),
    with the actions' usage in `score.action_usage`. scenario_scheme 2 keys every scenario
    draw by (the env's seed, robot, episode) (evaluations); 1 keeps the env's batched
    streams (training's, and the scripts that replay scheme-1 evals). bar: a progress bar
    (pmfsm.progress.bar) advanced once per control step, or None."""
    from torchrl.envs.utils import step_mdp

    task = env.task
    ids = env.reflex_ids
    score = EpisodeScore(env.num_envs, task.control_dt, task.metric.stride_seconds,
                         task.metric.success_margin, ids)
    score.action_usage = usage = ActionUsage(env.action_spec.shape[-1],
                                             getattr(env, "applied_rho", None))
    if scenario_scheme == 2:
        env.randomization.key_by_episode()
    td = env.reset()
    if after_reset is not None:
        after_reset()
    score.set_target_distance(target_distances(env.scenario, task.max_steps, task.control_dt))
    # E_v covers the whole horizon: after an early end the robot counts as standing still
    score.set_target_profile(target_profile(env.scenario, task.max_steps, task.control_dt))
    for t in range(task.max_steps + 1):
        if policy is None:
            td["action"] = torch.zeros(env.num_envs, env.action_spec.shape[-1])
        else:
            td = policy(td)
        usage.update(td["action"], score.alive)
        td = env.step(td)
        if on_step is not None:
            on_step(t, score)
        score.update(td["next", "info"], td["next", "done"])
        if bar is not None:
            bar.update(1)
        if not bool(score.alive.any()):
            break
        td = step_mdp(td)
    score.finish()
    return score


def _recorders(env, video, plot_feet):
    """(frames, feet, on_step): collect episode 0's video frames and PLOT_LEG's hip/knee
    angles."""
    frames, feet = [], []
    frame = _renderer(env) if video else None

    def on_step(t, score):
        if not bool(score.alive[0]):
            return
        if frame is not None and t % VIDEO_EVERY == 0:
            frames.append(frame(0))
        if plot_feet:
            q = env.sim.joint_pos[0]
            feet.append((float(q[3 * PLOT_LEG + 1]), float(q[3 * PLOT_LEG + 2])))

    return frames, feet, on_step


def evaluate(checkpoint: str | Path | Checkpoint, task: str | Path, episodes: int = 10,
             seed: int = 0, video: str | Path | None = None, plot_feet: str | Path | None = None,
             json_path: str | Path | None = None, robot: str | Path | None = None,
             stochastic: bool = False, reflexes=None, progress: bool = False) -> dict:
    """Score a checkpoint (a path, or a `Checkpoint` loaded already: its run and weights) on
    a task (a stock name or a task YAML); see the module doc. The robot is the run's (its
    stored texts), or `robot` (--robot) in its place.
    reflexes: None runs the reflexes the checkpoint trained with; a list of reflex spec
    files (stock names or paths; [] for none) runs those instead, compiled with the stored
    gait: an ablation (FSM agents only; the JSON says `reflexes_swapped`), never a Table I
    figure. progress: a bar on stderr (a terminal only), and the work announced if long."""
    from pmfsm import progress as bars
    from tensordict.nn import InteractionType, set_interaction_type

    from pmfsm.envs import make_env
    from pmfsm.envs.run_spec import swap_reflexes, warn_if_task_changed

    ckpt = checkpoint if isinstance(checkpoint, Checkpoint) else load_checkpoint(checkpoint)
    source = ckpt.path if checkpoint is ckpt else checkpoint  # as named, for the JSON
    trained = ckpt.run  # the run that wrote it (pmfsm.train.resolved.ResolvedRun)
    torch.set_num_threads(trained.config.torch_threads)
    actor = load_policy(ckpt)
    scenario_seed = SCENARIO_SEED_BASE + seed
    run = trained.spec  # the stored texts, never files
    if reflexes is not None:
        run = swap_reflexes(run, reflexes)
    warn_if_task_changed(trained.spec.task)
    env = make_env(task, trained.agent, num_envs=episodes, seed=scenario_seed, run=run,
                   robot=run.robot_spec() if robot is None else robot)
    obs_dim = env.observation_spec["observation"].shape[-1]
    if obs_dim != ckpt.obs_dim:
        raise UserError(f"checkpoint expects {ckpt.obs_dim} observations, the "
                        f"'{env.task.name}' env for agent {trained.agent} gives {obs_dim}")
    frames, feet, on_step = _recorders(env, video, plot_feet)
    torch.manual_seed(scenario_seed)  # the stochastic policy's samples too
    interaction = InteractionType.RANDOM if stochastic else InteractionType.DETERMINISTIC
    with torch.no_grad(), set_interaction_type(interaction), bars.bar(
            env.task.max_steps + 1, f"eval {env.task.name}", show=progress) as bar:
        score = run_episodes(env, actor, on_step, scenario_scheme=SCENARIO_SCHEME, bar=bar)
    per_episode = score.episodes()
    summary = summarize(per_episode, env.task.metric.kind, score.reflex_ids)
    result = {
        "checkpoint": str(source),
        "agent": trained.agent, "train_task": trained.task, "trained_frames": ckpt.frames,
        "budget_frames": trained.config.frames, "train_seed": trained.seed,
        "task": env.task.name, "task_file": env.task.source,
        "robot": env.robot.name, "physics": getattr(env.sim, "physics_settings", None),
        "num_episodes": episodes, "seed": seed, "scenario_seed": scenario_seed,
        "scenario_scheme": SCENARIO_SCHEME,
        "policy": "stochastic" if stochastic else "deterministic",
        "reflexes": [r.name for r in run.reflexes], "reflexes_swapped": reflexes is not None,
        "episodes": per_episode, "summary": summary,
        "action_usage": score.action_usage.summary(), "provenance": provenance(),
    }
    # the headline again at the top level, as earlier readers of these files expect
    values = [e[HEADLINE[env.task.metric.kind]] for e in per_episode]
    mean = summary["value"]
    result.update(metric=summary["metric"], unit=summary["unit"], mean=mean,
                  std=(sum((v - mean) ** 2 for v in values) / len(values)) ** 0.5,
                  falls=summary["falls"])
    if video:
        _write_video(Path(video), frames, fps=max(1, round(1 / (env.task.control_dt * VIDEO_EVERY))))
        result["video"] = str(video)
    if plot_feet:
        _plot_feet(Path(plot_feet), feet, env.kinematics, trained.agent, env.task,
                   env.robot.leg_names[PLOT_LEG])
        result["plot_feet"] = str(plot_feet)
    if json_path:
        atomic.write_text(Path(json_path), json.dumps(result, indent=2))
    return result


def _write_video(path: Path, frames: list, fps: int) -> None:
    import imageio.v2 as imageio

    from pmfsm import atomic

    with atomic.replacing(path) as tmp:  # keeps the suffix imageio picks a writer by
        with imageio.get_writer(tmp, fps=fps, codec="libx264", quality=7,
                                macro_block_size=8) as w:
            for f in frames:
                w.append_data(f)


def _plot_feet(path: Path, angles, kinematics, agent: str, task, leg="FR", start_s=5.0,
               seconds=2.0):
    """PLOT_LEG's foot x-z in the hip frame (the env's leg kinematics): a point per
    control step."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dt = task.control_dt
    a, b = int(start_s / dt), int((start_s + seconds) / dt)
    window = angles[a:b] if len(angles) > a else angles[-int(seconds / dt):]
    hip = torch.tensor([h for h, _ in window])
    knee = torch.tensor([k for _, k in window])
    xs, zs = kinematics.foot_x(hip, knee).tolist(), kinematics.foot_z(hip, knee).tolist()
    xz = list(zip(xs, zs))
    fig, ax = plt.subplots(figsize=(4.5, 4))
    ax.plot([p[0] for p in xz], [p[1] for p in xz], "--", color="0.6", lw=0.8)
    ax.plot([p[0] for p in xz], [p[1] for p in xz], "o", ms=3, color="C3")
    ax.set_xlabel("x (m, forward)")
    ax.set_ylabel("z (m, up)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(f"{leg} foot, {agent} on {task.name}, {len(xz)} steps", fontsize=9)
    fig.tight_layout()
    from pmfsm import atomic

    with atomic.replacing(path) as tmp:
        fig.savefig(tmp, dpi=120, format=path.suffix.lstrip(".") or "png")
    plt.close(fig)
