"""Raw MuJoCo physics throughput for the A1 model: control steps/s (substeps included).

    python benchmarks/bench_physics.py               # mujoco.rollout at N = 16, 64, 256, flat and stairs
    python benchmarks/bench_physics.py --backends    # rollout vs mujoco.batch vs a thread pool around mj_step,
                                                     # and "layer": BatchedSim.step itself (batch + bookkeeping)
    python benchmarks/bench_physics.py --contacts    # contact settings: feet+trunk/pyramidal vs all geoms/elliptic

The workload is the same everywhere: N robots on the model `pmfsm.envs.sim.BatchedSim`
builds (per-robot stairs when `stairs`), each driven open loop by a trot-like sinusoid on
hip and knee (random phase per robot): they trot forward without falling, so that feet
make and break contact as in walking; on stairs they start spread over the steps zone. A rate is the best of `repeats`
timed runs, interleaved between the compared runners (the machines are shared: take
figures as indicative); the tables also give work per CPU-second of the process, which a
busy machine disturbs less than wall-clock time. No TorchRL, no FSM.

The runners and the workload are pmfsm/envs/physics_rate.py's (`raw_physics_rate` there is
what `pmfsm bench` calls for its env/raw ratio, from an installed wheel too).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout

from pmfsm.envs.physics_rate import (BACKENDS, compare_rates, gait_controls,  # noqa: E402
                                     make_runner, make_workload, timed_rounds)

def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--backends", action="store_true", help="compare rollout, batch and a thread pool")
    p.add_argument("--contacts", action="store_true", help="compare contact settings (batch backend)")
    p.add_argument("--num-envs", type=int, nargs="+", default=[16, 64, 256])
    p.add_argument("--nthread", type=int, default=None, help="threads (default: the CPUs available)")
    p.add_argument("--control-dt", type=float, default=0.025)
    p.add_argument("--repeats", type=int, default=5, help="timed rounds; the best counts")
    args = p.parse_args(argv)
    physics_steps = round(args.control_dt / 0.005)
    print(f"control_dt {args.control_dt} s, physics_dt 0.005 s, {physics_steps} substeps; "
          f"rates in control steps/s (x{physics_steps} = physics steps/s)")
    if args.contacts:  # every variant on the batch backend, interleaved per (terrain, N)
        for stairs in (False, True):
            for n in args.num_envs:
                rates = {}
                for name, variant in CONTACT_VARIANTS.items():
                    kwargs = dict(variant)
                    noslip = kwargs.pop("noslip", None)
                    setup = None if noslip is None else (
                        lambda sim, k=noslip: sim._batch.expand("opt.noslip_iterations").__setitem__(..., k))
                    rates[name] = (kwargs, setup)
                cpu: dict = {}
                measured = _compare_variants(n, stairs, rates, args, cpu)
                for name, r in measured.items():
                    print(f"{'stairs' if stairs else 'flat':6s} N={n:4d}  {name:48s} wall {r:8.0f}"
                          f"  per CPU-s {cpu[name]:8.0f}", flush=True)
        return 0
    backends = BACKENDS + ("layer",) if args.backends else ("rollout",)
    for stairs in (False, True):
        for n in args.num_envs:
            cpu: dict = {}
            rates = compare_rates(n, stairs, backends, nthread=args.nthread, repeats=args.repeats,
                                  control_dt=args.control_dt, cpu_rates=cpu)
            cells = "  ".join(f"{b} {r:7.0f} ({cpu[b]:7.0f}/CPU-s)" for b, r in rates.items())
            print(f"{'stairs' if stairs else 'flat':6s} N={n:4d}  {cells}", flush=True)
    return 0


def _compare_variants(n: int, stairs: bool, variants: dict, args, cpu_rates: dict) -> dict[str, float]:
    """Like compare_rates, across model variants (batch backend), interleaved."""
    runners, ctrl = {}, None
    for name, (kwargs, setup) in variants.items():
        sim = make_workload(n, stairs, nthread=args.nthread, control_dt=args.control_dt, **kwargs)
        if setup is not None:
            setup(sim)
        ctrl = gait_controls(sim, 80) if ctrl is None else ctrl
        runners[name] = make_runner("batch", sim)
        runners[name](ctrl)
    return timed_rounds(runners, ctrl, n * 80, args.repeats, cpu_rates)


if __name__ == "__main__":
    raise SystemExit(main())
