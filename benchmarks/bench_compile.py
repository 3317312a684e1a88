"""How long `pmfsm compile gaits/trot.fsm --check` takes, next to a bare import.

The check must be quick enough for a pre-commit hook: close to the time Python takes just to
import lark, pydantic and yaml. Each command is timed as a fresh subprocess, alternating,
and the medians printed: wall time, and CPU time (user + system of the child), which a busy
machine distorts less; the ratio to the first line is the figure to read.

Two reference lines show the floor of any pydantic IR: `from pydantic import BaseModel`
(`import pydantic` alone is lazy) and the first model class, declared as the IR's are
(validator deferred), which loads pydantic's field machinery. When PYTHONDONTWRITEBYTECODE is set (as in some sandboxes), pmfsm's own modules
are compiled from source on every run while site-packages has its .pyc files; the commands
are then timed a second time with bytecode caches (PYTHONPYCACHEPREFIX, a temporary
folder), as an installed pmfsm runs.

    python benchmarks/bench_compile.py [--runs 20] [--increments] [--checker]

`--increments` also times, inside one fresh process each run, what each stage adds above
"lark + yaml + BaseModel + one model class": argparse, the IR import, the parser modules,
lark's cached tables, the CLI import and the check of trot itself (medians, ms).

`--checker` times, in one process, what the model checker (pmfsm.dsl.properties: compile
the table, explore, properties, bounds) adds to `compile --check` for every stock gait with
the stock reflexes (upstairs, downstairs), and the whole check of each as a fresh process.
"""
from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BARE = "import lark, pydantic, yaml"
BASEMODEL = "import lark, yaml; from pydantic import BaseModel"
# one model class as the IR's are declared (validator deferred): pydantic's field machinery
ONE_MODEL = ("import lark, yaml; from pydantic import BaseModel, ConfigDict\n"
             "class M(BaseModel):\n    model_config = ConfigDict(defer_build=True)\n    x: int = 0")


# in one process: perf_counter after each stage, printed as JSON (ms per stage)
INCREMENTS = """
import time; t = [time.perf_counter()]
import lark, yaml
from pydantic import BaseModel, ConfigDict
class M(BaseModel):
    model_config = ConfigDict(defer_build=True)
    x: int = 0
t.append(time.perf_counter())
import argparse; t.append(time.perf_counter())
import pmfsm.dsl.ir; t.append(time.perf_counter())
from pmfsm.dsl import parse_fsm, loader, validate; t.append(time.perf_counter())
parse_fsm.parser(); t.append(time.perf_counter())
from pmfsm.cli import main; t.append(time.perf_counter())
import contextlib, io, json
with contextlib.redirect_stdout(io.StringIO()):
    code = main(["compile", "gaits/trot.fsm", "--check"])
t.append(time.perf_counter())
print(json.dumps([1e3 * (b - a) for a, b in zip(t, t[1:])]))
"""
STAGES = ("floor: lark, yaml, BaseModel, one model", "argparse", "import pmfsm.dsl.ir",
          "parse_fsm, loader, validate imports", "lark parser (cached tables)",
          "pmfsm.cli import", "compile --check of trot")


def increments(runs: int, env: dict[str, str]) -> None:
    import json

    samples = [json.loads(subprocess.run([sys.executable, "-c", INCREMENTS], cwd=REPO,
                                         check=True, capture_output=True, env=env,
                                         text=True).stdout) for _ in range(runs)]
    print(f"in-process increments: median over {runs} runs, ms")
    for i, stage in enumerate(STAGES):
        print(f"  {statistics.median(s[i] for s in samples):7.1f}  {stage}")
    print(f"  {statistics.median(sum(s[1:]) for s in samples):7.1f}  above the floor, in all")


CHECKER = """
import json, statistics, sys, time
from pmfsm.dsl import loader, properties
from pmfsm.dsl.compile import compile_gait
out = {}
for gait in sys.argv[1:]:
    checked = loader.check(gait, ("upstairs", "downstairs"))
    times = []
    for _ in range(RUNS):
        t = time.perf_counter()
        found, bounds = properties.check(compile_gait(checked.spec, checked.reflexes, checked.resolved),
                                         checked.spec, checked.reflexes)
        times.append(1e3 * (time.perf_counter() - t))
    out[gait] = (statistics.median(times), bounds.configurations, [d.code for d in found])
print(json.dumps(out))
"""


def checker(runs: int, env: dict[str, str]) -> None:
    import json

    gaits = sorted(str(p.relative_to(REPO)) for p in (REPO / "gaits").glob("*.*")
                   if p.suffix in (".fsm", ".yaml"))
    found = json.loads(subprocess.run(
        [sys.executable, "-c", CHECKER.replace("RUNS", str(runs)), *gaits], cwd=REPO,
        check=True, capture_output=True, env=env, text=True).stdout)
    print(f"model checker, in process (compile + explore + properties + bounds), median over "
          f"{runs} runs, with --reflex upstairs --reflex downstairs:")
    for gait, (ms, configs, codes) in found.items():
        print(f"  {ms:6.2f} ms  {configs:4d} configurations  {gait}  {' '.join(codes) or 'passes'}")
    print(f"whole check as a fresh process (pmfsm compile GAIT --check --reflex upstairs "
          f"--reflex downstairs), median over {runs} runs:")
    for gait in gaits:
        cmd = [sys.executable, "-m", "pmfsm", "compile", gait, "--check", "--reflex",
               "upstairs", "--reflex", "downstairs"]
        timed(cmd, env)
        samples = [timed(cmd, env) for _ in range(runs)]
        print(f"  {statistics.median(s[0] for s in samples) * 1e3:6.1f} ms wall "
              f"{statistics.median(s[1] for s in samples) * 1e3:6.1f} ms cpu  {gait}")


def commands() -> dict[str, list[str]]:
    py = sys.executable
    out = {
        f"python -c '{BARE}'": [py, "-c", BARE],
        f"python -c '{BASEMODEL}'": [py, "-c", BASEMODEL],
        "python -c '... + one model class'": [py, "-c", ONE_MODEL],
        "python -m pmfsm compile gaits/trot.fsm --check": [
            py, "-m", "pmfsm", "compile", "gaits/trot.fsm", "--check"],
    }
    pmfsm = shutil.which("pmfsm")
    if pmfsm:
        out["pmfsm compile gaits/trot.fsm --check"] = [pmfsm, "compile", "gaits/trot.fsm",
                                                       "--check"]
    return out


def timed(cmd: list[str], env: dict[str, str]) -> tuple[float, float]:
    """(wall s, CPU s) of one run of `cmd`."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(cmd, cwd=REPO, check=True, stdout=subprocess.DEVNULL, env=env)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def measure(runs: int, env: dict[str, str], title: str) -> None:
    cmds = commands()
    for cmd in cmds.values():  # warm the caches (lark's grammar cache, .pyc, file cache)
        timed(cmd, env)
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in cmds}
    for _ in range(runs):
        for name, cmd in cmds.items():
            times[name].append(timed(cmd, env))
    base_wall = statistics.median(t[0] for t in next(iter(times.values())))
    base_cpu = statistics.median(t[1] for t in next(iter(times.values())))
    print(f"{title}: median over {runs} runs ({sys.executable})")
    print("      wall           cpu")
    for name, values in times.items():
        wall = statistics.median(t[0] for t in values)
        cpu = statistics.median(t[1] for t in values)
        print(f"  {wall * 1000:6.1f} ms {wall / base_wall:4.2f}x  {cpu * 1000:6.1f} ms "
              f"{cpu / base_cpu:4.2f}x  {name}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--increments", action="store_true",
                        help="also time each stage above the pydantic floor, in process")
    parser.add_argument("--checker", action="store_true",
                        help="only time the model checker on every stock gait")
    args = parser.parse_args()
    env = dict(os.environ)
    if args.checker:
        checker(args.runs, env)
        return
    measure(args.runs, env, "as this shell runs them"
            + (" (PYTHONDONTWRITEBYTECODE set)" if env.get("PYTHONDONTWRITEBYTECODE") else ""))
    if env.get("PYTHONDONTWRITEBYTECODE"):
        with tempfile.TemporaryDirectory(prefix="pmfsm-pyc-") as cache:
            env.pop("PYTHONDONTWRITEBYTECODE")
            env["PYTHONPYCACHEPREFIX"] = cache
            print()
            measure(args.runs, env, "with bytecode caches (PYTHONPYCACHEPREFIX)")
    if args.increments:
        print()
        increments(args.runs, env)


if __name__ == "__main__":
    main()
