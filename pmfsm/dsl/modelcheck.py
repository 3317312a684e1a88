"""The model checker of `pmfsm compile --check`: an exhaustive search of the compiled FSM.

It explores an abstraction of the `CompiledFSM` the runtime executes (pmfsm.runtime.executor
and reflexes.py are the semantics it follows; docs/spec-language.md, "What the checker
proves"). A *configuration* is what decides the FSM's discrete future:

* the gait state, and per leg its sub-automaton state (given by the gait state);
* the active reflex, its step and the leg that fired it (reflexes frozen in code order);
* the reflexes already fired in this visit of the state (each fires once per visit);
* the state's step counter when it matters (a `resume continue` keeps it running);
* per leg a carried `lift` (a finished reflex's offset stays until that leg's touchdown);
* the legs in transfer in this row visit and in the previous one (for E401).

Transitions are the events a control step can show, nondeterministically: the swing legs
reach their targets or touch down (the state exits), the state times out, a reflex
triggers on a leg (contact / no contact, near or far from its target, after its guards'
runs), a reflex step exits or times out. Each transition lasts a range of control steps
(durations from the declared timeouts, at the slowest cycle f = f.min and the task's control
rate), so the search also gives worst-case bounds. Breadth-first, so every counterexample
is a shortest one. No torch: `compile --check` stays fast.
"""
from __future__ import annotations

import math
import struct
from collections import deque
from dataclasses import dataclass

from pmfsm.dsl.compiled import CompiledFSM

DEFAULT_CONTROL_HZ = 40  # the tasks' default control rate (pmfsm.envs.task.TaskSpec)
MAX_CONFIGS = 100_000  # the search stops here (E404); the stock specs need < 1000
# memory one explored configuration holds (its Config, parent entry, out-edges, the queue):
# about 4 KB measured with --max-configs 1000000 (issue 38), so a bound is refused up front
# when BYTES_PER_CONFIG x bound exceeds the machine's available memory (pmfsm.budget)
BYTES_PER_CONFIG = 4096
PROGRESS_EVERY = 10_000  # configurations between two progress reports
CEIL_SLACK = 1e-4  # as pmfsm.runtime.interpolation.ideal_cycle_steps
SUPPORT = "support"


def f32(x: float) -> float:
    """x rounded to float32, as the runtime's tensors hold it."""
    return struct.unpack("f", struct.pack("f", x))[0]


@dataclass(frozen=True)
class Config:
    state: int  # index into CompiledFSM.states
    reflex: int = -1  # index into Model.reflexes (code order); -1: none active
    step: int = 0  # the reflex's step
    leg: int = -1  # the leg that fired it
    fired: int = 0  # bitmask over Model.reflexes: fired in this visit of the state
    k: int = 1  # the state's step counter at the next step (kept through `continue` only)
    boot: bool = False  # the first step after a reset: no target counts as reached
    raised: int = 0  # bitmask over legs: a carried `lift` until the leg's touchdown
    cur: int = 0  # legs in transfer in this row visit so far
    prev: int = 0  # legs in transfer in the previous row visit


@dataclass(frozen=True)
class Edge:
    kind: str  # "exit" (targets / touchdown / timeout), "fire", "step" (a reflex step ends)
    target: Config
    low: int  # control steps it takes at least (the witness's length) ...
    high: int  # ... and at most
    leg: int = -1


class Model:
    """The abstraction of one CompiledFSM at control rate `control_hz` and frequency `f`
    (Hz, default the slowest, f.min: the longest timeouts)."""

    def __init__(self, fsm: CompiledFSM, control_hz: float = DEFAULT_CONTROL_HZ,
                 f: float | None = None):
        self.fsm, self.dt = fsm, 1.0 / control_hz
        self.legs = tuple(fsm.legs)
        self.f = fsm.modulation["f"].min if f is None else f
        self.T = max(1, math.ceil(f32(f32(f32(1.0 / f32(self.f)) * f32(1.0 / self.dt))
                                      - CEIL_SLACK)))
        self.reflexes = tuple(sorted(fsm.reflexes, key=lambda r: r.code))
        self.states = fsm.states
        index = {s.name: i for i, s in enumerate(self.states)}
        self.next = [index[s.next] for s in self.states]
        d = fsm.durations
        self.limit = [f32(self.T * f32(fsm.timeout * (d["extension"] if s.exit == "targets_reached"
                                                       else d["retraction"])))
                      for s in self.states]  # control steps before the state times out
        self.swing = [self._mask(l for l in self.legs if s.phases[l] != SUPPORT)
                      for s in self.states]
        self.start = index[fsm.start]
        self._selected: dict[tuple, int] = {}  # selected()'s answers: a few dozen keys

    # ---- helpers -------------------------------------------------------------------------
    def _mask(self, legs) -> int:
        return sum(1 << self.legs.index(leg) for leg in set(legs))

    def sub(self, state: int, leg: int) -> str:
        return self.states[state].phases[self.legs[leg]]

    def step_limit(self, state: int, r: int, s: int) -> float:
        step = self.reflexes[r].steps[s]
        return float(step.steps) if step.steps > 0 else f32(self.limit[state] / self.fsm.timeout)

    def min_air(self, r: int) -> int:
        return max(1, math.ceil(self.reflexes[r].trigger.airborne / self.dt - 1e-6))

    def selected(self, r: int, upto: int, me: int, state: int, kinds: tuple[str, ...]) -> int:
        """Legs that the actions of `kinds` in steps 0..upto of reflex r pick (reflexes.py's
        _selected: `lower_torso` only acts on support legs)."""
        key = (r, upto, me, state, kinds)
        if key in self._selected:
            return self._selected[key]
        swing, out = self.swing[state], 0
        for step in self.reflexes[r].steps[:upto + 1]:
            for action in step.actions:
                if action.kind not in kinds:
                    continue
                for i, leg in enumerate(self.legs):
                    kind, mine, in_swing = action.selector.kind, i == me, bool(swing >> i & 1)
                    if {"self": mine, "others": not mine, "swing": in_swing and not mine,
                        "stance": not in_swing and not mine, "all": True,
                        "legs": leg in action.selector.legs}[kind]:
                        out |= 1 << i
        self._selected[key] = out
        return out

    def off_ground(self, c: Config) -> int:
        """Legs off the ground: swinging, carrying a lift, or lifted / retracted by the
        active reflex."""
        out = self.swing[c.state] | c.raised
        if c.reflex >= 0:
            out |= self.selected(c.reflex, c.step, c.leg, c.state, ("lift", "retract"))
        return out

    def support(self, c: Config) -> int:
        return len(self.legs) - bin(self.off_ground(c)).count("1")

    def nominal(self, c: Config) -> bool:
        """A fresh visit of a gait state: no reflex, nothing fired, nothing carried."""
        return c.reflex < 0 and not c.fired and c.k == 1 and not c.boot and not c.raised

    def initial(self) -> Config:
        return Config(self.start, boot=True, cur=self.swing[self.start])

    # ---- transitions ---------------------------------------------------------------------
    def _enter(self, c: Config, state: int, raised: int) -> Config:
        """A fresh visit of `state` after `c` (its row's transfer legs tracked for E401)."""
        entering = self.swing[c.state] & ~self.swing[state]  # legs touching down
        raised &= ~entering
        if self.states[state].row != self.states[c.state].row:
            cur, prev = self.swing[state] | raised, c.cur
        else:
            cur, prev = c.cur | self.swing[state] | raised, c.prev
        return Config(state, raised=raised, cur=cur, prev=prev)

    def fire_window(self, c: Config, r: int, leg: int) -> tuple[int, int] | None:
        """(earliest, latest) step of the visit at which reflex r can fire on `leg`, or None.
        The guards' runs are counted from the visit's start (the leg leaves the ground,
        then touches: airborne + dwell steps; or dwell steps without contact)."""
        t = self.reflexes[r].trigger
        if self.sub(c.state, leg) != t.state or c.fired >> r & 1:
            return None
        low = self.min_air(r) + t.dwell if t.event == "contact" else t.dwell
        if c.boot and t.when == "at_targets":
            low = max(low, 2)  # nothing is reached on the first step after a reset
        high = math.ceil(self.limit[c.state] - c.k + 1) - 1  # blocked once the state times out
        if low > high or not self._exit_avoidable(c.state, leg, t):
            return None
        return low, high

    def _exit_avoidable(self, state: int, leg: int, t) -> bool:
        """Firing needs the state not to exit on that step: some swing leg is not done."""
        on_targets = self.states[state].exit == "targets_reached"
        done = (t.when == "at_targets") if on_targets else (t.event == "contact")
        others = self.swing[state] & ~(1 << leg)
        return not done or bool(others) or not self.swing[state] >> leg & 1

    def edges(self, c: Config) -> list[Edge]:
        if c.reflex >= 0:
            return self._reflex_edges(c)
        raw = self.limit[c.state] - c.k + 1
        timeout = max(1, math.ceil(raw))
        low = 1 + (c.boot and self.states[c.state].exit == "targets_reached")
        out = [Edge("exit", self._enter(c, self.next[c.state], c.raised), min(low, timeout),
                    timeout)]
        for r, reflex in enumerate(self.reflexes):
            for leg in range(len(self.legs)):
                window = self.fire_window(c, r, leg)
                if window is None:
                    continue
                lo, hi = window
                keep = reflex.resume == "continue"
                for m in (range(lo, hi + 1) if keep else (lo,)):
                    off = self.selected(r, 0, leg, c.state, ("lift", "retract"))
                    target = Config(c.state, r, 0, leg, c.fired | 1 << r,
                                    c.k + m if keep else 0, False, c.raised, c.cur | off, c.prev)
                    out.append(Edge("fire", target, m, hi if not keep else m, leg))
        return out

    def _reflex_edges(self, c: Config) -> list[Edge]:
        reflex = self.reflexes[c.reflex]
        step = reflex.steps[c.step]
        top = max(1, math.ceil(self.step_limit(c.state, c.reflex, c.step)))
        low = top if step.exit == "steps" else 1
        keep = reflex.resume == "continue"
        cap = math.ceil(self.limit[c.state]) + 1
        out = []
        for d in (range(low, top + 1) if keep else (low,)):
            k = min(c.k + d, cap) if keep else 0
            high = d if keep else top
            if c.step + 1 < len(reflex.steps):
                off = self.selected(c.reflex, c.step + 1, c.leg, c.state, ("lift", "retract"))
                target = Config(c.state, c.reflex, c.step + 1, c.leg, c.fired, k, False,
                                c.raised, c.cur | off, c.prev)
            else:
                raised = c.raised | self.selected(c.reflex, c.step, c.leg, c.state, ("lift",))
                if reflex.resume == "next":
                    target = self._enter(c, self.next[c.state], raised)
                else:  # retry: the same visit, counted afresh; continue: where it was
                    target = Config(c.state, fired=c.fired, k=k if keep else 1, raised=raised,
                                    cur=c.cur | raised, prev=c.prev)
            out.append(Edge("step", target, d, high, c.leg))
        return out


    # ---- witnesses: control-step inputs that realise an edge (for replaying traces) ----
    def witness(self, c: Config, edge: Edge) -> list[tuple[tuple[bool, ...], tuple[bool, ...]]]:
        """Per control step of `edge` at its shortest, (contact, near) per leg: near = the
        joints at the commanded target (reached, at targets), else far from it."""
        L, swing = len(self.legs), self.swing[c.state]
        support = tuple(not swing >> i & 1 for i in range(L))
        quiet = (support, support)  # swing legs airborne and far: no exit, no trigger
        if edge.kind == "exit":
            done = (tuple(True for _ in range(L)), tuple(True for _ in range(L)))
            if self.states[c.state].exit == "targets_reached":
                done = (support, tuple(True for _ in range(L)))
            return [quiet] * (edge.low - 1) + [done]
        if edge.kind == "step":
            return [(support, tuple(True for _ in range(L)))] * edge.low
        r, leg = edge.target.reflex, edge.leg
        t = self.reflexes[r].trigger
        out = []
        for m in range(1, edge.low + 1):
            contact, near = list(quiet[0]), list(quiet[1])
            if t.event == "contact":
                contact[leg] = m > self.min_air(r)
            else:
                contact[leg] = False
            near[leg] = t.when == "at_targets" and (t.event == "contact" or m == edge.low)
            out.append((tuple(contact), tuple(near)))
        return out


# ---- the search ---------------------------------------------------------------------------
class TooLarge(Exception):
    """The configurations exceeded the bound; `count` were explored."""

    def __init__(self, count: int):
        super().__init__(count)
        self.count = count


@dataclass
class Graph:
    model: Model
    order: list[Config]  # breadth-first: each configuration after the ones nearer the start
    parent: dict[Config, tuple[Config, Edge] | None]
    out: dict[Config, list[Edge]]

    def trace(self, c: Config) -> list[tuple[Config, Edge]]:
        """The shortest path from the start to `c`: (configuration, edge leaving it)."""
        path = []
        while self.parent[c] is not None:
            before, edge = self.parent[c]
            path.append((before, edge))
            c = before
        return path[::-1]


def explore(model: Model, limit: int = MAX_CONFIGS, progress=None) -> Graph:
    """Breadth-first search of the reachable configurations, at most `limit` (else
    TooLarge). progress(count): called every PROGRESS_EVERY configurations, or None."""
    start = model.initial()
    parent: dict[Config, tuple[Config, Edge] | None] = {start: None}
    order, out, todo = [], {}, deque([start])
    while todo:
        c = todo.popleft()
        order.append(c)
        out[c] = model.edges(c)
        for edge in out[c]:
            if edge.target not in parent:
                if len(parent) >= limit:
                    raise TooLarge(len(parent))
                parent[edge.target] = (c, edge)
                todo.append(edge.target)
                if progress is not None and len(parent) % PROGRESS_EVERY == 0:
                    progress(len(parent))
    return Graph(model, order, parent, out)


def trapped(graph: Graph) -> list[Config]:
    """The reachable configurations from which no path leads back to the nominal cycle
    (traps), breadth-first: the nearest first."""
    model = graph.model
    into: dict[Config, list[Config]] = {c: [] for c in graph.order}
    for c in graph.order:
        for edge in graph.out[c]:
            into[edge.target].append(c)
    back = {c for c in graph.order if model.nominal(c)}
    todo = list(back)
    while todo:
        for before in into[todo.pop()]:
            if before not in back:
                back.add(before)
                todo.append(before)
    return [c for c in graph.order if c not in back]


def longest(graph: Graph, inside, stop) -> dict[Config, float]:
    """Per configuration where `inside(config)`, the most control steps spent from it
    while `inside` holds, not counting past configurations where `stop(config)`; inf on a
    cycle (a trap: a leg held off the ground for good)."""
    memo: dict[Config, float] = {}
    for root in graph.order:
        if root in memo or not inside(root):
            continue
        stack, on_path = [(root, iter(graph.out[root]), 0.0)], {root}
        pending: list[int] = []  # the high of the edge into each deeper frame
        while stack:
            node, it, best = stack[-1]
            edge = next(it, None)
            if edge is None:
                memo[node] = best
                on_path.discard(node)
                stack.pop()
                if stack:
                    parent, pit, pbest = stack[-1]
                    stack[-1] = (parent, pit, max(pbest, pending[-1] + best))
                    pending.pop()
                continue
            t = edge.target
            if stop(t) or not inside(t):
                stack[-1] = (node, it, max(best, edge.high))
            elif t in on_path:
                stack[-1] = (node, it, math.inf)
            elif t in memo:
                stack[-1] = (node, it, max(best, edge.high + memo[t]))
            else:
                pending.append(edge.high)
                on_path.add(t)
                stack.append((t, iter(graph.out[t]), 0.0))
    return memo


@dataclass
class Bounds:
    """Worst cases in control steps at `model.f` Hz and the model's control rate."""

    model: Model
    configurations: int
    recovery: float  # from any reachable configuration back to a fresh nominal visit
    reflex_hold: dict[str, int]  # per reflex id: firing to resume, the longest
    airborne: dict[str, float]  # per leg: the longest run off the ground

    def text(self, name: str) -> str:
        m = self.model
        hz = 1.0 / m.dt
        lines = [f"{name}: {self.configurations} configurations; at f = {m.f:g} Hz "
                 f"(the slowest), {hz:g} Hz control: T = {m.T} steps a cycle"]
        if self.recovery == math.inf:
            lines.append("  back to the nominal cycle: unbounded (reflexes firing on every "
                         "visit can keep the machine off it)")
        else:
            lines.append(f"  back to the nominal cycle within {self.recovery:g} control steps "
                         f"({self.recovery * m.dt:.3g} s) from any reachable configuration")
        if self.reflex_hold:
            lines.append("  longest reflex hold: " + ", ".join(
                f"{k} {v:g} steps" for k, v in self.reflex_hold.items()))
        lines.append("  longest airborne: " + ", ".join(
            f"{k} {v:g} steps" if v != math.inf else f"{k} unbounded"
            for k, v in self.airborne.items()))
        return "\n".join(lines)


def bounds(graph: Graph) -> Bounds:
    model = graph.model
    rec = longest(graph, lambda c: True, model.nominal)
    hold = {}
    for r, reflex in enumerate(model.reflexes):
        steps = longest(graph, lambda c, r=r: c.reflex == r, lambda c: False)
        starts = [steps[c] for c in graph.order if c.reflex == r and c.step == 0]
        if starts:
            hold[reflex.id] = max(starts)
    air = {}
    for i, leg in enumerate(model.legs):
        inside = lambda c, i=i: bool(model.off_ground(c) >> i & 1)  # noqa: E731
        runs = longest(graph, inside, lambda c: False)
        air[leg] = max(runs.values(), default=0)
    return Bounds(model, len(graph.order), max(rec.values(), default=0), hold, air)
