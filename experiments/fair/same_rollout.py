"""Does this checkout's env step exactly as another commit's? Rolls a task's env with seeded
random actions and saves the rewards and observations, so two checkouts' files can be
compared bit for bit (a new task feature switched off must change nothing).

    PYTHONPATH=<worktree A> python experiments/fair/same_rollout.py TASK --out a.pt
    PYTHONPATH=<worktree B> python experiments/fair/same_rollout.py TASK --out b.pt --compare a.pt

Defaults: agent pmfsm-reflex, 4 robots, scenario seed 5, 120 control steps.
"""
import argparse
import sys
from pathlib import Path

import torch

from pmfsm import make_env


def rollout(task: str, agent: str, robots: int, seed: int, steps: int):
    """(rewards [T, N, 1], observations [T, N, D]) under uniform random raw actions."""
    env = make_env(task, agent, num_envs=robots, seed=seed)
    td, gen = env.reset(), torch.Generator().manual_seed(1)
    rewards, observations = [], []
    for _ in range(steps):
        td["action"] = torch.rand(robots, env.action_spec.shape[-1], generator=gen) * 2 - 1
        td = env.step(td)["next"]
        rewards.append(td["reward"].clone())
        observations.append(td["observation"].clone())
    return torch.stack(rewards), torch.stack(observations)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("task")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--compare", type=Path, help="a file this script wrote from another checkout")
    ap.add_argument("--agent", default="pmfsm-reflex")
    ap.add_argument("--robots", type=int, default=4)
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--steps", type=int, default=120)
    args = ap.parse_args(argv)
    mine = rollout(args.task, args.agent, args.robots, args.seed, args.steps)
    torch.save(mine, args.out)
    if args.compare is None:
        return 0
    other = torch.load(args.compare)
    same = [torch.equal(a, b) for a, b in zip(mine, other)]
    print(f"rewards identical: {same[0]}; observations identical: {same[1]}")
    return 0 if all(same) else 1


if __name__ == "__main__":
    sys.exit(main())
