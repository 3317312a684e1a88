"""The push-robustness ladder: fall rate against push impulse, per agent.

One batched env holds every rung of the ladder at once: each robot walks the `per` task's
velocity profile (v_max 0.6 m/s, flat ground) and gets exactly one push of a given force
(N) and duration (s), horizontal (a random azimuth) or vertical (up or down at random),
starting at PUSH_AT s; the episode ends PUSH_AT + 3 s + the longest duration later. A
rung's fall rate is the fraction of its robots that fall after the push starts (robots
that fell before it are left out of the rung). Per direction, a logistic fit
P(fall) = sigmoid(a + b·impulse) over every robot gives the impulse (N·s) at which the fall
rate crosses 50 %.

    pmfsm robustness CKPT... --json results/robustness.json --plot results/robustness.png
"""
from __future__ import annotations

import math

import torch

from pmfsm.errors import UserError

FORCES = (0.0, 15.0, 30.0, 45.0, 60.0, 90.0)  # N
DURATIONS = (0.1, 0.3, 1.0)  # s
DIRECTIONS = ("horizontal", "vertical")
PUSH_AT = 6.0  # s: during the profile's hold at full speed for most draws
AFTER = 3.0  # s watched after the longest push ends


def ladder(reps: int) -> list[dict]:
    """The rungs, each repeated `reps` times (one robot each), in a fixed order."""
    return [{"direction": d, "force": f, "duration": t, "impulse": f * t}
            for d in DIRECTIONS for f in FORCES for t in DURATIONS for _ in range(reps)]


def _push_env(agent: str, robots: int, seed: int, run, robot=None):
    """The `per` task with one push slot per robot and a short episode."""
    from pmfsm.envs.agents import agent_spec
    from pmfsm.envs.env import A1Env
    from pmfsm.envs.task import PushSpec, load_task

    task = load_task("per")
    pushes = PushSpec(count=(1, 1), f_xy_max=1.0, f_z_max=1.0)  # rewritten per robot below
    task = task.model_copy(update={"pushes": pushes,
                                   "episode_seconds": PUSH_AT + max(DURATIONS) + AFTER})
    return A1Env(task, agent_spec(agent), num_envs=robots, seed=seed, run=run, robot=robot)


def _set_pushes(env, rungs: list[dict], gen: torch.Generator) -> None:
    """Give robot i the push of rung i (overriding the scenario's random draw)."""
    n = len(rungs)
    force = torch.tensor([r["force"] for r in rungs])
    horizontal = torch.tensor([r["direction"] == "horizontal" for r in rungs])
    azimuth = torch.rand(n, generator=gen) * 2 * math.pi
    sign = torch.where(torch.rand(n, generator=gen) < 0.5, -1.0, 1.0)
    vec = torch.where(horizontal[:, None],
                      torch.stack((azimuth.cos(), azimuth.sin(), torch.zeros(n)), -1),
                      torch.stack((torch.zeros(n), torch.zeros(n), sign), -1))
    sc = env.scenario
    sc.push_start[:, 0] = PUSH_AT
    sc.push_end[:, 0] = PUSH_AT + torch.tensor([r["duration"] for r in rungs])
    sc.push_force[:, 0] = (force[:, None] * vec).to(sc.push_force)


def run_ladder(policy, agent: str, reps: int = 6, seed: int = 0, run=None, robot=None):
    """Per robot: (rung, fell_before_push, fell_after_push). run: the RunSpec whose prior
    runs (pmfsm.envs.run_spec; None: the agent's stock specs); robot: a RobotSpec or None
    (the task's)."""
    from pmfsm.evaluate.episodes import SCENARIO_SEED_BASE, run_episodes

    rungs = ladder(reps)
    env = _push_env(agent, len(rungs), SCENARIO_SEED_BASE + seed, run, robot)
    gen = torch.Generator().manual_seed(SCENARIO_SEED_BASE + seed)
    score = run_episodes(env, policy, after_reset=lambda: _set_pushes(env, rungs, gen))
    end_s = score.steps * env.task.control_dt  # s: when each episode stopped counting
    before = score.fell & (end_s <= PUSH_AT)
    return rungs, before, score.fell & ~before


def fit_half_impulse(impulse: torch.Tensor, fell: torch.Tensor) -> float | None:
    """Impulse (N·s) where a logistic fit of P(fall | impulse) crosses 0.5; None when the
    data have no falls or only falls, or when the fit crosses beyond the ladder's largest
    impulse (an extrapolation the ladder cannot vouch for: "beyond the ladder")."""
    y = fell.double()
    if y.sum() == 0 or y.sum() == len(y):
        return None
    x = impulse.double() / max(float(impulse.max()), 1e-9)  # scaled for the Newton steps
    w = torch.zeros(2, dtype=torch.float64)
    X = torch.stack((torch.ones_like(x), x), 1)
    for _ in range(50):  # Newton–Raphson on the log-likelihood, a small ridge for safety
        p = torch.sigmoid(X @ w)
        grad = X.T @ (y - p) - 1e-6 * w
        hess = (X.T * (p * (1 - p))) @ X + 1e-6 * torch.eye(2, dtype=torch.float64)
        w = w + torch.linalg.solve(hess, grad)
    if w[1] <= 0:
        return None
    half = float(-w[0] / w[1] * impulse.max())
    return None if half > float(impulse.max()) else half


def summarize_ladder(rungs, before, after) -> dict:
    """Fall rate per rung and direction, the 50 % impulse per direction."""
    out = {"cells": [], "half_impulse": {}, "fell_before_push": int(before.sum())}
    keys = sorted({(r["direction"], r["force"], r["duration"]) for r in rungs})
    for d, f, t in keys:
        idx = [i for i, r in enumerate(rungs) if (r["direction"], r["force"], r["duration"]) ==
               (d, f, t) and not bool(before[i])]
        falls = int(after[idx].sum()) if idx else 0
        out["cells"].append({"direction": d, "force": f, "duration": t, "impulse": f * t,
                             "n": len(idx), "falls": falls,
                             "fall_rate": falls / len(idx) if idx else None})
    for d in DIRECTIONS:
        idx = [i for i, r in enumerate(rungs) if r["direction"] == d and not bool(before[i])]
        if not idx:
            raise UserError("every robot fell before the push: no robustness to measure")
        impulse = torch.tensor([rungs[i]["impulse"] for i in idx])
        out["half_impulse"][d] = fit_half_impulse(impulse, after[idx])
    return out
