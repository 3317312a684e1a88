"""`pmfsm export`: a checkpoint -> a deployable bundle folder (pmfsm/export/bundle.py)."""
from __future__ import annotations

import argparse
import importlib.util
from pathlib import Path

HELP = "export a checkpoint as a deployable bundle: the whole controller as one ONNX graph, manifest"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("checkpoint", type=Path)
    parser.add_argument("--out", type=Path, required=True, metavar="DIR",
                        help="the bundle folder to create (must not exist, or be empty)")
    parser.add_argument("--control-hz", type=float, default=None, metavar="HZ",
                        help="the rate the robot steps the controller at, baked into the graph "
                             "(default: the trained rate)")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress on stderr (off anyway when it is no terminal)")


def run(args: argparse.Namespace) -> int:
    from pmfsm.cli.paths import check_output_dir
    from pmfsm.errors import UsageError

    if not args.checkpoint.exists():
        raise UsageError(f"no checkpoint at {args.checkpoint}")
    check_output_dir(args.out, "--out")
    if args.out.is_dir() and any(args.out.iterdir()):
        raise UsageError(f"--out {args.out}: exists and is not empty",
                         hint="pass a new folder; an existing bundle is never overwritten")
    for module in ("onnx", "onnxruntime"):
        if importlib.util.find_spec(module) is None:
            raise UsageError(f"pmfsm export needs the Python package {module}, not installed",
                             hint="pip install 'pmfsm[deploy]'")
    from pmfsm import progress
    from pmfsm.export.bundle import export

    with progress.ticking(f"export {args.checkpoint.name}", show=not args.no_progress):
        data = export(args.checkpoint, args.out, control_hz=args.control_hz)
    src = data["source"]
    print(f"{data['agent']} ({src['task']}, {src['frames']} frames) -> {args.out}")
    print(f"  {data['graph']['file']}, manifest.json; {data['control']['hz']:g} Hz "
          f"(trained at {data['control']['trained_hz']:g}), {len(data['robot']['joints'])} "
          f"joints; checkpoint sha256 {src['sha256'][:12]}")
    return 0
