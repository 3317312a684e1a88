"""The sweep's aggregate, after every finished run: per cell (agent x training task x
overrides x test task) over the seeds, the IQM of the runs' headline values with a 95 %
percentile-bootstrap interval, the mean falls and success rate; and for every two agents
of a training task and test the probability of improvement P(X better than Y).

The aggregate covers every finished run in OUT, not only the ones this sweep planned: a
sweep that adds seeds or agents to a folder an earlier sweep wrote aggregates them all,
provided each earlier run has this sweep's parameters (same config, frames, episodes; a
run trained otherwise is left out and counted as such, as `plan` would refuse it).

This module only collects the runs' results (their eval JSONs, read leniently: a damaged
or missing file is a run not evaluated yet); the cells are pmfsm.report.aggregate's, the
markdown pmfsm.report.render's. Written to OUT/aggregate.json and OUT/aggregate.md
(printed again by `pmfsm table --sweep OUT --aggregate`), atomically.
"""
from __future__ import annotations

import json
import math
from datetime import datetime, timezone
from pathlib import Path

from pmfsm.atomic import write_text
from pmfsm.inputs import json_object
from pmfsm.report.aggregate import ESTIMATE, cells, headline, improvement
from pmfsm.report.stats import CONFIDENCE, RESAMPLES
from pmfsm.errors import UserError
from pmfsm.sweep.runs import PARAMS, eval_json, plan, tests_for
from pmfsm.sweep.spec import Run

# a cell of aggregate.json, in its order (pmfsm.report.aggregate.COLUMNS)
CELL = ("train_task", "variant", "overrides", "agent", "test", "metric", "lower_is_better",
        "n", "seeds", "values", ESTIMATE, "mean_falls", "episodes", "success_rate")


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


def earlier_runs(out: Path, planned: list, spec) -> tuple[list, int]:
    """The finished runs in OUT that `planned` does not hold (an earlier sweep's), planned
    again against this spec, and how many other run folders were left out (trained with
    other parameters, unfinished, or with an unreadable params.json)."""
    mine = {p.folder.resolve() for p in planned}
    found, left_out = [], 0
    for params_path in sorted(Path(out).glob(f"*/*/s*/{PARAMS}")):
        folder = params_path.parent
        if folder.resolve() in mine:
            continue
        params = json_object(params_path) or {}
        agent, task, seed = params.get("agent"), params.get("task"), params.get("seed")
        overrides = params.get("overrides", {})
        if not (isinstance(agent, str) and isinstance(task, str) and type(seed) is int
                and isinstance(overrides, dict)):  # not a params.json a sweep wrote
            left_out += 1
            continue
        try:  # planned as this sweep plans its own runs, with its tests
            run = Run(agent, task, seed, overrides)
            p = plan(Path(out), spec, run, tests_for(spec, run.train_task))
        except (UserError, ValueError, TypeError, OSError):
            left_out += 1
            continue
        if p.folder == folder and p.todo == "done":  # not a name pointing elsewhere
            found.append(p)
        else:
            left_out += 1
    return found, left_out


def build(planned: list, spec, out: Path | None = None) -> dict:
    earlier, left_out = earlier_runs(out, planned, spec) if out is not None else ([], 0)
    runs, records = [], []
    for p, is_planned in [*((p, True) for p in planned), *((p, False) for p in earlier)]:
        results = run_results(p) if p.todo != "refused" else None
        r = p.run
        runs.append({"name": r.name, "agent": r.agent, "train_task": r.train_task,
                     "variant": r.variant, "overrides": r.overrides, "seed": r.seed,
                     "folder": str(p.folder), "finished": results is not None,
                     "planned": is_planned,
                     "tests": results or {}})
        for test, h in (results or {}).items():
            records.append({**h, "train_task": r.train_task, "variant": r.variant,
                            "overrides": r.overrides, "agent": r.agent, "test": test,
                            "seed": r.seed})
    table = cells(records, ("train_task", "variant", "agent", "test"), CELL)
    return {"written": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "confidence": CONFIDENCE, "num_resamples": RESAMPLES,
            "sweep": spec.model_dump(mode="json", by_alias=True),
            "runs": runs, "earlier_left_out": left_out, "cells": table,
            "improvement": improvement(table, ("train_task", "variant", "test"),
                                       ("train_task", "variant", "test", "metric"))}


def write(out: Path, planned: list, spec) -> dict:
    from pmfsm.report.render import render_markdown

    agg = build(planned, spec, out)
    write_text(out / "aggregate.json", json.dumps(agg, indent=2))
    write_text(out / "aggregate.md", render_markdown(agg))
    return agg
