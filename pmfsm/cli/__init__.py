"""`pmfsm` command line: one module per subcommand under `pmfsm.cli`.

Each subcommand module defines `HELP` (one line), `add_arguments(parser)` and
`run(args) -> int` (the exit code). Modules import nothing heavy at top level (no torch,
no mujoco): `pmfsm compile --check` must start as fast as lark and pydantic allow, so
heavy imports live inside `run`.

Exit codes: 0 success, 1 errors in the input (a bad spec, a corrupt checkpoint),
2 usage errors (unknown flag, missing file). Errors meant for people are `UserError`s and
print without a traceback.
"""
from __future__ import annotations

import argparse
import importlib
import sys

from pmfsm.errors import UserError

# name -> module under pmfsm.cli (order is the order of `pmfsm --help`)
SUBCOMMANDS = {
    "compile": "compile_cmd",
    "graph": "graph",
    "schema": "schema",
    "fmt": "fmt",
    "demo": "demo",
    "bench": "bench",
    "train": "train",
    "eval": "eval_cmd",
    "table": "table",
}


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The full parser, or (with `only`) one holding just that subcommand, so that
    `pmfsm compile --check` does not pay for importing every other subcommand."""
    parser = argparse.ArgumentParser(
        prog="pmfsm",
        description="Policies Modulating Finite State Machines for legged locomotion.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, module_name in SUBCOMMANDS.items():
        if only is not None and name != only:
            continue
        try:
            module = importlib.import_module(f"pmfsm.cli.{module_name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"pmfsm.cli.{module_name}":
                continue  # subcommand not built yet
            raise
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    only = argv[0] if argv and argv[0] in SUBCOMMANDS else None
    parser = build_parser(only)
    args = parser.parse_args(argv)  # exits 2 on usage errors
    try:
        code = args._run(args)
    except UserError as err:
        print(err.render(), file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    return int(code or 0)


if __name__ == "__main__":  # python -m pmfsm.cli
    sys.exit(main())
