"""`pmfsm graph`: the compiled FSM as a Mermaid or Graphviz diagram, reflex edges included."""
from __future__ import annotations

import argparse

HELP = "draw a compiled gait FSM (with its reflexes) as Mermaid or Graphviz dot"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("spec", metavar="SPEC", help="a gait spec (.fsm, .yaml)")
    parser.add_argument("--format", choices=("mermaid", "dot"), default="mermaid")
    parser.add_argument("--reflex", action="append", default=[], metavar="REFLEX",
                        help="add a reflex spec (repeatable)")
    parser.add_argument("-o", "--output", metavar="FILE", help="write to FILE, not stdout")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from pmfsm.cli.compile_cmd import write_atomic
    from pmfsm.dsl import compile_file, graph

    fsm = compile_file(args.spec, reflexes=args.reflex)
    text = graph.mermaid(fsm) if args.format == "mermaid" else graph.dot(fsm)
    if args.output:
        write_atomic(Path(args.output), text)
    else:
        print(text, end="")
    return 0
