"""The body input (roll, pitch) of the FSM's poses in the torch runtime and the env: a
pose reading roll moves exactly as the same pose written with the number; a gait that
reads nothing keeps the 3-column bank (bit-identical to before); the TG ignores it; the
env's roll and pitch have the stated signs."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import torch

import runtime_fixtures as F
from pmfsm.dsl import compile_file
from pmfsm.runtime import FSMExecutor, TrajectoryGenerator, load_tg_spec

REPO = Path(__file__).resolve().parents[2]
HEAD = "gait g\nlegs FL FR RL RR\nmatrix {\n    T S S T\n    S T T S\n}\n"


def _compiled(tmp_path, text, name="g.fsm"):
    path = tmp_path / name
    path.write_text(text)
    return compile_file(path)


def test_a_pose_reading_roll_moves_as_the_written_number(tmp_path):
    level = _compiled(tmp_path, HEAD + "pose support: lift = 0.2*side*roll - 0.1*fore*pitch\n")
    # the same gait with the lifts at roll = 0.1, pitch = -0.05 written out per leg
    fixed = _compiled(tmp_path, HEAD + "pose support for FL: lift = 0.025\n"
                      "pose support for FR: lift = -0.015\npose support for RL: lift = 0.015\n"
                      "pose support for RR: lift = -0.025\n", "fixed.fsm")
    kin = F.kinematics()
    a, b = FSMExecutor(level, 3, 0.025, kin), FSMExecutor(fixed, 3, 0.025, kin)
    assert a.poses.uses_body and not b.poses.uses_body
    rho = torch.tensor([[2.0, 0.3, 0.06]] * 3)
    body = torch.tensor([[0.1, -0.05]] * 3)
    contacts = torch.ones(3, 4, dtype=torch.bool)
    q = torch.tensor([[[0.0, 0.9, -1.8]] * 4] * 3)
    for _ in range(12):
        out_a, out_b = a.step(rho, contacts, q, body=body), b.step(rho, contacts, q)
        torch.testing.assert_close(out_a.targets, out_b.targets, atol=1e-6, rtol=0)
        q = out_a.targets


def test_no_body_is_a_level_body(tmp_path):
    level = _compiled(tmp_path, HEAD + "pose support: lift = 0.2*side*roll\n")
    kin = F.kinematics()
    a, b = FSMExecutor(level, 2, 0.025, kin), FSMExecutor(level, 2, 0.025, kin)
    rho, c = torch.tensor([[2.0, 0.3, 0.06]] * 2), torch.ones(2, 4, dtype=torch.bool)
    q = torch.tensor([[[0.0, 0.9, -1.8]] * 4] * 2)
    for _ in range(5):
        assert torch.equal(a.step(rho, c, q).targets,
                           b.step(rho, c, q, body=torch.zeros(2, 2)).targets)


def test_gaits_that_read_no_body_keep_the_three_column_bank():
    ex = FSMExecutor(compile_file(REPO / "gaits" / "trot.fsm"), 2, 0.025, F.kinematics())
    assert not ex.poses.uses_body and ex.poses.bank._affine[1].shape[0] == 3
    rho, c = torch.tensor([[3.0, 0.3, 0.08]] * 2), torch.ones(2, 4, dtype=torch.bool)
    q = torch.tensor([[[0.0, 0.9, -1.8]] * 4] * 2)
    other = FSMExecutor(compile_file(REPO / "gaits" / "trot.fsm"), 2, 0.025, F.kinematics())
    for _ in range(5):  # a body input changes nothing for it
        assert torch.equal(ex.step(rho, c, q).targets,
                           other.step(rho, c, q, body=torch.full((2, 2), 0.3)).targets)


def test_the_tg_ignores_the_body():
    spec = load_tg_spec(REPO / "gaits" / "tg" / "trot.yaml")
    a = TrajectoryGenerator(spec, 2, 0.025, F.kinematics())
    b = TrajectoryGenerator(spec, 2, 0.025, F.kinematics())
    rho = torch.tensor([[2.0, 0.3, 0.1]] * 2)
    assert torch.equal(a.step(rho).targets, b.step(rho, body=torch.ones(2, 2)).targets)


def _quat(axis, angle):
    half = angle / 2
    v = [0.0, 0.0, 0.0]
    v["xyz".index(axis)] = math.sin(half)
    return np.array([[math.cos(half), *v]])


def _rotate(quat, vector):
    w, x, y, z = quat[0]
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                  [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                  [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    return r @ np.asarray(vector)


def test_env_roll_and_pitch_have_the_stated_signs():
    from pmfsm.envs.env import body_roll_pitch

    q = _quat("x", 0.2)
    assert np.allclose(body_roll_pitch(q), [[0.2, 0.0]])
    assert _rotate(q, [0, 1, 0])[2] > 0  # roll > 0: the left (+y) side is up
    q = _quat("y", 0.3)
    assert np.allclose(body_roll_pitch(q), [[0.0, 0.3]])
    assert _rotate(q, [1, 0, 0])[2] < 0  # pitch > 0: the nose (+x) is down
    # yaw does not change them; torch gives what numpy gives
    yawed = np.array([[math.cos(0.5), 0, 0, math.sin(0.5)]])
    assert np.allclose(body_roll_pitch(yawed), 0.0)
    both = np.array([[0.97, 0.1, -0.2, 0.05]]) / np.linalg.norm([0.97, 0.1, -0.2, 0.05])
    assert np.allclose(body_roll_pitch(torch.tensor(both)).numpy(), body_roll_pitch(both))


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_the_env_hands_its_trunk_orientation_to_the_prior():
    import pmfsm
    from pmfsm.envs.env import body_roll_pitch

    env = pmfsm.make_env("str", "pmfsm", num_envs=2, gait=str(REPO / "gaits" / "trot_level.fsm"))
    td = env.reset()
    seen = []
    original = env.prior.step

    def spy(*args, **kwargs):
        seen.append(args[4] if len(args) > 4 else kwargs["body"])
        return original(*args, **kwargs)

    env.prior.step = spy
    for _ in range(3):
        expected = torch.as_tensor(body_roll_pitch(env.sim.qpos[:, 3:7]), dtype=torch.float32)
        td["action"] = torch.zeros(2, 11)
        td = env.step(td)["next"]
        torch.testing.assert_close(seen[-1], expected)
    env.close()
