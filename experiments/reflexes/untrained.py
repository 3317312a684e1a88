"""The untrained FSM (action 0: nominal rho, no feedback) with and without reflexes: falls,
capped distance, success and reflex firings, on STR and on flat ground with the training
perturbations (train-flat: pushes, dropped steps, CoM offset), where every firing is false.

    python experiments/reflexes/untrained.py                 # stock -> results/reflexes/untrained-stock.json
    python experiments/reflexes/untrained.py --noise 0.37    # + Gaussian action noise (std)
    python experiments/reflexes/untrained.py --reflex A.fsm --reflex B.fsm --tag variant
    python experiments/reflexes/untrained.py --gait results/reflexes/gait-variants/X.fsm --tag X

Episodes: 32 per (task, agent), 25 s, scenario seed 10 000 (the eval seed set).
"""
import argparse
import json
import sys
import time
from pathlib import Path

import torch

import pmfsm
from pmfsm.evaluate.episodes import SCENARIO_SEED_BASE, run_episodes
from pmfsm.evaluate.metrics import summarize

RESULTS = Path(__file__).resolve().parents[2] / "results" / "reflexes"  # the outputs' folder


class Noise:
    """Action 0 plus N(0, std^2) on every action, clipped as the env clips (a fixed seed)."""

    def __init__(self, std: float, on: str = "all", seed: int = 0):
        self.std, self.gen = std, torch.Generator().manual_seed(seed)
        self.mask = torch.ones(11)  # on: "all", "rho" (f, A, h) or "feedback" (the other 8)
        if on == "rho":
            self.mask[3:] = 0
        elif on == "feedback":
            self.mask[:3] = 0

    def __call__(self, td):
        shape = td["observation"].shape[:-1] + (11,)
        noise = torch.randn(shape, generator=self.gen) * self.std * self.mask
        td["action"] = noise.clamp(-1, 1)
        return td


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--tasks", default="str,train-flat")
    ap.add_argument("--episodes", type=int, default=32)
    ap.add_argument("--noise", type=float, default=0.0)
    ap.add_argument("--noise-on", default="all", choices=("all", "rho", "feedback"))
    ap.add_argument("--reflex", action="append", help="reflex spec (default: the stock ones)")
    ap.add_argument("--agents", default="pmfsm,pmfsm-reflex")
    ap.add_argument("--gait", help="FSM gait spec for the FSM agents (default: the stock trot)")
    ap.add_argument("--tag", default="stock")
    ap.add_argument("--out-dir", type=Path, default=RESULTS,
                    help="where untrained-<tag>[-noise...].json goes (default %(default)s)")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    out = {"command": "python experiments/reflexes/untrained.py " + " ".join(sys.argv[1:]),
           "episodes": args.episodes, "noise_std": args.noise, "noise_on": args.noise_on, "reflexes": args.reflex, "gait": args.gait}
    for task in args.tasks.split(","):
        for agent in args.agents.split(","):
            t0 = time.time()
            env = pmfsm.make_env(task, agent, num_envs=args.episodes, seed=SCENARIO_SEED_BASE,
                                 reflexes=args.reflex if agent == "pmfsm-reflex" else None,
                                 gait=args.gait if agent.startswith("pmfsm") else None)
            policy = Noise(args.noise, args.noise_on) if args.noise > 0 else None
            score = run_episodes(env, policy)
            episodes = score.episodes()
            s = summarize(episodes, env.task.metric.kind, score.reflex_ids)
            s["median_steps"] = float(score.steps.median())
            out[f"{task}/{agent}"] = s
            firings = {k: round(v, 2) for k, v in s["reflex_firings_per_episode"].items()}
            print(f"{task:12s} {agent:13s} D_capped {s['distance_capped_mean']:5.2f} m  "
                  f"falls {s['falls']:2d}/{len(episodes)}  success {s['success_rate']:.2f}  "
                  f"E_v {s['velocity_error_mean']:.3f}/{s['velocity_error_stride_mean']:.3f}  "
                  f"firings/ep {firings}  in-reflex {s['reflex_time_fraction_mean']:.3f}  "
                  f"({time.time() - t0:.0f} s)", flush=True)
    suffix = "" if args.noise == 0 else f"-noise{args.noise:g}-{args.noise_on}"
    path = args.out_dir / f"untrained-{args.tag}{suffix}.json"
    path.write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
