"""The deployed controller's cost per control step on one CPU core (pmfsm.deploy).

    python benchmarks/bench_deploy.py [--steps 5000] [--repeats 3] [--bundle DIR ...]

Without --bundle, the committed Table I checkpoints train-stairs/{pmfsm-reflex,pmtg}/s0 are
exported into a temporary folder first (`pmfsm export`). The process is pinned to one core
and ONNX Runtime to one thread. Each bundle's Controller steps through `steps` sensor
readings recorded from the MuJoCo env (the bundle's own controller driving 1 robot on str,
so the FSM changes state and the reflexes can fire); per step: the whole `step` (observation,
ONNX policy, prior, composition), and the ONNX call and the prior step alone, as median and
99th percentile over the steps, best of `repeats`; `cpu med` is the whole step's median in
this thread's CPU time (on a shared machine wall time also counts the time other processes
hold the core).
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


def record_sensors(bundle: Path, steps: int) -> list[dict]:
    """Sensor readings of one robot on str, driven by the bundle's controller."""
    import torch
    from torchrl.envs.utils import step_mdp

    from pmfsm.deploy import load_bundle
    from pmfsm.evaluate.bundle_eval import BundleDriver, build_env, robot_sensors

    env = build_env(load_bundle(bundle).manifest, "str", 1, 10_000)
    driver = BundleDriver(env, bundle)
    readings, td = [], env.reset()
    with torch.no_grad():
        while len(readings) < steps:
            readings.append({k: (v.copy() if hasattr(v, "copy") else v)
                             for k, v in robot_sensors(env, td, 0).items()})
            td = env.step(driver(td))
            if bool(td["next", "done"].any()):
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


def numpy_op_us(calls: int = 20000) -> float:
    """Median wall time of one np.add on two [4] float32 arrays (the machine's load shows
    here: the controller's cost is mostly such calls)."""
    import numpy as np

    a = np.ones(4, np.float32)
    return stats(time_steps(lambda _: np.add(a, a), range(calls)))[0]


def bench(bundle: Path, readings: list[dict], repeats: int) -> dict:
    import numpy as np

    from pmfsm.deploy import Controller

    c = Controller.from_bundle(bundle, threads=1)
    best = {}
    for _ in range(repeats):
        c.reset()
        whole = stats(time_steps(c.step, readings))
        c.reset()
        cpu = stats(time_steps(c.step, readings, time.thread_time_ns))
        c.reset()
        obs = [c.observation(s).copy() for s in readings[:2000]]
        onnx = stats(time_steps(lambda o: c._session.run(None, {"observation": o}), obs))
        c.reset()
        rho = np.array([3.0, 0.3, 0.08], np.float32)
        fb = np.zeros((c.L, 2), np.float32)
        prior_in = [(np.asarray(s["contacts"], bool),
                     np.asarray(s["joint_pos"], np.float32).reshape(c.L, 3)) for s in readings]
        prior = stats(time_steps(lambda a: c.prior.step(rho, a[0], a[1], fb), prior_in))
        for key, value in (("step", whole), ("cpu", cpu), ("onnx", onnx), ("prior", prior)):
            if key not in best or value[0] < best[key][0]:
                best[key] = value
    return best


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000)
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
        print(f"bench_deploy: {args.steps} recorded sensor readings (str), 1 core, ONNX Runtime "
              f"1 thread, best of {args.repeats}; microseconds per control step")
        print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; one numpy "
              f"ufunc on a [4] array: {numpy_op_us():.2f} us median (the prior is mostly such calls)")
        print(f"{'bundle':<16} {'step med':>9} {'step p99':>9} {'cpu med':>8} {'onnx med':>9} "
              f"{'prior med':>10} {'prior p99':>10}")
        for bundle in bundles:
            readings = record_sensors(bundle, args.steps)
            r = bench(bundle, readings, args.repeats)
            print(f"{bundle.name:<16} {r['step'][0]:9.1f} {r['step'][1]:9.1f} {r['cpu'][0]:8.1f} "
                  f"{r['onnx'][0]:9.1f} {r['prior'][0]:10.1f} {r['prior'][1]:10.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
