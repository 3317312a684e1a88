"""Why the untrained FSM falls on stairs and the untrained TG does not: the support pattern
in the half second before each fall.

    python experiments/reflexes/stairs_falls.py --tasks str,<variant.yaml> --json OUT.json

For each (task, agent), 32 episodes of action 0 (the prior alone) on the eval scenario
seed. Per fall (roll or pitch beyond the task's tilt, or the trunk too low) it reports the
roll at the fall and, over the 20 control steps (0.5 s) before it: the mean number of feet
in contact, the share of steps with at most one foot on the ground, and, for the FSM, the
share of those steps the FSM spent in a state longer than the state's ideal duration
(waiting for a touchdown that does not come, or for targets it cannot reach).
"""
import argparse
import json
import sys

import torch

import pmfsm
from pmfsm.runtime.executor import SUB_STATE_CODE
from pmfsm.runtime.interpolation import ideal_cycle_steps
from pmfsm.evaluate.episodes import SCENARIO_SEED_BASE, run_episodes

F_NOMINAL = 3.0  # Hz: the middle of the trot's f range, what action 0 commands
WINDOW = 20  # control steps before the fall (0.5 s at 40 Hz)


def roll_deg(quat: torch.Tensor) -> torch.Tensor:
    w, x, y, z = quat.unbind(-1)
    return torch.rad2deg(torch.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)))


def probe(task: str, agent: str, episodes: int, gait: str | None = None) -> dict:
    env = pmfsm.make_env(task, agent, num_envs=episodes, seed=SCENARIO_SEED_BASE, gait=gait)
    fsm = hasattr(env.prior, "state_names")
    history = {"feet": [], "over": [], "over_ext": [], "roll": [], "x": [], "alive": []}

    def on_step(t, score):
        sim = env.sim
        history["feet"].append(torch.as_tensor(sim.foot_contact).sum(-1).float())
        history["roll"].append(roll_deg(torch.as_tensor(sim.base_quat)).float())
        history["x"].append(torch.as_tensor(sim.base_pos[:, 0]).float())
        if fsm:  # steps in the state vs its ideal duration at the nominal f (action 0)
            p = env.prior
            T = ideal_cycle_steps(torch.full((episodes,), F_NOMINAL), p.dt)
            ideal = T * p.state_tables.limit_per_T.index_select(0, p.state) / p.timeout
            over = p.steps > ideal
            extension = (p.state_tables.phase.index_select(0, p.state) == SUB_STATE_CODE["extension"]).any(-1)
            history["over"].append(over.float())
            history["over_ext"].append((over & extension).float())
        history["alive"].append(score.alive.clone())

    score = run_episodes(env, None, on_step)
    feet = torch.stack(history["feet"])  # [T, N]
    roll = torch.stack(history["roll"])
    xs = torch.stack(history["x"])
    over = torch.stack(history["over"]) if history["over"] else None
    over_ext = torch.stack(history["over_ext"]) if history["over_ext"] else None
    alive = torch.stack(history["alive"])  # [T, N] bool: alive before the step
    falls = []
    for i in range(episodes):
        if not bool(score.fell[i]):
            continue
        t = int(score.steps[i]) - 1
        lo = max(0, t - WINDOW)
        w = feet[lo:t, i]
        falls.append({
            "t_s": round((t + 1) * env.task.control_dt, 3), "x_m": round(float(xs[t, i]), 2),
            "roll_deg": round(float(roll[t, i]), 1),
            "feet_in_contact_mean": round(float(w.mean()), 2),
            "share_steps_le1_foot": round(float((w <= 1).float().mean()), 2),
            "share_steps_fsm_overtime": None if over is None else round(float(over[lo:t, i].mean()), 2),
            "share_steps_fsm_overtime_extension": None if over is None
            else round(float(over_ext[lo:t, i].mean()), 2),
        })
    alive_feet = feet[alive].mean().item()
    le1_alive = (feet[alive] <= 1).float().mean().item()
    over_alive = None if over is None else round(over[alive].mean().item(), 3)
    summary = {
        "falls": len(falls), "episodes": episodes,
        "roll_falls": sum(abs(f["roll_deg"]) >= 45 for f in falls),
        "feet_in_contact_mean_before_fall": _mean([f["feet_in_contact_mean"] for f in falls]),
        "share_steps_le1_foot_before_fall": _mean([f["share_steps_le1_foot"] for f in falls]),
        "share_steps_fsm_overtime_before_fall": _mean([f["share_steps_fsm_overtime"] for f in falls
                                                       if f["share_steps_fsm_overtime"] is not None]),
        "share_steps_fsm_overtime_in_extension_before_fall": _mean(
            [f["share_steps_fsm_overtime_extension"] for f in falls
             if f["share_steps_fsm_overtime_extension"] is not None]),
        "feet_in_contact_mean_alive": round(alive_feet, 2),
        "share_steps_le1_foot_alive": round(le1_alive, 3),
        "share_steps_fsm_overtime_alive": over_alive,
        "median_fall_x_m": _median([f["x_m"] for f in falls]),
    }
    return {"summary": summary, "falls": falls}


def _mean(values):
    return round(sum(values) / len(values), 3) if values else None


def _median(values):
    return sorted(values)[len(values) // 2] if values else None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--tasks", default="str")
    ap.add_argument("--agents", default="pmtg,pmfsm")
    ap.add_argument("--episodes", type=int, default=32)
    ap.add_argument("--gait", help="FSM gait spec (default: the stock trot)")
    ap.add_argument("--json", required=True)
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    out = {"command": "python experiments/reflexes/stairs_falls.py " + " ".join(sys.argv[1:])}
    for task in args.tasks.split(","):
        for agent in args.agents.split(","):
            r = probe(task, agent, args.episodes, args.gait if agent.startswith("pmfsm") else None)
            out[f"{task}/{agent}"] = r
            print(f"{task:28s} {agent:8s} {json.dumps(r['summary'])}", flush=True)
    with open(args.json, "w") as fh:
        json.dump(out, fh, indent=1)
        fh.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
