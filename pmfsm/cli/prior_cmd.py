"""`pmfsm prior`: score an agent's prior open-loop (constant rho, no feedback, no
policy), one point or a grid over the rho box, and report the best point."""
from __future__ import annotations

import argparse
from pathlib import Path

from pmfsm.cli.argtypes import positive_int, renamed, seed_list
from pmfsm.train.config import AGENTS  # light: pydantic only

HELP = "score an agent's prior open-loop (constant rho, no policy): a grid search over rho"


def _rho(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or not all(-1.0 <= v <= 1.0 for v in values):
        raise argparse.ArgumentTypeError(
            f"expected three raw values in [-1, 1] as f,A,h (e.g. 0,0.5,-1), got {text!r}")
    return values


def _spec_entry(given: str) -> dict:
    """{path, sha256} of a spec file argument (sha256 None for a stock name, say "trot")."""
    from pmfsm.experiment.values import sha256

    return {"path": given, "sha256": sha256(given) if Path(given).is_file() else None}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--agent", required=True, choices=AGENTS,
                        help="whose prior: the PMTG agents run the TG, the PM-FSM agents the FSM")
    parser.add_argument("--task", required=True, help="a test task (vel, per, str) or a task YAML")
    parser.add_argument("--gait", help="gait spec (FSM agents) or TG spec (PMTG agents); "
                        "default the stock one")
    parser.add_argument("--reflex", action="append", dest="reflexes", metavar="FILE",
                        help="reflex spec (pmfsm-reflex; repeat; default: the stock ones)")
    parser.add_argument("--levels", type=positive_int, default=3,
                        help="grid levels per variable: levels^3 points in [-1, 1]^3 (default 3)")
    parser.add_argument("--rho", type=_rho, help="score one point f,A,h (raw, in [-1, 1]) "
                        "instead of a grid")
    parser.add_argument("--episodes", type=positive_int, default=16,
                        help="episodes per scenario seed and point (default 16)")
    parser.add_argument("--scenario-seeds", type=seed_list, default=(0,), metavar="S,S",
                        help="scenario seeds S (scenarios drawn with 10000 + S): '0,1' or a "
                        "range '0-4' (default 0)")
    renamed(parser, "--scenario-seeds", "--seeds", "--seed")
    parser.add_argument("--json", type=Path, metavar="FILE", help="write every point as JSON")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar on stderr (off anyway when it is no terminal)")


def run(args: argparse.Namespace) -> int:
    import json
    import shlex
    import sys

    import torch

    from pmfsm import atomic
    from pmfsm.cli.paths import check_output_file
    from pmfsm.errors import UsageError
    from pmfsm.provenance import provenance
    from pmfsm.evaluate import openloop

    if args.reflexes and args.agent != "pmfsm-reflex":
        raise UsageError(f"--reflex needs --agent pmfsm-reflex (agent {args.agent} runs none)")
    if args.rho is None and not 2 <= args.levels <= openloop.MAX_LEVELS:
        raise UsageError(f"--levels must be 2..{openloop.MAX_LEVELS} (levels^3 points)")
    if args.json is not None:
        check_output_file(args.json, "--json")
    from pmfsm.budget import check_memory
    from pmfsm.envs.task import load_task
    from pmfsm.evaluate.episodes import task_work

    # the grid, and the nominal point even levels miss (openloop.search)
    points = 1 if args.rho is not None else args.levels ** 3 + (args.levels % 2 == 0)
    check_memory("--episodes", args.episodes)
    task_work(load_task(args.task), args.episodes, "pmfsm prior",
              runs=points * len(args.scenario_seeds))
    torch.set_num_threads(1)
    from pmfsm import progress

    bar = progress.bar(points * len(args.scenario_seeds), f"prior {args.agent}", unit="run",
                       show=not args.no_progress)
    if args.rho is not None:
        from pmfsm.envs import make_env

        s = openloop.score_point(make_env, args.task, args.agent, args.rho, args.episodes,
                                 args.scenario_seeds, args.gait, args.reflexes, bar=bar)
        result = {"task": args.task, "agent": args.agent, "points": [s], "best": s,
                  "nominal": None, "scenario_scheme": openloop.SCENARIO_SCHEME}
        print(f"rho {openloop._fmt(args.rho)}  {openloop._line(s)}")
    else:
        result = openloop.search(args.task, args.agent, args.levels, args.episodes,
                                 args.scenario_seeds, args.gait, args.reflexes, log=print,
                                 bar=bar)
        b, n = result["best"], result["nominal"]
        print(f"best    rho {openloop._fmt(b['rho_raw'])}  {openloop._line(b)}")
        print(f"nominal rho {openloop._fmt(n['rho_raw'])}  {openloop._line(n)}")
    bar.close()
    result["command"] = "pmfsm prior " + shlex.join(sys.argv[2:])  # quoted: one word a path
    # the spec files it ran, by path and content: which arm's prior it is
    result["gait"] = None if args.gait is None else _spec_entry(args.gait)
    result["reflexes"] = [_spec_entry(r) for r in args.reflexes or []]
    result["provenance"] = provenance()
    if args.json is not None:
        atomic.write_text(args.json, json.dumps(result, indent=2) + "\n")
    return 0
