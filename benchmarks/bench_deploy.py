"""The deployed controller's cost per control step on one CPU core (pmfsm.deploy).

    python benchmarks/bench_deploy.py [--steps 5000] [--batch 64] [--repeats 3] [--bundle DIR ...]

Without --bundle, the committed Table I checkpoints train-stairs/{pmfsm-reflex,pmtg}/s0 are
exported into a temporary folder first (`pmfsm export`). The process is pinned to one core
and ONNX Runtime to one thread. Each bundle's Controller steps through sensor readings
recorded from the MuJoCo env (the bundle's own controller driving the robots on str, so the
FSM changes state and the reflexes can fire): `steps` readings of one robot, and
`steps // 10` readings of `batch` robots stepped in one call. Per step: the whole `step`
(the readings checked, one graph call: observation, policy, action map, FSM/TG,
composition; the state kept) and the bare graph call (`run_with_iobinding` on the bound
buffers, the readings copied in outside the timing), as
median and 99th percentile over the steps, best of `repeats`; `cpu med` is the whole step's
median in this thread's CPU time (on a shared machine wall time also counts the time other
processes hold the core); for the batch also its median per robot.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from a checkout
TABLE1 = ROOT / "results" / "sweeps" / "table1" / "train-stairs"


def record_sensors(bundle: Path, steps: int, robots: int) -> list[dict]:
    """Sensor readings [robots, ...] on str, the robots driven by the bundle's controller."""
    import torch
    from torchrl.envs.utils import step_mdp

    from pmfsm.deploy import load_bundle
    from pmfsm.evaluate.bundle_eval import BundleDriver, build_env, robot_sensors

    env = build_env(load_bundle(bundle).manifest, "str", robots, 10_000)
    driver = BundleDriver(env, bundle)
    readings, td = [], env.reset()
    with torch.no_grad():
        while len(readings) < steps:
            readings.append({k: v.copy() for k, v in robot_sensors(env, td).items()})
            td = env.step(driver(td))
            if bool(td["next", "done"].all()):
                td, _ = env.reset(), driver.reset()
            else:
                td = step_mdp(td)
    env.close()
    return readings


def time_steps(fn, items, clock=time.perf_counter_ns) -> list[float]:
    """Microseconds per call, by `clock` (wall time, or this thread's CPU time, which a
    shared machine's other processes inflate less)."""
    out = []
    for item in items:
        t0 = clock()
        fn(item)
        out.append((clock() - t0) / 1e3)
    return out


def stats(us: list[float]) -> tuple[float, float]:
    import numpy as np

    return float(np.median(us)), float(np.percentile(us, 99))


def bench(bundle: Path, readings: list[dict], robots: int, repeats: int) -> dict:
    from pmfsm.deploy import Controller

    c = Controller.from_bundle(bundle, threads=1, robots=robots)
    best = {}
    for _ in range(repeats):
        c.reset()
        whole = stats(time_steps(c.step, readings))
        c.reset()
        cpu = stats(time_steps(c.step, readings, time.thread_time_ns))
        c.reset()

        def graph_only(s):  # the readings copied in outside the timing, then the graph call
            c._read(s)
            t0 = time.perf_counter_ns()
            c._run()
            t1 = time.perf_counter_ns()
            c.step(s)  # (the same call again, untimed, and the state advanced)
            return (t1 - t0) / 1e3

        graph = stats([graph_only(s) for s in readings])
        for key, value in (("step", whole), ("cpu", cpu), ("graph", graph)):
            if key not in best or value[0] < best[key][0]:
                best[key] = value
    return best


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--batch", type=int, default=64)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--bundle", type=Path, nargs="*")
    args = parser.parse_args(argv)
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    with tempfile.TemporaryDirectory(prefix="bench-deploy-") as tmp:
        bundles = args.bundle
        if not bundles:
            from pmfsm.export.bundle import export

            bundles = []
            for agent in ("pmfsm-reflex", "pmtg"):
                bundles.append(Path(tmp) / agent)
                export(TABLE1 / agent / "s0" / "latest.pt", bundles[-1])
        print(f"bench_deploy: sensor readings recorded on str, 1 core, ONNX Runtime 1 thread, "
              f"best of {args.repeats}; microseconds per control step")
        print(f"{'bundle':<16} {'robots':>6} {'steps':>6} {'step med':>9} {'step p99':>9} "
              f"{'cpu med':>8} {'graph med':>10} {'graph p99':>10} {'med/robot':>10}  load")
        for bundle in bundles:
            for robots, steps in ((1, args.steps), (args.batch, max(100, args.steps // 10))):
                readings = record_sensors(bundle, steps, robots)
                r = bench(bundle, readings, robots, args.repeats)
                print(f"{bundle.name:<16} {robots:6d} {steps:6d} {r['step'][0]:9.1f} "
                      f"{r['step'][1]:9.1f} {r['cpu'][0]:8.1f} {r['graph'][0]:10.1f} "
                      f"{r['graph'][1]:10.1f} {r['step'][0] / robots:10.2f}  "
                      f"{os.getloadavg()[0]:.1f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
