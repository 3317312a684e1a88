"""Training speed against its physics floor: one fixed short `pmfsm train` run.

A run of `--frames` frames (default 4 batches of 64 robots x 128 control steps, seed 0,
the stock PPO config otherwise) is trained from scratch in a temporary folder, and its
wall time split as the trainer records it (summary.json `time_split_s`): simulation (env
stepping inside the collector), policy (actor forward passes in the collector) and update
(GAE + PPO epochs). Beside it, the physics floor: raw MuJoCo stepping of the same robots
for the same frames (`pmfsm.envs.physics_rate.raw_physics_rate`, best of 3, the same
physics threads, no TorchRL, no FSM). The headline is one number, training time / physics
floor. The time spent inside `BatchedSim.step` during the run is printed too: measured in
the same process as the training, it is the figure a busy machine distorts least.

    python benchmarks/bench_train.py [--frames 32768] [--agent pmfsm] [--task train-flat]
                                     [--envs 64] [--steps 128] [--seed 0]
                                     [--minibatch-size 2048] [--epochs 5]

`--frames 2000000` is the paper's budget (a full run: minutes).
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))


class PhysicsTimer:
    """`make_env` that times every `BatchedSim.step` of the envs it builds (seconds)."""

    def __init__(self):
        self.seconds = 0.0
        self.threads: int | None = None

    def __call__(self, *args, **kwargs):
        from pmfsm.envs import make_env

        env = make_env(*args, **kwargs)
        sim = getattr(env, "sim", None)
        if sim is not None and hasattr(sim, "step"):
            self.threads = getattr(sim, "nthread", None)
            step = sim.step

            def timed_step(*step_args, **step_kwargs):
                start = time.perf_counter()
                out = step(*step_args, **step_kwargs)
                self.seconds += time.perf_counter() - start
                return out

            sim.step = timed_step
        return env


def train_once(args, physics: PhysicsTimer) -> tuple[dict, object]:
    """(the run's summary (summary.json), its PPOConfig), trained in a temporary folder."""
    from pmfsm.train.config import load_config
    from pmfsm.train.ppo import train
    from pmfsm.train.resolved import ResolvedRun

    cfg = load_config("ppo", frames=args.frames, num_envs=args.envs,
                      steps_per_env=args.steps, checkpoint_every=10 ** 9,
                      minibatch_size=args.minibatch_size, epochs=args.epochs)
    with tempfile.TemporaryDirectory(prefix="pmfsm-bench-train-") as out:
        run = ResolvedRun.resolve(args.agent, args.task, cfg, seed=args.seed)
        return train(run, Path(out) / "run", progress=False, make_env=physics), cfg


def physics_floor(args, frames: int, threads: int | None) -> float:
    """Seconds raw MuJoCo takes for `frames` control steps of `args.envs` robots."""
    from pmfsm.envs.physics_rate import raw_physics_rate

    from pmfsm.envs.task import load_task

    stairs = load_task(args.task).terrain.kind == "stairs"
    rate = raw_physics_rate(args.envs, stairs=stairs, nthread=threads, num_steps=args.steps)
    return frames / rate


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=4 * 64 * 128)
    parser.add_argument("--agent", default="pmfsm")
    parser.add_argument("--task", default="train-flat")
    parser.add_argument("--envs", type=int, default=64)
    parser.add_argument("--steps", type=int, default=128, help="control steps per robot per batch")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--minibatch-size", type=int, default=None,
                        help="PPO frames per gradient step (default: the stock config's)")
    parser.add_argument("--epochs", type=int, default=None,
                        help="PPO passes per batch (default: the stock config's)")
    args = parser.parse_args(argv)
    if min(args.frames, args.envs, args.steps) < 1:
        parser.error("--frames, --envs and --steps must be positive")

    physics = PhysicsTimer()
    summary, cfg = train_once(args, physics)
    frames, wall = summary["frames_this_session"], summary["wall_s_this_session"]
    split = summary["time_split_s"]
    floor = physics_floor(args, frames, physics.threads)
    other = wall - sum(split.values())
    print(f"bench_train: {args.agent} on {args.task}, {args.envs} robots x {args.steps} steps "
          f"per batch, {frames} frames, seed {args.seed}, physics threads {physics.threads}"
          + f", PPO {cfg.epochs} epochs x minibatch {cfg.minibatch_size}")
    print(f"  training      {wall:8.2f} s  {frames / wall:8.0f} frames/s")
    print(f"    simulation  {split['sim_s']:8.2f} s  (inside BatchedSim.step {physics.seconds:.2f} s)")
    print(f"    policy      {split['policy_s']:8.2f} s")
    print(f"    update      {split['update_s']:8.2f} s")
    print(f"    other       {other:8.2f} s  (logging, checkpoint; set-up not counted)")
    print(f"  physics floor {floor:8.2f} s  {frames / floor:8.0f} frames/s  "
          "(raw MuJoCo, same robots and frames, best of 3)")
    print(f"  in-run physics share {physics.seconds / wall:.2f}  "
          f"(training time / in-run physics time {wall / max(physics.seconds, 1e-9):.2f})")
    print(f"training time / physics floor: {wall / floor:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
