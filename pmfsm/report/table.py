"""The paper's Table I over training seeds, from the checkpoints of a `pmfsm sweep`.

Runs are the sweep's folders `SWEEP/<train task>/<agent>/s<seed>/` (latest.pt, params.json,
progress.csv, eval/<test>.json). `pmfsm table` reads the eval JSONs (re-evaluating every
checkpoint with `--reevaluate`), runs the push-robustness ladder on the train-flat
checkpoints (`--robustness`), and writes `results/table1.md`, `results/table1.json`,
`results/curves.png` and `results/robustness.{json,png}`. Per cell: the IQM over seeds of
each run's headline value, with a 95 % bootstrap interval (`bootstrap_estimate`), mean falls
and success; pairwise probabilities of improvement between agents.
"""
from __future__ import annotations

import json
from pathlib import Path

from pmfsm.train.config import AGENTS  # light: pydantic only

TESTS = {"train-flat": ("vel", "per"), "train-stairs": ("str",)}
# Table I of the paper (E_v in m/s for VEL; D in m for PER and STR)
PAPER = {
    "pmtg": {"vel": 0.254, "per": 7.38, "str": 0.84},
    "pmtg-contact": {"vel": 0.115, "per": 9.20, "str": 1.25},
    "pmfsm": {"vel": 0.055, "per": 8.35, "str": 1.71},
    "pmfsm-reflex": {"vel": 0.064, "per": 10.25, "str": 5.34},
}
LABEL = {"pmtg": "PMTG", "pmtg-contact": "PMTG-contact", "pmfsm": "PM-FSM",
         "pmfsm-reflex": "PM-FSM-reflex"}


# the keys of an eval JSON's summary that the table reads
SUMMARY_KEYS = ("metric", "value", "falls", "success_rate", "distance_mean", "velocity_error_mean")
# hints for a damaged file
DAMAGED_RUN = "the run folder is damaged: move it aside, or rerun the sweep to redo that run"
DAMAGED_EVAL = "delete it (or run pmfsm table --reevaluate) to evaluate that checkpoint again"
DAMAGED_LADDER = "delete it, or run pmfsm table --robustness to measure the ladder again"


def read_json(path: Path, hint: str) -> dict:
    """A JSON object from `path`; a UserError naming the file if it is not one."""
    from pmfsm.errors import UserError
    from pmfsm.inputs import read_json as read_any

    try:
        data = read_any(path, hint=hint)
    except UserError as exc:
        raise UserError(f"{path}: not a readable JSON file ({exc.message})", hint=hint) from None
    if not isinstance(data, dict):
        raise UserError(f"{path}: not a JSON object", hint=hint)
    return data


def eval_summary(path: Path) -> dict:
    """The `summary` of an eval JSON, with the keys the table reads (else a UserError)."""
    from pmfsm.errors import UserError

    summary = read_json(path, DAMAGED_EVAL).get("summary")
    missing = [k for k in SUMMARY_KEYS if not isinstance(summary, dict) or k not in summary]
    if missing:
        raise UserError(f"{path}: an eval JSON without summary.{', summary.'.join(missing)}",
                        hint=DAMAGED_EVAL)
    return summary


def find_runs(sweep: Path) -> list[dict]:
    """Every trained run of the sweep folder: agent, train task, seed, folder."""
    runs = []
    for params in sorted(sweep.glob("*/*/s*/params.json")):
        folder = params.parent
        p = read_json(params, DAMAGED_RUN)
        if p.get("agent") not in AGENTS or p.get("train_task") not in TESTS:
            continue
        if not (folder / "latest.pt").is_file() or not (folder / "summary.json").is_file():
            continue  # still training (summary.json is written when a run ends)
        summary = read_json(folder / "summary.json", DAMAGED_RUN)
        if summary.get("frames", 0) < p.get("frames", 0):
            continue
        runs.append({"agent": p["agent"], "train_task": p["train_task"], "seed": p["seed"],
                     "frames": summary["frames"], "folder": folder})
    return runs


def eval_path(folder: Path, test: str, scenario_seed: int = 0) -> Path:
    """run/eval/<test>.json for scenario seed 0 (what the sweep writes), else
    run/eval/<test>.seed<S>.json."""
    name = f"{test}.json" if scenario_seed == 0 else f"{test}.seed{scenario_seed}.json"
    return folder / "eval" / name


def evaluate_runs(runs, episodes: int, reevaluate: bool, log=print, scenario_seeds=(0,)) -> None:
    """Make sure run/eval/<test>[.seed<S>].json exists for every test of every run and
    every scenario seed S."""
    from pmfsm.evaluate.episodes import evaluate

    for r in runs:
        for test in TESTS[r["train_task"]]:
            for seed in scenario_seeds:
                out = eval_path(r["folder"], test, seed)
                if out.is_file() and not reevaluate:
                    continue
                res = evaluate(r["folder"] / "latest.pt", test, episodes=episodes, seed=seed,
                               json_path=out)
                s = res["summary"]
                log(f"{r['agent']:>13} s{r['seed']} {test} scenario seed {seed}: {s['metric']} = "
                    f"{s['value']:.3f} falls {s['falls']}/{episodes} success {s['success_rate']:.0%}")


def _episodes(path: Path) -> int:
    eps = read_json(path, DAMAGED_EVAL).get("episodes")
    return len(eps) if isinstance(eps, list) else int(eps or 0)


def pooled_summary(paths: list[Path]) -> dict:
    """One run's summary over the eval JSONs of several scenario seeds: episode-weighted
    means; falls, stalls and episodes summed. Stalls (alive at the end, short of the
    target) are counted from older JSONs that lack them as episodes - falls - successes."""
    parts = [(eval_summary(p), _episodes(p)) for p in paths]
    known = all(n for _, n in parts)  # hand-made or very old files may not list episodes
    weights = [n if known else 1 for _, n in parts]
    total = sum(weights)
    wmean = lambda key: sum(s[key] * w for (s, _), w in zip(parts, weights)) / total  # noqa: E731
    if all("stalls" in s for s, _ in parts):
        stalls = sum(s["stalls"] for s, _ in parts)
    else:
        stalls = (sum(round(n * (1 - s["success_rate"])) - s["falls"] for s, n in parts)
                  if known else None)
    return {"metric": parts[0][0]["metric"], "value": wmean("value"),
            "falls": sum(s["falls"] for s, _ in parts), "stalls": stalls,
            "success_rate": wmean("success_rate"), "distance_mean": wmean("distance_mean"),
            "velocity_error_mean": wmean("velocity_error_mean"),
            "episodes": total if known else None,
            "scenario_files": len(parts)}


def cell_values(runs, scenario_seeds=(0,)) -> dict:
    """(test, agent) -> per-run summaries pooled over the scenario seeds, in seed order."""
    cells = {}
    for r in sorted(runs, key=lambda r: r["seed"]):
        for test in TESTS[r["train_task"]]:
            paths = [eval_path(r["folder"], test, s) for s in scenario_seeds]
            paths = [p for p in paths if p.is_file()]
            if paths:
                s = pooled_summary(paths)
                cells.setdefault((test, r["agent"]), []).append({**s, "seed": r["seed"]})
    return cells


def aggregate(cells: dict, robustness: dict | None) -> dict:
    """IQM + CI, falls and success per cell; probabilities of improvement."""
    from pmfsm.report.stats import estimate, probability_of_improvement

    table = {}
    for (test, agent), items in cells.items():
        values = [s["value"] for s in items]
        table[f"{test}/{agent}"] = {
            "test": test, "agent": agent, "metric": items[0]["metric"], "n": len(items),
            "seeds": [s["seed"] for s in items], "values": values, **estimate(values),
            "falls_per_run": [s["falls"] for s in items],
            "stalls_per_run": [s.get("stalls") for s in items],
            "episodes_per_run": [s.get("episodes") for s in items],
            "success_rate": sum(s["success_rate"] for s in items) / len(items),
            "distance_mean": sum(s["distance_mean"] for s in items) / len(items),
            "velocity_error_mean": sum(s["velocity_error_mean"] for s in items) / len(items),
        }
    pairs = []
    for test in ("vel", "per", "str"):
        for x in AGENTS:
            for y in AGENTS:
                cx, cy = table.get(f"{test}/{x}"), table.get(f"{test}/{y}")
                if x != y and cx and cy:
                    pairs.append({"test": test, "x": x, "y": y, **probability_of_improvement(
                        cx["values"], cy["values"], cx["metric"] == "E_v")})
    if robustness:
        for x in AGENTS:
            for y in AGENTS:
                rx, ry = robustness.get(x), robustness.get(y)
                if x != y and rx and ry:  # lower mean fall rate over the ladder is better
                    pairs.append({"test": "per-ladder", "x": x, "y": y,
                                  **probability_of_improvement(rx, ry, True)})
    return {"cells": table, "improvement": pairs}


def ladder_fall_rates(runs, reps: int, results: Path) -> dict:
    """agent -> per-run mean fall rate over the ladder (train-flat runs); writes
    results/robustness.json and .png."""
    from pmfsm import atomic
    from pmfsm.evaluate.robustness_report import measure, plot, print_report

    flat = [r for r in runs if r["train_task"] == "train-flat"]
    result = measure([r["folder"] / "latest.pt" for r in flat], [], reps, seed=0)
    result["command"] = f"pmfsm table --robustness --reps {reps}"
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
