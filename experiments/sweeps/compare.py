"""Runs of two sweep folders side by side on one test: per agent the IQM over seeds with its
95 % bootstrap interval, falls and success, and P(B's agent better than A's) over seeds.
Used for an ablation sweep against the Table I sweep, e.g.

    python experiments/sweeps/compare.py results/sweeps/table1 results/sweeps/ablation-timeout1 \
        --test str --json results/sweeps/ablation-timeout1/compare.json

Runs and cells are read as `pmfsm table` reads them (pmfsm.report.table): a run counts once
it finished training and its eval/<test>.json exists.
"""
import argparse
import json
import sys
from pathlib import Path

from pmfsm.report.stats import probability_of_improvement
from pmfsm.report.table import aggregate, find_runs, run_summaries


def cells(sweep: Path, test: str) -> dict[str, dict]:
    """agent -> the table's cell for `test` (IQM, CI, values, falls, success)."""
    table = aggregate(run_summaries(find_runs(sweep)), None)["cells"]
    return {c["agent"]: c for c in table.values() if c["test"] == test}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("a", type=Path, help="baseline sweep folder")
    ap.add_argument("b", type=Path, help="variant sweep folder")
    ap.add_argument("--test", default="str")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    a, b = cells(args.a, args.test), cells(args.b, args.test)
    out = {"command": "python experiments/sweeps/compare.py " + " ".join(sys.argv[1:]),
           "test": args.test, "a": str(args.a), "b": str(args.b), "agents": {}}
    for agent in sorted(set(a) & set(b)):
        ca, cb = a[agent], b[agent]
        p = probability_of_improvement(cb["values"], ca["values"], ca["metric"] == "E_v")
        out["agents"][agent] = {"a": ca, "b": cb, "p_b_better": p}
        print(f"{agent:13s} A {ca['iqm']:5.2f} [{ca['ci_low']:.2f}, {ca['ci_high']:.2f}] n={ca['n']} "
              f"falls {ca['falls_per_run']}   B {cb['iqm']:5.2f} [{cb['ci_low']:.2f}, "
              f"{cb['ci_high']:.2f}] n={cb['n']} falls {cb['falls_per_run']}   "
              f"P(B > A) {p['p']:.2f} [{p['ci_low']:.2f}, {p['ci_high']:.2f}]")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
