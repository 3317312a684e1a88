"""The paper's Table I over training seeds, from the checkpoints of a `pmfsm sweep`.

Runs are the sweep's folders `SWEEP/<train task>/<agent>/s<seed>/` (latest.pt, params.json,
progress.csv, eval/<test>.json). `pmfsm table` reads the eval JSONs (evaluating the
missing ones with `--evaluate-missing`, every checkpoint again with `--reevaluate`; else a
missing one is an error), runs the push-robustness ladder on the train-flat checkpoints
(`--robustness`), and writes `results/table1.md`, `results/table1.json`,
`results/curves.png` and `results/robustness.{json,png}`. Per cell: the IQM over seeds of
each run's headline value, with a 95 % bootstrap interval (`bootstrap_estimate`), mean falls
and success; pairwise probabilities of improvement between agents (the one aggregator,
pmfsm/report/aggregate.py; rendered by pmfsm/report/render.py).
"""
from __future__ import annotations

import json
from pathlib import Path

from pmfsm.report import arms
from pmfsm.report.aggregate import (DAMAGED_RUN, ESTIMATE, LOWER_IS_BETTER, cells, improvement,
                                    pooled_summary, read_json)
from pmfsm.train.config import AGENTS  # light: pydantic only

TESTS = {"train-flat": ("vel", "per"), "train-stairs": ("str",)}
# Table I of the paper (E_v in m/s for VEL; D in m for PER and STR)
PAPER = {
    "pmtg": {"vel": 0.254, "per": 7.38, "str": 0.84},
    "pmtg-contact": {"vel": 0.115, "per": 9.20, "str": 1.25},
    "pmfsm": {"vel": 0.055, "per": 8.35, "str": 1.71},
    "pmfsm-reflex": {"vel": 0.064, "per": 10.25, "str": 5.34},
}


def tests_with(extra: list[str]) -> dict:
    """Table I's training tasks and their tests (TESTS), with 'TASK=TEST[,TEST]' entries
    added: how a script reads the runs of a training task variant (a UsageError if one is
    not of that form)."""
    from pmfsm.errors import UsageError

    out = dict(TESTS)
    for text in extra:
        task, sep, tests = text.partition("=")
        tests = tuple(t for t in tests.split(",") if t)
        if not (sep and task and tests):
            raise UsageError(f"--tests {text!r}: give TRAIN_TASK=TEST[,TEST]",
                             hint="e.g. --tests train-stairs-sharp=str")
        out[task] = tests
    return out


def find_runs(sweep: Path, tests: dict | None = None) -> list[dict]:
    """Every trained run of the sweep folder: agent, its arm (pmfsm.report.arms: the agent
    with the gait and reflex files it trained with), train task, seed, folder, and the test
    tasks it is scored on. `tests` (train task -> test tasks; default TESTS, Table I's two
    training tasks) names the training tasks read: a run of any other is left out."""
    from pmfsm.errors import UserError

    tests = TESTS if tests is None else tests
    runs = []
    for params in sorted(sweep.glob("*/*/s*/params.json")):
        folder = params.parent
        p = read_json(params, DAMAGED_RUN)
        if p.get("agent") not in AGENTS or not isinstance(p.get("train_task"), str) \
                or p["train_task"] not in tests:
            continue
        if not (folder / "latest.pt").is_file() or not (folder / "summary.json").is_file():
            continue  # still training (summary.json is written when a run ends)
        summary = read_json(folder / "summary.json", DAMAGED_RUN)
        frames, wanted = summary.get("frames"), p.get("frames", 0)
        if not all(_whole(v) for v in (p.get("seed"), frames, wanted)):
            raise UserError(f"{folder}: its seed and frames (params.json, summary.json) are "
                            f"not whole numbers ({p.get('seed')!r}, {frames!r}, {wanted!r})",
                            hint=DAMAGED_RUN)
        if frames < wanted:
            continue
        try:
            arm, specs = arms.of_params(p), arms.recorded_specs(p)
        except ValueError as exc:
            raise UserError(f"{params}: {exc}", hint=DAMAGED_RUN) from None
        runs.append({"agent": p["agent"], "arm": arm, "train_task": p["train_task"],
                     "tests": tuple(tests[p["train_task"]]), "seed": p["seed"],
                     "frames": frames, "folder": folder, "specs": specs})
    return runs


def _whole(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def find_runs_in(sweeps: list[Path], tests: dict | None = None) -> list[dict]:
    """The finished runs of every sweep folder; a run (train task, arm, seed) found twice is
    an error, not a cell counted twice; so are two different spec files of one name in one
    arm (their sha256 differ): an arm is named by its files' names (pmfsm.report.arms)."""
    from pmfsm.errors import UsageError

    runs, where, files = [], {}, {}
    for sweep in sweeps:
        for r in find_runs(sweep, tests):
            key = (r["train_task"], r["arm"], r["seed"])
            if key in where:
                raise UsageError(f"run {'/'.join(map(str, key[:2]))}/s{key[2]} is in both "
                                 f"{where[key]} and {r['folder']}", hint="give each run one folder")
            where[key] = r["folder"]
            gait, reflexes = r.pop("specs")
            for entry in ([gait] if gait else []) + reflexes:
                name, sha = Path(entry["path"]).stem, entry.get("sha256")
                seen = files.setdefault(name, (sha, r["folder"]))
                if sha is not None and seen[0] is not None and seen[0] != sha:
                    raise UsageError(f"{seen[1]} and {r['folder']} ran two different spec files "
                                     f"named {name} (sha256 {str(seen[0])[:12]}..., "
                                     f"{str(sha)[:12]}...)", hint="give the files different "
                                     "names: an arm is named by its files' names")
            runs.append(r)
    if not runs:
        raise UsageError(f"no finished runs in {', '.join(map(str, sweeps))}")
    return runs


def eval_path(folder: Path, test: str, scenario_seed: int = 0) -> Path:
    """run/eval/<test>.json for scenario seed 0 (what the sweep writes), else
    run/eval/<test>.seed<S>.json."""
    name = f"{test}.json" if scenario_seed == 0 else f"{test}.seed{scenario_seed}.json"
    return folder / "eval" / name


def missing_evals(runs, scenario_seeds=(0,)) -> list[Path]:
    """The eval JSONs of the runs' tests and scenario seeds that are not there yet."""
    paths = [eval_path(r["folder"], test, seed) for r in runs for test in r["tests"]
             for seed in scenario_seeds]
    return [p for p in paths if not p.is_file()]


def evaluate_runs(runs, episodes: int, reevaluate: bool, log=print, scenario_seeds=(0,),
                  progress: bool = False) -> None:
    """Write run/eval/<test>[.seed<S>].json with this checkout's code, for every test of
    every run and scenario seed S: all of them (`reevaluate`), else the missing ones only.
    progress: each evaluation's bar on stderr (a terminal only)."""
    from pmfsm.evaluate.episodes import evaluate

    for r in runs:
        for test in r["tests"]:
            for seed in scenario_seeds:
                out = eval_path(r["folder"], test, seed)
                if out.is_file() and not reevaluate:
                    continue
                res = evaluate(r["folder"] / "latest.pt", test, episodes=episodes, seed=seed,
                               json_path=out, progress=progress)
                s = res["summary"]
                log(f"{r['agent']:>13} s{r['seed']} {test} scenario seed {seed}: {s['metric']} = "
                    f"{s['value']:.3f} falls {s['falls']}/{episodes} success {s['success_rate']:.0%}")


def run_summaries(runs, scenario_seeds=(0,)) -> list[dict]:
    """One record per run and test (pmfsm.report.aggregate): the run's summary pooled over
    the scenario seeds' eval JSONs, in seed order; a test with no eval JSON is left out.
    A record's "agent" is the run's arm: the cells and claims are per arm."""
    records = []
    for r in sorted(runs, key=lambda r: r["seed"]):
        for test in r["tests"]:
            paths = [eval_path(r["folder"], test, s) for s in scenario_seeds]
            paths = [p for p in paths if p.is_file()]
            if paths:
                records.append({**pooled_summary(paths), "test": test, "agent": r["arm"],
                                "seed": r["seed"]})
    return records


# Table I's cell, in table1.json's order (pmfsm.report.aggregate.COLUMNS)
CELL = ("test", "agent", "metric", "n", "seeds", "values", ESTIMATE, "falls_per_run",
        "stalls_per_run", "overshoots_per_run", "episodes_per_run", "success_rate", "distance_mean",
        "velocity_error_mean")


def aggregate(records: list[dict], robustness: dict | None) -> dict:
    """IQM + CI, falls and success per cell (keyed `test/arm`, the arm of a stock run being
    its agent); probabilities of improvement per test, in Table I's order (test, then arm
    X, then Y: pmfsm.report.arms.ordered), and over the push ladder's per-run fall rates
    (`robustness`: agent -> rates) when given."""
    from pmfsm.report.stats import probability_of_improvement

    table = cells(records, ("test", "agent"), CELL)
    order = {(t, a): (i, j) for i, t in enumerate(("vel", "per", "str"))
             for j, a in enumerate(arms.ordered(c["agent"] for c in table))}
    ranked = sorted((c for c in table if (c["test"], c["agent"]) in order),
                    key=lambda c: order[c["test"], c["agent"]])
    pairs = improvement(ranked, ("test",), ("test",))
    if robustness:
        for x in AGENTS:
            for y in AGENTS:
                rx, ry = robustness.get(x), robustness.get(y)
                if x != y and rx and ry:  # lower mean fall rate over the ladder is better
                    lower = LOWER_IS_BETTER["fall_rate"]
                    pairs.append({"test": "per-ladder", "x": x, "y": y,
                                  **probability_of_improvement(rx, ry, lower)})
    return {"cells": {f"{c['test']}/{c['agent']}": c for c in table}, "improvement": pairs}


def ladder_fall_rates(runs, reps: int, results: Path) -> dict:
    """agent -> per-run mean fall rate over the ladder (train-flat runs); writes
    results/robustness.json and .png."""
    from pmfsm import atomic
    from pmfsm.evaluate.robustness_report import measure, plot, print_report

    flat = [r for r in runs if r["train_task"] == "train-flat"]
    result = measure([r["folder"] / "latest.pt" for r in flat], [], reps, seed=0)
    result["command"] = f"pmfsm table --robustness --ladder-episodes {reps}"
    print_report(result)
    atomic.write_text(results / "robustness.json", json.dumps(result, indent=2) + "\n")
    plot(result, results / "robustness.png")
    return rates_from(result)


def rates_from(result: dict) -> dict:
    """agent -> per-run mean fall rate over every rung of the ladder."""
    out = {}
    for run in result["runs"]:
        cells = [c for c in run["cells"] if c["n"]]
        out.setdefault(run["agent"], []).append(
            sum(c["falls"] for c in cells) / max(sum(c["n"] for c in cells), 1))
    return out
