"""What a trained agent's success would be if it turned its amplitude down to the bottom of
its range when told to stop: a diagnostic of the distance-feedback arms, whose episodes end
past the target because the policy walks on after the profile stops (results/fair/README.md).

    python experiments/fair/stand_at_stop.py CKPT... [--task T] [--episodes 20] [--seeds 0,1] [--json F]
    python experiments/fair/stand_at_stop.py --prior PRIOR.json ... [--task T]   # open-loop priors

Each checkpoint's episodes are those of `pmfsm eval CKPT --task T --scenario-seed S` (scenario seed
10 000 + S, deterministic policy), run twice: as trained, and with the amplitude's raw action
set to -1 (A at the range's low end, pmfsm.runtime.ActionMap) at every step where the command
the robot observed is <= 0 m/s (`info.target_velocity`: after the profile's stop, or far
enough ahead of the target that the distance feedback asks for no speed). Nothing else of
the policy changes: the other actions, the feedback, the reflexes. The first run's figures
are the eval's; the second says how much of the success lost is the stop alone (falls and
stalls stay). `--prior F` does the same for an open-loop prior (`pmfsm prior --json`): its
best constant ρ, with its gait and reflexes, so each agent is set beside its own prior under
the same rule. Printed as a table, and written as JSON with --json.
"""
import argparse
import json
import sys
from pathlib import Path

import torch
from tensordict.nn import InteractionType, set_interaction_type

import pmfsm
from pmfsm.envs.run_spec import RunSpec
from pmfsm.evaluate.episodes import SCENARIO_SEED_BASE, load_policy, run_episodes
from pmfsm.evaluate.metrics import summarize
from pmfsm.evaluate.openloop import ConstantRho
from pmfsm.report.render import read_prior
from pmfsm.train.checkpoint import load_checkpoint

AMPLITUDE = 1  # the raw action's A column: (f, A, h, feedback...)


def standing_at_stop(actor):
    """The actor, with A's raw action at -1 wherever the observed command is <= 0."""
    def act(td):
        td = actor(td)
        stop = td["info", "target_velocity"][:, 0] <= 0.0  # [N] the command the robot saw
        action = td["action"].clone()
        action[:, AMPLITUDE] = torch.where(stop, -1.0, action[:, AMPLITUDE])
        td["action"] = action
        return td
    return act


def actor_of(path: Path, prior: bool):
    """(agent, RunSpec, the actor) of a checkpoint, or of a prior JSON's best point."""
    if not prior:
        ckpt = load_checkpoint(path)
        return ckpt["agent"], RunSpec.restore(ckpt["specs"], ckpt["agent"]), load_policy(ckpt)
    data = json.loads(path.read_text())
    read_prior(path, data.get("agent", ""))  # a damaged prior file is refused here
    from pmfsm.envs.run_spec import resolve_run

    agent = data["agent"]
    reflexes = [r["path"] for r in data.get("reflexes") or []] or None
    spec = resolve_run(agent, data["task"], (data.get("gait") or {}).get("path"), reflexes)
    return agent, spec, ConstantRho(data["best"]["rho_raw"], spec.action_dim())


def score(run, task: str, episodes: int, seed: int, stand: bool) -> dict:
    """run: actor_of's (agent, RunSpec, actor); one scenario seed, as trained or standing."""
    agent, spec, actor = run
    env = pmfsm.make_env(task, agent, num_envs=episodes, seed=SCENARIO_SEED_BASE + seed, run=spec)
    torch.manual_seed(SCENARIO_SEED_BASE + seed)
    with torch.no_grad(), set_interaction_type(InteractionType.DETERMINISTIC):
        result = run_episodes(env, standing_at_stop(actor) if stand else actor)
    s = summarize(result.episodes(), env.task.metric.kind)
    return {k: s[k] for k in ("value", "success_rate", "falls", "stalls", "overshoots")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("checkpoints", nargs="+", type=Path, help="checkpoints, or prior JSONs with --prior")
    ap.add_argument("--prior", action="store_true", help="the files are `pmfsm prior --json` results")
    ap.add_argument("--task", default="str", help="the test task, as pmfsm eval --task")
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--seeds", default="0,1", help="scenario seed offsets, as pmfsm eval --scenario-seed")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    seeds = [int(s) for s in args.seeds.split(",")]
    print("| run | as trained: D, success, falls / stalls / overshoots | standing at the stop |")
    print("|---|---|---|")
    results = []
    for path in args.checkpoints:
        row = {"checkpoint": str(path), "task": args.task, "episodes": args.episodes,
               "scenario_seeds": [SCENARIO_SEED_BASE + s for s in seeds]}
        run = actor_of(path, args.prior)  # read once: each episode batch resets the env
        for arm, stand in (("as_trained", False), ("standing_at_stop", True)):
            per_seed = [score(run, args.task, args.episodes, s, stand) for s in seeds]
            total = {k: sum(p[k] for p in per_seed) for k in per_seed[0]}  # counts: summed
            row[arm] = {**total, **{k: total[k] / len(seeds) for k in ("value", "success_rate")}}
        results.append(row)
        cell = lambda r: (f"{r['value']:.2f} m, {100 * r['success_rate']:.1f} %, "  # noqa: E731
                          f"{r['falls']} / {r['stalls']} / {r['overshoots']}")
        run = path.name if args.prior else "/".join(path.parts[-4:-1])
        print(f"| {run} | {cell(row['as_trained'])} | {cell(row['standing_at_stop'])} |", flush=True)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(results, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
