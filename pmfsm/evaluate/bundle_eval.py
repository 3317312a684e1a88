"""Exported bundles in simulation: the robots' sensor readings for `pmfsm.deploy`, and
`pmfsm eval --bundle`.

`BundleDriver` runs the bundle's `pmfsm.deploy.Controller` for all the robots of an env
(one graph call per control step) on the sensor readings a real robot would report
(docs/deploy.md): trunk orientation quaternion, gyro, forward velocity, foot contacts,
joint angles, target velocity. The controller's joint targets drive the robots (the env's
"joint_targets" input); its raw actions also go to the env's own torch prior, which runs
beside it for the telemetry (reflex firings), as the lockstep test shows both agree.

`evaluate_bundle` scores a bundle exactly as `pmfsm eval` scores a checkpoint: the same
scenario seeds (SCENARIO_SEED_BASE + seed), episodes and figures (pmfsm.evaluate.metrics).
(`pmfsm eval CHECKPOINT --bundle DIR` compares the two: pmfsm/report/bundle_difference.py.)
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch

from pmfsm.errors import UserError


def robot_sensors(env, td) -> dict:
    """What every robot's sensors read now (after the env's last reset or step), [N, ...]
    each, in the units and frames of docs/deploy.md."""
    sim = env.sim
    return {
        "quaternion": sim.qpos[:, 3:7],  # (w, x, y, z) body -> world
        "angular_velocity": sim.qvel[:, 3:6],  # rad/s, body frame
        "forward_velocity": sim.qvel[:, 0],  # m/s along +x (an estimator's job on hardware)
        "contacts": env._state["contacts"].cpu().numpy(),  # [N, L] bool, what the prior reads
        "joint_pos": sim.joint_pos,  # [N, 3L] rad, robot.joints order
        "target_velocity": td["info", "target_velocity"][:, 0].numpy().astype(np.float64),  # m/s
    }


class BundleDriver:
    """A policy for pmfsm.evaluate.episodes.run_episodes: the bundle's controller for all
    the env's robots, one graph call per control step. A robot whose graph output was not
    finite (its targets held by the controller) gets a NaN action, which the env ends as a
    failure (info.nonfinite), as it ends a checkpoint's NaN action."""

    def __init__(self, env, bundle: str | Path, control_hz: float | None = None):
        from pmfsm.deploy import Controller

        self.env = env
        self.controller = Controller.from_bundle(bundle, control_hz=control_hz,
                                                 robots=env.num_envs)
        self.last_targets: np.ndarray | None = None  # [N, 3L] rad

    def reset(self) -> None:
        self.controller.reset()

    def __call__(self, td):
        c = self.controller
        n = self.env.num_envs
        targets = c.step(robot_sensors(self.env, td)).reshape(n, -1)
        actions = np.where(c.nonfinite[:, None], np.float32(np.nan), c.last_action.reshape(n, -1))
        self.last_targets = targets
        td["action"] = torch.from_numpy(np.ascontiguousarray(actions, np.float32))
        td["joint_targets"] = torch.from_numpy(np.ascontiguousarray(targets, np.float32))
        return td


def build_env(manifest: dict, task, episodes: int, seed: int):
    """The env of the bundle's agent on `task`, with the spec texts the bundle carries."""
    from pmfsm.envs import make_env
    from pmfsm.envs.run_spec import RunSpec

    run = RunSpec.restore(manifest.get("specs") or {}, manifest["agent"])  # texts, no files
    env = make_env(task, manifest["agent"], num_envs=episodes, seed=seed, run=run,
                   robot=run.robot_spec())  # the bundle's robot
    if env.task.randomization.drop_probability > 0:
        raise UserError(f"task '{env.task.name}' drops control steps (randomization."
                        "drop_probability); a bundle's controller assumes each command it "
                        "returns is applied", hint="evaluate bundles on vel, per or str")
    return env


def evaluate_bundle(bundle: str | Path, task, episodes: int = 10, seed: int = 0,
                    json_path: str | Path | None = None, progress: bool = False) -> dict:
    """Score a bundle on a task; the controller runs at the task's control rate.
    progress: a bar on stderr (a terminal only)."""
    from pmfsm import progress as bars
    from pmfsm.deploy import load_bundle
    from pmfsm.provenance import provenance
    from pmfsm.envs.keyed_draws import SCENARIO_SCHEME
    from pmfsm.evaluate.episodes import SCENARIO_SEED_BASE, run_episodes
    from pmfsm.evaluate.metrics import HEADLINE, summarize

    manifest = load_bundle(bundle).manifest
    scenario_seed = SCENARIO_SEED_BASE + seed
    env = build_env(manifest, task, episodes, scenario_seed)
    if abs(env.task.control_hz - manifest["control"]["hz"]) > 1e-9:
        raise UserError(f"{bundle}: the bundle's controller runs at {manifest['control']['hz']:g} "
                        f"Hz, task '{env.task.name}' at {env.task.control_hz:g} Hz",
                        hint=f"export the checkpoint for the task's rate: pmfsm export "
                             f"CHECKPOINT --out DIR --control-hz {env.task.control_hz:g}")
    driver = BundleDriver(env, bundle, control_hz=env.task.control_hz)
    torch.manual_seed(scenario_seed)
    with torch.no_grad(), bars.bar(env.task.max_steps + 1, f"eval {env.task.name}",
                                   show=progress) as bar:
        score = run_episodes(env, driver, after_reset=driver.reset,
                             scenario_scheme=SCENARIO_SCHEME, bar=bar)
    per_episode = score.episodes()
    summary = summarize(per_episode, env.task.metric.kind, score.reflex_ids)
    src = manifest.get("source", {})
    values = [e[HEADLINE[env.task.metric.kind]] for e in per_episode]
    mean = summary["value"]
    result = {
        "bundle": str(bundle), "agent": manifest["agent"], "train_task": src.get("task"),
        "trained_frames": src.get("frames"), "train_seed": src.get("seed"),
        "checkpoint_sha256": src.get("sha256"), "control_hz": env.task.control_hz,
        "trained_control_hz": manifest["control"]["trained_hz"], "task": env.task.name,
        "task_file": env.task.source, "num_episodes": episodes, "seed": seed,
        "scenario_seed": scenario_seed, "scenario_scheme": SCENARIO_SCHEME,
        "episodes": per_episode, "summary": summary,
        "metric": summary["metric"], "unit": summary["unit"], "mean": mean,
        "std": (sum((v - mean) ** 2 for v in values) / len(values)) ** 0.5,
        "falls": summary["falls"],
        "action_usage": score.action_usage.summary(), "provenance": provenance(),
    }
    if json_path:
        from pmfsm import atomic

        atomic.write_text(Path(json_path), json.dumps(result, indent=2))
    return result

