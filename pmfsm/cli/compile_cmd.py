"""`pmfsm compile`: check gait specs and compile them into FSM tables.

Imports only the DSL (lark, pydantic, yaml): never torch or mujoco, so that
`pmfsm compile --check` is quick enough for a pre-commit hook.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

HELP = "check gait and reflex specs and compile gaits into FSM tables"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from pmfsm import bytecode

    bytecode.install()  # before the front end's modules: no compile from source each run
    from pmfsm import assets
    from pmfsm.cli.argtypes import positive_float, positive_int

    parser.add_argument("specs", nargs="+", metavar="SPEC",
                        help="gait specs (.fsm, .yaml) or stock gaits by name ("
                        + ", ".join(assets.stock_names("gait")) + "); with --check, reflex "
                        "specs too (stock: " + ", ".join(assets.stock_names("reflex")) + ")")
    parser.add_argument("--check", action="store_true",
                        help="validate only: report diagnostics, write and print nothing else")
    parser.add_argument("-o", "--output", metavar="FILE",
                        help="write the compiled table as JSON (one SPEC only)")
    parser.add_argument("--format", choices=("text", "json"), default="text",
                        help="diagnostics as text on stderr (default) or a JSON list on stdout")
    parser.add_argument("--strict", action="store_true", help="treat warnings as errors")
    parser.add_argument("--reflex", action="append", default=[], metavar="REFLEX",
                        help="add a reflex spec to every gait (repeatable)")
    parser.add_argument("--bounds", action="store_true",
                        help="print the model checker's worst-case bounds (control steps)")
    parser.add_argument("--control-hz", type=positive_float, default=None, metavar="HZ",
                        help="control rate the bounds and guards are counted at (default "
                        "40, the tasks')")
    parser.add_argument("--max-configs", type=positive_int, default=None, metavar="N",
                        help="stop the model checker after N configurations (default 100000)")


def run(args: argparse.Namespace) -> int:
    from pmfsm.dsl import diagnostics as dg
    from pmfsm.dsl import ir, loader
    from pmfsm.errors import UsageError

    if args.output and len(args.specs) != 1:
        raise UsageError("-o/--output takes exactly one SPEC",
                         hint=f"got {len(args.specs)}; compile them one at a time")
    if args.output:
        from pmfsm.cli.paths import check_not_an_input

        check_not_an_input(args.output, [*args.specs, *args.reflex], "-o/--output")
    results, diagnostics, sources, unreadable = check_all(args.specs, args.reflex)
    bounds = model_check(results, args)
    for spec, checked in results:
        if not args.check and checked.ok and isinstance(checked.spec, ir.ReflexSpec):
            file = loader.display(Path(spec))
            checked.diagnostics.append(dg.Diagnostic(
                "E011", f"{file} is a reflex spec; compile a gait with --reflex {file}", file,
                hint="or check it alone with --check"))
        diagnostics += checked.diagnostics
    failed = unreadable or dg.has_errors(diagnostics, strict=args.strict)
    if args.format == "json":
        print(dg.to_json(diagnostics))
    elif diagnostics:
        errors = sum(d.severity == "error" for d in diagnostics)
        warnings = len(diagnostics) - errors
        print(dg.render_all(diagnostics, sources), file=sys.stderr)
        print(f"{errors} error(s), {warnings} warning(s)"
              + (" (warnings are errors with --strict)" if args.strict and warnings else ""),
              file=sys.stderr)
    if args.bounds and args.format == "text":
        print("\n".join(bounds))
    if failed or args.check:
        return 2 if unreadable else 1 if failed else 0
    from pmfsm.dsl.compile import compile_gait

    for spec, checked in results:
        fsm = compile_gait(checked.spec, checked.reflexes, checked.resolved)
        if args.output:
            write_atomic(Path(args.output), fsm.to_json() + "\n")
            if args.format == "text":
                print(f"wrote {args.output} ({fsm.gait}: {len(fsm.states)} states, "
                      f"{len(fsm.reflexes)} reflex(es))", file=sys.stderr)
        elif args.format == "text":
            print(describe(fsm))
    return 0


def check_all(specs: list[str], reflexes: list[str]):
    """Check every spec, whatever happens to the others: (spec, Checked) of those read,
    every diagnostic (a file that cannot be read is one too), the sources, and whether
    some file could not be read at all (a usage error: exit 2)."""
    from pmfsm.dsl import loader
    from pmfsm.dsl.diagnostics import SpecError

    results, diagnostics, sources, unreadable = [], [], {}, False
    for spec in specs:
        try:
            checked = loader.check(spec, tuple(reflexes))
        except loader.Unreadable as err:
            diagnostics.append(err.diagnostic)
            unreadable = True
        except SpecError as err:  # binary, not UTF-8, too large
            diagnostics += err.diagnostics
            sources.update(err.sources)
        else:
            results.append((spec, checked))
            sources.update(checked.sources)
    return results, diagnostics, sources, unreadable


def model_check(results, args) -> list[str]:
    """Run the model checker (pmfsm.dsl.properties) on every gait that passed validation;
    its diagnostics join the gait's. Returns the bounds' text, one block per gait."""
    from pmfsm.dsl import modelcheck, properties
    from pmfsm.errors import UsageError

    hz = args.control_hz if args.control_hz is not None else modelcheck.DEFAULT_CONTROL_HZ
    limit = args.max_configs if args.max_configs is not None else modelcheck.MAX_CONFIGS
    if hz <= 0 or limit < 1:
        raise UsageError("--control-hz and --max-configs must be > 0")
    _check_search_memory(limit)
    out = []
    for _, checked in results:
        fsm, bounds = properties.prove(checked, hz, limit, show_progress=True)
        if bounds is not None:
            with_ = " with " + ", ".join(r.id for r in bounds.model.reflexes) \
                if fsm.reflexes else ""
            out.append(bounds.text(f"{fsm.gait} ({checked.spec.source}){with_}"))
    return out


def _check_search_memory(limit: int) -> None:
    """A --max-configs whose search cannot fit in memory, refused before it starts."""
    from pmfsm.budget import available_bytes
    from pmfsm.dsl import modelcheck
    from pmfsm.errors import UsageError

    need, have = limit * modelcheck.BYTES_PER_CONFIG, available_bytes()
    if have is not None and need > have:
        raise UsageError(
            f"--max-configs {limit}: the search could hold about {need / 2**30:.1f} GiB "
            f"({modelcheck.BYTES_PER_CONFIG} bytes per configuration); this machine has "
            f"{have / 2**30:.1f} GiB available",
            hint=f"at most about {have // modelcheck.BYTES_PER_CONFIG} fit here; a spec "
            "that needs that many is better split (fewer reflexes at once)")


def write_atomic(path: Path, text: str) -> None:
    """`-o FILE` of compile, graph and schema: into an existing folder (else a usage
    error), through pmfsm.atomic (nothing half-written, the umask's mode)."""
    from pmfsm import atomic
    from pmfsm.errors import UsageError

    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise UsageError(f"{path}: the folder {folder} does not exist")
    atomic.write_text(path, text)


def describe(fsm) -> str:
    """The compiled table, readably."""
    from pmfsm.dsl.expr import to_text
    from pmfsm.dsl.graph import trigger_text

    width = max(len(s.name) for s in fsm.states) + 2
    cols = [max(len(leg), len("retraction")) + 2 for leg in fsm.legs]
    lines = [f"{fsm.gait} ({fsm.source}): legs {' '.join(fsm.legs)}, {len(fsm.states)} states, "
             f"start {fsm.start}", ""]
    header = "state".ljust(width) + "".join(l.ljust(w) for l, w in zip(fsm.legs, cols))
    lines.append("  " + header + "exit".ljust(17) + "next")
    for s in fsm.states:
        row = s.name.ljust(width) + "".join(s.phases[l].ljust(w) for l, w in zip(fsm.legs, cols))
        lines.append("  " + row + s.exit.ljust(17) + s.next)
    d, m = fsm.durations, fsm.modulation
    lines += ["", "durations  " + ", ".join(f"{k} {v:g}" for k, v in d.items()),
              "modulation " + ", ".join(f"{k} [{r.min:g}, {r.max:g}] {u}" for (k, r), u
                                        in zip(m.items(), ("Hz", "rad", "m"))),
              f"tolerance {fsm.tolerance:g} rad, timeout {fsm.timeout:g} x ideal steps, "
              f"feedback_scale {fsm.feedback_scale:g} rad"]
    if fsm.groups:
        lines.append("groups     " + "; ".join(f"{k} = {' '.join(v)}" for k, v in fsm.groups.items()))
    lines.append("poses")
    by_pose: dict[str, list[str]] = {}
    for leg in fsm.legs:
        text = "; ".join(
            f"{state}: hip = {to_text(p.hip)}, "
            + (f"knee = {to_text(p.knee)}" if p.knee is not None else f"lift = {to_text(p.lift)}")
            for state, p in fsm.poses[leg].items())
        by_pose.setdefault(text, []).append(leg)
    for text, legs in by_pose.items():
        lines.append(f"  {' '.join(legs)}:")
        lines += [f"    {part}" for part in text.split("; ")]
    if fsm.reflexes:
        lines.append("reflexes")
    for r in fsm.reflexes:
        lines.append(f"  {r.id} (code {r.code}): on {trigger_text(r)}; resume {r.resume}")
        for i, step in enumerate(r.steps, start=1):
            acts = ", ".join(
                f"{a.kind} {a.selector.kind if a.selector.kind != 'legs' else ' '.join(a.selector.legs)}"
                + (f" by {a.amount:g}" if a.amount else "") for a in step.actions)
            timeout = (f"timeout {step.steps} steps" if step.steps  # 0: the default
                       else "timeout: the frozen state's ideal duration")
            limit = f"after {step.steps} steps" if step.exit == "steps" else \
                f"until {step.exit} ({timeout})"
            lines.append(f"    step {i}: {acts}; {limit}")
    return "\n".join(lines)
