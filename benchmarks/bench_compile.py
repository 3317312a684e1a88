"""How long `pmfsm compile gaits/trot.fsm --check` takes, next to a bare import.

The check must be quick enough for a pre-commit hook: close to the time Python takes just to
import lark, pydantic and yaml. Both are timed as fresh subprocesses, alternating, and the
medians printed (wall time; on a shared machine, read them as indicative).

    python benchmarks/bench_compile.py [--runs 20]
"""
from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def timed(cmd: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(cmd, cwd=REPO, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=20)
    args = parser.parse_args()
    pmfsm = shutil.which("pmfsm")
    commands = {
        "python -c 'import lark, pydantic, yaml'": [sys.executable, "-c",
                                                     "import lark, pydantic, yaml"],
        # `import pydantic` is lazy; the IR needs BaseModel, which loads pydantic's core
        "python -c 'import lark, yaml; from pydantic import BaseModel'": [
            sys.executable, "-c", "import lark, yaml; from pydantic import BaseModel"],
        "python -m pmfsm compile gaits/trot.fsm --check": [
            sys.executable, "-m", "pmfsm", "compile", "gaits/trot.fsm", "--check"],
    }
    if pmfsm:
        commands["pmfsm compile gaits/trot.fsm --check"] = [pmfsm, "compile", "gaits/trot.fsm",
                                                            "--check"]
    for cmd in commands.values():  # warm the caches (lark's grammar cache, file cache)
        timed(cmd)
    times: dict[str, list[float]] = {name: [] for name in commands}
    for _ in range(args.runs):
        for name, cmd in commands.items():
            times[name].append(timed(cmd))
    base = statistics.median(next(iter(times.values())))
    print(f"median wall time over {args.runs} runs ({sys.executable}):")
    for name, values in times.items():
        median = statistics.median(values)
        print(f"  {median * 1000:7.1f} ms  ({median / base:4.2f}x)  {name}")


if __name__ == "__main__":
    main()
