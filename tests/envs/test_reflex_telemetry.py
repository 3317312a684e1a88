"""Reflex telemetry under "info", and the stock reflexes' false firings on flat ground."""
import pytest
import torch
from torchrl.envs.utils import step_mdp

import pmfsm
from pmfsm.evaluate.episodes import SCENARIO_SEED_BASE, run_episodes


def test_info_has_the_active_reflex_and_counters_per_reflex_id():
    env = pmfsm.make_env("str", "pmfsm-reflex", num_envs=2, seed=1)
    td = env.reset()
    assert set(td["info", "reflex_firings"].keys()) == {"UR", "DR"}
    codes, fired = set(), torch.zeros(2)
    for _ in range(200):
        td["action"] = torch.zeros(2, 11)
        td = env.step(td)
        info = td["next", "info"]
        codes |= set(info["reflex"].view(-1).tolist())
        fired = info["reflex_firings", "UR"].view(-1) + info["reflex_firings", "DR"].view(-1)
        td = step_mdp(td)
    assert codes <= {0.0, 1.0, 2.0}
    # counters agree with the executor's and are whole numbers
    assert torch.equal(fired, env.prior.reflex_firings.sum(1))
    assert torch.equal(fired, fired.round())
    steps = info["reflex_steps", "UR"] + info["reflex_steps", "DR"]
    assert bool((steps <= 200).all())


def test_agents_without_reflexes_report_reflex_zero_and_no_counters():
    env = pmfsm.make_env("vel", "pmtg", num_envs=2, seed=1)
    td = env.reset()
    assert td["info", "reflex"].abs().sum() == 0
    assert "reflex_firings" not in td["info"].keys()


@pytest.mark.slow  # 32 full episodes: a measurement (results/log/reflexes.md) more than a unit check
def test_stock_reflexes_rarely_fire_on_flat_ground_with_the_training_perturbations():
    """train-flat: pushes, dropped steps, CoM offset; every firing on flat ground is false.
    32 untrained 25 s episodes on the evaluation scenario seed (deterministic)."""
    env = pmfsm.make_env("train-flat", "pmfsm-reflex", num_envs=32, seed=SCENARIO_SEED_BASE)
    score = run_episodes(env)
    per_episode = score.firings.sum() / 32
    assert per_episode < 0.2, f"{float(per_episode):.2f} false firings per episode"
