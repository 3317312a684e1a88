"""Runs of two sweep folders side by side on one test: per agent the IQM over seeds with its
95 % bootstrap interval, falls and success, and P(B's agent better than A's) over seeds.
Used for an ablation sweep against the Table I sweep, e.g.

    python experiments/sweeps/compare.py results/sweeps/table1 results/sweeps/ablation-timeout1 \
        --test str --json results/sweeps/ablation-timeout1/compare.json

Runs and cells are read as `pmfsm table` reads them (pmfsm.report.table): a run counts once
it finished training and its eval/<test>.json exists; `--scenario-seeds 0,1` pools each
run's eval JSONs of those scenario seeds as `pmfsm table --scenario-seeds` does. `--cross`
also compares every agent of B with every agent of A (an arm against the other agents, e.g.
the range-parity PMTG against the FSM agents), with one-sided exact permutation p-values
in both directions:

    python experiments/sweeps/compare.py results/sweeps/fair-stairs \
        results/sweeps/fair-range-parity --test str --scenario-seeds 0,1 --cross \
        --json results/fair/range-parity.json

`--test per-ladder` compares the push ladder instead: each side is then a ladder file
(`pmfsm robustness --json`, experiments/sweeps/ladder.sh, merge_ladders.py), each run's
value its mean fall rate over the rungs (lower is better), read as `pmfsm table` reads
robustness.json (pmfsm.report.table.rates_from):

    python experiments/sweeps/compare.py results/robustness.json \
        results/fair/ladder-trot-level/robustness.json --test per-ladder --cross

A training task Table I does not know (a task variant, e.g. the pilot's
envs/variants/train-stairs-sharp.yaml) is read with `--tests TASK=TEST[,TEST]`:

    python experiments/sweeps/compare.py results/sweeps/fair-stairs,results/sweeps/fair-stairs-s5-9 \
        results/sweeps/fair-sharp --tests train-stairs-sharp=str --test str --cross

`--test-b` scores B on another test than A, a variant of A's on the same courses (the
distance-feedback arms on str-tracking against the paper's task on str):

    python experiments/sweeps/compare.py results/sweeps/fair-trot-level results/sweeps/fair-tracking \
        --tests train-stairs-tracking=str-tracking --test str --test-b str-tracking --cross

A side may be several folders joined by commas (`results/sweeps/fair-stairs,results/sweeps/fair-stairs-s5-9`):
their runs are pooled as `pmfsm table` pools its `--sweep` folders, and a run found in two
of them is an error.
"""
import argparse
import json
import sys
from pathlib import Path

from pmfsm.errors import UserError
from pmfsm.report import arms
from pmfsm.report.aggregate import LOWER_IS_BETTER
from pmfsm.report.stats import permutation_test, probability_of_improvement
from pmfsm.report.table import aggregate, find_runs_in, rates_from, run_summaries, tests_with


def folders(text: str) -> list[Path]:
    """A side of the comparison: one sweep folder, or several joined by commas."""
    return [Path(part) for part in text.split(",") if part]


def cells(sweeps: list[Path], test: str, scenario_seeds=(0,), tests=None) -> dict[str, dict]:
    """agent -> the table's cell for `test` (IQM, CI, values, falls, stalls, success). The
    table's cells are per arm (pmfsm.report.arms); an ablation folder holds one arm per
    agent, named here by its agent so that the two folders pair up. A training task
    variant's runs are read where `tests` names it (train task -> tests)."""
    runs = find_runs_in(sweeps, tests)
    table = aggregate(run_summaries(runs, scenario_seeds), None)["cells"]
    out = {}
    for c in table.values():
        if c["test"] == test:
            agent = arms.parts(c["agent"])[0]
            if agent in out:
                sys.exit(f"{','.join(map(str, sweeps))} holds two arms of {agent} ({out[agent]['agent']}, "
                         f"{c['agent']}): give each its own folder")
            out[agent] = c
    return out


def ladder_cells(path: Path) -> dict[str, dict]:
    """agent -> a cell of the ladder file's per-run mean fall rates (IQM, CI, values)."""
    from pmfsm.report.stats import estimate

    try:
        rates = rates_from(json.loads(path.read_text()))
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        sys.exit(f"{path}: not a readable ladder file ({type(exc).__name__}: {exc})")
    return {agent: {"agent": agent, "test": "per-ladder", "metric": "fall_rate",
                    "values": values, "n": len(values), **estimate(values)}
            for agent, values in rates.items()}


def _describe(c: dict) -> str:
    if c["metric"] == "fall_rate":
        return f"{c['iqm']:5.3f} [{c['ci_low']:.3f}, {c['ci_high']:.3f}] n={c['n']}"
    return (f"{c['iqm']:5.2f} [{c['ci_low']:.2f}, {c['ci_high']:.2f}] n={c['n']} falls "
            f"{c['falls_per_run']} stalls {c.get('stalls_per_run')} overshoots "
            f"{c.get('overshoots_per_run')}")


def cross(a: dict, b: dict) -> list[dict]:
    """Every agent of B against every agent of A: P(B better) and exact permutation p."""
    rows = []
    for agent_b, cb in sorted(b.items()):
        print(f"B {agent_b:13s} {_describe(cb)}")
        for agent_a, ca in sorted(a.items()):
            lower = LOWER_IS_BETTER.get(ca["metric"], False)
            p = probability_of_improvement(cb["values"], ca["values"], lower)
            b_better = permutation_test(cb["values"], ca["values"], lower)["perm_p"]
            a_better = permutation_test(ca["values"], cb["values"], lower)["perm_p"]
            rows.append({"b": agent_b, "a": agent_a, "p_b_better": p,
                         "perm_p_b_better": b_better, "perm_p_a_better": a_better,
                         "n": [cb["n"], ca["n"]]})
            print(f"  vs A {agent_a:13s} {_describe(ca)}  P(B > A) {p['p']:.2f}  "
                  f"perm p: B better {b_better:.4f}, A better {a_better:.4f}")
    return rows


def against_priors(b: dict, given: list[str]) -> dict:
    """B's agents against the open-loop priors named `AGENT=FILE`: each seed's value
    against the prior's best point, with the one-sided sign-test p. A prior file is read
    and checked as `pmfsm table --priors` reads it (pmfsm.report.render.read_prior), on
    any task, and must be of the arm B's runs trained (the same gait and reflex files)."""
    from pmfsm.report.render import read_prior
    from pmfsm.report.stats import sign_test

    out = {}
    for text in given:
        agent, sep, path = text.partition("=")
        if not (sep and agent and path):
            sys.exit(f"--prior {text!r}: give AGENT=FILE")
        if agent not in b:
            sys.exit(f"--prior {text!r}: B has no runs of {agent} "
                     f"(it has {', '.join(sorted(b)) or 'none'})")
        c = b[agent]
        try:
            arm, prior = read_prior(Path(path), agent)
        except UserError as exc:
            sys.exit(exc.render())
        if arm != c["agent"]:
            sys.exit(f"--prior {text!r}: that file is the prior of {arm}, "
                     f"B's runs are {c['agent']}")
        best = prior["best"]
        ref = float(best["value"])
        t = sign_test(c["values"], ref, LOWER_IS_BETTER.get(c["metric"], False))
        out[agent] = {"prior": path, "prior_value": ref, "prior_falls": best.get("falls"),
                      "prior_success_rate": best.get("success_rate"), **t}
        print(f"B {agent:13s} against its prior {path}: {ref:.3f} (falls {best.get('falls')}, "
              f"success {best.get('success_rate')}); seeds better {t['better']}/{t['n']}, "
              f"sign p {t['sign_p']:.4f}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("a", type=folders, help="baseline sweep folder (or several, comma-joined; "
                    "a ladder file with --test per-ladder)")
    ap.add_argument("b", type=folders, help="variant sweep folder (or several, comma-joined; "
                    "a ladder file with --test per-ladder)")
    ap.add_argument("--test", default="str", help="vel, per, str, or per-ladder")
    ap.add_argument("--test-b", help="B's test where it differs from A's (a variant of it, "
                    "e.g. str-tracking against str: the same courses, another command)")
    ap.add_argument("--scenario-seeds", default="0", help="pooled per run, e.g. 0,1")
    ap.add_argument("--cross", action="store_true", help="every agent of B against every agent of A")
    ap.add_argument("--tests", action="append", default=[], metavar="TASK=TEST[,TEST]",
                    help="the tests of a training task Table I does not know (repeatable)")
    ap.add_argument("--prior", action="append", default=[], metavar="AGENT=FILE",
                    help="B's AGENT against an open-loop prior (`pmfsm prior --json FILE`, its "
                    "best point): seeds better and the sign-test p (repeatable)")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    seeds = tuple(int(s) for s in args.scenario_seeds.split(","))
    try:
        if args.test == "per-ladder":
            if len(args.a) != 1 or len(args.b) != 1:
                sys.exit("--test per-ladder: each side is one ladder file "
                         "(merge_ladders.py joins several)")
            a, b = ladder_cells(args.a[0]), ladder_cells(args.b[0])
        else:
            tests = tests_with(args.tests)
            a = cells(args.a, args.test, seeds, tests)
            b = cells(args.b, args.test_b or args.test, seeds, tests)
    except UserError as exc:  # no runs, a run in two folders, a damaged file
        sys.exit(exc.render())
    out = {"command": "python experiments/sweeps/compare.py " + " ".join(sys.argv[1:]),
           "test": args.test, "test_b": args.test_b or args.test,
           "a": ",".join(map(str, args.a)), "b": ",".join(map(str, args.b)),
           "agents": {}}
    for agent in sorted(set(a) & set(b)):
        ca, cb = a[agent], b[agent]
        lower = LOWER_IS_BETTER.get(ca["metric"], False)
        p = probability_of_improvement(cb["values"], ca["values"], lower)
        out["agents"][agent] = {"a": ca, "b": cb, "p_b_better": p}
        print(f"{agent:13s} A {_describe(ca)}   B {_describe(cb)}   "
              f"P(B > A) {p['p']:.2f} [{p['ci_low']:.2f}, {p['ci_high']:.2f}]")
    if args.cross:
        out["cross"] = cross(a, b)
    if args.prior:
        out["priors"] = against_priors(b, args.prior)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
