"""Exported bundles in simulation: the robots' sensor readings for `pmfsm.deploy`, and
`pmfsm eval --bundle`.

`BundleDriver` gives each robot of an env its own `pmfsm.deploy.Controller` and, each
control step, the sensor readings a real robot would report (docs/deploy.md): trunk
orientation quaternion, gyro, forward velocity, foot contacts, joint angles, target
velocity. The controllers' joint targets drive the robots (the env's "joint_targets"
input); their raw actions also go to the env's own torch prior, which runs beside them
for the telemetry (reflex firings), as the lockstep test shows both agree.

`evaluate_bundle` scores a bundle exactly as `pmfsm eval` scores a checkpoint: the same
scenario seeds (SCENARIO_SEED_BASE + seed), episodes and figures (pmfsm.evaluate.metrics).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch

from pmfsm.errors import UserError


def robot_sensors(env, td, i: int) -> dict:
    """What robot i's sensors read now (after the env's last reset or step), in the units
    and frames of docs/deploy.md."""
    sim = env.sim
    return {
        "quaternion": sim.qpos[i, 3:7],  # (w, x, y, z) body -> world
        "angular_velocity": sim.qvel[i, 3:6],  # rad/s, body frame
        "forward_velocity": float(sim.qvel[i, 0]),  # m/s along +x (an estimator's job on hardware)
        "contacts": env._state["contacts"][i].cpu().numpy(),  # [L] bool, what the prior reads
        "joint_pos": sim.joint_pos[i],  # [3L] rad, robot.joints order
        "target_velocity": float(td["info", "target_velocity"][i, 0]),  # m/s
    }


class BundleDriver:
    """A policy for pmfsm.evaluate.episodes.run_episodes: one Controller per robot."""

    def __init__(self, env, bundle: str | Path, control_hz: float | None = None):
        from pmfsm.deploy import Controller

        self.env = env
        self.controllers = [Controller.from_bundle(bundle, control_hz=control_hz)
                            for _ in range(env.num_envs)]
        self.last_targets: np.ndarray | None = None  # [N, 3L] rad

    def reset(self) -> None:
        for c in self.controllers:
            c.reset()

    def __call__(self, td):
        targets = np.stack([c.step(robot_sensors(self.env, td, i))
                            for i, c in enumerate(self.controllers)])
        actions = np.stack([c.last_action for c in self.controllers])
        self.last_targets = targets
        td["action"] = torch.from_numpy(actions)
        td["joint_targets"] = torch.from_numpy(targets)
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
                    json_path: str | Path | None = None) -> dict:
    """Score a bundle on a task; the controller runs at the task's control rate."""
    from pmfsm.deploy import load_bundle
    from pmfsm.provenance import provenance
    from pmfsm.evaluate.episodes import SCENARIO_SEED_BASE, run_episodes
    from pmfsm.evaluate.metrics import HEADLINE, summarize

    manifest = load_bundle(bundle).manifest
    scenario_seed = SCENARIO_SEED_BASE + seed
    env = build_env(manifest, task, episodes, scenario_seed)
    driver = BundleDriver(env, bundle, control_hz=env.task.control_hz)
    torch.manual_seed(scenario_seed)
    with torch.no_grad():
        score = run_episodes(env, driver, after_reset=driver.reset)
    per_episode = score.episodes()
    summary = summarize(per_episode, env.task.metric.kind, score.reflex_ids)
    src = manifest.get("source", {})
    values = [e[HEADLINE[env.task.metric.kind]] for e in per_episode]
    mean = summary["value"]
    result = {
        "bundle": str(bundle), "agent": manifest["agent"], "train_task": src.get("task"),
        "trained_frames": src.get("frames"), "train_seed": src.get("seed"),
        "checkpoint_sha256": src.get("sha256"), "control_hz": env.task.control_hz,
        "trained_control_hz": manifest["control"]["hz"], "task": env.task.name,
        "task_file": env.task.source, "num_episodes": episodes, "seed": seed,
        "scenario_seed": scenario_seed, "episodes": per_episode, "summary": summary,
        "metric": summary["metric"], "unit": summary["unit"], "mean": mean,
        "std": (sum((v - mean) ** 2 for v in values) / len(values)) ** 0.5,
        "falls": summary["falls"],
        "action_usage": score.action_usage.summary(), "provenance": provenance(),
    }
    if json_path:
        from pmfsm import atomic

        atomic.write_text(Path(json_path), json.dumps(result, indent=2))
    return result
