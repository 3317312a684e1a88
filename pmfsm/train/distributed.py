"""Collection on a cluster through TorchRL's Ray collectors (docs/training.md).

`collector.backend: ray` in the config replaces the local collector by a
`torchrl.collectors.distributed.RayCollector`: `ray.num_collectors` remote `Collector`s, each
simulating `num_envs / ray.num_collectors` robots in its own batched env, send their
batches to the learner (this process), which runs PPO and pushes the policy's weights and
buffers (the observation normaliser's statistics too) back after each batch. `ray` comes
with the `cluster` extra (`pip install -e '.[cluster]'`); without it this backend is
refused with a clear message.

`collector.ray.address` unset starts a private local Ray (`address="local"`, never one that
happens to run on the machine) with at least the CPUs the collectors ask for; `auto` or
`host:port` joins a running cluster.
"""
from __future__ import annotations

import math
import os
import socket
from functools import partial

from pmfsm.errors import UserError
from pmfsm.train.config import PPOConfig


CONNECT_TIMEOUT_S = 5.0  # a cluster that does not answer in this time is unreachable


def require_ray(what: str) -> None:
    """ray importable (the `cluster` extra), else a UserError before anything is written."""
    import importlib.util

    if importlib.util.find_spec("ray") is None:
        raise UserError(f"{what} needs ray, which is not installed",
                        hint="pip install -e '.[cluster]' (the `cluster` extra)")


def check_reachable(address: str | None) -> None:
    """A Ray address someone answers at, tried with a plain TCP connection first: Ray's
    own client waits minutes on a dead host, printing only its warnings (issue 22).
    None, "auto" and "local" name no host and are left to Ray."""
    if not address or address in ("auto", "local"):
        return
    hostport = address.removeprefix("ray://").rstrip("/")
    host, _, port = hostport.rpartition(":")
    host = host.strip("[]")  # [::1]:6379
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise UserError(f"the Ray address {address!r} is not host:port",
                        hint="e.g. 10.0.0.5:6379 or ray://10.0.0.5:10001, or auto")
    try:
        socket.create_connection((host, int(port)), timeout=CONNECT_TIMEOUT_S).close()
    except OSError as exc:
        reason = "no answer" if isinstance(exc, TimeoutError) else (exc.strerror or str(exc))
        raise UserError(f"cannot reach the Ray cluster at {address}: {reason} (tried for "
                        f"{CONNECT_TIMEOUT_S:g} s)",
                        hint="start it with `ray start --head`, or check the address") from None


def ray_collector_kwargs(cfg: PPOConfig, make, policy, total_frames: int, seed: int) -> dict:
    """The RayCollector arguments for this config (pure data + callables; no ray needed)."""
    from torchrl.collectors import Collector

    rc = cfg.collector.ray
    if cfg.num_envs % rc.num_collectors:
        raise UserError(f"num_envs ({cfg.num_envs}) must be a multiple of "
                        f"collector.ray.num_collectors ({rc.num_collectors})")
    per = cfg.num_envs // rc.num_collectors
    init = {"address": rc.address, "log_to_driver": False} if rc.address else {
        "address": "local", "include_dashboard": False, "log_to_driver": False,
        # this machine's cores, or more: the collectors must all be placed, else none starts
        "num_cpus": max(os.cpu_count() or 1, math.ceil(rc.num_collectors * rc.num_cpus_per_collector)),
    }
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
                        hint="pip install -e '.[cluster]', or set collector.backend: local") from None
    check_reachable(cfg.collector.ray.address)
    from torchrl.collectors.distributed import RayCollector

    kwargs = ray_collector_kwargs(cfg, make, policy, total_frames, seed)
    if not cfg.collector.ray.address:
        # Ray's memory monitor would kill the collectors when the *machine* runs short of
        # memory, whoever uses it (read by the raylet this process starts)
        os.environ.setdefault("RAY_memory_monitor_refresh_ms", "0")
    collector = RayCollector(**kwargs)
    # set up the weight sync now: the first batch is collected with the learner's weights
    # (RayCollector warns otherwise), and the first update is not charged for the set-up
    collector.update_policy_weights_()
    return collector
