"""Where trained agents walk past the target distance: while the target profile still asks
to walk, or after it has stopped (target speed 0 for the episode's last seconds).

    python experiments/fair/overshoot.py CKPT... [--task str] [--episodes 20] [--seed 0] [--json F]
    python experiments/fair/overshoot.py --table F.json...   # a markdown table of written results
    python experiments/fair/overshoot.py --again F.json...   # rerun their checkpoints, write them again

The test tasks' target profile ramps up, holds v_max, ramps down and then stays at 0 until
the 25 s horizon (envs/<task>.yaml `velocity`: 14-26 s of walking, so on average about
5 s of standing at the end). Episodes, scenarios and actions are those of
`pmfsm eval CKPT --task T --scenario-seed S` (scenario seed 10 000 + S, deterministic policy), so
the episodes are the ones the table scores. Per checkpoint, over the episodes alive at the
end, it reports the mean of
  e          m, distance - target distance (the table's overshoot when > 0.5)
  e_walking  m, distance covered while the target speed is > 0, minus the target distance
  after_stop m, distance covered after the target speed reached 0 (the prior kept stepping)
  stop_s     s, time from the target's stop to the horizon
  speed_after_stop  m/s, after_stop / stop_s over the episodes with stop_s >= 1
so e = e_walking + after_stop: the share of the overshoot that is "cannot stand still";
past_if_standing_after_stop counts the alive episodes still past the target by more than
0.5 m without the distance walked after the stop.
phase_error_*: m walked minus m the target profile walked in each phase (ramp up, hold at
v_max, ramp down, after the stop), the mean over alive episodes and over those past the
target by more than 0.5 m; their sum is e up to the first step's distance.
rho_hold, rho_after_stop: the applied ρ = (f Hz, A rad, h m) averaged over the control
steps of the hold and of the stop, in the episodes past the target by more than 0.5 m and
in those within it ("past", "near"); rho_low: the agent's lowest ρ (raw action -1), so
whether a policy that walks on after the stop has turned its amplitude down is read beside
what it could have turned it down to.
"""
import argparse
import json
import sys
from pathlib import Path

import numpy as np

from pmfsm.evaluate.episodes import SCENARIO_SEED_BASE

sys.path.insert(0, str(Path(__file__).parent))
from stalls import record, write_results  # noqa: E402  (x, alive, target speed per step)


def phase_errors(x: np.ndarray, v_target: np.ndarray, dt: float):
    """From x [T, E] (m, after each control step) and the target speed [T, E] (m/s): the
    distance walked after the target's stop [E] (m), the time from the stop to the horizon
    [E] (s), and per phase of the profile (ramp_up, hold at its top speed, ramp_down,
    after_stop) the distance walked minus the distance the target walked [E] (m)."""
    T = len(x)
    stop, phases = profile_phases(v_target)
    after = x[-1] - x[np.maximum(stop - 1, 0), np.arange(x.shape[1])]  # x before the stop
    stop_s = (T - stop) * dt
    dx = np.diff(x, axis=0, prepend=x[:1])                   # [T, E] m per step (first: 0)
    by_phase = {k: (dx * m).sum(0) - (v_target * dt * m).sum(0) for k, m in phases.items()}
    return after, stop_s, by_phase


def profile_phases(v_target: np.ndarray):
    """From the target speed [T, E] (m/s): the first step of the stop [E], and the [T, E]
    masks of the profile's phases (ramp_up, hold at its top speed, ramp_down, after_stop)."""
    moving = v_target > 1e-6
    T = len(v_target)
    stop = np.where(moving.any(0), T - moving[::-1].argmax(0), 0)  # [E] first step of the stop
    walking = np.arange(T)[:, None] < stop                   # [T, E] before the stop
    hold = v_target >= v_target.max(0) - 1e-6                # [T, E] at its top speed
    first, last = hold.argmax(0), T - 1 - hold[::-1].argmax(0)
    t = np.arange(T)[:, None]
    return stop, {"ramp_up": t < first, "hold": (t >= first) & (t <= last),
                  "ramp_down": (t > last) & walking, "after_stop": ~walking}


def mean_rho(rho: np.ndarray, cells: np.ndarray):
    """rho [T, E, 3] averaged over the [T, E] cells (f Hz, A rad, h m); None where none."""
    return [round(float(v), 3) for v in rho[cells].mean(0)] if cells.any() else None


def analyze(path: Path, episodes: int, seed: int, task: str) -> dict:
    ckpt, env, rec, score = record(path, episodes, seed, task)
    x = np.stack([r["x"] for r in rec.rows])              # [T, E] m
    v_target = np.stack([r["v_target"] for r in rec.rows])  # [T, E] m/s
    eps = score.episodes()
    alive = np.array([not (e["fell"] or e["nonfinite"]) for e in eps])
    target = np.array([e["target_distance"] for e in eps])
    e = np.array([e["distance"] for e in eps]) - target
    after, stop_s, by_phase = phase_errors(x, v_target, env.task.control_dt)
    e_walking = e - after
    a = alive
    long_stop = a & (stop_s >= 1.0)
    mean = lambda v, m: round(float(v[m].mean()), 3) if m.any() else None
    past = a & (e > 0.5)
    return {"checkpoint": str(path), "agent": ckpt["agent"], "task": task, "episodes": episodes,
            "scenario_seed": SCENARIO_SEED_BASE + seed, "alive": int(a.sum()),
            "past": int(past.sum()),
            "alive_mean": {"e": mean(e, a), "e_walking": mean(e_walking, a),
                           "after_stop": mean(after, a), "stop_s": mean(stop_s, a)},
            "past_mean": {"e": mean(e, past), "e_walking": mean(e_walking, past),
                          "after_stop": mean(after, past), "stop_s": mean(stop_s, past)},
            "phase_error_alive": {k: mean(v, a) for k, v in by_phase.items()},
            "phase_error_alive_std": {k: (round(float(v[a].std()), 3) if a.any() else None)
                                      for k, v in by_phase.items()},
            "phase_error_past": {k: mean(v, past) for k, v in by_phase.items()},
            "speed_after_stop": round(float(after[long_stop].sum() / stop_s[long_stop].sum()), 3)
            if long_stop.any() else None,
            "past_if_standing_after_stop": int((a & (e_walking > 0.5)).sum()),
            **rho_around_the_stop(env, rec, v_target, past, a & ~past)}


def rho_around_the_stop(env, rec, v_target, past, near) -> dict:
    """The applied ρ during the hold and after the stop, in the episodes past the target and
    in those near it ([E] masks), while alive; and the agent's lowest ρ."""
    rho = np.stack([r["rho"] for r in rec.rows])            # [T, E, 3] applied (f, A, h)
    alive = np.stack([r["alive"] for r in rec.rows])        # [T, E]
    _, phases = profile_phases(v_target)
    return {"rho_low": [round(float(v), 3) for v in env.action_map.low.cpu()],
            **{f"rho_{phase}": {name: mean_rho(rho, phases[phase] & alive & episodes[None])
                                for name, episodes in (("past", past), ("near", near))}
               for phase in ("hold", "after_stop")}}


def table(paths: list[Path]) -> str:
    """One row per checkpoint of the written results: the end error by phase (m)."""
    rows = ["| run | test | alive / past | hold: alive mean (sd) | after the stop: alive mean "
            "| past the target: hold, after the stop | speed after the stop (m/s) "
            "| A (rad) past: hold → after the stop; near: after the stop; lowest |",
            "|---|---|---|---|---|---|---|---|"]
    for path in paths:
        for r in json.loads(path.read_text()):
            run = "/".join(Path(r["checkpoint"]).parts[-4:-1])
            alive, past = r["phase_error_alive"], r["phase_error_past"]
            num = lambda v: "-" if v is None else f"{v:+.2f}"
            rows.append(f"| {run} | {r['task']} | {r['alive']} / {r['past']} | "
                        f"{num(alive['hold'])} ({r['phase_error_alive_std']['hold']:.2f}) | "
                        f"{num(alive['after_stop'])} | {num(past['hold'])}, "
                        f"{num(past['after_stop'])} | {num(r['speed_after_stop'])} | "
                        f"{amplitudes(r)} |")
    return "\n".join(rows) + "\n"


def amplitudes(r: dict) -> str:
    """The table's A column: in the episodes past the target, A during the hold and after
    the stop; in those near it, after the stop; the agent's lowest A ("-": not recorded)."""
    if "rho_low" not in r:  # written before the ρ was recorded
        return "-"
    a = lambda rho: "-" if rho is None else f"{rho[1]:.2f}"  # noqa: E731
    hold, after = r["rho_hold"], r["rho_after_stop"]
    return (f"{a(hold['past'])} → {a(after['past'])}; {a(after['near'])}; "
            f"{r['rho_low'][1]:.2f}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("checkpoints", nargs="*", type=Path)
    ap.add_argument("--table", nargs="+", type=Path, help="print the written results as a table")
    ap.add_argument("--again", nargs="+", type=Path,
                    help="rerun the checkpoints of written results (each on its task, episodes "
                         "and scenario seed) and write each file again")
    ap.add_argument("--task", default="str", help="the test task, as pmfsm eval --task")
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0, help="scenario seed offset, as pmfsm eval --scenario-seed")
    ap.add_argument("--json", type=Path, help="write the results here")
    args = ap.parse_args(argv)
    if args.table:
        print(table(args.table), end="")
        return 0
    if args.again:
        for path in args.again:  # each result with the task, episodes and seed it was run on
            old = json.loads(path.read_text())
            write_results([analyze(Path(r["checkpoint"]), r["episodes"],
                                   r["scenario_seed"] - SCENARIO_SEED_BASE, r["task"])
                           for r in old], path)
        return 0
    if not args.checkpoints:
        ap.error("give checkpoints, or --table F.json")
    write_results([analyze(p, args.episodes, args.seed, args.task) for p in args.checkpoints],
                  args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
