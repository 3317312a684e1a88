"""`pmfsm experiment run|status|report FILE`: an experiment file's runs, state and report."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

HELP = "run, follow and report an experiment file (arms, tests, claims; docs/experiments.md)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    run = sub.add_parser("run", help="train and evaluate what is missing (resumable)")
    run.add_argument("file", type=Path, metavar="FILE.yaml")
    run.add_argument("--address", help="a Ray cluster (default: $RAY_ADDRESS or a local Ray)")
    run.add_argument("--arm", help="only this arm's runs")
    run.add_argument("--stage", choices=("train", "all"), default="all",
                     help="train: only the trainings (the evaluations wait)")
    status = sub.add_parser("status", help="what is done, running and left, with an ETA")
    status.add_argument("file", type=Path, metavar="FILE.yaml")


def run(args) -> int:
    from pmfsm.experiment.spec import load

    exp = load(args.file)
    if args.action == "run":
        from pmfsm.experiment.driver import run_training

        code = run_training(exp, args.address, args.arm)
        if code != 0 or args.stage == "train":
            return code
        print("evaluation: not yet available in this version", file=sys.stderr)
        return 1
    if args.action == "status":
        from pmfsm.experiment.status import print_status

        return print_status(exp)
    return 2
