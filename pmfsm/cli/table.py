"""`pmfsm table`: the paper's Table I and learning curves, measured (pmfsm/train/table.py)."""
from __future__ import annotations

import argparse
from pathlib import Path

from pmfsm.cli.argtypes import positive_int, seed
from pmfsm.train.config import AGENTS  # light: pydantic only

HELP = ("train (or load) the 4 agents on train-flat and train-stairs, evaluate them on "
        "vel/per/str, write results/table1.md and results/curves.png")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--frames", type=positive_int, help="training budget per agent (default: the config's, 2 M)")
    parser.add_argument("--seed", type=seed, default=0, help="training seed and scenario seed S")
    parser.add_argument("--train", action="store_true",
                        help="train even where results/checkpoints/<task>/<agent>.pt exists")
    parser.add_argument("--episodes", type=positive_int, default=10)
    parser.add_argument("--config", type=Path, help="hyper-parameters YAML (default configs/ppo.yaml)")
    parser.add_argument("--results", type=Path, help="results folder (default results/)")
    parser.add_argument("--agent", action="append", dest="agents", choices=AGENTS,
                        help="only these agents (repeat; default all four)")
    parser.add_argument("--train-task", action="append", dest="train_tasks",
                        choices=("train-flat", "train-stairs"),
                        help="only these training tasks (repeat; default both)")
    parser.add_argument("--no-progress", action="store_true")
    parser.add_argument("--sweep", type=Path, metavar="DIR",
                        help="instead: print the aggregate of `pmfsm sweep --out DIR` as markdown")
    parser.add_argument("--reference", default="pmfsm-reflex", choices=AGENTS,
                        help="with --sweep: the agent whose probability of improvement is shown")


def run(args: argparse.Namespace) -> int:
    if args.sweep is not None:
        from pmfsm.sweep.render import load_aggregate, render_markdown

        print(render_markdown(load_aggregate(args.sweep), reference=args.reference), end="")
        return 0
    from pmfsm.train.config import load_config

    from pmfsm.cli.paths import check_output_dir

    load_config(args.config, frames=args.frames)  # refuse a bad config before any work
    from pmfsm.train.table import RESULTS, run_table

    check_output_dir(args.results or RESULTS, "--results")

    out = run_table(frames=args.frames, seed=args.seed, train=args.train, episodes=args.episodes,
                    config=args.config, results=args.results or RESULTS,
                    agents=tuple(args.agents or AGENTS), progress=not args.no_progress,
                    train_tasks=tuple(args.train_tasks or ("train-flat", "train-stairs")))
    print(f"wrote {out} and {out.parent / 'curves.png'}")
    return 0
