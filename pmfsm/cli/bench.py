"""`pmfsm bench`: environment throughput next to raw MuJoCo for the same model.

For each terrain (flat = task `vel`, stairs = task `str`) and each N, the environment is
stepped through TorchRL's `step_and_maybe_reset` (what a collector calls), by default with
action 0 (the open-loop FSM walk, the same kind of workload as the raw runs' open-loop trot;
`--actions random` adds falls and the partial resets they cause), and compared with raw physics: `mujoco.rollout` for the same model, substeps and
thread count, with no TorchRL and no FSM (`pmfsm.envs.physics_rate.raw_physics_rate`).
Rates are robot control steps per second (N x batched steps / s). "physics share" is the
fraction of the env's wall time spent inside `BatchedSim.step` in the same run: the env's
efficiency, unaffected by other load on the machine (the env/raw ratio compares two runs
made at different moments).

`--contact-read` measures what reading foot contact from the foot geoms' contacts with the
terrain (MuJoCo contact sensors, the default for a robot file without touch sensors) costs
against touch sensors: the same robot and task both ways, the env's rate and the
microseconds of one batched foot-force read-out (`BatchedSim.foot_force`, [N, k]).
"""
from __future__ import annotations

import argparse

from pmfsm.cli.argtypes import non_negative_int, positive_int, robots

HELP = "measure env control-steps/s against raw MuJoCo physics (N = 16, 64, 256)"
TERRAINS = {"flat": "vel", "stairs": "str"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--num-envs", type=robots, nargs="+", default=[16, 64, 256])
    parser.add_argument("--terrains", nargs="+", choices=sorted(TERRAINS),
                        default=["flat", "stairs"])
    parser.add_argument("--agent", default="pmfsm-reflex",
                        help="agent whose prior runs in the env (default pmfsm-reflex)")
    parser.add_argument("--steps", type=positive_int, default=100, help="timed control steps per run")
    parser.add_argument("--actions", choices=("zero", "random"), default="zero",
                        help="zero: the open-loop FSM walk; random: uniform in [-1, 1]")
    parser.add_argument("--nthread", type=positive_int, default=None,
                        help="physics threads (default: the simulator's, every core)")
    parser.add_argument("--raw-backend", default="rollout", choices=("rollout", "batch", "threads"),
                        help="raw physics runner (default mujoco.rollout)")
    parser.add_argument("--no-raw", action="store_true", help="skip the raw physics runs")
    parser.add_argument("--profile", type=non_negative_int, default=0, metavar="N",
                        help="also cProfile the env at N robots on the first terrain")
    parser.add_argument("--contact-read", action="store_true",
                        help="instead: the cost of foot contact from the foot geoms' contacts "
                        "against touch sensors (the A1, same task), per terrain and N")


def _raw_physics():
    """`raw_physics_rate` (pmfsm.envs.physics_rate: part of the package, so `pmfsm bench`
    compares with raw MuJoCo from an installed wheel too)."""
    from pmfsm.envs.physics_rate import raw_physics_rate

    return raw_physics_rate


def env_rate(task: str, agent: str, num_envs: int, steps: int, nthread=None,
             warmup: int = 20, repeats: int = 3, actions: str = "zero", robot=None,
             on_env=None) -> tuple[float, float, int]:
    """(robot control steps/s, share of the wall time spent in BatchedSim.step, physics
    threads) of the best of `repeats` runs of `steps` env steps (raw_physics_rate also
    takes its best of 3). The share is measured inside the same run, so it is immune to
    other load on the machine, unlike the env/raw ratio of two separate runs. robot: a
    RobotSpec or robot file in place of the task's; on_env(env): called after the timed
    runs, before the env closes."""
    import time

    import torch

    from pmfsm.envs import make_env

    env = make_env(task, agent, num_envs=num_envs, seed=0, nthread=nthread, robot=robot)
    in_physics = [0.0]  # s spent inside BatchedSim.step
    physics_step = env.sim.step

    def timed_step(ctrl, force=None):
        start = time.perf_counter()
        unstable = physics_step(ctrl, force)
        in_physics[0] += time.perf_counter() - start
        return unstable

    env.sim.step = timed_step
    gen = torch.Generator().manual_seed(0)
    chosen = actions
    actions = torch.rand(steps, num_envs, env.action_spec.shape[-1], generator=gen) * 2 - 1
    if chosen == "zero":
        actions.zero_()
    td = env.reset()
    if env.task.terrain.kind == "stairs":  # over the steps zone, like the raw workload
        _place_over_steps(env)
    for k in range(warmup):
        td["action"] = actions[k % steps]
        _, td = env.step_and_maybe_reset(td)
    elapsed, share = float("inf"), 0.0
    for _ in range(repeats):
        in_physics[0] = 0.0
        start = time.perf_counter()
        for k in range(steps):
            td["action"] = actions[k]
            _, td = env.step_and_maybe_reset(td)
        wall = time.perf_counter() - start
        if wall < elapsed:
            elapsed, share = wall, in_physics[0] / wall
    threads = getattr(env.sim, "nthread", nthread)
    if on_env is not None:
        on_env(env)
    env.close()
    return num_envs * steps / elapsed, share, threads


def _place_over_steps(env) -> None:
    """Move every robot to a random x in its course's steps zone, feet on the step there."""
    import numpy as np

    stairs, sim = env.task.terrain.stairs, env.sim
    x = np.random.default_rng(0).uniform(stairs.flat_before,
                                         stairs.flat_before + stairs.zone_length, env.num_envs)
    sim.qpos[:, 0] = x
    sim.qpos[:, 2] += sim.course.height_at(x)
    sim.forward()
    env._state = env._prior_inputs(sim.foot_contact)  # noqa: SLF001  (the prior's inputs)


def _geom_contact_robot(robot):
    """`robot` (a RobotSpec) with its touch sensors left out: contact from the foot geoms."""
    legs = {name: leg.model_copy(update={"contact": None}) for name, leg in robot.legs.items()}
    return robot.model_copy(update={"legs": legs})


def read_cost_us(sim, repeats: int = 2000) -> float:
    """Microseconds of one `sim.foot_force` read-out ([N, k], best of 5 batches)."""
    import time

    best = float("inf")
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(repeats):
            sim.foot_force
        best = min(best, (time.perf_counter() - start) / repeats)
    return 1e6 * best


def contact_read(args) -> None:
    """The `--contact-read` table: touch sensors against foot-geom contacts."""
    from pmfsm.envs.robot_spec import load_robot

    touch = load_robot("a1")
    geoms = _geom_contact_robot(touch)
    print(f"pmfsm bench --contact-read: robot a1, agent {args.agent}, {args.steps} timed control "
          "steps per run (best of 3); env rates in robot control steps/s, read-out in µs")
    print(f"{'terrain':<8} {'N':>5} {'env touch':>10} {'env geoms':>10} {'geoms/touch':>12} "
          f"{'read touch':>11} {'read geoms':>11}")
    for terrain in args.terrains:
        for n in args.num_envs:
            row = []
            for robot in (touch, geoms):
                read = []
                rate, _, _ = env_rate(TERRAINS[terrain], args.agent, n, args.steps, args.nthread,
                                      actions=args.actions, robot=robot,
                                      on_env=lambda env: read.append(read_cost_us(env.sim)))
                row.append((rate, read[0]))
            (t_rate, t_read), (g_rate, g_read) = row
            print(f"{terrain:<8} {n:>5} {t_rate:10.0f} {g_rate:10.0f} {g_rate / t_rate:12.3f} "
                  f"{t_read:11.1f} {g_read:11.1f}", flush=True)


def _profile(task: str, agent: str, num_envs: int, steps: int, nthread, actions) -> None:
    import cProfile
    import pstats

    profiler = cProfile.Profile()
    profiler.enable()
    env_rate(task, agent, num_envs, steps, nthread, warmup=0, repeats=1, actions=actions)
    profiler.disable()
    print(f"\nprofile: {task}, N = {num_envs}, {steps} steps (cumulative time, top 25)")
    pstats.Stats(profiler).sort_stats("tottime").print_stats(25)


def run(args: argparse.Namespace) -> int:
    import torch

    from pmfsm.errors import UsageError

    if min(args.num_envs) < 1 or args.steps < 1:
        raise UsageError("--num-envs and --steps must be positive")
    torch.set_num_threads(1)  # the cores belong to MuJoCo's threads
    if args.contact_read:
        contact_read(args)
        return 0
    raw_rate = None if args.no_raw else _raw_physics()
    print(f"pmfsm bench: agent {args.agent}, {args.actions} actions, {args.steps} timed "
          "control steps per run (best of 3); rates in robot control steps/s")
    print(f"{'terrain':<8} {'N':>5} {'env':>10} {'raw':>10} {'env/raw':>8} "
          f"{'physics share':>14} {'threads':>8}")
    for terrain in args.terrains:
        task = TERRAINS[terrain]
        for n in args.num_envs:
            rate, share, threads = env_rate(task, args.agent, n, args.steps, args.nthread,
                                            actions=args.actions)
            raw = None
            if raw_rate is not None:
                raw = raw_rate(n, stairs=terrain == "stairs", num_steps=args.steps,
                               nthread=threads, backend=args.raw_backend)
            raw_s = f"{raw:10.0f}" if raw else f"{'-':>10}"
            ratio = f"{rate / raw:8.2f}" if raw else f"{'-':>8}"
            print(f"{terrain:<8} {n:>5} {rate:10.0f} {raw_s} {ratio} {share:14.2f} "
                  f"{threads!s:>8}", flush=True)
    if args.profile:
        _profile(TERRAINS[args.terrains[0]], args.agent, args.profile, args.steps, args.nthread,
                 args.actions)
    return 0
