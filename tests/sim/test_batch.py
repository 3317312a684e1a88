"""Batch behaviour: pushes act as F = m·a, masked resets, determinism, blow-up isolation."""
from __future__ import annotations

import numpy as np

from conftest import wiggle
from pmfsm.envs.sim import BatchedSim
from pmfsm.envs.task import StairsSpec
from pmfsm.envs.terrain import sample_courses

G = 9.81


def run(sim: BatchedSim, steps: range, seed: int = 0) -> None:
    for k in steps:
        sim.step(wiggle(sim, k, seed))


def test_push_moves_the_trunk_as_f_equals_m_a(flat_sim):
    """Robots in free flight (2 m up): a force on the trunk's CoM changes the robot's
    velocity by F·dt/M (M the whole robot: the servos hold the legs rigid), on top of
    gravity; F_z = M·g makes it hover."""
    sim = flat_sim
    m = sim.index.total_mass
    sim.reset(np.ones(4, bool))
    sim.qpos[:, 2] = 2.0
    sim.forward()
    force = np.array([[0.0, 0.0, 0.0], [30.0, 0.0, 0.0], [0.0, -20.0, 0.0], [0.0, 0.0, m * G]])
    ctrl = np.tile(sim.index.home_ctrl, (4, 1))
    steps = 4
    for _ in range(steps):  # 0.1 s
        assert not sim.step(ctrl, force).any()
    dt = steps * sim.control_dt
    expected = force * dt / m + np.array([0.0, 0.0, -G * dt])
    np.testing.assert_allclose(sim.base_linvel, expected, atol=0.03 * np.abs(expected).max() + 1e-3)
    assert not sim.foot_contact.any()
    # the trunk's CoM is above the robot's: +x pitches about +y, -y rolls about +x
    w = sim.base_angvel
    assert w[1, 1] > 0.05 and abs(w[1, 0]) < 0.01 and w[2, 0] > 0.05 and abs(w[2, 1]) < 0.01


def test_reset_by_mask_leaves_other_robots_bit_identical():
    spec = StairsSpec()
    a = BatchedSim(num_envs=4, nthread=2, terrain=spec)
    b = BatchedSim(num_envs=4, nthread=2, terrain=spec)
    for sim in (a, b):
        sim.reset(np.ones(4, bool), sample_courses(spec, 4, np.random.default_rng(1)))
        run(sim, range(10))
    keep = np.array([False, True, False, True])
    course_before = a.course.height.copy()
    rng = np.random.default_rng(2)
    n = int((~keep).sum())
    a.reset(~keep, sample_courses(spec, n, rng), rng.uniform(-0.02, 0.02, (n, 3)))
    # reset robots: home pose, at rest, time 0, new course and CoM offset
    np.testing.assert_array_equal(a.qpos[~keep], np.tile(a.index.home_qpos, (2, 1)))
    assert not a.qvel[~keep].any() and not a.time[~keep].any()
    assert not np.array_equal(a.course.height[~keep], course_before[~keep])
    assert np.all(np.abs(a.com_offset[~keep]) <= 0.02) and np.abs(a.com_offset[~keep]).min() > 0
    np.testing.assert_array_equal(a.course.height[keep], course_before[keep])
    np.testing.assert_array_equal(a.state[keep], b.state[keep])
    run(a, range(10, 20))
    run(b, range(10, 20))
    np.testing.assert_array_equal(a.state[keep], b.state[keep])
    assert not np.array_equal(a.state[~keep], b.state[~keep])


def test_same_seed_same_rollout():
    def rollout(seed: int) -> tuple[np.ndarray, np.ndarray]:
        sim = BatchedSim(num_envs=3, nthread=2, terrain=StairsSpec())
        rng = np.random.default_rng(seed)
        sim.reset(np.ones(3, bool), sample_courses(sim.terrain, 3, rng), rng.uniform(-0.03, 0.03, (3, 3)))
        run(sim, range(20))
        return sim.state.copy(), sim.course.height.copy()

    s1, c1 = rollout(7)
    s2, c2 = rollout(7)
    s3, c3 = rollout(8)
    np.testing.assert_array_equal(s1, s2)
    np.testing.assert_array_equal(c1, c2)
    assert not np.array_equal(c1, c3)


def test_nan_or_runaway_flags_only_that_robot(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo logs its warnings to ./MUJOCO_LOG.TXT
    a = BatchedSim(num_envs=4, nthread=2)
    b = BatchedSim(num_envs=4, nthread=2)
    for sim in (a, b):
        run(sim, range(5))
    a.qpos[2, 8] = np.nan  # one joint angle of robot 2
    a.qvel[0, 0] = 1e3  # robot 0 flies off at 1 km/s
    unstable = a.step(wiggle(a, 5))
    b.step(wiggle(b, 5))
    np.testing.assert_array_equal(unstable, [True, False, True, False])
    assert a.blowups == 2
    np.testing.assert_array_equal(a.state[[1, 3]], b.state[[1, 3]])
    # the env resets them; they then run as fresh robots, the others undisturbed
    a.reset(unstable)
    assert not a.step(wiggle(a, 6)).any()
    b.step(wiggle(b, 6))
    np.testing.assert_array_equal(a.state[[1, 3]], b.state[[1, 3]])
    assert a.blowups == 2
