"""`pmfsm lsp`: the spec language's Language Server (stdio), for editors (docs/editor.md)."""
from __future__ import annotations

import argparse

HELP = "the language server for .fsm and YAML specs, over stdio (for editors; pip install -e '.[lsp]')"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--stdio", action="store_true",
                        help="talk LSP over stdin/stdout (the default and only transport; "
                        "accepted because editors pass it)")


def run(args: argparse.Namespace) -> int:
    from pmfsm.errors import UsageError

    try:
        import lsprotocol  # noqa: F401
        import pygls  # noqa: F401
    except ImportError as err:
        raise UsageError(f"pmfsm lsp needs {err.name}, which is not installed",
                         hint="pip install -e '.[lsp]' (pygls and lsprotocol)") from None
    from pmfsm import bytecode

    bytecode.install()  # the compiler's modules: bytecode cached as for compile --check
    from pmfsm.lsp.server import serve

    serve()
    return 0
