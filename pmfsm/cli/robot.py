"""`pmfsm robot init MODEL.xml [--out robot.yaml]`: propose a robot file from a MuJoCo model."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

HELP = "robot files: `robot init MODEL.xml` proposes one from a MuJoCo model (guesses marked)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="robot_command", metavar="ACTION", required=True)
    init = sub.add_parser("init", help="walk MODEL.xml and write a robot file for it",
                          description="Walk the model (trunk, legs, joints, actuators, feet), "
                          "write a robot file with every guess marked in a comment, and load it "
                          "as pmfsm will (every check of docs/robots.md).")
    init.add_argument("model", type=Path, metavar="MODEL.xml",
                      help="the MJCF (a scene with a geom named 'floor', as pmfsm runs it)")
    init.add_argument("--out", type=Path, default=Path("robot.yaml"),
                      help="the robot file to write (default %(default)s; its `mjcf:` is "
                      "relative to it)")
    init.add_argument("--force", action="store_true", help="replace an existing --out")


def run(args: argparse.Namespace) -> int:
    from pmfsm import atomic
    from pmfsm.envs.robot import load_model
    from pmfsm.envs.robot_init import propose
    from pmfsm.envs.robot_spec import parse_robot
    from pmfsm.errors import UserError

    out: Path = args.out
    if out.exists() and not args.force:
        raise UserError(f"{out} exists", hint="pass --force to replace it, or another --out")
    if out.parent and not out.parent.is_dir():
        raise UserError(f"--out {out}: no folder {out.parent}")
    text, guesses = propose(args.model, out)
    robot = parse_robot(text, str(out))
    load_model(robot)  # every check a robot file gets; a RobotError is located in `text`
    atomic.write_text(out, text)
    print(f"wrote {out}: robot {robot.name} with legs {' '.join(robot.leg_names)}; "
          f"{len(guesses)} guesses marked in its comments; loaded and checked (names, one "
          "part per leg, position servos, leg lengths, home pose on the ground)",
          file=sys.stderr)
    return 0
