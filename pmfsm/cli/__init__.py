"""`pmfsm` command line: one module per subcommand under `pmfsm.cli`.

Each subcommand module defines `HELP` (one line), `add_arguments(parser)` and
`run(args) -> int` (the exit code). Modules import nothing heavy at top level (no torch,
no mujoco): `pmfsm compile --check` must start as fast as lark and pydantic allow, so
heavy imports live inside `run`.

Exit codes: 0 success, 1 errors in the input (a bad spec, a corrupt checkpoint, an
unreadable file), 2 usage errors (unknown flag, bad flag value, missing file), 70 an
internal error (a one-line message; PMFSM_DEBUG=1 shows the traceback), 130/143 stopped by
SIGINT/SIGTERM (at every stage, with `error: interrupted by SIGTERM (...)`: pmfsm.signals),
141 stdout closed early (`pmfsm demo | head -1`, silent). Errors meant
for people are `UserError`s and print without a traceback.

Old spellings stay as one-line errors that name what replaced them: a renamed flag
(`argtypes.renamed`, exit 2) and a removed subcommand (`REMOVED`, exit 1).
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys

from pmfsm.errors import UserError

EXIT_INTERNAL = 70  # EX_SOFTWARE (sysexits.h): a bug in pmfsm
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE, what a shell reports for a killed writer

# what a signal during a command's set-up says, where docs promise more than its name
SETUP_STAGE = {"train": "before training started, nothing written"}  # docs/training.md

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
    "prior": "prior_cmd",
    "export": "export_cmd",
    "robustness": "robustness",
    "experiment": "experiment",
    "lsp": "lsp",
    "robot": "robot",
}

# removed subcommand -> what to do instead (docs/experiments.md replaced both)
REMOVED = {
    "sweep": "declare the arms in an experiment file and run `pmfsm experiment run FILE`",
    "table": "declare the arms in an experiment file and run `pmfsm experiment report FILE`",
}


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The full parser, or (with `only`) one holding just that subcommand, so that
    `pmfsm compile --check` does not pay for importing every other subcommand. A
    subcommand module that fails to import is an error, never a hidden subcommand."""
    parser = argparse.ArgumentParser(
        prog="pmfsm",
        description="Policies Modulating Finite State Machines for legged locomotion.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, module_name in SUBCOMMANDS.items():
        if only is not None and name != only:
            continue
        module = importlib.import_module(f"pmfsm.cli.{module_name}")
        # help= is %-formatted by argparse (a "50 % impulse" broke `pmfsm --help`), description not
        p = sub.add_parser(name, help=module.HELP.replace("%", "%%"), description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def _quiet_stdout() -> None:
    """stdout's reader went away (`pmfsm demo | head -1`): drop what is left to write."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


def _os_error(err: OSError) -> str:
    where = " -> ".join(str(f) for f in (err.filename, err.filename2) if f is not None)
    return f"error: {err.strerror or err}" + (f": {where}" if where else "")


def main(argv: list[str] | None = None) -> int:
    """Run one subcommand; every outcome is a message and an exit code, never a traceback
    (set PMFSM_DEBUG=1 to get the traceback of an internal error)."""
    from pmfsm import signals

    argv = sys.argv[1:] if argv is None else argv
    only = argv[0] if argv and argv[0] in SUBCOMMANDS else None
    try:
        if argv[:1] and argv[0] in REMOVED:
            raise UserError(f"`pmfsm {argv[0]}` was removed; {REMOVED[argv[0]]} "
                            "(docs/experiments.md)")
        with signals.handling(signals.interrupt):  # every stage: a message, never silence
            signals.stage(SETUP_STAGE.get(only, f"pmfsm {only}" if only else ""))
            args = build_parser(only).parse_args(argv)  # exits 2 on usage errors
            code = int(args._run(args) or 0)
            sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return code
    except UserError as err:
        print(err.render(), file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        _quiet_stdout()
        return EXIT_BROKEN_PIPE
    except OSError as err:  # a file the command reads or writes
        print(_os_error(err), file=sys.stderr)
        return 1
    except Exception as err:  # a bug: one line, the traceback on request
        if os.environ.get("PMFSM_DEBUG"):
            raise
        text = " ".join(str(err).split())[:200]
        print(f"internal error: {type(err).__name__}: {text}\n"
              "  hint: rerun with PMFSM_DEBUG=1 to see the traceback, and report it",
              file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":  # python -m pmfsm.cli
    sys.exit(main())
