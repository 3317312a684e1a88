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
from pmfsm.atomic import write_text
from pmfsm.sweep.runs import eval_json
from pmfsm.report.stats import (CONFIDENCE, RESAMPLES, SEED, estimate,  # noqa: F401  (re-exported)
                               permutation_test, probability_of_improvement)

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
    write_text(out / "aggregate.json", json.dumps(agg, indent=2))
    write_text(out / "aggregate.md", render_markdown(agg))
    return agg
