"""`pmfsm schema`: the JSON Schema of the YAML spec form, for editors."""
from __future__ import annotations

import argparse

HELP = "print the JSON Schema of YAML gait and reflex specs"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--kind", choices=("any", "gait", "reflex"), default="any",
                        help="the schema of gait specs, reflex specs, or either (default)")
    parser.add_argument("-o", "--output", metavar="FILE", help="write to FILE, not stdout")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from pmfsm.cli.compile_cmd import write_atomic
    from pmfsm.dsl.schema import dumps

    text = dumps(args.kind) + "\n"
    if args.output:
        write_atomic(Path(args.output), text)
    else:
        print(text, end="")
    return 0
