"""Progress lines: one per run state change, and an overall line after each."""
from __future__ import annotations

import sys
import time

STATES = ("queued", "training", "evaluating", "done", "failed", "skipped", "interrupted",
          "not started")


def _duration(seconds: float) -> str:
    seconds = int(round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}h{m:02d}m" if h else (f"{m}m{s:02d}s" if m else f"{s}s")


class Progress:
    """Counts runs per state; the ETA is the mean duration of the runs finished in this
    invocation times the runs left, divided by how many run side by side."""

    def __init__(self, names: list[str], slots: int = 1, stream=None):
        self.state = {name: "queued" for name in names}
        self.slots = max(1, slots)
        self.durations: list[float] = []
        self.started: dict[str, float] = {}
        self.stream = stream or sys.stdout

    def _print(self, text: str) -> None:
        print(text, file=self.stream, flush=True)

    def set(self, name: str, state: str, folder, detail: str = "", quiet: bool = False) -> None:
        previous = self.state.get(name)
        self.state[name] = state
        now = time.monotonic()
        if state in ("training", "evaluating") and name not in self.started:
            self.started[name] = now
        if state == "done" and previous != "skipped" and name in self.started:
            self.durations.append(now - self.started[name])
        self._print(f"[{state:>11}] {name}  ({folder})" + (f"  {detail}" if detail else ""))
        if not quiet:
            self.overall()

    def failed(self, name: str, folder, reason: str, log: str = "", log_tail: str = "") -> None:
        self.set(name, "failed", folder, quiet=True)
        self._print(f"  why: {reason}")
        if log_tail:
            self._print("\n".join(f"  | {line}" for line in log_tail.splitlines()))
        if log:
            self._print(f"  log: {log}")
        self.overall()

    def counts(self) -> dict[str, int]:
        out = {s: 0 for s in STATES}
        for s in self.state.values():
            out[s] += 1
        return out

    def eta(self) -> str:
        c = self.counts()
        left = c["queued"] + c["training"] + c["evaluating"]
        if not left:
            return "0s"
        if not self.durations:
            return "?"
        mean = sum(self.durations) / len(self.durations)
        return _duration(mean * left / min(self.slots, left))

    def overall(self) -> None:
        c = self.counts()
        running = c["training"] + c["evaluating"]
        finished = c["done"] + c["skipped"]
        self._print(f"sweep: {finished}/{len(self.state)} done ({c['skipped']} already), "
                    f"{running} running, {c['failed']} failed, {c['queued']} queued, "
                    f"ETA {self.eta()}")
