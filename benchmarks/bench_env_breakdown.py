"""Where an env step's time goes: per-call wall timers around each stage of `A1Env._step`.

    python benchmarks/bench_env_breakdown.py [--num-envs 16 64] [--task vel] [--agent pmfsm-reflex]
                                             [--steps 200] [--mode no_grad inference]

The env is stepped with action 0 through `step_and_maybe_reset` (as `pmfsm bench` and a
collector do) under each grad mode of `--mode` (the collector runs under no_grad). The
prior's step, `BatchedSim.step`, the read-out, the TensorDict packing and the action map
are wrapped with timers. The output is µs per control step for each, "overhead" (the step
minus the physics) and "outside _step" (TorchRL's `step_and_maybe_reset` around it).
Timed on the machine as it is: run it on an idle one.
"""
from __future__ import annotations

import argparse
import collections
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout

STAGES = (("prior", "step"), ("sim", "step"), ("env", "_read_out"), ("env", "_pack"),
          ("action_map", "split"), ("action_map", "compose"), ("env", "_step"))


def breakdown(task: str, agent: str, num_envs: int, steps: int, mode: str) -> dict[str, float]:
    """µs per control step of each stage, plus "wall", "overhead" and "outside _step"."""
    import torch

    from pmfsm.envs import make_env

    env = make_env(task, agent, num_envs=num_envs, seed=0)
    spent = collections.Counter()
    for owner, name in STAGES:
        obj = env if owner == "env" else getattr(env, owner)
        inner = getattr(obj, name)

        def timed(*args, _inner=inner, _label=f"{owner}.{name}", **kwargs):
            start = time.perf_counter()
            out = _inner(*args, **kwargs)
            spent[_label] += time.perf_counter() - start
            return out

        setattr(obj, name, timed)
    context = {"no_grad": torch.no_grad, "inference": torch.inference_mode,
               "grad": torch.enable_grad}[mode]
    td = env.reset()
    td["action"] = torch.zeros(num_envs, env.action_spec.shape[-1])  # 2k + 3
    with context():
        for _ in range(50):  # warm-up
            _, td = env.step_and_maybe_reset(td)
        spent.clear()
        start = time.perf_counter()
        for _ in range(steps):
            _, td = env.step_and_maybe_reset(td)
        wall = time.perf_counter() - start
    env.close()
    out = {k: v / steps * 1e6 for k, v in spent.items()}
    out["wall"] = wall / steps * 1e6
    out["overhead"] = out["wall"] - out["sim.step"]
    out["outside _step"] = out["wall"] - out["env._step"]
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--num-envs", type=int, nargs="+", default=[16, 64])
    parser.add_argument("--task", default="vel")
    parser.add_argument("--agent", default="pmfsm-reflex")
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--mode", nargs="+", choices=("no_grad", "inference", "grad"),
                        default=["no_grad"])
    args = parser.parse_args(argv)
    import torch

    torch.set_num_threads(1)  # the cores belong to MuJoCo's threads
    rows = ("prior.step", "sim.step", "env._read_out", "env._pack", "action_map.split",
            "action_map.compose", "outside _step", "overhead", "wall")
    results = {(n, m): breakdown(args.task, args.agent, n, args.steps, m)
               for n in args.num_envs for m in args.mode}
    print(f"bench_env_breakdown: {args.agent} on {args.task}, action 0, {args.steps} steps; "
          "us per control step")
    print(f"{'stage':<20}" + "".join(f"{f'N={n} {m}':>18}" for n, m in results))
    for row in rows:
        print(f"{row:<20}" + "".join(f"{r[row]:>18.1f}" for r in results.values()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
