"""The PPO update keeps only the keys its loss reads (for speed) without changing a
single number: the same seed gives the same losses and weights as the whole batch."""
import torch
from torchrl.collectors import Collector

from pmfsm.envs import make_env
from pmfsm.train.config import load_config
from pmfsm.train.update import (build_learner, compute_advantage, gradient_steps, loss_keys,
                                ppo_update)


def _batch_and_learners(cfg):
    env = make_env("train-flat", "pmfsm-reflex", num_envs=4, seed=0)
    obs_dim = env.observation_spec["observation"].shape[-1]
    learners = [build_learner(cfg, obs_dim, 11, -1.0) for _ in range(2)]
    learners[1].bundle.load_state_dict(learners[0].bundle.state_dict())
    collector = Collector(env, learners[0].actor, frames_per_batch=4 * 24, total_frames=4 * 24)
    batch = next(iter(collector))
    collector.shutdown()
    return batch, learners


def test_update_without_unread_keys_matches_the_whole_batch():
    cfg = load_config("ppo", minibatch_size=32, epochs=2)
    batch, (lean, whole) = _batch_and_learners(cfg)
    assert all(batch.get(k, None) is not None for k in ("next", "info", "reward_terms"))
    torch.manual_seed(1)
    lean_losses = ppo_update(lean, batch.clone(), cfg, lr=1e-3)
    torch.manual_seed(1)  # the same minibatch order
    full = batch.clone()
    for group in whole.optimizer.param_groups:
        group["lr"] = 1e-3
    compute_advantage(whole, full, cfg)
    whole_losses = gradient_steps(whole, full.reshape(-1), cfg)
    whole.normalizer.update(full["observation"])
    assert lean_losses == whole_losses and lean_losses["loss_critic"] > 0
    for (name, a), (_, b) in zip(lean.bundle.state_dict().items(),
                                 whole.bundle.state_dict().items()):
        assert torch.equal(a, b), name
    # what the loss reads is kept, what it never reads is left out
    kept = set(loss_keys(lean))
    assert {"observation", "action", "action_log_prob", "advantage", "value_target"} <= kept
    assert not {"next", "info", "reward_terms", "collector"} & kept
