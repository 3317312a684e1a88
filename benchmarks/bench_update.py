"""The PPO update's cost per gradient step, with the whole collected batch against only the
keys the loss reads (pmfsm.train.update.loss_keys, what `ppo_update` indexes).

    python benchmarks/bench_update.py [--envs 64] [--steps 128] [--agent pmfsm] [--repeats 3]

One batch of `envs` x `steps` frames is collected on train-flat with a fresh policy
(torchrl Collector), GAE is computed once, then for each form of the batch: the time to
index one minibatch (`minibatch_size` frames of the stock config) and the time per
gradient step of `gradient_steps` (stock epochs and minibatches), best of `repeats`,
interleaved. The numbers that come out of the two forms are the same
(tests/train/test_update_keys.py).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", type=int, default=64)
    parser.add_argument("--steps", type=int, default=128)
    parser.add_argument("--agent", default="pmfsm")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    import torch
    from torchrl.collectors import Collector

    from pmfsm.envs import make_env
    from pmfsm.train.config import load_config
    from pmfsm.train.update import build_learner, compute_advantage, gradient_steps, loss_keys

    torch.set_num_threads(1)
    torch.manual_seed(0)
    cfg = load_config("ppo")
    env = make_env("train-flat", args.agent, num_envs=args.envs, seed=0)
    learner = build_learner(cfg, env.observation_spec["observation"].shape[-1], 11,
                            cfg.init_log_std)
    frames = args.envs * args.steps
    collector = Collector(env, learner.actor, frames_per_batch=frames, total_frames=frames,
                          auto_register_policy_transforms=False)
    batch = next(iter(collector))
    collector.shutdown()
    compute_advantage(learner, batch, cfg)
    forms = {"whole batch": batch.reshape(-1),
             "loss keys only": batch.reshape(-1).select(*loss_keys(learner))}
    index = torch.randperm(frames)[:cfg.minibatch_size]
    steps_per_update = cfg.epochs * -(-frames // cfg.minibatch_size)
    best = {name: [float("inf"), float("inf")] for name in forms}
    for _ in range(args.repeats):
        for name, flat in forms.items():
            start = time.perf_counter()
            for _ in range(20):
                flat[index]
            best[name][0] = min(best[name][0], (time.perf_counter() - start) / 20)
            start = time.perf_counter()
            gradient_steps(learner, flat, cfg)
            best[name][1] = min(best[name][1], (time.perf_counter() - start) / steps_per_update)
    print(f"bench_update: {args.agent}, one batch of {frames} frames, minibatch "
          f"{cfg.minibatch_size}, {steps_per_update} gradient steps per update, 1 torch thread, "
          f"best of {args.repeats}")
    print(f"{'batch':<16} {'index (ms)':>11} {'gradient step (ms)':>19}")
    for name, (idx, step) in best.items():
        print(f"{name:<16} {idx * 1e3:>11.2f} {step * 1e3:>19.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
