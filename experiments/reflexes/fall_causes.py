"""How trained agents fall on STR: per fall, where (x, m), how (roll / pitch at the fall,
deg; trunk height above the terrain, m) and what the terrain under the trunk was doing.

    python experiments/reflexes/fall_causes.py CKPT... [--episodes 10] [--json out.json]

Episodes, scenarios and actions are those of `pmfsm eval CKPT --task str` (scenario seed
10 000, deterministic policy), so the falls are the ones the table counts.
"""
import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
import torch
from tensordict.nn import InteractionType, set_interaction_type

import pmfsm
from pmfsm.train.checkpoint import load_checkpoint
from pmfsm.evaluate.episodes import SCENARIO_SEED_BASE, load_policy, run_episodes
from pmfsm.envs.run_spec import RunSpec


def roll_pitch(quat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """[N] roll and pitch (deg) from (w, x, y, z) quaternions."""
    w, x, y, z = quat.T
    roll = np.degrees(np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)))
    pitch = np.degrees(np.arcsin(np.clip(2 * (w * y - z * x), -1, 1)))
    return roll, pitch


def falls_of(path: Path, episodes: int) -> dict:
    ckpt = load_checkpoint(path)
    actor = load_policy(ckpt)
    env = pmfsm.make_env("str", ckpt["agent"], num_envs=episodes, seed=SCENARIO_SEED_BASE,
                         run=RunSpec.restore(ckpt["specs"], ckpt["agent"]))
    seen = {}

    def on_step(t, score):  # before the score's update: alive = not yet counted as done
        sim = env.sim
        roll, pitch = roll_pitch(sim.qpos[:, 3:7])
        ground = sim.course.height_at(sim.qpos[:, 0])
        for i in range(episodes):
            if bool(score.alive[i]):
                seen[i] = {"t_s": (t + 1) * env.task.control_dt, "x_m": float(sim.qpos[i, 0]),
                           "roll_deg": float(roll[i]), "pitch_deg": float(pitch[i]),
                           "height_m": float(sim.qpos[i, 2] - ground[i])}

    torch.manual_seed(SCENARIO_SEED_BASE)
    with torch.no_grad(), set_interaction_type(InteractionType.DETERMINISTIC):
        score = run_episodes(env, actor, on_step)
    falls = [seen[i] for i in range(episodes) if bool(score.fell[i])]
    by = {"roll": 0, "pitch": 0, "height": 0}
    for f in falls:
        tilt = max(abs(f["roll_deg"]), abs(f["pitch_deg"]))
        if tilt >= 60 * 0.8:
            by["roll" if abs(f["roll_deg"]) >= abs(f["pitch_deg"]) else "pitch"] += 1
        else:
            by["height"] += 1
    return {"checkpoint": str(path), "agent": ckpt["agent"], "episodes": episodes,
            "falls": falls, "mostly": by,
            "median_fall_x_m": float(np.median([f["x_m"] for f in falls])) if falls else math.nan}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("checkpoints", nargs="+", type=Path)
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    out = {"command": "python experiments/reflexes/fall_causes.py " + " ".join(sys.argv[1:]), "runs": []}
    for path in args.checkpoints:
        r = falls_of(path, args.episodes)
        out["runs"].append(r)
        print(f"{r['agent']:13s} {path.parent.name}: {len(r['falls'])}/{args.episodes} falls, "
              f"by {r['mostly']}, median x {r['median_fall_x_m']:.2f} m", flush=True)
    if args.json:
        args.json.write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
