"""Raw MuJoCo physics throughput: N robots on the model `BatchedSim` builds, stepped with no
TorchRL and no FSM, in control steps per second (substeps included). `pmfsm bench` calls
`raw_physics_rate` for its env/raw ratio; benchmarks/bench_physics.py compares runners and
model variants with the same workload.

The workload: each robot driven open loop by a trot-like sinusoid on hip and knee (random
phase per robot): they trot forward without falling, so that feet make and break contact
as in walking; on stairs they start spread over the steps zone. A rate is the best of
`repeats` timed runs, interleaved between the compared runners.
"""
from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor

import mujoco
import numpy as np
from mujoco import rollout as mjrollout

from pmfsm.envs.sim import BatchedSim
from pmfsm.envs.task import load_task
from pmfsm.envs.terrain import sample_courses

BACKENDS = ("rollout", "batch", "threads")
GAIT_HZ = 3.0  # open-loop sinusoid frequency (Hz)
GAIT_AMPLITUDE = (0.1, 0.3)  # rad on hip, knee: the robots trot forward (~0.27 m/s) without falling


def make_workload(num_envs: int, stairs: bool, seed: int = 0, **sim_kwargs) -> BatchedSim:
    """A BatchedSim reset to home, on stairs robots placed over the steps zone."""
    terrain = load_task("str").terrain.stairs if stairs else None  # the STR course
    sim = BatchedSim(num_envs=num_envs, terrain=terrain, **sim_kwargs)
    rng = np.random.default_rng(seed)
    sim.reset(np.ones(num_envs, bool), sample_courses(terrain, num_envs, rng) if stairs else None)
    if stairs:
        x = rng.uniform(terrain.flat_before, terrain.flat_before + terrain.zone_length, num_envs)
        sim.qpos[:, 0] = x
        sim.qpos[:, 2] += sim.course.height_at(x)
        sim.forward()
    return sim


def gait_controls(sim: BatchedSim, num_steps: int, seed: int = 0) -> np.ndarray:
    """[T, N, 12] open-loop joint targets: home + trot-like sinusoids on hip and knee."""
    rng = np.random.default_rng(seed)
    t = np.arange(num_steps)[:, None, None] * sim.control_dt  # [T, 1, 1]
    phase0 = rng.uniform(0, 2 * np.pi, (1, sim.num_envs, 1))
    leg_phase = np.array([0.0, np.pi, np.pi, 0.0])[None, None, :]  # trot: diagonal pairs
    s = np.sin(2 * np.pi * GAIT_HZ * t + phase0 + leg_phase)  # [T, N, 4]
    ctrl = np.broadcast_to(sim.index.home_ctrl, (num_steps, sim.num_envs, 12)).copy()
    ctrl[:, :, 1::3] += GAIT_AMPLITUDE[0] * s
    ctrl[:, :, 2::3] += GAIT_AMPLITUDE[1] * np.maximum(s, 0.0)  # bend the knee to swing
    return ctrl


def _run_batch(sim: BatchedSim, ctrl: np.ndarray) -> None:
    """Bare mujoco.batch.Batch on the sim's per-robot models (no BatchedSim bookkeeping)."""
    b = sim._batch  # noqa: SLF001 (benchmark of the layer's own engine)
    ctrl_view = b.bind("ctrl")
    for u in ctrl:
        ctrl_view[:] = u
        b.step(nstep=sim.substeps)


class _RolloutRunner:
    def __init__(self, sim: BatchedSim, nthread: int):
        n = sim.num_envs
        self.models = [sim._batch.get_model(i) for i in range(n)]  # noqa: SLF001
        self.datas = [mujoco.MjData(self.models[0]) for _ in range(max(1, nthread))]
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        self.state = np.empty((n, mujoco.mj_stateSize(self.models[0], spec)))
        for i in range(n):
            d = sim._batch.get_data(i)  # noqa: SLF001
            mujoco.mj_getState(self.models[i], d, self.state[i], spec)
        self.substeps = sim.substeps
        self.out = np.empty((n, sim.substeps, self.state.shape[1]))
        self.sensor = np.empty((n, sim.substeps, self.models[0].nsensordata))
        self.pool = mjrollout.Rollout(nthread=nthread if nthread > 1 else 0)

    def run(self, ctrl: np.ndarray) -> None:
        for u in ctrl:
            control = np.ascontiguousarray(np.broadcast_to(u[:, None, :], (u.shape[0], self.substeps, 12)))
            self.pool.rollout(
                self.models, self.datas, self.state, control, nstep=self.substeps,
                state=self.out, sensordata=self.sensor, skip_checks=True,
            )
            self.state[:] = self.out[:, -1]


class _ThreadRunner:
    def __init__(self, sim: BatchedSim, nthread: int):
        n = sim.num_envs
        self.models = [sim._batch.get_model(i) for i in range(n)]  # noqa: SLF001
        self.datas = [sim._batch.get_data(i) for i in range(n)]  # noqa: SLF001
        for m, d in zip(self.models, self.datas):
            mujoco.mj_forward(m, d)
        self.chunks = np.array_split(np.arange(n), nthread)
        self.pool = ThreadPoolExecutor(nthread)
        self.substeps = sim.substeps

    def _chunk(self, ids: np.ndarray, u: np.ndarray) -> None:
        for i in ids:
            self.datas[i].ctrl[:] = u[i]
            mujoco.mj_step(self.models[i], self.datas[i], self.substeps)  # releases the GIL

    def run(self, ctrl: np.ndarray) -> None:
        for u in ctrl:
            list(self.pool.map(self._chunk, self.chunks, [u] * len(self.chunks)))


def make_runner(backend: str, sim: BatchedSim):
    """A function ctrl [T, N, 12] -> None that steps the sim's robots with one backend."""
    if backend == "batch":
        return lambda ctrl: _run_batch(sim, ctrl)
    if backend == "rollout":
        return _RolloutRunner(sim, sim.nthread).run
    if backend == "threads":
        return _ThreadRunner(sim, sim.nthread).run
    if backend == "layer":  # BatchedSim.step itself, bookkeeping included
        def run(ctrl: np.ndarray) -> None:
            for u in ctrl:
                sim.step(u)
        return run
    raise ValueError(f"backend must be one of {BACKENDS + ('layer',)}")


def raw_physics_rate(
    num_envs: int,
    stairs: bool = False,
    *,
    backend: str = "rollout",
    nthread: int | None = None,
    num_steps: int = 80,
    repeats: int = 3,
    seed: int = 0,
    **sim_kwargs,
) -> float:
    """Control steps per second (robots x control steps / s) of bare physics."""
    return compare_rates(num_envs, stairs, (backend,), nthread=nthread, num_steps=num_steps,
                         repeats=repeats, seed=seed, **sim_kwargs)[backend]


def compare_rates(
    num_envs: int,
    stairs: bool,
    backends: tuple[str, ...],
    *,
    nthread: int | None = None,
    num_steps: int = 80,
    repeats: int = 3,
    seed: int = 0,
    setup=None,
    cpu_rates: dict | None = None,
    **sim_kwargs,
) -> dict[str, float]:
    """Best-of-`repeats` rates of several backends on identical workloads, timed in
    interleaved rounds so that each sees the same share of a busy machine's load.
    `setup(sim)` may adjust each sim (e.g. model options) before its runner is built."""
    runners, ctrl = {}, None
    for backend in backends:
        sim = make_workload(num_envs, stairs, seed=seed, nthread=nthread, **sim_kwargs)
        if setup is not None:
            setup(sim)
        ctrl = gait_controls(sim, num_steps, seed) if ctrl is None else ctrl
        runners[backend] = make_runner(backend, sim)
        runners[backend](ctrl)  # warm up (caches, thread pools); the robots move on
    return timed_rounds(runners, ctrl, num_envs * num_steps, repeats, cpu_rates)


def timed_rounds(runners: dict, ctrl: np.ndarray, work: int, repeats: int, cpu_rates: dict | None) -> dict:
    """Best wall-clock rate of each runner over interleaved rounds; with `cpu_rates`, also
    fill it with work per CPU-second of this process (all threads), the figure that a
    busy shared machine disturbs least."""
    best = dict.fromkeys(runners, 0.0)
    for _ in range(repeats):
        for name, run in runners.items():
            t0, c0 = time.perf_counter(), time.process_time()
            run(ctrl)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            best[name] = max(best[name], work / wall)
            if cpu_rates is not None:
                cpu_rates[name] = max(cpu_rates.get(name, 0.0), work / max(cpu, 1e-9))
    return best


CONTACT_VARIANTS = {
    # name: BatchedSim keyword arguments (noslip: opt.noslip_iterations written after build)
    "feet+trunk, pyramidal, impratio 1, noslip 1 (used)": dict(contacts="fast", cone="pyramidal", impratio=1.0),
    "feet+trunk, pyramidal, impratio 1, noslip 0": dict(contacts="fast", cone="pyramidal", impratio=1.0, noslip=0),
    "feet+trunk, elliptic, impratio 100, noslip 0": dict(contacts="fast", cone="elliptic", impratio=100.0, noslip=0),
    "all geoms, pyramidal, impratio 1, noslip 0": dict(contacts="all", cone="pyramidal", impratio=1.0, noslip=0),
    "all geoms, elliptic, impratio 100, noslip 0": dict(contacts="all", cone="elliptic", impratio=100.0, noslip=0),
}
