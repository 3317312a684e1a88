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
    """Each file on its own: one that cannot be read or parsed is reported, the others are
    still formatted. Exit 2 if a file could not be read, else 1 if one is bad (or, with
    --check, not formatted), else 0."""
    from pathlib import Path

    from pmfsm import atomic
    from pmfsm.dsl import diagnostics as dg
    from pmfsm.dsl.fmt import format_text
    from pmfsm.dsl.loader import Unreadable, display, read_text

    status = 0
    for spec in args.specs:
        path = Path(spec)
        try:
            if path.suffix != ".fsm":
                raise Unreadable("E011", "fmt formats .fsm files only", spec)
            text = read_text(path)
        except Unreadable as err:
            print(err.render(), file=sys.stderr)
            status = 2
            continue
        except dg.SpecError as err:  # binary, not UTF-8, too large
            print(dg.render_all(err.diagnostics, err.sources), file=sys.stderr)
            status = max(status, 1)
            continue
        formatted, diagnostics = format_text(text, display(path))
        if formatted is None:
            print(dg.render_all(diagnostics, {display(path): text}), file=sys.stderr)
            status = max(status, 1)
        elif formatted != text and args.check:
            print(f"would reformat {spec}", file=sys.stderr)
            status = max(status, 1)
        elif formatted != text:
            atomic.write_text(path, formatted)  # keeps the file's mode; through a symlink
            print(f"reformatted {spec}", file=sys.stderr)
    return status
