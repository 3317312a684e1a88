"""Shared helpers for the simulation-layer tests (pmfsm.envs.sim / terrain / robot)."""
from __future__ import annotations

import numpy as np
import pytest

from pmfsm.envs.sim import BatchedSim
from pmfsm.envs.task import StairsSpec


@pytest.fixture(scope="module")
def flat_sim() -> BatchedSim:
    return BatchedSim(num_envs=4, nthread=2)


@pytest.fixture(scope="module")
def stairs_sim() -> BatchedSim:
    return BatchedSim(num_envs=4, nthread=2, terrain=StairsSpec())


def hold_home(sim: BatchedSim, seconds: float, force: np.ndarray | None = None) -> np.ndarray:
    """Step with ctrl = home for `seconds`; return the OR of the unstable flags."""
    ctrl = np.tile(sim.index.home_ctrl, (sim.num_envs, 1))
    unstable = np.zeros(sim.num_envs, dtype=bool)
    for _ in range(round(seconds / sim.control_dt)):
        unstable |= sim.step(ctrl, force)
    return unstable


def wiggle(sim: BatchedSim, k: int, seed: int = 0) -> np.ndarray:
    """[N, 12] joint targets for control step k: home plus a per-robot sinusoid (rad)."""
    phase = np.random.default_rng(seed).uniform(0, 2 * np.pi, (sim.num_envs, 1))
    return sim.index.home_ctrl + 0.3 * np.sin(2 * np.pi * 2.0 * k * sim.control_dt + phase)
