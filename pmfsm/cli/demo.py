"""`pmfsm demo`: the untrained PM-FSM (zero feedback, nominal rho) walking on its own.

Action 0 everywhere: the modulation (f, A, h) sits at the middle of the gait spec's ranges
(the nominal rho) and the feedback u_fb is zero, so the robot is driven by the FSM alone.
Prints the distance travelled, the falls and the FSM states visited.
"""
from __future__ import annotations

import argparse

from pmfsm.cli.argtypes import positive_float, renamed, robots, seed

HELP = "run the open-loop PM-FSM (no policy) and report distance, falls and FSM states"
MAX_STEPS = 10_000_000  # control steps: --seconds beyond this is a typo, not a demo
TERRAINS = {"flat": "vel", "str": "str", "stairs": "str"}  # --task shorthand -> stock task


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--task", default="flat",
                        help="flat, str (stairs), or any stock task name / task YAML path")
    parser.add_argument("--seconds", type=positive_float, default=25.0,
                        help="simulated time (s)")
    parser.add_argument("--gait", default=None, help="gait spec (default gaits/trot.fsm)")
    parser.add_argument("--reflex", action="append", dest="reflexes", metavar="FILE",
                        help="run pmfsm-reflex with this reflex spec (repeat; stock: upstairs, "
                             "downstairs); a gait that includes reflexes runs them without "
                             "this flag")
    renamed(parser, "--reflex FILE (repeated)", "--reflexes")
    parser.add_argument("--robot", default=None, metavar="NAME|PATH",
                        help="a robot file (stock: a1, go1, hexapod) in place of the task's")
    parser.add_argument("--num-envs", type=robots, default=1, metavar="N",
                        help="robots side by side")
    parser.add_argument("--scenario-seed", type=seed, default=0, metavar="S",
                        help="seed of the robots' scenarios (terrain, velocity profile, pushes)")
    renamed(parser, "--scenario-seed", "--seed")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar on stderr (off anyway when it is no terminal)")


def run(args: argparse.Namespace) -> int:
    import torch

    from pmfsm import progress
    from pmfsm.budget import check_memory, check_work, substeps_of
    from pmfsm.envs import make_env
    from pmfsm.envs.task import load_task
    from pmfsm.envs.run_spec import resolve_demo_run
    from pmfsm.errors import UsageError, UserError

    if args.seconds * 40 > MAX_STEPS:
        raise UsageError(f"--seconds {args.seconds:g}: at most {MAX_STEPS // 40} s")
    task_name = TERRAINS.get(args.task, args.task)
    check_memory("--num-envs", args.num_envs)
    spec = load_task(task_name)
    check_work("pmfsm demo", int(round(args.seconds * spec.control_hz)),
               substeps_of(spec), args.num_envs)
    run = resolve_demo_run(task_name, args.gait, args.reflexes, args.robot)
    env = make_env(task_name, run.agent, num_envs=args.num_envs, seed=args.scenario_seed, run=run,
                   robot=args.robot)
    n, task = env.num_envs, env.task
    steps = int(round(args.seconds * task.control_hz))
    names = [state.name for state in env.prior.compiled.states]
    visits = torch.zeros(n, len(names), dtype=torch.long)  # control steps spent per state
    alive = torch.ones(n, dtype=torch.bool)  # still in its first episode
    falls = torch.zeros(n, dtype=torch.long)
    distance = torch.zeros(n)
    blew_up = torch.zeros(n, dtype=torch.bool)  # the physics diverged at least once
    ids = env.reflex_ids
    firings = torch.zeros(n, len(ids))  # per reflex, over each robot's first episode
    in_reflex = torch.zeros(n, len(ids))  # control steps spent in each reflex
    counted = torch.zeros(n)  # control steps of each robot's first episode
    td = env.reset()
    action = torch.zeros(n, env.action_spec.shape[-1])  # 2k + 3 zeros: nominal rho, no feedback
    td["action"] = action
    speed = torch.zeros(n)  # m/s: mean forward speed over each robot's first episode
    bar = progress.bar(steps, f"demo {task.name}", show=not args.no_progress)
    for _ in range(steps):
        bar.update(1)
        td = env.step(td)["next"]
        state = env.last_prior_output.features["state"].long().cpu()
        visits[torch.arange(n), state] += alive.long()
        info = td["info"]
        blew_up |= info["blowups"][:, 0].cpu() > 0
        distance = torch.where(alive, info["distance"][:, 0].cpu(), distance)
        counted += alive.float()
        for j, r in enumerate(ids):
            firings[:, j] = torch.where(alive, info["reflex_firings", r][:, 0].cpu(), firings[:, j])
            in_reflex[:, j] = torch.where(alive, info["reflex_steps", r][:, 0].cpu(), in_reflex[:, j])
        falls += (alive & td["terminated"][:, 0].cpu()).long()
        alive &= ~td["done"][:, 0].cpu()
        if not alive.any():
            break
        td["action"] = action
    bar.close()
    env.close()
    speed = distance / (counted * task.control_dt).clamp_min(1e-9)

    print(f"pmfsm demo: task {task.name} ({task.terrain.kind}), robot {env.robot.name} "
          f"({env.num_legs} legs), gait {env.prior.compiled.gait}, {n} robot(s), "
          f"{args.seconds:g} s at {task.control_hz} Hz")
    for i in range(n):
        print(f"  robot {i}: distance {distance[i]:.2f} m, forward speed {speed[i]:.3f} m/s, "
              f"falls {int(falls[i])}")
    if n > 1:
        print(f"  mean distance {distance.mean():.2f} m, mean forward speed "
              f"{speed.mean():.3f} m/s, falls {int(falls.sum())}/{n}")
    _print_states_and_reflexes(names, visits, ids, firings, in_reflex, counted)
    print(f"  physics blow-ups: {env.blowups}")
    if bool(blew_up.all()):
        raise UserError(f"the physics blew up on every robot ({n} of {n}): the gait's targets "
                        "or modulation drive MuJoCo out of range",
                        hint="check the poses and modulation ranges of the gait spec")
    return 0


def _print_states_and_reflexes(names, visits, ids, firings, in_reflex, counted) -> None:
    """Control steps per FSM state; per reflex its firings and share of the time [N, R]."""
    print("  FSM states visited (control steps, all robots):")
    for name, count in zip(names, visits.sum(0).tolist()):
        print(f"    {name:<20} {count:>7d}")
    if ids:
        print("  reflexes (all robots): firings, and the fraction of time spent in each")
        share = in_reflex.sum(0) / counted.sum().clamp_min(1)
        for j, r in enumerate(ids):
            print(f"    {r:<20} {int(firings[:, j].sum()):>7d}   {float(share[j]):6.1%}")
