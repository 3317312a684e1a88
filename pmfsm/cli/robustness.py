"""`pmfsm robustness`: fall rate against push impulse for checkpoints (pmfsm/evaluate/robustness.py)."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from pmfsm.cli.argtypes import renamed, robots, seed
from pmfsm.train.config import AGENTS  # light: pydantic only

HELP = "push-robustness ladder: fall rate vs push impulse per agent, and the 50 % impulse"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("checkpoints", type=Path, nargs="*", metavar="CHECKPOINT",
                        help="checkpoints; those of one agent are pooled into its curve")
    parser.add_argument("--untrained", action="append", default=[], metavar="AGENT",
                        choices=AGENTS,
                        help="also run AGENT's prior with action 0 (no policy)")
    parser.add_argument("--episodes", type=robots, default=6,
                        help="episodes (one robot each) per rung of the ladder (default 6)")
    parser.add_argument("--scenario-seed", type=seed, default=0, metavar="S",
                        help="scenario seed S; scenarios are drawn with seed 10000 + S")
    renamed(parser, "--episodes", "--reps")
    renamed(parser, "--scenario-seed", "--seed")
    parser.add_argument("--json", type=Path, metavar="FILE.json", help="write the results")
    parser.add_argument("--plot", type=Path, metavar="FILE.png", help="plot the curves")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar on stderr (off anyway when it is no terminal)")


def run(args: argparse.Namespace) -> int:
    from pmfsm.cli.paths import check_output_file
    from pmfsm.errors import UsageError

    if not args.checkpoints and not args.untrained:
        raise UsageError("give checkpoints, or --untrained AGENT")
    for path in args.checkpoints:
        if not path.is_file():
            raise UsageError(f"no checkpoint at {path}")
    unique: dict[Path, Path] = {}  # resolved -> the first spelling given
    for path in args.checkpoints:
        unique.setdefault(path.resolve(), path)
    if len(unique) < len(args.checkpoints):  # pooled twice, one run would count double
        print("note: a checkpoint given twice is used once", file=sys.stderr)
        args.checkpoints = list(unique.values())
    if args.json:
        check_output_file(args.json, "--json", (".json",))
    if args.plot:
        check_output_file(args.plot, "--plot", (".png", ".pdf", ".svg"))
    from pmfsm.budget import check_memory
    from pmfsm.evaluate.robustness import ladder
    from pmfsm.evaluate.robustness_report import measure, plot, print_report

    check_memory("--episodes", len(ladder(args.episodes)))  # a robot per episode of every rung
    result = measure(args.checkpoints, args.untrained, args.episodes, args.scenario_seed,
                     progress=not args.no_progress)
    result["command"] = "pmfsm robustness " + " ".join(
        [str(p) for p in args.checkpoints] + [f"--untrained {a}" for a in args.untrained]
        + [f"--episodes {args.episodes}", f"--scenario-seed {args.scenario_seed}"])
    print_report(result)
    if args.json:
        from pmfsm import atomic

        atomic.write_text(args.json, json.dumps(result, indent=2) + "\n")
        print(f"json: {args.json}")
    if args.plot:
        plot(result, args.plot)
        print(f"plot: {args.plot}")
    return 0
