"""The actor, the critic and the observation normaliser (TorchRL modules).

actor:  observation [N, D] -> normaliser -> MLP (128, 64) -> loc [N, 2k+3]; a state-independent
        log-std parameter [2k+3] (k legs: 11 for the quadrupeds)
        (AddStateIndependentNormalScale) gives the scale; TanhNormal keeps actions in [-1, 1]
        (action 0 = the prior's nominal modulation and no feedback).
critic: observation [N, D] -> normaliser -> MLP (128, 64) -> state_value [N, 1].
The normaliser is shared, so both see the same standardised observation.
"""
from __future__ import annotations

import torch
from tensordict.nn import (AddStateIndependentNormalScale, TensorDictModule,
                           TensorDictSequential)
from tensordict.nn.utils import add_custom_mapping
from torch import nn
from torchrl.modules import MLP, ProbabilisticActor, TanhNormal, ValueOperator

from pmfsm.train.config import PPOConfig

ACTIVATIONS = {"tanh": nn.Tanh, "elu": nn.ELU, "relu": nn.ReLU}


class RunningNormalizer(nn.Module):
    """Standardises observations with a running mean/variance (Chan et al. parallel update).

    The statistics are buffers (saved with the model) and change only when `update` is
    called, which the training loop does after each PPO update, so the log-probabilities
    recomputed during an update match those of collection.
    """

    def __init__(self, dim: int, clip: float = 5.0, enabled: bool = True):
        super().__init__()
        self.clip = clip
        self.enabled = enabled
        self.register_buffer("count", torch.zeros((), dtype=torch.float64))
        self.register_buffer("mean", torch.zeros(dim, dtype=torch.float64))
        self.register_buffer("var", torch.ones(dim, dtype=torch.float64))

    @torch.no_grad()
    def update(self, obs: torch.Tensor) -> None:  # obs [..., D]
        if not self.enabled:
            return
        x = obs.reshape(-1, obs.shape[-1]).to(torch.float64)
        n = x.shape[0]
        batch_mean, batch_var = x.mean(0), x.var(0, unbiased=False)
        total = self.count + n
        delta = batch_mean - self.mean
        self.mean += delta * n / total
        m2 = self.var * self.count + batch_var * n + delta**2 * self.count * n / total
        self.var.copy_(m2 / total)
        self.count.copy_(total)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        if not self.enabled or self.count == 0:
            return obs
        std = self.var.clamp_min(1e-8).sqrt()
        z = (obs - self.mean.to(obs.dtype)) / std.to(obs.dtype)
        return z.clamp(-self.clip, self.clip)


# exp(clamp(log_std, -5, 2)): the std stays in [0.0067, 7.4] action units
add_custom_mapping("pmfsm_clamped_exp", lambda log_std: log_std.clamp(-5.0, 2.0).exp())


class GaussianHead(nn.Module):
    """MLP mean and a learned, state-independent log-std: (loc [.., A], scale [.., A]).

    The log-std is TensorDict's `AddStateIndependentNormalScale` parameter
    (`scale.state_independent_scale`); checkpoints written before it was (key `log_std`)
    load into it unchanged.
    """

    def __init__(self, obs_dim: int, action_dim: int, hidden, activation, init_log_std: float):
        super().__init__()
        self.mlp = MLP(in_features=obs_dim, out_features=action_dim, num_cells=list(hidden),
                       activation_class=activation)
        last = self.mlp[-1]
        nn.init.orthogonal_(last.weight, gain=0.01)  # start near action 0: the nominal prior
        nn.init.zeros_(last.bias)
        self.scale = AddStateIndependentNormalScale(
            action_dim, scale_mapping="pmfsm_clamped_exp", init_value=float(init_log_std))
        self.register_load_state_dict_pre_hook(_rename_old_log_std)

    def forward(self, obs: torch.Tensor):
        return self.scale(self.mlp(obs))


def _rename_old_log_std(module, state_dict, prefix, *args) -> None:
    """Checkpoints written before AddStateIndependentNormalScale name the log-std `log_std`."""
    old = prefix + "log_std"
    if old in state_dict:
        state_dict[prefix + "scale.state_independent_scale"] = state_dict.pop(old)


def build_modules(cfg: PPOConfig, obs_dim: int, action_dim: int, action_spec=None,
                  init_log_std: float | None = None):
    """Return (normalizer, actor, critic); actor and critic share the normaliser module.
    init_log_std: the initial log-std (default cfg.init_log_std); loaded weights replace it."""
    act = ACTIVATIONS[cfg.activation]
    normalizer = RunningNormalizer(obs_dim, enabled=cfg.normalize_observations)
    norm_module = TensorDictModule(normalizer, in_keys=["observation"], out_keys=["observation_norm"])
    head = TensorDictModule(
        GaussianHead(obs_dim, action_dim, cfg.actor_hidden, act,
                     cfg.init_log_std if init_log_std is None else init_log_std),
        in_keys=["observation_norm"], out_keys=["loc", "scale"],
    )
    actor = ProbabilisticActor(
        TensorDictSequential(norm_module, head),
        in_keys=["loc", "scale"],
        out_keys=["action"],
        spec=action_spec,
        distribution_class=TanhNormal,
        distribution_kwargs={"low": -1.0, "high": 1.0},
        return_log_prob=True,
    )
    critic_mlp = MLP(in_features=obs_dim, out_features=1, num_cells=list(cfg.critic_hidden),
                     activation_class=act)
    critic = TensorDictSequential(
        norm_module,
        ValueOperator(critic_mlp, in_keys=["observation_norm"]),
    )
    return normalizer, actor, critic


class ModelBundle(nn.Module):
    """Actor and critic under one module, so one state_dict holds both (and the normaliser)."""

    def __init__(self, normalizer, actor, critic):
        super().__init__()
        self.normalizer, self.actor, self.critic = normalizer, actor, critic
