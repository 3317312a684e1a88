"""Cost of a stairs reset of every robot: new courses drawn (`sample_courses`, as
pmfsm.envs.randomization draws them) and `BatchedSim.reset` with them, and, inside it,
`BatchedSim._write_boxes` (box poses, sizes and bounding volumes of the new courses).

    python benchmarks/bench_reset.py                 # N = 16, 64, 256 on the `str` course
    python benchmarks/bench_reset.py --num-envs 64 --repeats 50

Times are the best of `repeats` calls (ms), wall clock, one physics thread: the least
disturbed by other load on a shared machine; take them as indicative. No TorchRL, no FSM.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout

from pmfsm.envs.sim import BatchedSim  # noqa: E402
from pmfsm.envs.task import load_task  # noqa: E402
from pmfsm.envs.terrain import sample_courses  # noqa: E402


def best_ms(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1e3 * min(times)


def measure(num_envs: int, repeats: int) -> tuple[float, float]:
    """(ms per full stairs reset, ms per _write_boxes of as many new courses)."""
    course = load_task("str").terrain.stairs
    sim = BatchedSim(num_envs=num_envs, nthread=1, terrain=course)
    rng = np.random.default_rng(0)
    everyone = np.ones(num_envs, dtype=bool)
    ids = np.arange(num_envs, dtype=np.int32)
    courses = sample_courses(course, num_envs, rng)
    # a reset as the env does it: draw the courses (randomization.physics_draws), write them
    reset = best_ms(lambda: sim.reset(everyone, sample_courses(course, num_envs, rng)), repeats)
    boxes = best_ms(lambda: sim._write_boxes(ids, courses), repeats)  # noqa: SLF001
    return reset, boxes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--num-envs", type=int, nargs="+", default=[16, 64, 256])
    parser.add_argument("--repeats", type=int, default=30)
    args = parser.parse_args()
    print(f"{'N':>5} {'reset (ms)':>11} {'_write_boxes (ms)':>18}")
    for n in args.num_envs:
        reset, boxes = measure(n, args.repeats)
        print(f"{n:>5} {reset:11.2f} {boxes:18.3f}", flush=True)


if __name__ == "__main__":
    main()
