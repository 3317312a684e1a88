"""The reflex runtime before the guards (commit a71e55d, which had no telemetry): firings
counted as the executor's reflex row going 0 -> >0, falls and D, untrained (action 0),
32 robots, 25 s, scenario seed 10000, on that commit's train-flat and str tasks.

    git worktree add /tmp/old a71e55d && cd /tmp/old && \
        PYTHONPATH=. python /path/to/experiments/reflexes/old_runtime_firings.py train-flat,str old.json
"""
import sys, json
if len(sys.argv) != 3 or sys.argv[1] in ("-h", "--help"):
    sys.exit(__doc__ + "\nusage: old_runtime_firings.py TASK[,TASK] OUT.json")
import torch
from torchrl.envs.utils import step_mdp
import pmfsm
out = {}
for task in sys.argv[1].split(","):
  for agent in ("pmfsm", "pmfsm-reflex"):
    env = pmfsm.make_env(task, agent, num_envs=32, seed=10000)
    td = env.reset(); alive = torch.ones(32, dtype=torch.bool); fired = torch.zeros(32); dist = torch.zeros(32); fell = torch.zeros(32, dtype=torch.bool)
    prev = torch.zeros(32, dtype=torch.long)
    for t in range(1000):
        td["action"] = torch.zeros(32, 11); td = env.step(td)
        if agent == "pmfsm-reflex":
            row = env.prior.reflex_row.clone(); fired += ((prev == 0) & (row > 0) & alive).float(); prev = row
        nx = td["next"]; dist = torch.where(alive, nx["info","distance"].view(-1), dist)
        fell = torch.where(alive, nx["info","fell"].view(-1) > 0.5, fell); alive &= ~nx["done"].view(-1)
        if not alive.any(): break
        td = step_mdp(td)
    out[f"{task}/{agent}"] = {"falls": int(fell.sum()), "distance_mean": float(dist.mean()), "firings_per_episode": float(fired.mean())}
    print(task, agent, out[f"{task}/{agent}"], flush=True)
json.dump(out, open(sys.argv[2], "w"), indent=2)
