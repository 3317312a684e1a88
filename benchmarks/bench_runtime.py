"""Step cost of the runtime's priors: FSMExecutor (trot + upstairs + downstairs reflexes)
and the PMTG TrajectoryGenerator, for N = 1, 64, 1024, 4096 robots.

    python benchmarks/bench_runtime.py [--sizes 1 64 1024 4096] [--steps 200] [--repeats 7]
                                       [--threads 1] [--device cpu]

Prints µs per batch step and per robot-step (median over repeats, after warm-up), under
torch.inference_mode as the environment calls it. One intra-op thread by default: on a
shared 2-core machine a second thread mostly waits for a busy core, and the figures then
scatter by 10x; pass --threads 2 to measure that too. The FSM uses the stock gaits/trot.fsm and
reflexes/*.fsm when they compile, otherwise the test suite's hand-written trot. Inputs are
random but realistic: joint angles near the targets, contacts flickering, ρ inside its
ranges, so transitions and reflexes actually happen during the timed steps.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import torch

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "runtime"))


def _compiled():
    """(CompiledFSM, where it came from)."""
    try:
        from pmfsm.dsl import compile_file

        compiled = compile_file(REPO / "gaits" / "trot.fsm",
                                reflexes=(REPO / "reflexes" / "upstairs.fsm",
                                          REPO / "reflexes" / "downstairs.fsm"))
        return compiled, "gaits/trot.fsm + reflexes/{upstairs,downstairs}.fsm"
    except Exception as err:  # the stock specs are not there yet: the test fixture
        import runtime_fixtures as F

        return F.trot([F.UPSTAIRS, F.DOWNSTAIRS]), f"test fixture trot + UR + DR ({type(err).__name__})"


def _kinematics():
    import runtime_fixtures as F

    return F.kinematics()


def _inputs(n: int, steps: int, ranges, seed: int = 0):
    gen = torch.Generator().manual_seed(seed)
    low = torch.tensor([ranges[k][0] for k in ("f", "A", "h")])
    high = torch.tensor([ranges[k][1] for k in ("f", "A", "h")])
    rho = low + (high - low) * torch.rand(steps, n, 3, generator=gen)
    contacts = torch.rand(steps, n, 4, generator=gen) < 0.6
    noise = 0.03 * torch.randn(steps, n, 4, 3, generator=gen)
    return rho, contacts, noise


def _time(prior, n: int, steps: int, repeats: int, ranges, closed_loop: bool) -> tuple[float, float]:
    """Median (wall, CPU) seconds per batch step."""
    rho, contacts, noise = (x.to(prior.device) for x in _inputs(n, steps, ranges))
    sync = torch.cuda.synchronize if prior.device.type == "cuda" else (lambda: None)
    with torch.inference_mode():
        q = prior.observe().targets
        for k in range(min(steps, 50)):  # warm-up
            q = prior.step(rho[k], contacts[k], q + noise[k]).targets
        wall, cpu = [], []
        for _ in range(repeats):
            sync()
            start, start_cpu = time.perf_counter(), time.process_time()
            for k in range(steps):
                out = prior.step(rho[k], contacts[k], q + noise[k])
                if closed_loop:
                    q = out.targets
            sync()
            wall.append((time.perf_counter() - start) / steps)
            cpu.append((time.process_time() - start_cpu) / steps)
    return statistics.median(wall), statistics.median(cpu)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 64, 1024, 4096])
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--compile", action="store_true",
                        help="the FSM's step torch.compile'd (pmfsm.runtime.fused; not bit-identical)")
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)
    from pmfsm.runtime import FSMExecutor, TrajectoryGenerator, load_tg_spec

    compiled, origin = _compiled()
    kin = _kinematics()
    tg_spec = load_tg_spec(REPO / "gaits" / "tg" / "trot.yaml")
    fsm_ranges = {k: (v.min, v.max) for k, v in compiled.modulation.items()}
    tg_ranges = {k: (v.min, v.max) for k, v in tg_spec.modulation.items()}
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads, device {args.device}")
    print(f"FSM: {origin}; TG: gaits/tg/trot.yaml; dt = 0.025 s; "
          f"median of {args.repeats} x {args.steps} steps")
    print("wall: elapsed time; cpu: this process's CPU time (what the step costs on a core of")
    print("its own; on a shared machine wall > cpu while other processes hold the cores)")
    print(f"{'prior':<6}{'N':>6}{'us/batch step':>15}{'us/robot-step':>15}"
          f"{'cpu us/batch':>14}{'cpu us/robot':>14}")
    for name in ("fsm", "tg"):
        for n in args.sizes:
            if name == "fsm":
                prior = FSMExecutor(compiled, n, 0.025, kin, device=args.device, compile=args.compile)
                wall, cpu = _time(prior, n, args.steps, args.repeats, fsm_ranges, True)
            else:
                prior = TrajectoryGenerator(tg_spec, n, 0.025, kin, device=args.device)
                wall, cpu = _time(prior, n, args.steps, args.repeats, tg_ranges, False)
            print(f"{name:<6}{n:>6}{wall * 1e6:>15.1f}{wall * 1e6 / n:>15.3f}"
                  f"{cpu * 1e6:>14.1f}{cpu * 1e6 / n:>14.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
