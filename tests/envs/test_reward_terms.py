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
