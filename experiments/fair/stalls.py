"""Why trained agents stall (alive at the horizon, short of the target), on STR or another
test task: what the prior is doing in each stalled episode's last seconds, against the same
figures over the episodes' walking time.

    python experiments/fair/stalls.py CKPT... [--task str] [--episodes 20] [--seed 0] [--tail 5] [--json F]

Episodes, scenarios and actions are those of `pmfsm eval CKPT --task T --scenario-seed S`
(scenario seed 10 000 + S, deterministic policy), so the stalls are the ones the table
counts. Per checkpoint it reports, over the last `--tail` seconds of each stalled episode
("stuck") and over every alive step of every episode before its last `--tail` seconds
("walking"):
  - the share of FSM state visits that end at their time limit (timeout · T · d_state)
    rather than on their condition, split by sub-state: an extension state ends on its
    condition when every swing leg reached its targets, a retraction state when every
    swing leg touched down (FSM priors only);
  - the share of control steps in a reflex, and reflex firings per second;
  - progress (m/s) and, at the end, where the front feet are against the next riser:
    horizontal distance foot -> riser face (m, + = the riser is ahead) and foot height above
    the tread it stands on (m), with the riser's height (m).
The prior's step is wrapped (read only) to see its state before and after each step.
"""
import argparse
import json
import sys
from pathlib import Path

import numpy as np
import torch
from tensordict.nn import InteractionType, set_interaction_type

import pmfsm
from pmfsm.envs.run_spec import RunSpec
from pmfsm.evaluate.episodes import SCENARIO_SEED_BASE, load_policy, run_episodes
from pmfsm.runtime.interpolation import ideal_cycle_steps
from pmfsm.train.checkpoint import load_checkpoint

SUB_NAMES = ("extension", "retraction", "support")


class Recorder:
    """Per control step and robot: x (m), feet, the applied ρ, the target velocity and, for
    an FSM prior, the visits that ended (and whether at their time limit) and the reflex."""

    def __init__(self, env):
        self.env, self.prior = env, env.prior
        self.fsm = hasattr(self.prior, "state_tables")
        self.rows = []  # one dict of [N] numpy arrays per control step
        self._pending = {}
        real_step = self.prior.step

        def step(rho, contacts=None, joint_pos=None, feedback=None, body=None):
            p = self.prior
            pending = {"rho": rho.detach().float().numpy().copy()}  # [N, 3] (f Hz, A, h)
            if not self.fsm:
                self._pending = pending
                return real_step(rho, contacts, joint_pos, feedback, body)
            state, steps = p.state.clone(), p.steps.clone()
            limit = ideal_cycle_steps(rho[:, 0].float(), p.dt) \
                * p.state_tables.limit_per_T.index_select(0, state)
            out = real_step(rho, contacts, joint_pos, feedback, body)
            tables = p.state_tables
            swing = tables.flags.index_select(0, state).split(tables.flag_sizes, dim=1)[1]
            # the old state's swing legs' sub-state (0 extension, 1 retraction; 2: none swing)
            sub = torch.where(swing, tables.phase.index_select(0, state),
                              torch.full_like(swing, 2, dtype=torch.long)).amin(-1)
            no_reflex = np.zeros(len(state), bool)
            pending.update({
                "ended": (p.state != state).numpy(), "at_limit": (steps >= limit).numpy(),
                "swing_sub": sub.numpy(),
                "reflex": (p.reflex_row > 0).numpy() if p.reflexes is not None else no_reflex,
                "fired": p.reflex_firings.sum(-1).numpy().copy()
                if p.reflexes is not None else np.zeros(len(state))})
            self._pending = pending
            return out

        self.prior.step = step

    def on_step(self, t, score):
        env, sim = self.env, self.env.sim
        now = torch.full((env.num_envs,), (t + 1) * env.task.control_dt)
        row = {"alive": score.alive.numpy().copy(), "x": sim.qpos[:, 0].copy(),
               "foot": sim.foot_pos.copy(),
               "v_target": env.scenario.target_velocity(now).numpy().reshape(-1).copy(),
               "on_stairs": (sim.course.height_at(sim.qpos[:, 0]) > 0)}
        row.update(self._pending)
        self.rows.append(row)


def riser_ahead(courses, i: int, x: float) -> tuple[float, float, float]:
    """(distance to the next rise ahead of x (m), tread height at x, rise height) for robot i."""
    xs = np.linspace(x, x + 1.0, 401)
    h = courses.height_at(np.broadcast_to(xs, (courses.x0.shape[0], xs.size)))[i]
    up = np.nonzero(np.diff(h) > 1e-3)[0]
    if up.size == 0:
        return float("nan"), float(h[0]), 0.0
    j = up[0]
    return float(xs[j + 1] - x), float(h[0]), float(h[j + 1] - h[j])


def summarize(rows, mask_of, fsm: bool, dt: float) -> dict:
    """Aggregate the rows over the (t, robot) cells where mask_of(t) [N] is true."""
    visits = {s: [0, 0] for s in SUB_NAMES[:2]}  # sub-state: [ended, ended at the limit]
    reflex_steps = steps = 0
    progress, fired = [], 0.0
    for t, r in enumerate(rows):
        m = mask_of(t) & r["alive"]
        steps += int(m.sum())
        if not fsm:
            continue
        reflex_steps += int((m & r["reflex"]).sum())
        if t > 0:
            fired += float(((r["fired"] - rows[t - 1]["fired"]) * m).sum())
        for k, name in enumerate(SUB_NAMES[:2]):
            e = m & r["ended"] & (r["swing_sub"] == k)
            visits[name][0] += int(e.sum())
            visits[name][1] += int((e & r["at_limit"]).sum())
    out = {"robot_steps": steps}
    # speed (m/s) against the target, and the applied ρ, over the selected cells
    cells = [(r, mask_of(t) & r["alive"]) for t, r in enumerate(rows)]
    if steps:
        v = [(r["x"] - rows[max(t - 1, 0)]["x"]) / dt for t, (r, m) in enumerate(cells)]
        sel = lambda key_of: np.concatenate([key_of(t, r)[m] for t, (r, m) in enumerate(cells)])
        speed = sel(lambda t, r: v[t])
        target = sel(lambda t, r: r["v_target"])
        rho = np.concatenate([r["rho"][m] for r, m in cells]) if "rho" in rows[0] else None
        out["speed_m_per_s"] = round(float(speed.mean()), 3)
        out["target_m_per_s"] = round(float(target.mean()), 3)
        if rho is not None:
            out["rho_mean"] = [round(float(x), 3) for x in rho.mean(0)]
            out["rho_p10_p90"] = [[round(float(a), 3), round(float(b), 3)] for a, b in
                                  zip(np.percentile(rho, 10, 0), np.percentile(rho, 90, 0))]
    if fsm and steps:
        out["visits_ended"] = {k: v[0] for k, v in visits.items()}
        out["timeout_share"] = {k: (v[1] / v[0] if v[0] else None) for k, v in visits.items()}
        out["reflex_step_share"] = reflex_steps / steps
        out["firings_per_s"] = fired / (steps * dt)
    return out


def record(path: Path, episodes: int, seed: int, task: str):
    """The episodes of `pmfsm eval CKPT --task T --scenario-seed S` (deterministic policy), recorded
    step by step: (checkpoint, env, Recorder, EpisodeScore)."""
    ckpt = load_checkpoint(path)
    actor = load_policy(ckpt)
    env = pmfsm.make_env(task, ckpt["agent"], num_envs=episodes, seed=SCENARIO_SEED_BASE + seed,
                         run=RunSpec.restore(ckpt["specs"], ckpt["agent"]))
    rec = Recorder(env)
    torch.manual_seed(SCENARIO_SEED_BASE + seed)
    with torch.no_grad(), set_interaction_type(InteractionType.DETERMINISTIC):
        score = run_episodes(env, actor, rec.on_step)
    return ckpt, env, rec, score


def write_results(results: list[dict], path: Path | None) -> None:
    """Print the results as JSON, and write them to `path` when given."""
    text = json.dumps(results, indent=1)
    if path:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text + "\n")
    print(text)


def analyze(path: Path, episodes: int, seed: int, tail_s: float, task: str = "str") -> dict:
    ckpt, env, rec, score = record(path, episodes, seed, task)
    dt, T = env.task.control_dt, len(rec.rows)
    tail = int(round(tail_s / dt))
    stalled = np.array([e["stalled"] for e in score.episodes()])
    ends = np.array([max(t for t in range(T) if rec.rows[t]["alive"][i]) for i in range(episodes)])
    stuck = lambda t: stalled & (t > ends - tail)
    walking = lambda t: t <= ends - tail
    on_stairs = lambda t: rec.rows[t]["on_stairs"]
    flat = lambda t: ~rec.rows[t]["on_stairs"]
    courses = env.sim.course
    front = [j for j, leg in enumerate(env.prior.legs if hasattr(env.prior, "legs") else ())
             if leg.startswith("F")] or [0, 1]
    feet = []
    for i in np.nonzero(stalled)[0]:
        last = rec.rows[ends[i]]
        x_tail = rec.rows[max(ends[i] - tail, 0)]["x"][i]
        per_foot = []
        for j in front:
            fx, fz = last["foot"][i, j, 0], last["foot"][i, j, 2]
            d, tread, rise = riser_ahead(courses, int(i), float(fx))
            per_foot.append({"to_riser_m": round(d, 3), "above_tread_m": round(float(fz - tread), 3),
                             "rise_m": round(rise, 3)})
        feet.append({"episode": int(i), "x_end_m": round(float(last["x"][i]), 2),
                     "progress_tail_m_per_s": round(float(last["x"][i] - x_tail) / tail_s, 3),
                     "front_feet": per_foot})
    return {"checkpoint": str(path), "agent": ckpt["agent"], "task": task, "episodes": episodes,
            "scenario_seed": SCENARIO_SEED_BASE + seed, "stalled": int(stalled.sum()),
            "fell": int(score.fell.numpy().sum()), "tail_s": tail_s,
            "stuck": summarize(rec.rows, stuck, rec.fsm, dt),
            "walking": summarize(rec.rows, walking, rec.fsm, dt),
            "on_stairs": summarize(rec.rows, on_stairs, rec.fsm, dt),
            "flat": summarize(rec.rows, flat, rec.fsm, dt), "stalled_episodes": feet}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("checkpoints", nargs="+", type=Path)
    ap.add_argument("--task", default="str", help="the test task, as pmfsm eval --task")
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0, help="scenario seed offset, as pmfsm eval --scenario-seed")
    ap.add_argument("--tail", type=float, default=5.0, help="seconds before a stalled episode's end")
    ap.add_argument("--json", type=Path, help="write the results here")
    args = ap.parse_args(argv)
    write_results([analyze(p, args.episodes, args.seed, args.tail, args.task)
                   for p in args.checkpoints], args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
