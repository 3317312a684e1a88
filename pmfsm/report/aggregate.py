"""The one aggregator over training seeds, for Table I (`pmfsm table`, pmfsm/report/table.py)
and a sweep's aggregate (`pmfsm sweep`, OUT/aggregate.json, pmfsm/sweep/aggregate.py).

Its input is one record per run and test: the identity of the run (agent, train_task, test,
a sweep's variant and overrides), its seed and the numbers of its eval JSON(s) (`metric`,
`value`, `falls`, ...; read here, by `pooled_summary` or `headline`). `cells` groups the
records into cells over seeds and gives each the IQM of its runs' headline values with a
95 % percentile-bootstrap interval (pmfsm/report/stats.py) and the columns its caller
names; `improvement` gives every two agents of a group P(X better than Y). Table I and the
sweep keep their own file formats by naming their own columns, in order.

Every record carries its eval JSONs' `scenario_scheme` (how episode k's scenario was drawn:
1, the files without the field, one stream for all robots; 2, keyed by (scenario seed, k),
pmfsm.envs.keyed_draws). Two schemes score different scenarios, so `cells` refuses a table
that mixes them, and `pooled_summary_of` a run whose files do.
"""
from __future__ import annotations

from pathlib import Path

from pmfsm.report.stats import estimate, probability_of_improvement

# per metric: E_v (VEL), D (PER, STR), fall_rate (the push ladder's mean per run)
LOWER_IS_BETTER = {"E_v": True, "D": False, "fall_rate": True}

# the keys of an eval JSON's summary that Table I reads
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


def eval_summary(path: Path, data: dict | None = None) -> dict:
    """The `summary` of an eval JSON, with the keys Table I reads (else a UserError).
    data: the file's object, when the caller has read it already (else it is read)."""
    from pmfsm.errors import UserError

    summary = (read_json(path, DAMAGED_EVAL) if data is None else data).get("summary")
    missing = [k for k in SUMMARY_KEYS if not isinstance(summary, dict) or k not in summary]
    if missing:
        raise UserError(f"{path}: an eval JSON without summary.{', summary.'.join(missing)}",
                        hint=DAMAGED_EVAL)
    bad = [k for k in SUMMARY_KEYS[1:] if not finite_number(summary[k])]
    if bad:  # a NaN would make the table's cell "nan" and table1.json invalid JSON
        raise UserError(f"{path}: " + ", ".join(f"summary.{k} = {summary[k]!r}" for k in bad)
                        + " (expected a finite number)", hint=DAMAGED_EVAL)
    return summary


def scenario_scheme(path, data: dict) -> int:
    """The scenario drawing scheme of an eval JSON: its `scenario_scheme`, 1 if absent."""
    from pmfsm.errors import UserError

    scheme = data.get("scenario_scheme", 1)
    if scheme not in (1, 2) or isinstance(scheme, bool):
        raise UserError(f"{path}: scenario_scheme {str(scheme)[:20]!r} is no scheme this "
                        "pmfsm knows (1 or 2)", hint=DAMAGED_EVAL)
    return scheme


def refuse_mixed_schemes(records: list[dict], where: str) -> None:
    """A UserError if `records` (each with `scenario_scheme`, and `source` naming its
    file(s)) were drawn by more than one scheme."""
    from pmfsm.errors import UserError

    by_scheme: dict[int, list] = {}
    for r in records:
        by_scheme.setdefault(r.get("scenario_scheme", 1), []).append(r)
    if len(by_scheme) > 1:
        examples = "; ".join(f"scheme {s}: {rs[0].get('source', '?')}"
                             for s, rs in sorted(by_scheme.items()))
        raise UserError(f"{where} mixes evals of scenario schemes "
                        f"{' and '.join(str(s) for s in sorted(by_scheme))}, which score "
                        f"different scenarios ({examples})",
                        hint="rescore the scheme-1 checkpoints with this pmfsm's `pmfsm eval` "
                        "(pmfsm table --reevaluate), or build a table from one scheme only")


def finite_number(v) -> bool:
    """A JSON number that is neither a bool nor NaN/inf."""
    import math

    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def episode_count(eps) -> int:
    """The number of episodes of an eval JSON's `episodes`: a list of them, or (older
    files) their number; 0 where it is neither (absent or damaged)."""
    if isinstance(eps, list):
        return len(eps)
    return eps if isinstance(eps, int) and not isinstance(eps, bool) else 0


def _outcomes(eps, summary: dict) -> dict:
    """Stalls and overshoots of one eval JSON, recounted from its episodes where it lists
    them (pmfsm.evaluate.metrics.outcome_counts: older JSONs' "stalls" counted overshoots
    too), else its summary's; None where neither says."""
    from pmfsm.evaluate.metrics import outcome_counts

    keys = ("fell", "reached_end", "distance", "target_distance")
    if isinstance(eps, list) and eps and all(isinstance(e, dict) and all(k in e for k in keys)
                                             for e in eps):
        return outcome_counts(eps)
    return {"stalls": summary.get("stalls"), "overshoots": summary.get("overshoots")}


def refuse_diagnostic(path: Path, data: dict) -> None:
    """A diagnostic eval (`pmfsm eval --stochastic`, `--reflex`, `--no-reflexes`) scores
    another policy or prior than the one trained: a UserError if one sits where Table I
    reads a run's score."""
    from pmfsm.errors import UserError

    what = [w for w, on in (("a stochastic policy", data.get("policy") == "stochastic"),
                            ("swapped reflexes", bool(data.get("reflexes_swapped")))) if on]
    if what:
        raise UserError(f"{path} is a diagnostic eval ({' and '.join(what)}), not the "
                        "trained agent's score",
                        hint="write diagnostics outside the run's eval/ folder, and rescore "
                        "this one with pmfsm eval CKPT --task T --json ...")


def pooled_summary(paths: list[Path]) -> dict:
    """One run's summary over the eval JSONs of several scenario seeds (Table I, strict: a
    damaged file is a UserError naming it): episode-weighted means; falls, stalls,
    overshoots and episodes summed. Stalls (alive at the end, short of the target) are
    counted from JSONs that list neither them nor their episodes as episodes - falls -
    successes."""
    return pooled_summary_of([(p, read_json(p, DAMAGED_EVAL)) for p in paths])


def pooled_summary_of(items: list[tuple[Path | str, dict]]) -> dict:
    """`pooled_summary` of eval JSONs already read: (where it came from, its object)."""
    paths, data = [p for p, _ in items], [d for _, d in items]
    for p, d in zip(paths, data):
        refuse_diagnostic(p, d)
    schemes = [{"scenario_scheme": scenario_scheme(p, d), "source": str(p)}
               for p, d in zip(paths, data)]
    refuse_mixed_schemes(schemes, "one run's evals")
    episodes = [d.get("episodes") for d in data]
    parts = [(eval_summary(p, d), episode_count(e)) for p, d, e in zip(paths, data, episodes)]
    outcomes = [_outcomes(e, s) for e, (s, _) in zip(episodes, parts)]
    known = all(n for _, n in parts)  # hand-made or very old files may not list episodes
    weights = [n if known else 1 for _, n in parts]
    total = sum(weights)
    wmean = lambda key: sum(s[key] * w for (s, _), w in zip(parts, weights)) / total  # noqa: E731
    if all(o["stalls"] is not None for o in outcomes):
        stalls = sum(o["stalls"] for o in outcomes)
    else:
        stalls = (sum(round(n * (1 - s["success_rate"])) - s["falls"] for s, n in parts)
                  if known else None)
    overshoots = (sum(o["overshoots"] for o in outcomes)
                  if all(o["overshoots"] is not None for o in outcomes) else None)
    return {"metric": parts[0][0]["metric"], "value": wmean("value"),
            "falls": sum(s["falls"] for s, _ in parts), "stalls": stalls,
            "overshoots": overshoots,
            "success_rate": wmean("success_rate"), "distance_mean": wmean("distance_mean"),
            "velocity_error_mean": wmean("velocity_error_mean"),
            "episodes": total if known else None,
            "scenario_files": len(parts), "scenario_scheme": schemes[0]["scenario_scheme"],
            "source": str(paths[0])}


def headline(result: dict) -> dict:
    """The numbers of one eval JSON a sweep's aggregate uses (lenient: the caller counts a
    file this raises on as not evaluated yet): `summary` (the eval contract), or the older
    top-level `metric` / `mean` / `falls`."""
    s = result.get("summary") or {}
    eps = result.get("episodes")
    n = len(eps) if isinstance(eps, list) else eps
    return {"metric": s.get("metric", result.get("metric")),
            "value": float(s["value"] if "value" in s else result["mean"]),
            "falls": s.get("falls", result.get("falls")),
            "success_rate": s.get("success_rate"), "episodes": n,
            "scenario_scheme": result.get("scenario_scheme", 1)}


def _mean(values):
    values = [v for v in values if v is not None]
    return sum(values) / len(values) if values else None


# A cell's columns from its records (one per run, in seed order); any other column name is
# the first record's value (the identity keys, a sweep's overrides).
COLUMNS = {
    "metric": lambda g: g[0]["metric"],
    "lower_is_better": lambda g: LOWER_IS_BETTER.get(g[0]["metric"], False),
    "n": len,
    "seeds": lambda g: [r["seed"] for r in g],
    "values": lambda g: [r["value"] for r in g],
    "falls_per_run": lambda g: [r["falls"] for r in g],
    "stalls_per_run": lambda g: [r.get("stalls") for r in g],
    "overshoots_per_run": lambda g: [r.get("overshoots") for r in g],
    "episodes_per_run": lambda g: [r.get("episodes") for r in g],
    "mean_falls": lambda g: _mean([r["falls"] for r in g]),
    "success_rate": lambda g: _mean([r["success_rate"] for r in g]),
    "distance_mean": lambda g: _mean([r["distance_mean"] for r in g]),
    "velocity_error_mean": lambda g: _mean([r["velocity_error_mean"] for r in g]),
}
ESTIMATE = "estimate"  # the column name that stands for iqm, ci_low, ci_high of the values


def cells(records: list[dict], by: tuple[str, ...], columns: tuple[str, ...]) -> list[dict]:
    """One cell per distinct `by` of the records (in order of first appearance), each with
    `columns` in that order. Records of two scenario schemes are refused (a UserError)."""
    refuse_mixed_schemes(records, "this table")
    groups: dict[tuple, list[dict]] = {}
    for r in records:
        groups.setdefault(tuple(r[k] for k in by), []).append(r)
    out = []
    for group in groups.values():
        cell = {}
        for name in columns:
            if name == ESTIMATE:
                cell.update(estimate([r["value"] for r in group]))
            else:
                cell[name] = COLUMNS[name](group) if name in COLUMNS else group[0][name]
        out.append(cell)
    return out


def improvement(cells: list[dict], within: tuple[str, ...], label: tuple[str, ...]) -> list[dict]:
    """P(X better than Y) for every two agents' cells that agree on `within`, in cell order
    (x, then y); each row starts with the `label` keys of X's cell."""
    out = []
    for x in cells:
        for y in cells:
            if x["agent"] != y["agent"] and all(x[k] == y[k] for k in within):
                out.append({**{k: x[k] for k in label}, "x": x["agent"], "y": y["agent"],
                            **probability_of_improvement(
                                x["values"], y["values"],
                                LOWER_IS_BETTER.get(x["metric"], False))})
    return out
