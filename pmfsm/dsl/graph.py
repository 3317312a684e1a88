"""A `CompiledFSM` as a diagram (`pmfsm graph`): Mermaid state diagram or Graphviz dot.

Nodes are the FSM states (labelled with their swing legs and sub-states) and one node per
reflex (its steps); edges are the transitions with their exit conditions, and for every
reflex an edge from each state where its trigger can fire, and one to where it resumes.
"""
from __future__ import annotations

from pmfsm.dsl.compiled import CompiledFSM, Reflex, State


def _swing(state: State) -> str:
    legs = " ".join(state.swing_legs) or "none"
    half = state.name.split(".", 1)[1]
    return f"{legs} {half}"


def _steps(reflex: Reflex) -> list[str]:
    out = []
    for i, step in enumerate(reflex.steps, start=1):
        actions = ", ".join(
            f"{a.kind} {a.selector.kind if a.selector.kind != 'legs' else ' '.join(a.selector.legs)}"
            + (f" {a.amount:g}" if a.amount else "")
            for a in step.actions
        )
        until = f"steps {step.steps}" if step.exit == "steps" else step.exit
        out.append(f"{i}: {actions}; until {until}")
    return out


def reflex_edges(fsm: CompiledFSM, reflex: Reflex) -> list[tuple[str, str]]:
    """(state where the trigger can fire, state resumed) pairs."""
    edges = []
    for state in fsm.states:
        if reflex.trigger.state not in state.phases.values():
            continue
        target = state.next if reflex.resume == "next" else state.name
        edges.append((state.name, target))
    return edges


def trigger_text(reflex: Reflex) -> str:
    """`contact in extension before targets, airborne 0.05 s, dwell 2 steps`."""
    t = reflex.trigger
    when = "" if t.when == "any" else f" {t.when.replace('_', ' ')}"
    guards = [f"airborne {t.airborne:g} s"] if t.airborne else []  # only the non-default ones
    guards += [f"dwell {t.dwell} steps"] if t.dwell != 1 else []
    guards += [f"within {t.within:g} rad"] if t.within else []
    return f"{t.event.replace('_', ' ')} in {t.state}{when}" + "".join(", " + g for g in guards)


def trace_edges(trace) -> set[tuple[str, str]]:
    """The diagram's (source, target) node pairs a counterexample trace passes
    (Diagnostic.trace; a reflex's steps are its one node, "reflex ID")."""
    nodes = [step.state if ", " not in step.state else
             "reflex " + step.state.split(", ", 1)[1].split()[0] for step in trace]
    return {(a, b) for a, b in zip(nodes, nodes[1:]) if a != b}


def mermaid(fsm: CompiledFSM, highlight: set[tuple[str, str]] = frozenset()) -> str:
    """highlight: (source, target) pairs drawn red (`trace_edges`)."""
    ident = lambda name: "s_" + name.replace(".", "_")  # noqa: E731
    lines = ["stateDiagram-v2", f"    %% {fsm.gait}: {' '.join(fsm.legs)}",
             f"    [*] --> {ident(fsm.start)}"]
    for state in fsm.states:
        lines.append(f'    state "{state.name}: {_swing(state)}" as {ident(state.name)}')
    links: list[tuple[str, str]] = []  # (source, target) of each link, in order
    for state in fsm.states:
        lines.append(f"    {ident(state.name)} --> {ident(state.next)}: {state.exit}")
        links.append((state.name, state.next))
    for reflex in fsm.reflexes:
        node = f"r_{reflex.id}"
        steps = "<br/>".join(_steps(reflex))
        lines.append(f'    state "reflex {reflex.id} (code {reflex.code})<br/>{steps}" as {node}')
        for source, target in reflex_edges(fsm, reflex):
            lines.append(f"    {ident(source)} --> {node}: {trigger_text(reflex)}")
            lines.append(f"    {node} --> {ident(target)}: {reflex.resume}")
            links += [(source, f"reflex {reflex.id}"), (f"reflex {reflex.id}", target)]
    red = [str(i) for i, link in enumerate(links, start=1) if link in highlight]
    if red:  # link 0 is [*] --> start
        lines.append(f"    linkStyle {','.join(red)} stroke:red,stroke-width:3px")
    return "\n".join(lines) + "\n"


def dot(fsm: CompiledFSM, highlight: set[tuple[str, str]] = frozenset()) -> str:
    """highlight: (source, target) pairs drawn red (`trace_edges`)."""
    red = lambda a, b: ", color=red, penwidth=3" if (a, b) in highlight else ""  # noqa: E731
    q = lambda text: '"' + text.replace('"', r"\"") + '"'  # noqa: E731
    lines = [f"digraph {q(fsm.gait)} {{", "    rankdir=LR;", "    node [shape=box, style=rounded];",
             '    start [shape=point];', f"    start -> {q(fsm.start)};"]
    for state in fsm.states:
        lines.append(f"    {q(state.name)} [label={q(state.name + chr(92) + 'n' + _swing(state))}];")
    for state in fsm.states:
        lines.append(f"    {q(state.name)} -> {q(state.next)} [label={q(state.exit)}"
                     f"{red(state.name, state.next)}];")
    for reflex in fsm.reflexes:
        node = f"reflex {reflex.id}"
        label = (chr(92) + "n").join([f"reflex {reflex.id} (code {reflex.code})", *_steps(reflex)])
        lines.append(f"    {q(node)} [shape=octagon, label={q(label)}];")
        for source, target in reflex_edges(fsm, reflex):
            trigger = q(trigger_text(reflex))
            lines.append(f"    {q(source)} -> {q(node)} [style=dashed, label={trigger}"
                         f"{red(source, node)}];")
            lines.append(f"    {q(node)} -> {q(target)} [style=dashed, label={q(reflex.resume)}"
                         f"{red(node, target)}];")
    lines.append("}")
    return "\n".join(lines) + "\n"
