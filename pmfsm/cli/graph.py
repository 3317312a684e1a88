"""`pmfsm graph`: the compiled FSM as a Mermaid or Graphviz diagram, reflex edges included."""
from __future__ import annotations

import argparse

HELP = "draw a compiled gait FSM (with its reflexes) as Mermaid or Graphviz dot"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from pmfsm import assets

    parser.add_argument("spec", metavar="SPEC", help="a gait spec (.fsm, .yaml) or a stock "
                        "gait by name (" + ", ".join(assets.stock_names("gait")) + ")")
    parser.add_argument("--format", choices=("mermaid", "dot"), default="mermaid")
    parser.add_argument("--reflex", action="append", default=[], metavar="REFLEX",
                        help="add a reflex spec (repeatable)")
    parser.add_argument("-o", "--output", metavar="FILE", help="write to FILE, not stdout")
    parser.add_argument("--highlight", metavar="CODE",
                        help="draw in red the counterexample of the model checker's "
                        "diagnostic CODE (E401, E402, E403: `pmfsm compile --check`)")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from pmfsm.cli.compile_cmd import write_atomic
    from pmfsm.dsl import compile_file, graph

    if args.output:
        from pmfsm.cli.paths import check_not_an_input

        check_not_an_input(args.output, [args.spec, *args.reflex], "-o/--output")
    fsm = compile_file(args.spec, reflexes=args.reflex)
    edges = highlighted(args) if args.highlight else set()
    text = graph.mermaid(fsm, edges) if args.format == "mermaid" else graph.dot(fsm, edges)
    if args.output:
        write_atomic(Path(args.output), text)
    else:
        print(text, end="")
    return 0


def highlighted(args: argparse.Namespace) -> set[tuple[str, str]]:
    """The diagram edges of the trace of the first `args.highlight` diagnostic."""
    from pmfsm.dsl import graph, loader, properties
    from pmfsm.dsl.compile import compile_gait
    from pmfsm.errors import UsageError

    checked = loader.check(args.spec, tuple(args.reflex))
    fsm = compile_gait(checked.spec, checked.reflexes, checked.resolved)
    found, _ = properties.check(fsm, checked.spec, checked.reflexes)
    traced = [d for d in found if d.code == args.highlight.upper() and d.trace]
    if not traced:
        raise UsageError(f"{args.spec}: the model checker reports no {args.highlight} with a "
                         "counterexample", hint="codes with traces: E401, E402, E403; run "
                         "`pmfsm compile --check` to see what it reports")
    return graph.trace_edges(traced[0].trace)
