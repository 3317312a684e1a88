"""Contact flags, standing in the home pose, and feet that do not slip (friction 0.8)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import hold_home

G = 9.81


def test_dropped_robot_reports_contact_on_exactly_its_four_feet(flat_sim):
    sim = flat_sim
    sim.reset(np.ones(4, bool))
    sim.qpos[:, 2] = 0.30  # home pose, 3 cm higher: it falls onto its feet
    sim.forward()
    assert not sim.foot_contact.any()  # in the air
    hold_home(sim, 0.5)
    assert sim.foot_contact.all()
    # the weight rests on the feet: the four normal forces carry m·g (within 10 %)
    np.testing.assert_allclose(sim.foot_force.sum(axis=1), sim.index.total_mass * G, rtol=0.1)
    # the feet are the lowest points, on the floor (sphere radius 0.02 m)
    np.testing.assert_allclose(sim.foot_pos[:, :, 2], 0.02, atol=0.003)


@pytest.mark.parametrize("leg", range(4))
def test_robot_lifted_by_one_leg_reports_that_foot(flat_sim, leg):
    """Trunk held 5 cm up by 80 % of the weight; one knee straightened so that only that
    foot reaches the floor: only that foot's flag is set."""
    sim = flat_sim
    sim.reset(np.ones(4, bool))
    z_base = 0.32
    depth = z_base - 0.02 + 0.002  # hip-to-foot-centre depth that presses the foot 2 mm in
    theta = 0.9
    knee = -math.acos((depth - 0.2 * math.cos(theta)) / 0.2) - theta
    ctrl = np.tile(sim.index.home_ctrl, (4, 1))
    ctrl[:, 3 * leg + 2] = knee
    sim.qpos[:, 2] = z_base
    sim.qpos[:, 7 + 3 * leg + 2] = knee
    sim.forward()
    lift = np.tile([0.0, 0.0, 0.8 * sim.index.total_mass * G], (4, 1))
    for _ in range(2):  # 0.05 s (longer, and the robot tips over about that foot)
        sim.step(ctrl, lift)
    expected = np.zeros((4, 4), bool)
    expected[:, leg] = True
    np.testing.assert_array_equal(sim.foot_contact, expected)


def test_home_pose_stands_and_feet_do_not_slip(flat_sim):
    sim = flat_sim
    sim.reset(np.ones(4, bool))
    hold_home(sim, 0.25)
    feet0 = sim.foot_pos.copy()
    assert not hold_home(sim, 1.75).any()
    # standing height: home puts the trunk 0.2486 m above the feet centres (+0.02 radius);
    # the knees sag a little under the load with kp = 100
    z = sim.base_pos[:, 2]
    assert np.all((z > 0.25) & (z < 0.27)), z
    up = _body_z_axis(sim.base_quat)
    assert np.all(up[:, 2] > math.cos(0.02))  # level within 0.02 rad
    slip = np.linalg.norm((sim.foot_pos - feet0)[:, :, :2], axis=-1)
    assert slip.max() < 1e-3, slip  # m, over 1.75 s
    assert np.abs(sim.base_linvel).max() < 1e-2


def _body_z_axis(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q.T
    return np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], axis=-1)


def test_com_offset_shifts_the_weight_between_front_and_rear_feet(flat_sim):
    """Moving the trunk's CoM (mass m_t) forward by dx moves the robot's CoM by m_t·dx/M;
    with the feet a wheelbase L apart, the front pair then carries m_t·g·dx/L more and the
    rear pair as much less (statics)."""
    sim = flat_sim
    sim.reset(np.ones(4, bool), com_offset=np.random.default_rng(4).uniform(-0.05, 0.05, (4, 3)))
    sim.reset(np.array([True, False, False, False]))  # baseline
    dx = sim.com_offset[:, 0]
    assert dx[0] == 0 and np.abs(dx[1:]).max() > 0.02
    trunk = sim.index.trunk_body_id
    np.testing.assert_allclose(
        sim.per_robot_model_field("body_ipos")[:, trunk], sim.model.body_ipos[trunk] + sim.com_offset
    )
    hold_home(sim, 1.0)
    f = sim.foot_force
    front_minus_rear = f[:, :2].sum(1) - f[:, 2:].sum(1)
    wheelbase = sim.foot_pos[:, 0, 0] - sim.foot_pos[:, 2, 0]
    m_trunk = sim.model.body_mass[trunk]
    expected = 2 * m_trunk * G * dx / wheelbase
    np.testing.assert_allclose(front_minus_rear - front_minus_rear[0], expected, atol=0.25 * np.abs(expected).max())
