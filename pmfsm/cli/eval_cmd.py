"""`pmfsm eval`: score a checkpoint on VEL (E_v) or PER / STR (D) (pmfsm/evaluate/episodes.py),
or an exported bundle with `--bundle DIR` (its own controller drives the robots:
pmfsm/evaluate/bundle_eval.py)."""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from pmfsm.cli.argtypes import renamed, robots, seed

VIDEO_SUFFIXES = (".mp4", ".mkv", ".mov")  # containers for imageio-ffmpeg's libx264
PLOT_SUFFIXES = (".png", ".pdf", ".svg")  # matplotlib's Agg/PDF/SVG backends, no extras
HELP = "evaluate a checkpoint on a test task: capped distance D, falls, success, E_v"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("checkpoint", type=Path, nargs="?",
                        help="the checkpoint to score (or --bundle; with --bundle, the "
                             "bundle's own checkpoint to compare it with, episode by episode)")
    parser.add_argument("--bundle", type=Path, metavar="DIR",
                        help="score a `pmfsm export` bundle instead: its numpy/ONNX controller "
                             "drives the robots, at the task's control rate")
    parser.add_argument("--task", required=True,
                        help="a stock test task (vel, per, str) or a task YAML; its `metric:` "
                             "says how episodes are scored")
    parser.add_argument("--episodes", type=robots, default=10)
    parser.add_argument("--scenario-seed", type=seed, default=0, metavar="S",
                        help="scenario seed S: episode k's scenario is drawn from (10000 + S, "
                        "k) alone, so evals of different lengths share their first episodes")
    renamed(parser, "--scenario-seed", "--seed")
    parser.add_argument("--video", type=Path, metavar="FILE.mp4",
                        help="render episode 0 offscreen (MUJOCO_GL=egl unless set)")
    parser.add_argument("--plot-feet", type=Path, metavar="FILE.png",
                        help="plot the robot's second leg's foot trajectory (the "
                             "quadrupeds' FR) of episode 0 in the hip frame")
    parser.add_argument("--robot", metavar="NAME|PATH",
                        help="a robot file in place of the checkpoint's (same leg count)")
    parser.add_argument("--json", type=Path, metavar="FILE", help="write the result as JSON")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar on stderr (off anyway when it is no terminal)")
    parser.add_argument("--stochastic", action="store_true",
                        help="sample each action from the policy's Gaussian, as in training "
                        "(seeded by the scenario seed), not its mean: a diagnostic; Table I "
                        "scores the deterministic policy")
    swap = parser.add_mutually_exclusive_group()
    swap.add_argument("--reflex", action="append", dest="reflexes", metavar="FILE",
                      help="run these reflex specs (repeat) in place of the ones the "
                      "checkpoint trained with, compiled with its stored gait: an ablation "
                      "(FSM agents; the JSON says reflexes_swapped), not a Table I figure")
    swap.add_argument("--no-reflexes", action="store_const", const=[], dest="reflexes",
                      help="run the checkpoint's FSM with no reflexes (an ablation, as --reflex)")


def _check_gl_backend() -> None:
    """Import mujoco (and its GL binding) now, so a missing backend is one clear message."""
    from pmfsm.errors import UserError

    backend = os.environ.get("MUJOCO_GL")
    try:
        import mujoco  # noqa: F401  (imports the MUJOCO_GL backend's bindings)
    except Exception as exc:  # PyOpenGL raises AttributeError/ImportError for a missing lib
        hint = ("apt-get install -y libosmesa6" if backend == "osmesa" else
                "use MUJOCO_GL=egl (works without a GPU through Mesa) or osmesa")
        raise UserError(f"MUJOCO_GL={backend}: the OpenGL backend cannot be loaded "
                        f"({type(exc).__name__}: {str(exc)[:120]})", hint=hint) from None


def _check_outputs(args: argparse.Namespace) -> None:
    """Every file eval will write, checked before the evaluation runs (minutes)."""
    import importlib.util

    from pmfsm.cli.paths import check_output_file
    from pmfsm.errors import UsageError

    for flag, path, suffixes, module in (("--json", args.json, (".json",), None),
                                         ("--video", args.video, VIDEO_SUFFIXES, "imageio"),
                                         ("--plot-feet", args.plot_feet, PLOT_SUFFIXES,
                                          "matplotlib")):
        if path is None:
            continue
        check_output_file(path, flag, suffixes)
        if module and importlib.util.find_spec(module) is None:
            raise UsageError(f"{flag} needs the Python package {module}, not installed")


def _check_budget(args: argparse.Namespace) -> None:
    """The episodes' memory and physics work, before anything is built."""
    from pmfsm.budget import check_memory
    from pmfsm.envs.task import load_task
    from pmfsm.evaluate.episodes import task_work

    check_memory("--episodes", args.episodes)
    task_work(load_task(args.task), args.episodes, "pmfsm eval")


def _bundle_result(args: argparse.Namespace) -> dict:
    from pmfsm.errors import UsageError

    if (args.video is not None or args.plot_feet is not None or args.stochastic
            or args.reflexes is not None):
        raise UsageError("--video, --plot-feet, --stochastic, --reflex and --no-reflexes "
                         "score a checkpoint; drop them "
                         "with --bundle (a bundle's policy is its deterministic action)")
    if args.checkpoint is not None and not args.checkpoint.exists():
        raise UsageError(f"no checkpoint at {args.checkpoint}")
    _check_outputs(args)
    from pmfsm.deploy import load_bundle

    load_bundle(args.bundle)  # a bad bundle refused before mujoco starts
    _check_budget(args)
    from pmfsm.evaluate.bundle_eval import evaluate_bundle
    from pmfsm.report.bundle_difference import compare_with_checkpoint

    if args.checkpoint is not None:  # both on the same scenarios, compared per episode
        from pmfsm.train.checkpoint import load_checkpoint

        load_checkpoint(args.checkpoint)
        return compare_with_checkpoint(args.bundle, args.checkpoint, args.task,
                                       episodes=args.episodes, seed=args.scenario_seed,
                                       json_path=args.json, progress=not args.no_progress)
    return evaluate_bundle(args.bundle, args.task, episodes=args.episodes,
                           seed=args.scenario_seed, json_path=args.json,
                           progress=not args.no_progress)


def _print_difference(r: dict) -> None:
    d, ck, n = r["difference"], r["checkpoint"]["summary"], r["num_episodes"]
    print(f"  checkpoint on the same scenarios: {ck['metric']} = {ck['value']:.3f} {ck['unit']}"
          f"   falls {ck['falls']}/{n}   D {ck['distance_capped_mean']:.2f} m capped")
    # dD: capped D of the bundle minus the checkpoint's, same scenario (m; 0.1 mm printed)
    print(f"  bundle - checkpoint, per episode: mean dD {d['mean']:+.4f} m, "
          f"{d['confidence']:.0%} bootstrap interval [{d['ci_low']:+.4f}, {d['ci_high']:+.4f}] m;"
          f" max |dD| {d['max_abs']:.4f} m; {d['within_1mm']}/{n} within 1 mm")


def _swapped(r: dict) -> str:
    if not r.get("reflexes_swapped"):
        return ""
    return f", reflexes swapped to {', '.join(r['reflexes']) or 'none'}"


def run(args: argparse.Namespace) -> int:
    from pmfsm.errors import UsageError

    if args.bundle is not None:
        r = _bundle_result(args)
    else:
        if args.checkpoint is None:
            raise UsageError("pass a checkpoint to score, or --bundle DIR")
        if not args.checkpoint.exists():
            raise UsageError(f"no checkpoint at {args.checkpoint}")
        _check_outputs(args)
        from pmfsm.train.checkpoint import load_checkpoint

        ckpt = load_checkpoint(args.checkpoint)  # a bad one refused before mujoco/GL start
        _check_budget(args)
        if args.video is not None:
            os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is first imported
            _check_gl_backend()
        from pmfsm.evaluate.episodes import evaluate

        r = evaluate(ckpt, args.task, episodes=args.episodes, seed=args.scenario_seed,
                     video=args.video, plot_feet=args.plot_feet, json_path=args.json,
                     robot=args.robot, stochastic=args.stochastic, reflexes=args.reflexes,
                     progress=not args.no_progress)
    s, n = r["summary"], r["num_episodes"]
    what = f"bundle {r['bundle']} at {r['control_hz']} Hz" if "bundle" in r else \
        f"{r['trained_frames']} frames"
    print(f"{r['agent']} ({r['train_task']}, {what}) on {r['task']}, "
          f"robot {r.get('robot', 'a1')}, "
          f"{n} episode{'s' if n != 1 else ''}, scenario seed {r['scenario_seed']}"
          f"{', stochastic policy' if r.get('policy') == 'stochastic' else ''}"
          f"{_swapped(r)}:")
    print(f"  {s['metric']} = {s['value']:.3f} {s['unit']}   falls {s['falls']}/{n}   "
          f"success {s['success_rate']:.0%}")
    print(f"  D {s['distance_mean']:.2f} m (capped {s['distance_capped_mean']:.2f} of "
          f"{s['target_distance_mean']:.2f} m, overshoot {s['overshoot_mean']:.2f} m)   "
          f"E_v {s['velocity_error_mean']:.3f} m/s instantaneous, "
          f"{s['velocity_error_stride_mean']:.3f} stride-averaged")
    if s.get("standing_steps_mean"):
        print(f"  E_v counts {s['standing_steps_mean']:.0f} steps per episode (mean) after an "
              "early end as the robot standing still")
    if s.get("nonfinite"):
        print(f"  warning: {s['nonfinite']} episode(s) ended on a non-finite action, "
              "observation or reward (a broken policy, e.g. NaN weights); counted as falls",
              file=sys.stderr)
    if "difference" in r:
        _print_difference(r)
    if s["reflex_firings_per_episode"]:
        fired = ", ".join(f"{k} {v:.2f}" for k, v in s["reflex_firings_per_episode"].items())
        print(f"  reflex firings per episode: {fired}; time in a reflex "
              f"{s['reflex_time_fraction_mean']:.1%}")
    for key in ("video", "plot_feet"):
        if key in r:
            print(f"  {key.replace('_', ' ')}: {r[key]}")
    if args.json:
        print(f"  json: {args.json}")
    return 0
