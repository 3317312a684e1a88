"""A run's eval JSONs, read strictly and pooled over scenario seeds (`pooled_summary`), for
the report of an experiment (pmfsm/experiment/report.py); the statistics over training
seeds are pmfsm/report/stats.py's.

Every eval JSON carries its `scenario_scheme` (how episode k's scenario was drawn: 1, the
files without the field, one stream for all robots; 2, keyed by (scenario seed, k),
pmfsm.envs.keyed_draws). Two schemes score different scenarios, so `pooled_summary_of`
refuses a run whose files mix them (`refuse_mixed_schemes`).
"""
from __future__ import annotations

from pathlib import Path

# the keys of an eval JSON's summary that a report reads
SUMMARY_KEYS = ("metric", "value", "falls", "success_rate", "distance_mean", "velocity_error_mean")
# the hint for a damaged eval file
DAMAGED_EVAL = ("delete it, and `pmfsm experiment run FILE --stage eval` evaluates that "
                "checkpoint again")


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
    """The `summary` of an eval JSON, with the keys a report reads (else a UserError).
    data: the file's object, when the caller has read it already (else it is read)."""
    from pmfsm.errors import UserError

    summary = (read_json(path, DAMAGED_EVAL) if data is None else data).get("summary")
    missing = [k for k in SUMMARY_KEYS if not isinstance(summary, dict) or k not in summary]
    if missing:
        raise UserError(f"{path}: an eval JSON without summary.{', summary.'.join(missing)}",
                        hint=DAMAGED_EVAL)
    bad = [k for k in SUMMARY_KEYS[1:] if not finite_number(summary[k])]
    if bad:  # a NaN would make a report's cell "nan" and report.json invalid JSON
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
                        hint="rescore the scheme-1 checkpoints with this pmfsm's `pmfsm eval`, "
                        "or pool evals of one scheme only")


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
    another policy or prior than the one trained: a UserError if one sits where a report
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
    """One run's summary over the eval JSONs of several scenario seeds (strict: a damaged
    file is a UserError naming it): episode-weighted means; falls, stalls,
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
