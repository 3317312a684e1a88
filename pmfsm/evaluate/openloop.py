"""Open-loop priors: an agent's prior driven by a constant raw rho and no feedback, with
no policy at all, scored like a trained agent (pmfsm.evaluate.episodes's episodes and
metrics). `search` grids the rho box [-1, 1]^3 (f, A, h in raw action units) and reports
its best point: the baseline every trained agent is compared with ("training that does
not beat its own prior says so").

Each grid point runs in its own env seeded with the same scenario seed, so every point
sees the same E scenarios: episode k's scenario is drawn from (that seed, k) alone
(scenario scheme 2, as `pmfsm eval`'s), recorded as `scenario_scheme` in the result.
"""
from __future__ import annotations

import itertools
import time

import torch

from pmfsm.envs.keyed_draws import SCENARIO_SCHEME
from pmfsm.evaluate.episodes import SCENARIO_SEED_BASE, run_episodes
from pmfsm.evaluate.metrics import summarize

MAX_LEVELS = 9  # 9^3 = 729 points: more is a typo, not a search


def grid(levels: int) -> list[tuple[float, float, float]]:
    """levels^3 raw rho points, evenly spaced in [-1, 1] per variable (levels >= 2)."""
    if not 2 <= levels <= MAX_LEVELS:
        raise ValueError(f"levels must be 2..{MAX_LEVELS}, got {levels}")
    axis = [round(-1.0 + 2.0 * i / (levels - 1), 6) for i in range(levels)]
    return list(itertools.product(axis, axis, axis))


class ConstantRho:
    """A 'policy' writing action = (rho_raw, 0, ..., 0) for every robot."""

    def __init__(self, rho_raw, action_dim: int):
        self.action = torch.zeros(action_dim)
        self.action[:3] = torch.tensor(rho_raw, dtype=torch.float32)

    def __call__(self, td):
        td["action"] = self.action.expand(td.batch_size[0], -1).clone()
        return td


def better(a: dict, b: dict, kind: str) -> bool:
    """Is summary a better than b? The headline first (D up, E_v down), then fewer falls."""
    if kind == "velocity_error":
        return (a["value"], a["falls"]) < (b["value"], b["falls"])
    return (-a["value"], a["falls"]) < (-b["value"], b["falls"])


def score_point(make_env, task, agent, rho_raw, episodes, seeds, gait=None, reflexes=None,
                bar=None):
    """One constant rho on `episodes` scenarios of each scenario seed: summary over all.
    bar: a progress bar advanced once per scenario seed (or None)."""
    per_episode, kind, ids, applied = [], None, (), None
    for seed in seeds:
        env = make_env(task, agent, num_envs=episodes, seed=SCENARIO_SEED_BASE + seed,
                       gait=gait, reflexes=reflexes)
        kind, ids = env.task.metric.kind, env.reflex_ids
        with torch.no_grad():
            score = run_episodes(env, ConstantRho(rho_raw, env.action_spec.shape[-1]),
                                 scenario_scheme=SCENARIO_SCHEME)
        per_episode += score.episodes()
        if bar is not None:
            bar.update(1)
        applied = score.action_usage.summary().get("rho_applied")
    summary = summarize(per_episode, kind, ids)
    summary.update(rho_raw=list(rho_raw), rho_applied=applied, kind=kind,
                   episodes=len(per_episode))
    return summary


def search(task, agent, levels=3, episodes=16, seeds=(0,), gait=None, reflexes=None,
           make_env=None, log=None, bar=None) -> dict:
    """Every grid point's summary, the best point and the nominal point (rho 0)."""
    if make_env is None:
        from pmfsm.envs import make_env
    points = grid(levels)
    if (0.0, 0.0, 0.0) not in points:
        points.append((0.0, 0.0, 0.0))  # even levels miss the nominal point
    results, best, t0 = [], None, time.time()
    for i, rho in enumerate(points):
        s = score_point(make_env, task, agent, rho, episodes, seeds, gait, reflexes, bar)
        results.append(s)
        if best is None or better(s, best, s["kind"]):
            best = s
        if log is not None:
            log(f"[{i + 1:3d}/{len(points)}] rho {_fmt(rho)}  {_line(s)}  ({time.time() - t0:.0f} s)")
    nominal = next(s for s in results if s["rho_raw"] == [0.0, 0.0, 0.0])
    return {"task": task, "agent": agent, "levels": levels, "episodes_per_seed": episodes,
            "scenario_seeds": [SCENARIO_SEED_BASE + s for s in seeds],
            "scenario_scheme": SCENARIO_SCHEME, "gait": gait,
            "reflexes": reflexes, "points": results, "best": best, "nominal": nominal,
            "seconds": round(time.time() - t0, 1)}


def _fmt(rho) -> str:
    return "(" + ", ".join(f"{v:+.2f}" for v in rho) + ")"


def _line(s: dict) -> str:
    applied = s.get("rho_applied") or {}
    phys = " ".join(f"{k.split('_')[0]}={v:.3g}" for k, v in applied.items())
    return (f"{s['metric']} {s['value']:6.3f} {s['unit']:3s}  falls {s['falls']}/{s['episodes']}  "
            f"stalls {s['stalls']}  success {s['success_rate']:.2f}  [{phys}]")
