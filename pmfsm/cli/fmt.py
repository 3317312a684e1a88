"""`pmfsm fmt`: rewrite `.fsm` specs in canonical form, comments kept."""
from __future__ import annotations

import argparse
import sys

HELP = "format .fsm specs canonically (comments kept); --check only reports"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("specs", nargs="+", metavar="SPEC", help=".fsm files")
    parser.add_argument("--check", action="store_true",
                        help="change nothing; exit 1 if a file is not formatted")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from pmfsm.cli.compile_cmd import write_atomic
    from pmfsm.dsl import diagnostics as dg
    from pmfsm.dsl.fmt import format_text
    from pmfsm.dsl.loader import display, read_text
    from pmfsm.errors import UsageError

    status = 0
    for spec in args.specs:
        path = Path(spec)
        if path.suffix != ".fsm":
            raise UsageError(f"{spec}: fmt formats .fsm files only")
        text = read_text(path)
        formatted, diagnostics = format_text(text, display(path))
        if formatted is None:
            print(dg.render_all(diagnostics, {display(path): text}), file=sys.stderr)
            status = 1
            continue
        if formatted == text:
            continue
        if args.check:
            print(f"would reformat {spec}", file=sys.stderr)
            status = 1
        else:
            write_atomic(path, formatted)
            print(f"reformatted {spec}", file=sys.stderr)
    return status
