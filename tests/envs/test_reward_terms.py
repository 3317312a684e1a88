"""The reward's named terms: they sum to the reward the env reports, each has its sign,
and the fall term is exactly the penalty where a robot fell; the distance term
(reward.distance) is there only where the task asks for it."""
from pathlib import Path

import numpy as np
import pytest
import torch

import pmfsm.envs

from pmfsm import make_env
from pmfsm.envs.rewards import reward_terms, total_reward
from pmfsm.envs.task import DistanceTerm

TASKS = Path(pmfsm.envs.__file__).parents[2] / "envs"


def test_terms_sum_to_the_paper_formula_bit_for_bit():
    rng = np.random.default_rng(0)
    n = 257
    v, vt, vmax = rng.normal(0.5, 0.3, n), rng.uniform(0, 0.6, n), rng.uniform(0.4, 0.8, n)
    torque, fell = rng.normal(0, 20, (n, 12)), rng.random(n) < 0.3
    c_tau, penalty = 1e-4, 0.5
    terms = reward_terms(v, vt, vmax, torque, fell, c_tau, penalty)
    assert tuple(terms) == ("speed", "torque", "fall")  # no distance term unless asked
    formula = (vmax * np.exp(-((v - vt) ** 2) / (2.0 * vmax**2))
               - c_tau * (torque * torque).sum(-1) - penalty * fell)
    assert np.array_equal(total_reward(terms), formula)


def test_env_reports_terms_that_sum_to_its_reward():
    env = make_env("train-flat", "pmfsm", num_envs=4, seed=2)
    td = env.reset()
    assert env.task.reward.term_names() == ("speed", "torque", "fall")
    assert set(td["reward_terms"].keys()) == set(env.task.reward.term_names())
    gen = torch.Generator().manual_seed(0)
    penalty = env.task.reward.fall_penalty
    for _ in range(20):
        td["action"] = torch.rand(4, 11, generator=gen) * 2 - 1
        out = env.step(td)["next"]
        terms = out["reward_terms"]
        total = sum(terms[name] for name in env.task.reward.term_names())
        torch.testing.assert_close(total, out["reward"], rtol=0, atol=1e-6)
        assert (terms["speed"] > 0).all() and (terms["torque"] < 0).all()
        assert torch.equal(terms["fall"], -penalty * out["info", "fell"])
        td = out
    env.sim.qpos[0, 2] = 0.05  # robot 0's trunk 5 cm above the floor: fallen
    env.sim.forward()
    td["action"] = torch.zeros(4, 11)
    out = env.step(td)["next"]
    assert out["terminated"][0, 0] and out["reward_terms", "fall"][0, 0] == -penalty


def test_speed_sigma_narrows_the_speed_term(tmp_path):
    """reward.speed_sigma (m/s) replaces v_max as the speed term's width, not its height:
    the term is v_max * exp(-(v_R - v_T)^2 / (2 sigma^2)) on the env's own velocities, and
    below the paper's (sigma = v_max) wherever the robot misses the target speed."""
    from pathlib import Path

    import pmfsm.envs

    text = (Path(pmfsm.envs.__file__).parents[2] / "envs" / "train-flat.yaml").read_text()
    task = tmp_path / "train-flat-sharp.yaml"
    task.write_text(text.replace("reward:\n", "reward:\n  speed_sigma: 0.15\n", 1))
    env = make_env(task, "pmfsm", num_envs=4, seed=2)
    assert env.task.reward.speed_sigma == 0.15
    td = env.reset()
    gen = torch.Generator().manual_seed(0)
    for _ in range(10):
        td["action"] = torch.rand(4, 11, generator=gen) * 2 - 1
        out = env.step(td)["next"]
        v, vt = out["info", "forward_velocity"].double(), out["info", "target_velocity"].double()
        sharp = 0.6 * torch.exp(-((v - vt) ** 2) / (2 * 0.15**2))
        torch.testing.assert_close(out["reward_terms", "speed"].double(), sharp,
                                   rtol=0, atol=1e-6)
        assert (sharp <= 0.6 * torch.exp(-((v - vt) ** 2) / (2 * 0.6**2)) + 1e-12).all()
        td = out
    # the paper's width where it is left out
    assert make_env("train-flat", "pmfsm", num_envs=1).task.reward.speed_sigma is None


def test_the_distance_term_adds_in_its_place():
    rng = np.random.default_rng(1)
    n = 64
    v, vt, vmax = rng.normal(0.5, 0.3, n), rng.uniform(0, 0.6, n), rng.uniform(0.4, 0.8, n)
    torque, fell, error = rng.normal(0, 20, (n, 12)), rng.random(n) < 0.3, rng.normal(0, 1, n)
    term = DistanceTerm(weight=0.6, sigma=0.5)
    terms = reward_terms(v, vt, vmax, torque, fell, 1e-4, 0.5, None, error, term)
    assert tuple(terms) == ("speed", "distance", "torque", "fall")
    distance = 0.6 * np.exp(-(error**2) / (2 * 0.5**2))
    assert np.array_equal(terms["distance"], distance)
    formula = (vmax * np.exp(-((v - vt) ** 2) / (2.0 * vmax**2)) + distance
               - 1e-4 * (torque * torque).sum(-1) - 0.5 * fell)
    assert np.array_equal(total_reward(terms), formula)
    # the same on torch tensors (a device backend's physics)
    got = reward_terms(*(torch.as_tensor(a) for a in (v, vt, vmax, torque, fell)), 1e-4, 0.5,
                       None, torch.as_tensor(error), term)
    torch.testing.assert_close(got["distance"], torch.as_tensor(distance))


def _with_distance_term(tmp_path, block="  distance: {weight: 0.6, sigma: 0.5}\n"):
    text = (TASKS / "train-flat.yaml").read_text().replace("reward:\n", "reward:\n" + block, 1)
    path = tmp_path / "train-flat-hold.yaml"
    path.write_text(text)
    return path


def test_the_env_rewards_being_where_the_profile_is(tmp_path):
    """The term reads the profile's distance so far (x_T) against the distance walked (D):
    its value is weight * exp(-(x_T - D)^2 / (2 sigma^2)) robot for robot, it is added to the
    reward, and training logs it (Run.reward_terms)."""
    env = make_env(_with_distance_term(tmp_path), "pmfsm", num_envs=4, seed=2)
    assert env.task.reward.term_names() == ("speed", "distance", "torque", "fall")
    td = env.reset()
    assert set(td["reward_terms"].keys()) == {"speed", "distance", "torque", "fall"}
    dt, steps = env.task.control_dt, 80  # 2 s: the ramp-up, where the robots fall behind
    errors = []
    for s in range(1, steps + 1):
        td["action"] = torch.zeros(4, 11)  # the prior alone: it walks, and does not fall
        out = env.step(td)["next"]
        assert not out["done"].any()  # no reset within these steps: x_T is the profile's
        x_t = env.scenario.target_velocity(torch.arange(1, s + 1)[:, None] * dt).sum(0) * dt
        error = x_t - out["info", "distance"][:, 0]
        want = 0.6 * torch.exp(-(error.double() ** 2) / (2 * 0.5**2))
        torch.testing.assert_close(out["reward_terms", "distance"][:, 0].double(), want,
                                   rtol=0, atol=1e-5)
        total = sum(out["reward_terms", k] for k in env.task.reward.term_names())
        torch.testing.assert_close(total, out["reward"], rtol=0, atol=1e-6)
        errors.append(error)
        td = out
    assert (torch.stack(errors).abs().amax(0) > 0.05).all()  # it was tested off the peak too
    # training logs it: the Run's terms are the env's (progress.csv's reward/<term> columns)
    from pmfsm.train.config import PPOConfig
    from pmfsm.train.resolved import ResolvedRun
    from pmfsm.train.run import open_run

    def session(task, out):
        return open_run(ResolvedRun.resolve("pmfsm", task, PPOConfig()), out)

    run = session(str(_with_distance_term(tmp_path)), tmp_path / "run")
    assert run.reward_terms == ("speed", "distance", "torque", "fall")
    assert session("train-flat", tmp_path / "flat").reward_terms == ("speed", "torque", "fall")


@pytest.mark.parametrize("block, message", [
    ("  distance: {weight: 0, sigma: 0.5}\n", "greater than 0"),
    ("  distance: {weight: 0.6, sigma: -1}\n", "greater than 0"),
    ("  distance: {weight: 0.6, sigma: .nan}\n", ""),
    ("  distance: {weight: 0.6}\n", "sigma"),
    ("  distance: {weight: 0.6, sigma: 0.5, sigmaa: 1}\n", "unknown key 'sigmaa'"),
    ("  distance: 0.6\n", ""),
])
def test_a_bad_distance_term_is_located(tmp_path, block, message, assert_located):
    assert_located(_with_distance_term(tmp_path, block), "distance", message)
