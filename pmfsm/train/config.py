"""Typed PPO hyper-parameters, read from `configs/*.yaml` (unknown keys are refused).

No torch here: `pmfsm train --help` and config validation stay light. A bad file gives a
`UserError` that names file:line:col of the offending key with a caret under it.
"""
from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field, model_validator

from pmfsm import assets
from pmfsm.dsl.limits import (MAX_BATCH_FRAMES, MAX_LAYER_WIDTH, MAX_LAYERS, MAX_ROBOTS,
                              MAX_THREADS, SEED_MAX)
from pmfsm.envs import agents
from pmfsm.typed_yaml import Strict, load_model

AGENTS = tuple(agents.AGENTS)  # the agents' names, in the paper's order
Width = Annotated[int, Field(ge=1, le=MAX_LAYER_WIDTH)]  # units of one hidden layer
# SEED_MAX (the largest training seed) is pmfsm.dsl.limits', imported above for the seed checks


class RayConfig(Strict):
    """Where a Ray cluster is and how many remote collectors to start on it."""

    address: str | None = None  # None: start a local Ray instance; "auto": join a running one
    num_collectors: int = Field(2, ge=1, le=MAX_THREADS)
    num_cpus_per_collector: float = Field(1.0, gt=0)


class CollectorConfig(Strict):
    """How frames are collected.

    backend "local": one process collects (`torchrl.collectors.Collector`) when
    `processes` is 1, else a `MultiSyncCollector` with `processes` workers on this machine,
    each simulating num_envs / processes robots. backend "ray": a
    `torchrl.collectors.distributed.RayCollector` (see docs/training.md).
    """

    backend: Literal["local", "ray"] = "local"
    processes: int = Field(1, ge=1, le=MAX_THREADS)
    ray: RayConfig = RayConfig()


class PPOConfig(Strict):
    frames: int = Field(2_000_000, ge=1)  # paper: 2000 rollouts x 25 s x 40 Hz
    num_envs: int = Field(64, ge=1, le=MAX_ROBOTS)  # robots simulated in one batched MuJoCo env
    steps_per_env: int = Field(128, ge=1, le=MAX_BATCH_FRAMES)  # control steps per robot per batch
    epochs: int = Field(5, ge=1, le=10_000)  # PPO passes over each batch
    minibatch_size: int = Field(2048, ge=1, le=MAX_BATCH_FRAMES)  # frames per gradient step
    learning_rate: float = Field(3e-4, gt=0)
    anneal_lr: bool = True  # linear decay to 0 over the budget (as CleanRL)
    gamma: float = Field(0.99, gt=0, le=1)
    gae_lambda: float = Field(0.95, ge=0, le=1)
    clip_epsilon: float = Field(0.2, gt=0)
    entropy_coeff: float = Field(0.0, ge=0)
    critic_coeff: float = Field(0.5, ge=0)
    loss_critic_type: Literal["l2", "smooth_l1"] = "l2"
    max_grad_norm: float = Field(0.5, gt=0)
    normalize_advantage: bool = True
    actor_hidden: tuple[Width, ...] = Field((128, 64), max_length=MAX_LAYERS)  # paper: 128-64
    critic_hidden: tuple[Width, ...] = Field((128, 64), max_length=MAX_LAYERS)  # for both
    activation: Literal["tanh", "elu", "relu"] = "tanh"
    init_log_std: float = -1.0  # initial exploration std exp(-1) = 0.37 in action units
    # the FSM priors' initial log-std (None: init_log_std). An FSM prior falls under far
    # less action noise than the TG (docs/training.md, "Initial exploration")
    init_log_std_fsm: float | None = None
    normalize_observations: bool = True  # running mean/std, frozen during each update
    reward_scale: float = Field(1.0, gt=0)  # rewards are multiplied by this for PPO only
    checkpoint_every: int = Field(200_000, ge=1)  # frames between periodic checkpoints
    # torch intra-op threads for the learner. 1: the MLPs are tiny and MuJoCo's stepping
    # threads use the cores; 2 torch threads on this 2-core box were 10-50x slower.
    torch_threads: int = Field(1, ge=1, le=MAX_THREADS)
    collector: CollectorConfig = CollectorConfig()

    @model_validator(mode="after")
    def _consistent(self) -> "PPOConfig":
        batch = self.frames_per_batch
        if batch > MAX_BATCH_FRAMES:
            raise ValueError(f"num_envs x steps_per_env = {batch} frames per batch; at most "
                             f"{MAX_BATCH_FRAMES}")
        if "minibatch_size" in self.model_fields_set and self.minibatch_size > batch:
            # the default is left alone: a smaller --envs makes the batch one minibatch
            raise ValueError(f"minibatch_size ({self.minibatch_size}) is larger than a batch "
                             f"(num_envs x steps_per_env = {batch} frames): every gradient "
                             "step would use the whole batch")
        if self.num_envs % self.collector.processes:
            raise ValueError(
                f"num_envs ({self.num_envs}) must be a multiple of collector.processes "
                f"({self.collector.processes})"
            )
        return self

    def initial_log_std(self, prior: str) -> float:
        """The initial log-std of an agent whose prior is "tg" or "fsm"."""
        if prior == "fsm" and self.init_log_std_fsm is not None:
            return self.init_log_std_fsm
        return self.init_log_std

    @property
    def frames_per_batch(self) -> int:
        return self.num_envs * self.steps_per_env


def load_config(path: str | Path | None = None, **overrides) -> PPOConfig:
    """Read a config YAML (a path or a stock name: `ppo`, the default, or `smoke`), apply
    non-None overrides, validate; every problem is reported with file:line:col and a caret."""
    return load_model(
        PPOConfig, assets.resolve(assets.DEFAULT_CONFIG if path is None else path, "config"),
        "config",
        hint=f"the keys and their types are those of PPOConfig in {Path(__file__).name}",
        set_fields={k: v for k, v in overrides.items() if v is not None},
    )
