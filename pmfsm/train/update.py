"""The learner: networks, optimiser, PPO loss and GAE, and one PPO update on a batch.

update = set the learning rate (linear anneal over the budget) -> scale the rewards ->
GAE -> `epochs` passes of shuffled minibatches through ClipPPOLoss (gradient norm
clipped) -> update the observation normaliser (frozen during the passes, so the
log-probabilities recomputed there match those of collection).
"""
from __future__ import annotations

from dataclasses import dataclass

import torch
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE

from pmfsm.train.config import PPOConfig
from pmfsm.train.networks import ModelBundle, RunningNormalizer, build_modules

LOSS_FIELDS = ("loss_objective", "loss_critic", "loss_entropy", "kl_approx", "clip_fraction",
               "explained_variance")  # means over the update's gradient steps


@dataclass
class Learner:
    normalizer: RunningNormalizer
    actor: torch.nn.Module  # ProbabilisticActor: observation -> action, action_log_prob
    critic: torch.nn.Module  # observation -> state_value
    bundle: ModelBundle  # all three under one state_dict
    optimizer: torch.optim.Optimizer
    loss: ClipPPOLoss
    advantage: GAE


def build_learner(cfg: PPOConfig, obs_dim: int, action_dim: int,
                  init_log_std: float, device: torch.device | str = "cpu") -> Learner:
    """Networks, optimiser, loss and GAE, all on `device` (the env's: collection and
    update then exchange the batch without copies)."""
    normalizer, actor, critic = build_modules(cfg, obs_dim, action_dim,
                                              init_log_std=init_log_std)
    bundle = ModelBundle(normalizer, actor, critic).to(device)
    optimizer = torch.optim.Adam(bundle.parameters(), lr=cfg.learning_rate, eps=1e-5)
    loss = ClipPPOLoss(
        actor, critic, clip_epsilon=cfg.clip_epsilon, entropy_bonus=cfg.entropy_coeff > 0,
        entropy_coeff=cfg.entropy_coeff or None, critic_coeff=cfg.critic_coeff,
        loss_critic_type=cfg.loss_critic_type, normalize_advantage=cfg.normalize_advantage,
    )
    advantage = GAE(gamma=cfg.gamma, lmbda=cfg.gae_lambda, value_network=critic)
    return Learner(normalizer, actor, critic, bundle, optimizer, loss, advantage)


def learning_rate(cfg: PPOConfig, frames_before: int) -> float:
    """The rate for the batch collected after `frames_before` frames."""
    if not cfg.anneal_lr:
        return cfg.learning_rate
    return cfg.learning_rate * (1 - frames_before / cfg.frames)


def loss_keys(learner: Learner) -> tuple:
    """The batch keys the loss reads once GAE has run: its networks' inputs, then its
    advantage, value target, value, log-probability and action keys. Only these are kept
    before the minibatches are indexed, since each gradient step copies every leaf it is
    given (the next step's copy, telemetry and the collector's ids are never read:
    `python benchmarks/bench_update.py`, results/bench/update.txt)."""
    k = learner.loss.tensor_keys
    return tuple(dict.fromkeys([*learner.actor.in_keys, *learner.critic.in_keys, k.advantage,
                                k.value_target, k.value, k.sample_log_prob, k.action]))


def compute_advantage(learner: Learner, batch, cfg: PPOConfig) -> None:
    """Scale the batch's rewards by `reward_scale` and add GAE's advantage and value
    target to it, in place ([N, T])."""
    if cfg.reward_scale != 1.0:
        batch["next", "reward"] = batch["next", "reward"] * cfg.reward_scale
    with torch.no_grad():
        learner.advantage(batch)


def gradient_steps(learner: Learner, flat, cfg: PPOConfig) -> dict[str, float]:
    """`epochs` shuffled passes over the flat batch [N*T]; the mean of each loss term."""
    losses = dict.fromkeys(LOSS_FIELDS, 0.0)
    steps = 0
    params = learner.bundle.parameters
    for _ in range(cfg.epochs):
        order = torch.randperm(flat.numel())  # the global torch RNG (seeded, checkpointed)
        for idx in order.split(cfg.minibatch_size):
            out = learner.loss(flat[idx])
            loss = sum(v for k, v in out.items() if k.startswith("loss_"))
            learner.optimizer.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(params(), cfg.max_grad_norm)
            learner.optimizer.step()
            for k in losses:
                if k in out.keys():
                    losses[k] += float(out[k].detach())
            steps += 1
    return {k: v / steps for k, v in losses.items()}


def ppo_update(learner: Learner, batch, cfg: PPOConfig, lr: float) -> dict[str, float]:
    """One PPO update on a collected batch [N, T]; returns the mean losses."""
    for group in learner.optimizer.param_groups:
        group["lr"] = lr
    compute_advantage(learner, batch, cfg)
    flat = batch.reshape(-1).select(*loss_keys(learner))
    losses = gradient_steps(learner, flat, cfg)
    learner.normalizer.update(batch["observation"])
    return losses
