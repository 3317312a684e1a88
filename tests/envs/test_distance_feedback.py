"""velocity.distance_feedback: the command the robot observes and the reward tracks carries
the distance error, v_cmd = clip(v_T + gain * (x_T - D), 0, v_max + headroom), while the
metrics keep scoring against the profile; off, the env is bit-identical to the paper's."""
from pathlib import Path

import pytest
import torch

import pmfsm.envs
from pmfsm import make_env
from pmfsm.evaluate.metrics import target_distances

TASKS = Path(pmfsm.envs.__file__).parents[2] / "envs"
FEEDBACK = "  distance_feedback: {gain: 0.5, headroom: 0.2}\n"


def _with_feedback(tmp_path, block=FEEDBACK, name="train-flat"):
    text = (TASKS / f"{name}.yaml").read_text()
    text = text.replace("velocity:\n", "velocity:\n" + block, 1)
    path = tmp_path / f"{name}-feedback.yaml"
    path.write_text(text)
    return path


def _roll(env, steps, seed=0):
    td = env.reset()
    gen = torch.Generator().manual_seed(seed)
    out = []
    for _ in range(steps):
        td["action"] = torch.rand(env.num_envs, 11, generator=gen) * 2 - 1
        td = env.step(td)["next"]
        out.append(td.clone())
    return out


def test_the_command_is_the_profile_plus_the_distance_error(tmp_path):
    env = make_env(_with_feedback(tmp_path), "pmfsm", num_envs=4, seed=3)
    steps = 60  # 1.5 s: the ramp-up, where the robots lag the profile
    out = _roll(env, steps)
    dt = env.task.control_dt
    t = torch.arange(1, steps + 1, dtype=torch.float32) * dt
    profile = env.scenario.target_velocity(t[:, None])  # [S, N] m/s
    fell = torch.stack([o["terminated"][:, 0] for o in out]).any(0)
    keep = ~fell  # robots that ran all the steps without a reset
    assert keep.any()
    x_target = profile.cumsum(0) * dt  # the profile's distance after each step
    for s in (10, 30, steps - 1):
        walked = out[s]["info", "distance"][:, 0]
        want = (profile[s] + 0.5 * (x_target[s] - walked)).clamp(0.0, 0.6 + 0.2)
        got = out[s]["info", "target_velocity"][:, 0]
        torch.testing.assert_close(got[keep], want[keep], rtol=0, atol=1e-5)
    # it is the command that the observation carries (the 8th common number) and the
    # speed term tracks
    last = out[-1]
    cmd, v = last["info", "target_velocity"], last["info", "forward_velocity"]
    torch.testing.assert_close(last["observation"][:, 7:8], cmd, rtol=0, atol=1e-6)
    speed = 0.6 * torch.exp(-((v.double() - cmd.double()) ** 2) / (2 * 0.6**2))
    torch.testing.assert_close(last["reward_terms", "speed"].double(), speed, rtol=0, atol=1e-6)
    # the metrics' target is still the profile: x_T over the whole episode
    assert target_distances(env.scenario, env.task.max_steps, dt).shape == (4,)


def test_a_deficit_raises_the_command_and_a_lead_lowers_it(tmp_path):
    """Robots standing still fall behind the profile: their command climbs above it, to
    v_max + headroom at most; walking ahead of it pulls the command down, to 0 at least."""
    env = make_env(_with_feedback(tmp_path), "pmfsm", num_envs=2, seed=1)
    env.reset()
    env._target_x = torch.tensor([5.0, -5.0])  # 5 m behind, 5 m ahead
    cmd = env._command(torch.tensor([0.3, 0.3]))
    assert cmd.tolist() == pytest.approx([0.8, 0.0])
    env._target_x = torch.tensor([0.2, -0.2])
    assert env._command(torch.tensor([0.3, 0.3])).tolist() == pytest.approx([0.4, 0.2], abs=1e-4)


def test_a_negative_floor_asks_a_robot_past_its_target_to_step_back(tmp_path):
    block = "  distance_feedback: {gain: 0.5, headroom: 0.2, floor: -0.2}\n"
    env = make_env(_with_feedback(tmp_path, block), "pmfsm", num_envs=3, seed=1)
    env.reset()
    env._target_x = torch.tensor([-5.0, -0.2, 5.0])  # 5 m and 0.2 m ahead, 5 m behind
    assert env._command(torch.tensor([0.0, 0.0, 0.0])).tolist() == pytest.approx(
        [-0.2, -0.1, 0.8], abs=1e-4)


def test_off_it_is_the_papers_env_bit_for_bit(tmp_path):
    plain = make_env("train-flat", "pmfsm", num_envs=3, seed=5)
    assert plain.task.velocity.distance_feedback is None
    a = _roll(plain, 20, seed=2)
    b = _roll(make_env("train-flat", "pmfsm", num_envs=3, seed=5), 20, seed=2)
    for x, y in zip(a, b):
        assert torch.equal(x["observation"], y["observation"])
        assert torch.equal(x["reward"], y["reward"])
    # the target velocity observed is then the profile itself
    t = torch.arange(1, 21, dtype=torch.float32) * plain.task.control_dt
    alive = ~torch.stack([o["terminated"][:, 0] for o in a]).any(0)
    got = torch.stack([o["info", "target_velocity"][:, 0] for o in a])
    assert torch.equal(got[:, alive], plain.scenario.target_velocity(t[:, None])[:, alive])


def test_a_partial_reset_restarts_only_the_masked_robots_distance(tmp_path):
    env = make_env(_with_feedback(tmp_path), "pmfsm", num_envs=3, seed=4)
    _roll(env, 40)
    before = env._target_x.clone()
    assert (before > 0).all()
    from tensordict import TensorDict
    env.reset(TensorDict({"_reset": torch.tensor([[True], [False], [False]])}, batch_size=[3]))
    assert env._target_x[0] == 0 and torch.equal(env._target_x[1:], before[1:])


@pytest.mark.parametrize("block, message", [
    ("  distance_feedback: {gain: 0}\n", "greater than 0"),
    ("  distance_feedback: {gain: -1}\n", "greater than 0"),
    ("  distance_feedback: {gain: .nan}\n", ""),
    ("  distance_feedback: {gain: 0.5, headroom: -0.1}\n", "greater than or equal to 0"),
    ("  distance_feedback: {gain: 0.5, headrom: 0.1}\n", "unknown key 'headrom'"),
    ("  distance_feedback: {headroom: 0.1}\n", "gain"),
    ("  distance_feedback: 0.5\n", ""),
    ("  distance_feedback: {gain: 0.5, floor: 0.1}\n", "less than or equal to 0"),
])
def test_bad_feedback_is_located(tmp_path, block, message, assert_located):
    assert_located(_with_feedback(tmp_path, block), "distance_feedback", message)
