"""The sweep's aggregate: per cell (agent x training task x overrides x test task), over
the seeds, the IQM of the runs' headline values with a 95 % percentile-bootstrap interval
(`torchrl.collectors.bootstrap_estimate`), the mean falls and success rate; and for every
two agents of a training task and test the probability of improvement P(X better than Y).

Written to OUT/aggregate.json and OUT/aggregate.md (rendered by pmfsm/sweep/render.py, and
by `pmfsm table --sweep OUT --aggregate`) after every finished run, atomically.
"""
from __future__ import annotations

import json
import math
from datetime import datetime, timezone
from pathlib import Path

from pmfsm.inputs import json_object
from pmfsm.sweep.runs import eval_json, write_atomic

CONFIDENCE = 0.95
RESAMPLES = 2000
SEED = 0  # the bootstrap's generator: the same runs give the same intervals
LOWER_IS_BETTER = {"E_v": True, "D": False}


def headline(result: dict) -> dict:
    """The numbers of one eval JSON the aggregate uses: `summary` (the eval contract), or
    the older top-level `metric` / `mean` / `falls`."""
    s = result.get("summary") or {}
    eps = result.get("episodes")
    n = len(eps) if isinstance(eps, list) else eps
    return {"metric": s.get("metric", result.get("metric")),
            "value": float(s["value"] if "value" in s else result["mean"]),
            "falls": s.get("falls", result.get("falls")),
            "success_rate": s.get("success_rate"), "episodes": n}


def run_results(p) -> dict[str, dict] | None:
    """test -> headline of a finished run (None while any eval JSON is missing)."""
    out = {}
    for test in p.tests:
        result = json_object(eval_json(p.folder, test))
        try:  # a damaged file (wrong shapes too) counts as not evaluated yet
            out[test] = headline(result)
            if not math.isfinite(out[test]["value"]):
                return None
        except (TypeError, ValueError, KeyError, AttributeError):
            return None
    return out


def estimate(values: list[float]) -> dict:
    """IQM over seeds with its bootstrap interval."""
    import torch
    from torchrl.collectors import bootstrap_estimate

    gen = torch.Generator().manual_seed(SEED)
    r = bootstrap_estimate(torch.tensor(values, dtype=torch.float64), statistic="iqm",
                           confidence=CONFIDENCE, num_resamples=RESAMPLES, generator=gen)
    return {"iqm": float(r["estimate"]), "ci_low": float(r["ci_low"]), "ci_high": float(r["ci_high"])}


def probability_of_improvement(x: list[float], y: list[float], lower_is_better: bool) -> dict:
    """P(X better than Y) for two agents' per-seed values (Mann-Whitney: the fraction of
    all (x_i, y_j) pairs where x_i is better, ties half). Its interval is
    `bootstrap_estimate` of the mean over X's seeds of each seed's win fraction against
    every y_j: it resamples X's seeds only (Y's are held fixed), so it is narrower than an
    interval that resamples both."""
    import torch
    from torchrl.collectors import bootstrap_estimate

    a = torch.tensor(x, dtype=torch.float64)[:, None]
    b = torch.tensor(y, dtype=torch.float64)[None, :]
    wins = (a < b) if lower_is_better else (a > b)
    score = wins.double() + 0.5 * (a == b).double()  # [n_x, n_y]
    gen = torch.Generator().manual_seed(SEED)
    r = bootstrap_estimate(score.mean(1), statistic="mean", confidence=CONFIDENCE,
                           num_resamples=RESAMPLES, generator=gen)
    return {"p": float(score.mean()), "ci_low": float(r["ci_low"]), "ci_high": float(r["ci_high"]),
            "n_x": len(x), "n_y": len(y), **permutation_test(x, y, lower_is_better)}


EXACT_LIMIT = 200_000  # relabelings enumerated exactly (10 vs 10 seeds: 184 756)
MONTE_CARLO = 20_000  # random relabelings beyond that (a fixed generator)


def _u(values, in_x, lower_is_better: bool) -> float:
    """Mann-Whitney U of the group `in_x`: pairs (x, y) where x is better, ties half."""
    xs = [v for v, m in zip(values, in_x) if m]
    ys = [v for v, m in zip(values, in_x) if not m]
    sign = -1.0 if lower_is_better else 1.0
    return sum(1.0 if sign * (a - b) > 0 else 0.5 if a == b else 0.0 for a in xs for b in ys)


def permutation_test(x: list[float], y: list[float], lower_is_better: bool) -> dict:
    """One-sided exact permutation p of "X is better than Y" (Mann-Whitney U as the
    statistic): the fraction of all ways to relabel the n_x + n_y runs into groups of
    n_x and n_y whose U is at least the observed one. With 5 vs 5 seeds the smallest
    possible p is 1/252 = 0.004; 3 vs 3 cannot go below 0.05."""
    import itertools
    import math
    import random

    values, n = list(x) + list(y), len(x) + len(y)
    if not x or not y:
        return {"perm_p": None, "perm_exact": None}
    observed = _u(values, [True] * len(x) + [False] * len(y), lower_is_better)
    total = math.comb(n, len(x))
    if total <= EXACT_LIMIT:
        splits = (set(c) for c in itertools.combinations(range(n), len(x)))
        exact, count = True, total
    else:
        rng = random.Random(SEED)
        splits = (set(rng.sample(range(n), len(x))) for _ in range(MONTE_CARLO))
        exact, count = False, MONTE_CARLO
    hits = sum(_u(values, [i in c for i in range(n)], lower_is_better) >= observed - 1e-12
               for c in splits)
    return {"perm_p": hits / count, "perm_exact": exact}


def _mean(values):
    values = [v for v in values if v is not None]
    return sum(values) / len(values) if values else None


def build(planned: list, spec) -> dict:
    runs, groups = [], {}
    for p in planned:
        results = run_results(p) if p.todo != "refused" else None
        r = p.run
        runs.append({"name": r.name, "agent": r.agent, "train_task": r.train_task,
                     "variant": r.variant, "overrides": r.overrides, "seed": r.seed,
                     "folder": str(p.folder), "finished": results is not None,
                     "tests": results or {}})
        for test, h in (results or {}).items():
            groups.setdefault((r.train_task, r.variant, r.agent, test), []).append((r, h))
    cells = []
    for (task, variant, agent, test), items in groups.items():
        values = [h["value"] for _, h in items]
        metric = items[0][1]["metric"]
        cells.append({
            "train_task": task, "variant": variant, "overrides": items[0][0].overrides,
            "agent": agent, "test": test, "metric": metric,
            "lower_is_better": LOWER_IS_BETTER.get(metric, False), "n": len(values),
            "seeds": [r.seed for r, _ in items], "values": values, **estimate(values),
            "mean_falls": _mean([h["falls"] for _, h in items]),
            "episodes": items[0][1]["episodes"],
            "success_rate": _mean([h["success_rate"] for _, h in items]),
        })
    return {"written": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "confidence": CONFIDENCE, "num_resamples": RESAMPLES,
            "sweep": spec.model_dump(mode="json", by_alias=True),
            "runs": runs, "cells": cells, "improvement": _improvement(cells)}


def _improvement(cells: list[dict]) -> list[dict]:
    out = []
    for x in cells:
        for y in cells:
            same = all(x[k] == y[k] for k in ("train_task", "variant", "test"))
            if same and x["agent"] != y["agent"]:
                out.append({"train_task": x["train_task"], "variant": x["variant"],
                            "test": x["test"], "metric": x["metric"], "x": x["agent"],
                            "y": y["agent"], **probability_of_improvement(
                                x["values"], y["values"], x["lower_is_better"])})
    return out


def write(out: Path, planned: list, spec) -> dict:
    from pmfsm.sweep.render import render_markdown

    agg = build(planned, spec)
    write_atomic(out / "aggregate.json", json.dumps(agg, indent=2))
    write_atomic(out / "aggregate.md", render_markdown(agg))
    return agg
