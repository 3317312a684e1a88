"""`pmfsm experiment report`: the experiment's tables, claims and ladders from its eval JSONs.

Per test and arm: the IQM over training seeds of each run's value (pooled over the test's
scenario seeds) with a 95 % bootstrap interval, success, falls, stalls and overshoots
apart, and the arm's own open-loop prior beside it. Per claim: P(X better than Y), the
one-sided exact permutation p, and for the confirmatory claims a Holm correction across
all of them (an unmeasured claim counts with p = 1, so measuring part of a file never
makes the others easier to pass). A riser ladder: success, D and falls per rung, the rung
where success first falls below 50 %, and UR/DR firings per episode. A push ladder: each
run's 50 % fall impulse. Writes report.md, report.json and one PNG per ladder.
"""
from __future__ import annotations

import json
from pathlib import Path

from pmfsm.experiment import runs as R
from pmfsm.experiment.evals import key, rung_name, rungs, stored_evals
from pmfsm.experiment.spec import METRICS, Experiment
from pmfsm.report.aggregate import DAMAGED_EVAL, pooled_summary_of, read_json
from pmfsm.report.stats import estimate, permutation_test, probability_of_improvement

ALPHA = 0.05  # family-wise, over the confirmatory claims (Holm)


def metric_of(record: dict, metric: str) -> float:
    if metric in ("distance", "E_v"):
        return record["value"]
    if metric == "success":
        return record["success_rate"]
    return record["falls"] / max(record.get("episodes") or 1, 1)  # falls: a fraction


def _provenance(data: list[dict]) -> set[tuple]:
    """(commit, scenario scheme) of each eval JSON: one claim's evals must share one."""
    return {((d.get("provenance") or {}).get("commit"), d.get("scenario_scheme", 1)) for d in data}


def _record(items: list[tuple[str, dict]]) -> dict:
    rec = pooled_summary_of(items)
    fired: dict[str, float] = {}
    for _, d in items:  # reflex firings per episode, averaged over the files
        per = (d.get("summary") or {}).get("reflex_firings_per_episode") or {}
        for k, v in per.items():
            fired[k] = fired.get(k, 0.0) + float(v) / len(items)
    return {**rec, "reflex_firings_per_episode": fired}


def collect(exp: Experiment, root: Path, runs: list[R.TrainRun]) -> dict:
    """From each run's evals.json, read once: records (test -> arm -> rung ('' for a plain
    test) -> {seed: record}), their provenance, each arm's training commits, and the push
    ladders (test -> arm -> per-run 50 % fall impulses, N s)."""
    out, prov, training_code, pushes = {}, {}, {}, {}
    for run in runs:
        folder = R.run_folder(root, run)
        rj = folder / "run.json"
        trainer = read_json(rj, DAMAGED_EVAL) if rj.is_file() else (R.stored_record(folder) or {}).get("trainer")
        if trainer:
            training_code.setdefault(run.arm, set()).add((trainer.get("provenance") or {}).get("commit"))
        evals = stored_evals(folder) if folder.is_dir() else {}
        for name, test in exp.tests.items():
            if Path(test.trained_on).stem != run.train_task:
                continue
            if test.ladder and test.ladder.kind == "push":
                for s in test.scenario_seeds:
                    if key(name, f"s{s}") in evals:
                        pushes.setdefault(name, {}).setdefault(run.arm, []).append(
                            {"seed": run.seed, **_half_impulses(evals[key(name, f"s{s}")])})
                continue
            for rung in rungs(test):
                keys = [key(name, rung, f"s{s}") for s in test.scenario_seeds]
                if all(k in evals for k in keys):
                    items = [(f"{folder / 'evals.json'}[{k}]", evals[k]) for k in keys]
                    out.setdefault(name, {}).setdefault(run.arm, {}).setdefault(rung, {})[run.seed] = _record(items)
                    prov.setdefault(name, {}).setdefault(run.arm, set()).update(
                        _provenance([d for _, d in items]))
    return {"records": out, "provenance": prov, "training_code": training_code,
            "pushes": pushes}


def _half_impulses(ladder_json: dict) -> dict:
    """A run's 50 % fall impulse per direction (`pmfsm robustness` JSON of one checkpoint),
    None past the largest push of the ladder in that direction: the logistic fit's
    crossing there is an extrapolation, not a measurement."""
    run = (ladder_json.get("runs") or [{}])[0]
    out = {}
    for way in ("horizontal", "vertical"):
        half = run.get("half_impulse", {}).get(way)
        top = max((c["impulse"] for c in run.get("cells", []) if c.get("direction") == way),
                  default=None)
        out[way] = None if half is None or top is None or half > top else half
    return out


def priors(exp: Experiment, root: Path) -> dict:
    """test -> arm -> rung -> the prior's pooled best point (None where not scored)."""
    out = {}
    for arm in exp.arms:
        folder = root / "priors" / arm
        for name, test in exp.tests.items():
            if test.ladder and test.ladder.kind == "push":
                continue
            for rung in rungs(test):
                path = folder / f"{key(name, rung)}.json"
                if path.is_file():
                    d = read_json(path, DAMAGED_EVAL)
                    b = d["best"]
                    out.setdefault(name, {}).setdefault(arm, {})[rung] = {
                        "value": b["value"], "success_rate": b["success_rate"],
                        "falls": b["falls"], "rho_raw": b["rho_raw"],
                        "episodes": len(b["episodes"]) if isinstance(b.get("episodes"), list) else None}
    return out


def holm(ps: list[float | None]) -> list[float]:
    """Holm-adjusted p-values (None counts as 1)."""
    m = len(ps)
    order = sorted(range(m), key=lambda i: 1.0 if ps[i] is None else ps[i])
    adjusted, running = [1.0] * m, 0.0
    for rank, i in enumerate(order):
        p = 1.0 if ps[i] is None else ps[i]
        running = max(running, min(1.0, (m - rank) * p))
        adjusted[i] = running
    return adjusted


def claim_values(exp: Experiment, records: dict, claim) -> tuple[list, list]:
    x, _, y = claim.sides
    test = exp.tests[claim.test]

    def per_seed(arm):
        by_rung = records.get(claim.test, {}).get(arm, {})
        if test.ladder:  # the mean over the rungs from rises_from up, seeds with all of them
            high = [rung_name(r) for r in test.ladder.rises if r >= claim.rises_from]
            seeds = set.intersection(*(set(by_rung.get(g, {})) for g in high))
            return [sum(metric_of(by_rung[g][s], claim.metric) for g in high) / len(high)
                    for s in sorted(seeds)]
        return [metric_of(r, claim.metric) for _, r in sorted(by_rung.get("", {}).items())]

    return per_seed(x), per_seed(y)


def judge(exp: Experiment, records: dict, provenance: dict) -> list[dict]:
    rows = []
    for claim in exp.claims:
        x, op, y = claim.sides
        xs, ys = claim_values(exp, records, claim)
        lower = op == "<"  # "X < Y": X better when lower
        row = {"id": claim.id, "says": claim.says, "test": claim.test, "metric": claim.metric,
               "kind": claim.kind, "n_x": len(xs), "n_y": len(ys), "x": xs, "y": ys}
        used = set().union(*(provenance.get(claim.test, {}).get(a, set()) for a in (x, y)))
        if len(used) > 1:  # two codes or scenario schemes scored the arms compared
            row["mixed_evals"] = sorted((c[:7] if c else 'unrecorded') + (f" scheme {k}" if k != 1 else "")
                                        for c, k in used)
            if claim.kind == "confirmatory":
                row["refused"] = "its evals come from more than one commit or scenario scheme"
        if "refused" not in row and len(xs) >= 2 and len(ys) >= 2:
            row.update({"x_estimate": estimate(xs), "y_estimate": estimate(ys),
                        **probability_of_improvement(xs, ys, lower)})
            row["perm_p_reverse"] = permutation_test(ys, xs, lower)["perm_p"]
        rows.append(row)
    confirm = [r for r in rows if r["kind"] == "confirmatory"]
    for r, adj in zip(confirm, holm([r.get("perm_p") for r in confirm])):
        r["holm_p"] = adj
    for r in rows:
        if r.get("refused"):
            r["verdict"] = "refused: " + r["refused"]
        elif "perm_p" not in r:
            r["verdict"] = f"not measured yet ({r['n_x']} vs {r['n_y']} seeds)"
        elif r["kind"] == "confirmatory":
            r["verdict"] = "holds" if r["holm_p"] < ALPHA else "not shown"
        else:
            r["verdict"] = "exploratory: no verdict"
        if r.get("mixed_evals") and not r.get("refused"):
            r["verdict"] += " (evaluated by " + ", ".join(r["mixed_evals"]) + ")"
    return rows


def _cell(recs: dict, metric_key: str) -> dict:
    values = [r["value"] for _, r in sorted(recs.items())]
    return {"n": len(values), "seeds": sorted(recs), "values": values,
            **(estimate(values) if len(values) >= 2 else {"iqm": values[0], "ci_low": None,
                                                          "ci_high": None}),
            "metric": metric_key,
            "success_rate": sum(r["success_rate"] for r in recs.values()) / len(recs),
            "falls": sum(r["falls"] for r in recs.values()) / len(recs),
            "stalls": sum(r["stalls"] or 0 for r in recs.values()) / len(recs),
            "overshoots": sum(r["overshoots"] or 0 for r in recs.values()) / len(recs),
            "episodes": next(iter(recs.values())).get("episodes"),
            "reflex_firings_per_episode": {
                k: sum(r["reflex_firings_per_episode"].get(k, 0.0) for r in recs.values()) / len(recs)
                for k in sorted({k for r in recs.values() for k in r["reflex_firings_per_episode"]})}}


def build(exp: Experiment, root: Path, runs: list[R.TrainRun]) -> dict:
    """The report's numbers, from the planned runs' folders under root."""
    data = collect(exp, root, runs)
    records, prior = data["records"], priors(exp, root)
    tests = {}
    for name, by_arm in records.items():
        for arm, by_rung in by_arm.items():
            for rung, recs in by_rung.items():
                tests.setdefault(name, {}).setdefault(arm, {})[rung] = _cell(
                    recs, next(iter(recs.values()))["metric"])
    codes = {arm: sorted(c for c in commits if c) for arm, commits in data["training_code"].items()}
    return {"experiment": exp.name, "source": exp.source, "code": exp.code, "tests": tests,
            "priors": prior, "claims": judge(exp, records, data["provenance"]),
            "training_code": codes,
            "eval_provenance": {t: {a: sorted(map(list, p), key=str) for a, p in by_arm.items()}
                                for t, by_arm in data["provenance"].items()},
            "pushes": data["pushes"]}
