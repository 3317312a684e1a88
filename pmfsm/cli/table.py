"""`pmfsm table`: the paper's Table I over seeds, from a sweep's checkpoints (pmfsm/report/)."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from pmfsm.cli.argtypes import renamed, robots, seed_list
from pmfsm.train.config import AGENTS  # light: pydantic only

HELP = ("Table I over training seeds from the checkpoints of a sweep: IQM + CI, falls, "
        "success, probability of improvement, robustness and learning curves")
DEFAULT_SWEEP = Path("results/sweeps/table1")
DEFAULT_OUT = Path("runs/table")  # runs/ is git-ignored: a table never lands in the repo by default


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--sweep", type=Path, nargs="+", default=[DEFAULT_SWEEP], metavar="DIR",
                        help="the runs of `pmfsm sweep --out DIR`; several folders make one "
                        "table (say a stairs and a flat sweep; a run may be in one only) "
                        f"(default {DEFAULT_SWEEP})")
    parser.add_argument("--out", dest="results", type=Path, default=DEFAULT_OUT,
                        metavar="DIR", help="where table1.md/json, curves.png, robustness.* go "
                        "(default %(default)s, outside the tracked tree; `--out results` "
                        "rewrites the committed table, with its notes.md)")
    parser.add_argument("--reevaluate", action="store_true",
                        help="evaluate every checkpoint again (else reuse its eval JSONs)")
    parser.add_argument("--evaluate-missing", action="store_true",
                        help="evaluate the checkpoints whose eval JSON is missing, with this "
                        "checkout's code (else a missing one is an error: a table mixes no "
                        "code into a protocol unasked)")
    parser.add_argument("--episodes", type=robots, default=10,
                        help="episodes per evaluation with --reevaluate or --evaluate-missing "
                        "(default %(default)s; the fair protocol uses 20)")
    parser.add_argument("--robustness", action="store_true",
                        help="run the push ladder on the train-flat checkpoints (else reuse "
                             "RESULTS/robustness.json if present)")
    parser.add_argument("--ladder-episodes", type=robots, default=6, metavar="N",
                        help="with --robustness: episodes (one robot each) per ladder rung")
    renamed(parser, "--ladder-episodes", "--reps")
    renamed(parser, "--out", "--results")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bars on stderr (off anyway when it is no terminal)")
    parser.add_argument("--scenario-seeds", type=seed_list, default=(0,), metavar="S,S",
                        help="scenario seeds every checkpoint is scored on, pooled per run "
                        "(default 0; the fair protocol uses 0,1: docs/training.md)")
    parser.add_argument("--priors", type=Path, metavar="DIR",
                        help="open-loop prior JSONs (`pmfsm prior --json DIR/<agent>-<test>.json`) "
                        "shown beside the trained agents")
    parser.add_argument("--aggregate", action="store_true",
                        help="only print the sweep's own aggregate (DIR/aggregate.json) as markdown")
    parser.add_argument("--reference", default="pmfsm-reflex", choices=AGENTS,
                        help="with --aggregate: the agent whose probability of improvement is shown")


def run(args: argparse.Namespace) -> int:
    from pmfsm import atomic
    from pmfsm.cli.paths import check_output_dir
    from pmfsm.errors import UsageError

    for sweep in args.sweep:
        if not sweep.is_dir():
            raise UsageError(f"no sweep folder at {sweep}",
                             hint="make one with `pmfsm sweep`; for the committed studies use `pmfsm experiment report experiments/table1.yaml`")
    if args.aggregate:
        from pmfsm.report.render import load_aggregate, render_markdown

        if len(args.sweep) > 1:
            raise UsageError("--aggregate prints one sweep's own aggregate: give one --sweep")
        (sweep,) = args.sweep
        agg = load_aggregate(sweep)
        try:
            text = render_markdown(agg, reference=args.reference)
        except (KeyError, TypeError, ValueError, AttributeError, StopIteration) as exc:
            # a hand-edited or damaged aggregate.json: cells of the wrong shape
            raise UsageError(f"{sweep / 'aggregate.json'} is damaged ({type(exc).__name__}: "
                             f"{str(exc)[:80]})", hint="rerun the sweep to rewrite it") from None
        print(text, end="")
        return 0
    check_output_dir(args.results, "--out")
    from pmfsm.report.aggregate import (DAMAGED_LADDER, read_json, refuse_mixed_schemes,
                                        scenario_scheme)
    from pmfsm.report.curves import plot_curves
    from pmfsm.report.render import load_priors, render_table
    from pmfsm.report.table import aggregate, evaluate_runs, find_runs_in, run_summaries
    from pmfsm.report.table import ladder_fall_rates, missing_evals, rates_from

    runs = find_runs_in(args.sweep)
    missing = missing_evals(runs, args.scenario_seeds)
    if missing and not (args.reevaluate or args.evaluate_missing):
        more = f" (and {len(missing) - 1} more)" if len(missing) > 1 else ""
        raise UsageError(
            f"{len(missing)} eval JSON(s) missing, e.g. {missing[0]}{more}",
            hint="score them with the protocol's evaluation commit (e.g. "
            "`pmfsm eval CKPT --task T --scenario-seed S --json ...`), or pass "
            "--evaluate-missing to score them with this checkout's code")
    if missing or args.reevaluate:
        evaluate_runs(runs, args.episodes, args.reevaluate, scenario_seeds=args.scenario_seeds,
                      progress=not args.no_progress)
    ladder_json = args.results / "robustness.json"
    if args.robustness:
        rates = ladder_fall_rates(runs, args.ladder_episodes, args.results)
    else:
        stored = ladder_json.is_file()
        rates = rates_from(read_json(ladder_json, DAMAGED_LADDER)) if stored else None
    ladder = read_json(ladder_json, DAMAGED_LADDER) if ladder_json.is_file() else None
    records = run_summaries(runs, args.scenario_seeds)
    priors = load_priors(args.priors) if args.priors else None
    refuse_mixed_schemes(records + [  # the priors shown beside the arms too
        {"scenario_scheme": scenario_scheme(f"the prior of {arm} on {test}", p),
         "source": f"the prior of {arm} on {test}"} for (arm, test), p in (priors or {}).items()],
        "this table")
    agg = aggregate(records, rates)
    command = "pmfsm " + " ".join(sys.argv[1:]) if sys.argv[1:2] == ["table"] else "pmfsm table"
    sweeps = ", ".join(map(str, args.sweep))
    text = render_table(agg, args.episodes, sweeps, command, ladder, priors,
                        args.scenario_seeds, str(args.results))
    notes = args.results / "notes.md"
    if notes.is_file():
        try:
            text += "\n" + notes.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise UsageError(f"{notes}: not a readable text file ({type(exc).__name__})",
                             hint="the notes appended to the table are UTF-8 markdown") from None
    # the curves first: a damaged training log stops the table before anything is written
    plot_curves(runs, args.results / "curves.png")
    atomic.write_text(args.results / "table1.md", text)
    atomic.write_text(args.results / "table1.json", json.dumps(agg, indent=2) + "\n")
    print(f"{len(runs)} runs; wrote {args.results / 'table1.md'}, table1.json and curves.png")
    shown = {c["agent"] for c in agg["cells"].values()} | set(AGENTS)
    unused = sorted({arm for (arm, _), p in (priors or {}).items()
                     if arm not in shown and "shared_from" not in p})
    if unused:
        from pmfsm.report.arms import label

        print(f"not shown: the priors of {', '.join(map(label, unused))} (no run of theirs "
              "is in this table)")
    return 0
