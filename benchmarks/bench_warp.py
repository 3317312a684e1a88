"""MuJoCo Warp throughput for the A1: robot control steps/s, and the time 2 M frames take.

    python benchmarks/bench_warp.py                    # CPU device: N = 16, 64, with CPU MuJoCo
                                                       # (BatchedSim) at the same N, same process
    python benchmarks/bench_warp.py --device cuda:0    # N = 1024, 2048, 4096, 8192, 16384
    python benchmarks/bench_warp.py --env              # the whole env step (A1Env on warp: FSM
                                                       # runtime, read-out, TorchRL), not physics alone
    ... --terrain stairs --envs 4096 --steps 200 --out results/bench/warp-h100.txt

Workload: `pmfsm.envs.physics_rate.gait_controls` (home + trot-like sinusoids, open loop, per-robot
phase), 5 physics substeps per control step (40 Hz control, 200 Hz physics), flat or the
STR stairs course. On CUDA the substeps are one captured graph (pmfsm/envs/backends/
warp_sim.py). A rate is robot control steps per wall-clock second over `--steps` timed
steps after 3 warm-up steps (kernel compilation and graph capture excluded, reported as
`setup s`); 2 M frames = the paper's training budget (2000 rollouts x 25 s x 40 Hz).
The --env rate counts env steps (one frame per robot) with zero actions and partial resets.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout
sys.path.insert(0, str(Path(__file__).resolve().parent))

from pmfsm.envs.physics_rate import gait_controls  # noqa: E402

from pmfsm.envs.backends.warp_sim import WarpSim, import_warp  # noqa: E402
from pmfsm.envs.sim import BatchedSim  # noqa: E402
from pmfsm.envs.task import load_task  # noqa: E402
from pmfsm.envs.terrain import sample_courses  # noqa: E402

FRAMES = 2_000_000
GPU_ENVS = (1024, 2048, 4096, 8192, 16384)
CPU_ENVS = (16, 64)
WARMUP = 3


def synchronize(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def physics_rate(sim, ctrl: torch.Tensor, device: torch.device) -> tuple[float, float]:
    """(robot control steps per wall second, per CPU second of this process)."""
    for u in ctrl[:WARMUP]:
        sim.step(u)
    synchronize(device)
    wall, cpu = time.perf_counter(), time.process_time()
    for u in ctrl[WARMUP:]:
        sim.step(u)
    synchronize(device)
    work = sim.num_envs * (len(ctrl) - WARMUP)
    return work / (time.perf_counter() - wall), work / max(time.process_time() - cpu, 1e-9)


def warp_physics(n: int, stairs: bool, steps: int, device: torch.device) -> dict:
    terrain = load_task("str").terrain.stairs if stairs else None
    t0 = time.perf_counter()
    sim = WarpSim(num_envs=n, terrain=terrain, leg_collisions=stairs, device=device)
    sim.reset(np.ones(n, bool), sample_courses(terrain, n, np.random.default_rng(0)) if stairs else None)
    ctrl = torch.as_tensor(gait_controls(sim, steps + WARMUP), dtype=torch.float32, device=device)
    sim.step(ctrl[0])  # compiles (CPU) / captures the graph (CUDA)
    synchronize(device)
    setup = time.perf_counter() - t0
    wall, cpu = physics_rate(sim, ctrl, device)
    return {"setup_s": setup, "rate": wall, "cpu_rate": cpu, "unstable": sim.blowups}


def mujoco_physics(n: int, stairs: bool, steps: int) -> dict:
    terrain = load_task("str").terrain.stairs if stairs else None
    sim = BatchedSim(num_envs=n, terrain=terrain, leg_collisions=stairs)
    sim.reset(np.ones(n, bool), sample_courses(terrain, n, np.random.default_rng(0)) if stairs else None)
    ctrl = gait_controls(sim, steps + WARMUP)
    wall, cpu = physics_rate(sim, ctrl, torch.device("cpu"))
    return {"setup_s": 0.0, "rate": wall, "cpu_rate": cpu, "unstable": sim.blowups}


def warp_env(n: int, stairs: bool, steps: int, device: torch.device) -> dict:
    from pmfsm.envs import make_env

    t0 = time.perf_counter()
    env = make_env("str" if stairs else "vel", "pmfsm", num_envs=n, backend="warp", device=device)
    td = env.reset().set("action", torch.zeros(n, env.action_spec.shape[-1], device=device))
    for _ in range(WARMUP):
        _, td = env.step_and_maybe_reset(td)
    synchronize(device)
    setup = time.perf_counter() - t0
    wall, cpu = time.perf_counter(), time.process_time()
    for _ in range(steps):
        _, td = env.step_and_maybe_reset(td)
    synchronize(device)
    work = n * steps
    return {"setup_s": setup, "rate": work / (time.perf_counter() - wall),
            "cpu_rate": work / max(time.process_time() - cpu, 1e-9), "unstable": env.blowups}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--device", default="cpu", help="cpu or cuda[:i] (default cpu)")
    p.add_argument("--envs", help="comma-separated N (default: 16,64 on cpu, 1024..16384 on cuda)")
    p.add_argument("--steps", type=int, help="timed control steps per run (default 20 cpu, 200 cuda)")
    p.add_argument("--terrain", choices=("flat", "stairs", "both"), default="flat")
    p.add_argument("--env", action="store_true", help="time the whole env step, not physics alone")
    p.add_argument("--out", type=Path, help="also write the table to this file")
    args = p.parse_args(argv)
    device = torch.device(args.device)
    wp, _ = import_warp()
    cuda = device.type == "cuda"
    envs = [int(x) for x in args.envs.split(",")] if args.envs else (GPU_ENVS if cuda else CPU_ENVS)
    steps = args.steps or (200 if cuda else 20)
    terrains = ("flat", "stairs") if args.terrain == "both" else (args.terrain,)
    what = "env step (A1Env on warp, agent pmfsm, zero actions)" if args.env else "physics (WarpSim.step)"
    lines = [f"bench_warp: {what} on {wp.get_device(str(wp.device_from_torch(device)))} "
             f"(warp {wp.__version__}), {steps} timed control steps of 5 substeps; "
             "rates in robot control steps/s",
             f"{'backend':<8} {'terrain':<7} {'N':>6} {'steps/s':>10} {'per cpu-s':>10} "
             f"{'2M frames':>10} {'setup s':>8} {'unstable':>8}"]
    print("\n".join(lines), flush=True)
    for terrain in terrains:
        for n in envs:
            runs = {"warp": (warp_env if args.env else warp_physics)(n, terrain == "stairs", steps, device)}
            if not cuda and not args.env:  # the CPU baseline at the same N, same process
                runs["mujoco"] = mujoco_physics(n, terrain == "stairs", steps)
            for backend, r in runs.items():
                line = (f"{backend:<8} {terrain:<7} {n:>6} {r['rate']:>10.0f} {r['cpu_rate']:>10.0f} "
                        f"{FRAMES / r['rate']:>9.0f}s {r['setup_s']:>8.1f} {r['unstable']:>8}")
                lines.append(line)
                print(line, flush=True)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
