"""Collection on a cluster through TorchRL's Ray collectors (docs/training.md).

`collector.backend: ray` in the config replaces the local collector by a
`torchrl.collectors.distributed.RayCollector`: `ray.num_collectors` remote `Collector`s, each
simulating `num_envs / ray.num_collectors` robots in its own batched env, send their
batches to the learner (this process), which runs PPO and pushes weights back after each
batch. `ray` itself is optional (`pip install "ray[default]"`); without it this backend is
refused with a clear message.
"""
from __future__ import annotations

from functools import partial

from pmfsm.errors import UserError
from pmfsm.train.config import PPOConfig


def ray_collector_kwargs(cfg: PPOConfig, make, policy, total_frames: int, seed: int) -> dict:
    """The RayCollector arguments for this config (pure data + callables; no ray needed)."""
    from torchrl.collectors import Collector

    rc = cfg.collector.ray
    if cfg.num_envs % rc.num_collectors:
        raise UserError(f"num_envs ({cfg.num_envs}) must be a multiple of "
                        f"collector.ray.num_collectors ({rc.num_collectors})")
    per = cfg.num_envs // rc.num_collectors
    init = {"address": rc.address} if rc.address else {}
    return {
        # plain callables: each remote worker builds its own env (EnvCreator would build
        # one here first to read its specs)
        "create_env_fn": [partial(make, per, seed + 1000 * i)
                          for i in range(rc.num_collectors)],
        "policy": policy,
        "frames_per_batch": cfg.frames_per_batch,
        "total_frames": total_frames,
        "collector_class": Collector,
        "collector_kwargs": {"auto_register_policy_transforms": False},
        "remote_configs": {"num_cpus": rc.num_cpus_per_collector, "num_gpus": 0},
        "ray_init_config": init,
        "sync": True,  # one batch gathers every collector's share (on-policy PPO)
        "num_collectors": rc.num_collectors,
    }


def build_ray_collector(cfg: PPOConfig, make, policy, total_frames: int, seed: int):
    try:
        import ray  # noqa: F401
    except ModuleNotFoundError:
        raise UserError("collector.backend is 'ray' but ray is not installed",
                        hint='pip install "ray[default]", or set collector.backend: local') from None
    from torchrl.collectors.distributed import RayCollector

    return RayCollector(**ray_collector_kwargs(cfg, make, policy, total_frames, seed))
