"""Latency of the language server's live diagnostics: a didChange sent -> its
publishDiagnostics received, through the real `pmfsm lsp` over stdio (pygls's client).

Specs: the stock trot with both stock reflexes included (upstairs, downstairs), and a
12-leg gait (a wave over 12 legs, generated here). Each edit alternates one value (the
tolerance), so every check is a full one: parse, validate, includes, compile, the model
checker. The model checker's share is the server's own timing of each check (its
window/logMessage: "... ms check, ... ms model checker").

    python benchmarks/bench_lsp.py            # 40 edits per spec
    python benchmarks/bench_lsp.py --edits 100 --warmup 5
Goal (issue 40): median <= 50 ms for the stock specs.
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import statistics
import tempfile
import time
from pathlib import Path

from pmfsm.lsp.client import Client

REPO = Path(__file__).resolve().parents[1]
TIMING = re.compile(r"checked (\S+) \(version (\d+)\): ([\d.]+) ms check, ([\d.]+) ms model checker")


def twelve_legs() -> str:
    """A wave gait over 12 legs (6 a side): one pair swings per row, 6 rows."""
    legs = [f"{side}{i}" for i in range(1, 7) for side in "LR"]
    rows = []
    for r in range(6):
        rows.append(" ".join("T" if k // 2 == r else "S" for k in range(12)))
    return ("gait wave12\nlegs " + " ".join(legs) + "\nmatrix {\n"
            + "".join(f"    {row}\n" for row in rows) + "}\n"
            "durations extension = 0.06, retraction = 0.04, support = 0.90\n"
            "modulation {\n    f in [0.5, 1.5] Hz\n    A in [0.0, 0.4] rad\n"
            "    h in [0.02, 0.08] m\n}\ntolerance 0.1 rad\n"
            "pose extension: hip = 0.9 - 1.5*A, lift = h\n"
            "pose retraction: hip = 0.9 - 0.5*A, lift = -0.02\n"
            "pose support: hip = 0.9 + 0.5*A, lift = 0\n")


def measure(client: Client, name: str, text: str, edits: int, warmup: int) -> dict:
    uri = client.open(name, text)
    assert not [d for d in client.diagnostics(uri) if d.severity == 1], f"{name} has errors"
    variants = [text, text.replace("tolerance 0.1 rad", "tolerance 0.11 rad")]
    assert variants[0] != variants[1]
    latencies, check, prove = [], [], []
    for i in range(warmup + edits):
        sent = time.perf_counter()
        version = client.change(uri, variants[(i + 1) % 2])
        received, _ = client.wait_publish(uri, version)
        if i < warmup:
            continue
        latencies.append((received - sent) * 1e3)
        timing = _timing(client, name, version)
        if timing:
            check.append(timing[0])
            prove.append(timing[1])
    return {"name": name, "median": statistics.median(latencies),
            "p90": statistics.quantiles(latencies, n=10)[-1], "min": min(latencies),
            "check": statistics.median(check), "prove": statistics.median(prove),
            "n": len(latencies)}


def _timing(client: Client, name: str, version: int, timeout: float = 5.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for line in reversed(client.logs):
            m = TIMING.match(line)
            if m and m.group(1).endswith(name) and int(m.group(2)) == version:
                return float(m.group(3)), float(m.group(4))
        time.sleep(0.001)
    return None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--edits", type=int, default=40)
    parser.add_argument("--warmup", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        shutil.copytree(REPO / "gaits", root / "gaits")
        shutil.copytree(REPO / "reflexes", root / "reflexes")
        trot = (root / "gaits/trot.fsm").read_text() + "reflexes upstairs downstairs\n"
        specs = {"gaits/trot_stairs.fsm": trot, "gaits/wave12.fsm": twelve_legs()}
        with Client(cwd=root) as client:
            results = [measure(client, n, t, args.edits, args.warmup) for n, t in specs.items()]
    load = os.getloadavg()
    print(f"didChange -> publishDiagnostics, {args.edits} edits each ({os.cpu_count()} cores, "
          f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f})")
    for r in results:
        share = r["prove"] / r["median"] * 100 if r["median"] else 0
        print(f"  {r['name']:<24} median {r['median']:6.1f} ms  p90 {r['p90']:6.1f} ms  "
              f"min {r['min']:6.1f} ms | in the server: check {r['check']:5.1f} ms, model "
              f"checker {r['prove']:5.1f} ms ({share:.0f} % of the median)")


if __name__ == "__main__":
    main()
