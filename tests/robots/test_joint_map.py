"""Joint signs and offsets in a robot file: refused when they make no sense (located), the
identity for every stock robot, and where set, the one map between the model's joint
angles and pmfsm's, on targets, readings, torques, the home pose and the limits."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from pmfsm.envs.robot import RobotIndex, load_model
from pmfsm.envs.robot_spec import RobotError, load_robot, parse_robot

ROBOTS = Path(__file__).parents[2] / "envs" / "robots"
A1 = (ROBOTS / "a1.yaml").read_text().replace("mjcf: a1.xml", f"mjcf: {ROBOTS / 'a1.xml'}")
# the A1 with its front-left hip turned the other way and its rear-right knee's zero moved
MAPPED = A1.replace("    contact: FL_touch\n", "    contact: FL_touch\n    sign: {hip: -1}\n"
                    "    offset: {hip: 0.25}\n", 1).replace(
    "    contact: RR_touch\n", "    contact: RR_touch\n    offset: {knee: -0.5}\n", 1)


@pytest.mark.parametrize("extra, key, message", [
    ("    sign: {hip: 2}\n", "hip", "1 or -1"),
    ("    sign: {elbow: -1}\n", "elbow", "elbow"),
    ("    offset: {knee: 4.0}\n", "knee", "less than or equal to 3.14"),
    ("    offset: {knee: .nan}\n", "knee", "NaN"),
])
def test_a_bad_sign_or_offset_is_refused_at_its_key(extra, key, message):
    text = A1.replace("    contact: FL_touch\n", "    contact: FL_touch\n" + extra, 1)
    with pytest.raises(RobotError) as err:
        parse_robot(text, "robot.yaml")
    shown = err.value.render()
    line = text.splitlines().index(extra.rstrip("\n")) + 1
    assert f"robot.yaml:{line}:" in shown and message in shown, shown
    assert "^" in shown and key in shown


@pytest.mark.parametrize("name", ["a1", "go1", "hexapod"])
def test_the_stock_robots_are_the_identity(name):
    robot = load_robot(name)
    index = RobotIndex.from_model(load_model(robot), robot)
    assert index.joint_map.identity
    q = np.arange(6.0).reshape(2, 3)
    assert index.joint_map.to_model(q) is q and index.joint_map.from_model(q) is q


def _sims(tmp_path):
    from pmfsm.envs.sim import BatchedSim

    path = tmp_path / "mapped.yaml"
    path.write_text(MAPPED)
    return BatchedSim("a1", num_envs=2, nthread=1), BatchedSim(str(path), num_envs=2, nthread=1)


def test_targets_readings_torques_and_kinematics_go_through_the_map(tmp_path):
    from pmfsm.envs.backends.mujoco_physics import MujocoPhysics

    plain, mapped = _sims(tmp_path)
    sign = np.ones(12)
    sign[1] = -1.0  # FL hip
    offset = np.zeros(12)
    offset[1], offset[11] = 0.25, -0.5  # FL hip, RR knee
    # the same physical state, read in pmfsm's convention: sign * (q - offset)
    np.testing.assert_allclose(mapped.joint_pos, sign * (plain.joint_pos - offset))
    kin_p, kin_m = plain.kinematics, mapped.kinematics
    np.testing.assert_allclose(kin_m.nominal.reshape(-1), sign * (kin_p.nominal.reshape(-1).numpy()
                                                                  - offset), rtol=1e-6)
    assert (kin_m.lower < kin_m.upper).all()  # a flipped joint's range is swapped, not inverted
    np.testing.assert_allclose(kin_m.lower[0, 1], -(kin_p.upper[0, 1] - 0.25), rtol=1e-6)
    # targets in pmfsm's convention drive the model to the same physical state
    rng = np.random.default_rng(0)
    targets = plain.joint_pos + rng.uniform(-0.2, 0.2, (2, 12))
    for _ in range(3):
        plain.step(targets)
        mapped.step(sign * (targets - offset))
    np.testing.assert_allclose(mapped.qpos, plain.qpos, atol=1e-6)
    np.testing.assert_allclose(mapped.joint_torque, sign * plain.joint_torque, atol=1e-4)
    # the torch read-out (mujoco-torch and warp backends) maps as the numpy one does
    seen = MujocoPhysics(mapped)
    np.testing.assert_allclose(seen.joint_pos.numpy(), mapped.joint_pos)
    np.testing.assert_allclose(seen.joint_torque.numpy(), mapped.joint_torque)
    assert torch.is_tensor(seen.joint_pos)
