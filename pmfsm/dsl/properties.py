"""The properties `pmfsm compile --check` proves with the model checker, as diagnostics.

Over every reachable configuration of `pmfsm.dsl.modelcheck`'s abstraction of the
compiled gait with its reflexes (docs/spec-language.md, "What the checker proves"):

  E401 transfer-twice  no leg is off the ground in two successive gait states (rows), on
                       any path: reflexes that lift or retract a support leg included
  E402 trap            from every reachable configuration some path leads back to the
                       nominal cycle (a fresh visit, no reflex, nothing carried); the
                       bounds say within how many control steps every path does
  E403 invariant       each `require support >= N` holds
  E404 search-bound    the search stayed within its bound (else nothing was proved)
  W401 reflex-never-fires, W402 unreachable (a state or reflex step)

A failed property carries the shortest trace from the start (`Diagnostic.trace`), one
step per transition, with the spec places (matrix rows, reflex triggers and steps,
resume) that produced it. The spans come from the IR; the semantics from the CompiledFSM.
"""
from __future__ import annotations

from pmfsm.dsl import ir, modelcheck as mc
from pmfsm.dsl.compiled import CompiledFSM
from pmfsm.dsl.diagnostics import Diagnostic, Span, TraceStep

SHORT = {"extension": "ext", "retraction": "ret", "support": "sup"}


class Places:
    """Where the spec wrote what a transition uses: file and span, from the IR."""

    def __init__(self, gait: ir.GaitSpec, reflexes: list[ir.ReflexSpec]):
        self.gait, self.file = gait, gait.source
        self.reflexes = {r.reflex: r for r in reflexes}

    def row(self, index: int) -> tuple[str, Span] | None:
        rows = self.gait.matrix
        span = rows[index].span if index < len(rows) else self.gait.at("matrix")
        return (self.file, span) if span else None

    def cell(self, row: int, leg: int) -> tuple[str, Span] | None:
        cells = self.gait.matrix[row].cells if row < len(self.gait.matrix) else []
        return (self.file, cells[leg].span) if leg < len(cells) and cells[leg].span else None

    def reflex(self, rid: str, what: str, step: int = 0) -> tuple[str, Span] | None:
        spec = self.reflexes.get(rid)
        if spec is None:
            return None
        if what == "trigger":
            span = spec.trigger.span or spec.at("trigger")
        elif what == "step":
            span = spec.steps[step].span if step < len(spec.steps) else None
        else:
            span = spec.at("resume")
        return (spec.source, span) if span else None


def _phases(model: mc.Model, c: mc.Config) -> str:
    off = model.off_ground(c) & ~model.swing[c.state]
    return " ".join(f"{leg}:{SHORT[model.sub(c.state, i)]}{'^' if off >> i & 1 else ''}"
                    for i, leg in enumerate(model.legs))


def _where(model: mc.Model, c: mc.Config) -> str:
    name = model.states[c.state].name
    if c.reflex < 0:
        return name
    return f"{name}, {model.reflexes[c.reflex].id} step {c.step + 1} ({model.legs[c.leg]})"


def _event(model: mc.Model, c: mc.Config, e: mc.Edge, places: Places) -> tuple[str, tuple]:
    steps = f"{e.low} step{'s' if e.low != 1 else ''}"
    if e.kind == "exit":
        state = model.states[c.state]
        what = "reach their targets" if state.exit == "targets_reached" else "touch down"
        at = (places.row(state.row),)
        return f"swing legs {what} ({steps}; timeout after {e.high})", at
    if e.kind == "fire":
        r = model.reflexes[e.target.reflex]
        t = r.trigger
        when = "" if t.when == "any" else " " + t.when.replace("_", " ")
        return (f"{r.id} fires on {model.legs[e.leg]}: {t.event.replace('_', ' ')}{when} "
                f"(after {steps})", (places.reflex(r.id, "trigger"),))
    r = model.reflexes[c.reflex]
    step = r.steps[c.step]
    at = [places.reflex(r.id, "step", c.step)]
    text = f"{r.id} step {c.step + 1} ends: {step.exit.replace('_', ' ')} ({steps})"
    if c.step + 1 == len(r.steps):
        text += f", resume {r.resume}"
        at.append(places.reflex(r.id, "resume"))
    return text, tuple(at)


def trace(graph: mc.Graph, c: mc.Config, places: Places, last: str,
          last_at: tuple = ()) -> tuple[TraceStep, ...]:
    """The shortest trace to `c`, then `c` itself with `last` as its event."""
    model, out = graph.model, []
    for before, edge in graph.trace(c):
        event, at = _event(model, before, edge, places)
        out.append(TraceStep(_where(model, before), _phases(model, before), event,
                             tuple(a for a in at if a)))
    out.append(TraceStep(_where(model, c), _phases(model, c), last,
                         tuple(a for a in last_at if a)))
    return tuple(out)


def prove(checked, hz: float = mc.DEFAULT_CONTROL_HZ, limit: int = mc.MAX_CONFIGS,
          show_progress: bool = False):
    """The model checker on one `loader.Checked` gait that passed validation (else nothing
    runs): its diagnostics join the gait's. (CompiledFSM or None, Bounds or None). The one
    place `pmfsm compile --check` and the language server (pmfsm.lsp) run it.
    show_progress: the search's count on stderr (a terminal only) once it passes the
    default bound."""
    from pmfsm.dsl.compile import compile_gait

    if not checked.ok or not isinstance(checked.spec, ir.GaitSpec):
        return None, None
    fsm = compile_gait(checked.spec, checked.reflexes, checked.resolved)
    bar = None
    if show_progress and limit > mc.MAX_CONFIGS:
        from pmfsm import progress

        bar = progress.bar(limit, f"model checker {fsm.gait}", unit="config")

    def report(count: int) -> None:
        bar.update(count - bar.n)

    found, bounds = check(fsm, checked.spec, checked.reflexes, hz, limit,
                          report if bar is not None else None)
    if bar is not None:
        bar.close()
    checked.diagnostics += found
    return fsm, bounds


def check(fsm: CompiledFSM, gait: ir.GaitSpec, reflexes: list[ir.ReflexSpec],
          control_hz: float = mc.DEFAULT_CONTROL_HZ, limit: int = mc.MAX_CONFIGS,
          progress=None) -> tuple[list[Diagnostic], mc.Bounds | None]:
    """Every property of the module docstring; the bounds when the search completed and
    found no trap. progress(count): the search's progress (mc.explore), or None."""
    places, model = Places(gait, reflexes), mc.Model(fsm, control_hz)
    file = gait.source
    try:
        graph = mc.explore(model, limit, progress)
    except mc.TooLarge as err:
        return [Diagnostic("E404", f"the model checker stopped after {err.count} "
                           f"configurations (its bound): nothing was proved", file,
                           gait.at("gait"), "check fewer reflexes at once, or raise "
                           "--max-configs")], None
    out = _transfer_twice(graph, places) + _invariants(graph, places)
    out += _reachability(graph, places)
    traps = mc.trapped(graph)
    if traps:
        stuck, raised = next((c for c in traps if c.raised), traps[0]), 0
        for c in traps:
            raised |= c.raised
        legs = " ".join(l for i, l in enumerate(model.legs) if raised >> i & 1)
        why = f": leg(s) {legs} keep a carried lift and never touch down" if legs else ""
        out.append(Diagnostic(
            "E402", f"a trap: from a reachable configuration the nominal cycle is never "
            f"reached again{why}", file, gait.at("matrix"),
            "a reflex that lifts a leg must let it touch down (a leg that never swings "
            "never clears a carried lift)",
            trace=trace(graph, stuck, places, "trapped: no path leads back to the nominal "
                        "cycle")))
        return out, None
    return out, mc.bounds(graph)


def _transfer_twice(graph: mc.Graph, places: Places) -> list[Diagnostic]:
    model = graph.model
    for c in graph.order:
        both = c.cur & c.prev
        if both:
            i = (both & -both).bit_length() - 1
            row = model.states[c.state].row
            before = (row - 1) % len(places.gait.matrix or [0]) + 1
            leg = model.legs[i]
            span = places.cell(row, i) or places.row(row)
            return [Diagnostic(
                "E401", f"leg {leg} is off the ground in two successive gait states (rows "
                f"{before} and {row + 1}) on a path with reflexes", span[0], span[1],
                "a reflex that lifts or retracts a support leg must not resume into the row "
                "where that leg swings",
                trace=trace(graph, c, places, f"{leg} off the ground again, in row {row + 1}",
                            (places.cell(row, i),)))]
    return []


def _invariants(graph: mc.Graph, places: Places) -> list[Diagnostic]:
    model, out = graph.model, []
    for inv in places.gait.requires:
        for c in graph.order:
            count = model.support(c)
            if count < inv.at_least:
                on = [l for i, l in enumerate(model.legs) if not model.off_ground(c) >> i & 1]
                out.append(Diagnostic(
                    "E403", f"require support >= {inv.at_least} fails: {count} leg(s) in "
                    f"support ({' '.join(on) or 'none'}) in a reachable configuration",
                    places.file, inv.span, "the trace shows the shortest way there",
                    trace=trace(graph, c, places, f"{count} leg(s) in support",
                                ((places.file, inv.span),))))
                break
    return out


def _reachability(graph: mc.Graph, places: Places) -> list[Diagnostic]:
    model, out = graph.model, []
    states = {c.state for c in graph.order}
    steps = {(c.reflex, c.step) for c in graph.order if c.reflex >= 0}
    for j, state in enumerate(model.states):
        if j not in states:
            at = places.row(state.row)
            out.append(Diagnostic("W402", f"state {state.name} is never reached",
                                  at[0] if at else places.file, at[1] if at else None))
    for r, reflex in enumerate(model.reflexes):
        at = places.reflex(reflex.id, "trigger") or (places.file, None)
        if (r, 0) not in steps:
            t = reflex.trigger
            need = model.min_air(r) + t.dwell if t.event == "contact" else t.dwell
            longest = max((mc.math.ceil(model.limit[j]) - 1 for j, s in enumerate(model.states)
                           if t.state in s.phases.values()), default=0)
            out.append(Diagnostic(
                "W401", f"reflex {reflex.id} never fires: its trigger needs {need} control "
                f"step(s) in {t.state} (airborne + dwell), and a state with a leg there lasts "
                f"at most {longest} before it times out", at[0], at[1],
                f"at f = {model.f:g} Hz and {1 / model.dt:g} Hz control; shorten the guards"))
            continue
        for s in range(len(reflex.steps)):
            if (r, s) not in steps:
                where = places.reflex(reflex.id, "step", s) or at
                out.append(Diagnostic("W402", f"step {s + 1} of reflex {reflex.id} is never "
                                      "reached", where[0], where[1]))
    return out
