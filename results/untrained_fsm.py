"""The untrained PM-FSM (action 0: nominal rho, zero feedback) on the VEL and PER test
scenarios that `pmfsm eval` uses (10 episodes, scenario seed 10 000), scored like it, plus
the mean signed velocity error and the distance the target-velocity profile itself covers.
The notes in results/table1.md quote these figures.

    python results/untrained_fsm.py      # writes results/untrained_fsm.json (about 30 s)
"""
import json
from pathlib import Path

import torch
from torchrl.envs.utils import step_mdp

import pmfsm
from pmfsm.train.evaluate import SCENARIO_SEED_BASE, EpisodeScore

EPISODES, SEED = 10, 0
torch.set_num_threads(1)
out = {}
for task in ("vel", "per"):
    env = pmfsm.make_env(task, "pmfsm", num_envs=EPISODES, seed=SCENARIO_SEED_BASE + SEED)
    score = EpisodeScore(EPISODES)
    signed = torch.zeros(EPISODES)  # sum over counted steps of v_R - v_T (m/s)
    target_distance = torch.zeros(EPISODES)  # m covered by the target profile
    td = env.reset()
    while bool(score.alive.any()):
        td["action"] = torch.zeros(EPISODES, 11)
        td = env.step(td)
        info = td["next", "info"]
        alive = score.alive.clone()
        signed += torch.where(alive, (info["forward_velocity"] - info["target_velocity"]).view(-1), 0.0)
        target_distance += torch.where(alive, info["target_velocity"].view(-1) * env.task.control_dt, 0.0)
        score.update(info, td["next", "done"])
        td = step_mdp(td)
    e_v = torch.tensor(score.e_v())
    out[task] = {
        "E_v_mean": float(e_v.mean()), "signed_error_mean": float((signed / score.steps).mean()),
        "distance_mean": float(score.distance.mean()), "falls": int(score.fell.sum()),
        "target_profile_distance_mean": float(target_distance.mean()),
        "target_profile_distance_min": float(target_distance.min()),
        "target_profile_distance_max": float(target_distance.max()),
    }
    print(task, {k: round(v, 3) for k, v in out[task].items()})
Path(__file__).with_name("untrained_fsm.json").write_text(json.dumps(out, indent=2) + "\n")
