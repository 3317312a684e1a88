"""The cost of TorchRL itself per env step, against the overhead budget of `pmfsm bench`.

    python benchmarks/bench_torchrl_floor.py [--num-envs 16 64] [--steps 2000]

A no-physics env with A1Env's exact specs (observation, the nested "info" and
"reward_terms", reward, done/terminated/truncated; agent pmfsm-reflex) is stepped through
`step_and_maybe_reset`, as a collector does. Its `_step` does the least an EnvBase can:

- "prebuilt": returns a clone of one TensorDict built at start-up (TorchRL's own cost:
  the step wrapper, key moves into "next", done checks, the `_reset` mask handling);
- "packed": builds the output TensorDict each step from preallocated tensors, nested as
  A1Env._pack nests it (adds what constructing that TensorDict costs).

Beside them, the budget: the overhead per control step that env/raw >= 0.95 (and >= 0.85)
allows, from raw MuJoCo's step time at the same N (pmfsm.envs.physics_rate.raw_physics_rate,
best of 3). Overhead of A1Env is at least the "prebuilt" figure whatever the physics, FSM
and read-out cost; when that alone exceeds the budget, the target cannot be met with
TorchRL's EnvBase on this machine.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))


def floor_env(template, packed: bool):
    """An EnvBase with `template`'s specs whose step returns zeros (no physics)."""
    import torch
    from tensordict import TensorDict
    from torchrl.envs import EnvBase

    class FloorEnv(EnvBase):
        batch_locked = True

        def __init__(self):
            super().__init__(device="cpu", batch_size=template.batch_size)
            self.observation_spec = template.observation_spec.clone()
            self.action_spec = template.action_spec.clone()
            self.reward_spec = template.reward_spec.clone()
            self.done_spec = template.done_spec.clone()
            full = self.full_observation_spec.zero()
            full.update(self.full_done_spec.zero())
            full["reward"] = self.reward_spec.zero()
            self._out = full  # every leaf [N, ...], preallocated once
            self._leaves = {k: v for k, v in full.items(True, True)}

        def _pack(self) -> TensorDict:
            if not packed:
                return self._out.clone()
            nested: dict = {}
            for key, value in self._leaves.items():  # as A1Env._pack: dicts of fresh leaves
                key = key if isinstance(key, tuple) else (key,)
                node = nested
                for part in key[:-1]:
                    node = node.setdefault(part, {})
                node[key[-1]] = value.clone()
            return TensorDict(nested, batch_size=self.batch_size, device=self.device)

        def _step(self, tensordict):
            return self._pack()

        def _reset(self, tensordict=None, **kwargs):
            out = self._pack()
            del out["reward"]
            return out

        def _set_seed(self, seed):
            return seed

    return FloorEnv()


def step_us(env, steps: int, repeats: int = 3) -> float:
    """µs per `step_and_maybe_reset` call, best of `repeats` runs of `steps`."""
    import torch

    td = env.reset()
    td["action"] = torch.zeros(env.action_spec.shape)
    for _ in range(100):
        _, td = env.step_and_maybe_reset(td)
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(steps):
            _, td = env.step_and_maybe_reset(td)
        best = min(best, (time.perf_counter() - start) / steps)
    return best * 1e6


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--num-envs", type=int, nargs="+", default=[16, 64])
    parser.add_argument("--steps", type=int, default=2000)
    args = parser.parse_args(argv)
    import torch

    from pmfsm.envs.physics_rate import raw_physics_rate

    from pmfsm.envs import make_env

    torch.set_num_threads(1)
    print("bench_torchrl_floor: us per control step (best of 3 runs of "
          f"{args.steps} steps); budget = raw step time x (1/target - 1)")
    print(f"{'N':>5} {'prebuilt':>9} {'packed':>8} {'raw step':>9} "
          f"{'budget@0.95':>12} {'budget@0.85':>12}")
    for n in args.num_envs:
        template = make_env("vel", "pmfsm-reflex", num_envs=n, seed=0)
        prebuilt = step_us(floor_env(template, packed=False), args.steps)
        packed = step_us(floor_env(template, packed=True), args.steps)
        raw_us = n / raw_physics_rate(n) * 1e6  # µs per control step of all n robots
        template.close()
        print(f"{n:>5} {prebuilt:>9.0f} {packed:>8.0f} {raw_us:>9.0f} "
              f"{raw_us * (1 / 0.95 - 1):>12.0f} {raw_us * (1 / 0.85 - 1):>12.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
