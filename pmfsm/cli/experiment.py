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
    run.add_argument("--stage", choices=("train", "eval", "all"), default="all",
                     help="train: only the trainings; eval: only the evaluations of what is trained")
    status = sub.add_parser("status", help="what is done, running and left, with an ETA")
    status.add_argument("file", type=Path, metavar="FILE.yaml")
    report = sub.add_parser("report", help="tables, claims (permutation p, Holm) and ladder plots")
    report.add_argument("file", type=Path, metavar="FILE.yaml")
    report.add_argument("--out", type=Path, metavar="DIR",
                        help="where report.md, report.json and the plots go (default: the "
                        "experiment's results folder)")
    report.add_argument("--readme", type=Path, metavar="README.md",
                        help="also rewrite the verdict table between the README's markers "
                        "from every experiment's verdicts.md")


def run(args) -> int:
    from pmfsm.experiment.spec import load

    exp = load(args.file)
    if args.action == "run":
        import os

        from pmfsm.experiment.driver import run_training, session
        from pmfsm.experiment.evals import run_evaluations
        from pmfsm.train.distributed import check_reachable, require_ray

        require_ray("`pmfsm experiment run`")  # before a run folder is written
        check_reachable(args.address or os.environ.get("RAY_ADDRESS"))  # seconds, not minutes

        with session():
            if args.stage != "eval":
                code = run_training(exp, args.address, args.arm)
                if code != 0 or args.stage == "train":
                    return code
            return run_evaluations(exp, args.address, args.arm)
    if args.action == "status":
        from pmfsm.experiment.status import print_status

        return print_status(exp)
    if args.action == "report":
        return write_report(exp, args.out, args.readme)
    return 2


def write_report(exp, out: Path | None, readme: Path | None = None) -> int:
    import json

    from pmfsm import atomic
    from pmfsm.experiment import render, report
    from pmfsm.experiment.driver import planned_code
    from pmfsm.experiment.runs import plan_runs, results_root

    root = results_root(exp)
    out = out or root
    runs = plan_runs(exp, planned_code(exp))  # resolved once: report, curves
    rep = report.build(exp, root, runs)
    rel = Path(exp.source).resolve()
    try:
        rel = rel.relative_to(root.parents[2])
    except ValueError:
        pass
    command = f"pmfsm experiment report {rel}"
    atomic.write_text(out / "report.md", render.markdown(exp, rep, command))
    atomic.write_text(out / "report.json", json.dumps(rep, indent=2, default=str) + "\n")
    atomic.write_text(out / "verdicts.md", "\n".join(render.verdict_rows(exp, rep)) + "\n")
    plots = render.plot_ladders(exp, rep, out)
    curves = render.plot_curves(exp, root, runs, out)
    plots += [curves] if curves else []
    if readme is not None:
        from pmfsm.errors import UsageError

        text = readme.read_text(encoding="utf-8")
        if render.VERDICTS_BEGIN not in text or render.VERDICTS_END not in text:
            raise UsageError(f"{readme} has no verdict markers",
                             hint=f"put {render.VERDICTS_BEGIN} and {render.VERDICTS_END} "
                             "where the table goes")
        atomic.write_text(readme, render.with_readme_block(text, render.readme_block(root.parent)))
        print(f"rewrote the verdict table of {readme}")
    print(f"wrote {out / 'report.md'}, report.json" + "".join(f", {p.name}" for p in plots))
    for c in rep["claims"]:
        print(f"  {c['id']}: {c['verdict']}")
    return 0
