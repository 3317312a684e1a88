"""`pmfsm sweep`: train and evaluate a grid of runs on Ray (pmfsm/sweep/)."""
from __future__ import annotations

import argparse
from pathlib import Path

from pmfsm.cli.argtypes import positive_float, positive_int, robots

HELP = ("train agents x tasks x seeds (x config overrides) as Ray tasks, evaluate each run, "
        "write an aggregate (IQM, 95 % CI); re-running skips finished runs, resumes the rest")


def _list(text: str) -> list[str]:
    return [t.strip() for t in text.split(",") if t.strip()]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", nargs="?", type=Path,
                        help="sweep YAML (keys as the flags); flags given too replace its values")
    parser.add_argument("--agents", type=_list, help="comma-separated: pmtg,pmtg-contact,pmfsm,pmfsm-reflex")
    parser.add_argument("--tasks", type=_list, help="comma-separated training tasks or task YAMLs")
    parser.add_argument("--seeds", help="'0,1,2' or a range '0-4' (default 0)")
    parser.add_argument("--frames", type=positive_int, help="training budget per run (default: the config's)")
    parser.add_argument("--config", help="base hyper-parameters YAML (default configs/ppo.yaml)")
    parser.add_argument("--set", action="append", dest="set_flags", default=[], metavar="KEY=V[,V...]",
                        help="config override, its values alternatives of the grid "
                             "(learning_rate=3e-4,1e-4; collector.processes=2; gait.file=F; "
                             "reflex.file=A+B); repeat for more keys")
    parser.add_argument("--episodes", type=robots, help="evaluation episodes per test task (default 10)")
    parser.add_argument("--out", help="sweep folder (runs, aggregate.json, aggregate.md)")
    parser.add_argument("--cpus-per-run", type=positive_float, help="Ray CPUs one run reserves (default 2)")
    parser.add_argument("--address", help="Ray cluster (ray://host:10001 or host:6379; default "
                        "$RAY_ADDRESS, else a local Ray on this machine's cores)")


def run(args: argparse.Namespace) -> int:
    import os

    from pmfsm.errors import UsageError
    from pmfsm.sweep.spec import load_spec, parse_set_flags
    from pmfsm.train.distributed import check_reachable, require_ray

    require_ray("`pmfsm sweep`")  # before the sweep folder is touched

    flags = {"agents": args.agents, "tasks": args.tasks, "seeds": args.seeds,
             "frames": args.frames, "config": args.config, "episodes": args.episodes,
             "out": args.out, "cpus_per_run": args.cpus_per_run, "address": args.address,
             "set": parse_set_flags(args.set_flags) or None}
    spec = load_spec(args.file, flags)
    if spec.out is None:
        raise UsageError("no output folder", hint="give --out DIR (or `out:` in the sweep file)")
    from pmfsm.cli.paths import check_output_dir

    check_output_dir(spec.out, "--out")  # a file there: a usage error before any run starts
    from pmfsm.envs.run_spec import resolve_run
    from pmfsm.sweep.runs import spec_files
    from pmfsm.sweep.spec import grid

    # every distinct run resolved once here (pmfsm.envs.run_spec: the stock defaults and
    # the agent/reflex rule), so a bad task, spec or combination fails before Ray starts
    for key in {(r.agent, r.task, spec_files(r)[0], tuple(spec_files(r)[1])) for r in grid(spec)}:
        agent, task, gait, reflexes = key
        resolve_run(agent, task, gait, list(reflexes) or None)
    check_reachable(spec.address or os.environ.get("RAY_ADDRESS"))  # seconds, not Ray's minutes
    from pmfsm.sweep.driver import run_sweep

    return run_sweep(spec, Path(spec.out))
