"""The Ray path: the config builds RayCollector arguments; the collector itself needs ray."""
import importlib.util

import pytest

from pmfsm.errors import UserError
from pmfsm.train.config import PPOConfig
from pmfsm.train.distributed import build_ray_collector, ray_collector_kwargs

HAVE_RAY = importlib.util.find_spec("ray") is not None


def _make(num_envs, seed):  # never called here: RayCollector calls it on the workers
    raise AssertionError("no env is built by these tests")


def test_ray_config_splits_envs_over_collectors():
    cfg = PPOConfig(num_envs=64, steps_per_env=32, collector={
        "backend": "ray", "ray": {"address": "auto", "num_collectors": 4,
                                  "num_cpus_per_collector": 2}})
    kw = ray_collector_kwargs(cfg, _make, policy=None, total_frames=10_000, seed=7)
    assert len(kw["create_env_fn"]) == 4 and kw["num_collectors"] == 4
    assert kw["frames_per_batch"] == 64 * 32 and kw["total_frames"] == 10_000
    assert kw["sync"] is True
    assert kw["ray_init_config"] == {"address": "auto", "log_to_driver": False}
    assert kw["remote_configs"] == {"num_cpus": 2, "num_gpus": 0}


def test_envs_not_divisible_by_collectors_is_refused():
    cfg = PPOConfig(num_envs=10, collector={"backend": "ray", "ray": {"num_collectors": 4}})
    with pytest.raises(UserError, match="multiple of collector.ray.num_collectors"):
        ray_collector_kwargs(cfg, _make, None, 100, 0)


@pytest.mark.skipif(HAVE_RAY, reason="ray is installed: the refusal path cannot be seen")
def test_without_ray_the_backend_is_refused_clearly():
    cfg = PPOConfig(collector={"backend": "ray"})
    with pytest.raises(UserError, match="ray is not installed"):
        build_ray_collector(cfg, _make, None, 100, 0)


@pytest.mark.skipif(not HAVE_RAY, reason="ray is not installed (pip install 'ray[default]')")
def test_ray_collector_class_accepts_our_arguments():
    import inspect

    from torchrl.collectors.distributed import RayCollector

    cfg = PPOConfig(collector={"backend": "ray"})
    params = inspect.signature(RayCollector.__init__).parameters
    assert set(ray_collector_kwargs(cfg, _make, None, 100, 0)) <= set(params)
