"""The reward's named terms: they sum to the reward the env reports, each has its sign,
and the fall term is exactly the penalty where a robot fell."""
import numpy as np
import torch

from pmfsm import make_env
from pmfsm.envs.rewards import REWARD_TERMS, reward_terms, total_reward


def test_terms_sum_to_the_paper_formula_bit_for_bit():
    rng = np.random.default_rng(0)
    n = 257
    v, vt, vmax = rng.normal(0.5, 0.3, n), rng.uniform(0, 0.6, n), rng.uniform(0.4, 0.8, n)
    torque, fell = rng.normal(0, 20, (n, 12)), rng.random(n) < 0.3
    c_tau, penalty = 1e-4, 0.5
    terms = reward_terms(v, vt, vmax, torque, fell, c_tau, penalty)
    assert tuple(terms) == REWARD_TERMS
    formula = (vmax * np.exp(-((v - vt) ** 2) / (2.0 * vmax**2))
               - c_tau * (torque * torque).sum(-1) - penalty * fell)
    assert np.array_equal(total_reward(terms), formula)


def test_env_reports_terms_that_sum_to_its_reward():
    env = make_env("train-flat", "pmfsm", num_envs=4, seed=2)
    td = env.reset()
    assert set(td["reward_terms"].keys()) == set(REWARD_TERMS)
    gen = torch.Generator().manual_seed(0)
    penalty = env.task.reward.fall_penalty
    for _ in range(20):
        td["action"] = torch.rand(4, 11, generator=gen) * 2 - 1
        out = env.step(td)["next"]
        terms = out["reward_terms"]
        total = sum(terms[name] for name in REWARD_TERMS)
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
