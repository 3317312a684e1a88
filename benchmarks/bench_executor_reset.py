"""FSMExecutor.reset(mask) at N robots: the per-buffer torch.where it uses against one
TensorDict.where over the same buffers (the alternative measured for issue 11).

    python benchmarks/bench_executor_reset.py --num-envs 64
"""
import argparse
import sys
import timeit
from pathlib import Path

import torch
from tensordict import TensorDict

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "runtime"))
import runtime_fixtures as F  # noqa: E402  (the hand-written trot with UR and DR)

from pmfsm.runtime import FSMExecutor  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--num-envs", type=int, default=64)
    ap.add_argument("--repeats", type=int, default=2000)
    args = ap.parse_args()
    torch.set_num_threads(1)
    n = args.num_envs
    ex = FSMExecutor(F.trot([F.UPSTAIRS, F.DOWNSTAIRS]), n, 0.025, F.kinematics())
    mask = torch.zeros(n, dtype=torch.bool)
    mask[::7] = True

    def tensordict_where():
        current = TensorDict({k: getattr(ex, k) for k in ex._fresh.keys()}, batch_size=[n])
        for name, value in ex._fresh.where(mask, current).items():
            setattr(ex, name, value)

    for label, fn in (("per-buffer torch.where (used)", lambda: ex.reset(mask)),
                      ("one TensorDict.where", tensordict_where)):
        best = min(timeit.repeat(fn, number=args.repeats, repeat=3)) / args.repeats
        print(f"{label:32s} N={n}: {best * 1e6:7.0f} us per masked reset")


if __name__ == "__main__":
    main()
