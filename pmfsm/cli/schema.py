"""`pmfsm schema`: the JSON Schema of the YAML spec form, for editors."""
from __future__ import annotations

import argparse

HELP = "print the JSON Schema of YAML gait and reflex specs"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--kind", choices=("any", "gait", "reflex", "experiment"), default="any",
                        help="the schema of gait specs, reflex specs, either (default), or "
                        "experiment files (docs/experiments.md)")
    parser.add_argument("-o", "--output", metavar="FILE", help="write to FILE, not stdout")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from pmfsm.cli.compile_cmd import write_atomic
    from pmfsm.dsl.schema import dumps

    if args.kind == "experiment":  # the pydantic model's own schema: one home for its keys
        import json

        from pmfsm.experiment.spec import Experiment

        schema = Experiment.model_json_schema()
        schema["properties"].pop("source", None)  # set by the loader, never written
        text = json.dumps(schema, indent=2) + "\n"
    else:
        text = dumps(args.kind) + "\n"
    if args.output:
        write_atomic(Path(args.output), text)
    else:
        print(text, end="")
    return 0
