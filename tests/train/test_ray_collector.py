"""`collector.backend: ray` for real: TorchRL's RayCollector with 2 remote collectors on a
local Ray, the real env. The learner's weights and normaliser statistics reach the remote
collectors after each update; training with it collects, learns and checkpoints. One local
Ray for the module (RayCollector uses a running Ray and leaves it running)."""
import copy
import csv
from functools import partial

import pytest
import torch

from pmfsm.envs import make_env
from pmfsm.train.config import PPOConfig
from pmfsm.train.distributed import build_ray_collector
from pmfsm.train.networks import build_modules

RAY = {"backend": "ray", "ray": {"num_collectors": 2, "num_cpus_per_collector": 0.5}}


# make(num_envs, seed); a partial of pmfsm's own function, which the workers can import
# (they cannot import this test module)
_make = partial(make_env, "train-flat", "pmfsm")


# A local Ray cluster and two remote collectors: over a minute on the 2-core CI machine, so
# `-m slow`; tests/train/test_resume_and_cluster.py keeps the ray config paths in the default run.
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module", autouse=True)
def local_ray():
    import os

    import ray

    os.environ.setdefault("RAY_memory_monitor_refresh_ms", "0")  # as distributed.py does
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def _log_prob(actor, batch):
    with torch.no_grad():
        return actor.get_dist(batch.clone()).log_prob(batch["action"])


def test_remote_collectors_act_with_the_learners_latest_weights():
    cfg = PPOConfig(num_envs=4, steps_per_env=8, collector=RAY)
    probe = _make(1, 0)
    obs_dim = probe.observation_spec["observation"].shape[-1]
    normalizer, actor, _ = build_modules(cfg, obs_dim, probe.action_spec.shape[-1])
    collector = build_ray_collector(cfg, _make, actor, total_frames=10 * 32, seed=0)
    try:
        batches = iter(collector)
        first = next(batches)
        assert first.shape == (2, 2, 8)  # [collectors, robots each, steps]: 32 frames
        assert torch.allclose(_log_prob(actor, first), first["action_log_prob"], atol=1e-4)
        stale = copy.deepcopy(actor)
        with torch.no_grad():  # a learner update: weights and the normaliser's statistics
            [p for n, p in actor.named_parameters() if n.endswith("bias")][-1].add_(0.2)
            normalizer.update(first["observation"].reshape(-1, obs_dim))
        collector.update_policy_weights_()
        second = next(batches)
        # the stored log-probabilities are those of the updated policy, not the stale one
        assert torch.allclose(_log_prob(actor, second), second["action_log_prob"], atol=1e-4)
        assert not torch.allclose(_log_prob(stale, second), second["action_log_prob"], atol=1e-2)
    finally:
        collector.shutdown()


def test_training_with_two_ray_collectors_collects_and_checkpoints(tmp_path):
    from pmfsm.train.ppo import train
    from pmfsm.train.resolved import ResolvedRun

    cfg = PPOConfig(frames=1024, num_envs=8, steps_per_env=32, epochs=2, minibatch_size=64,
                    collector=RAY)
    out = tmp_path / "run"
    summary = train(ResolvedRun.resolve("pmfsm", "train-flat", cfg), out, progress=False)
    assert summary["frames"] == 1024
    with (out / "progress.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [int(row["frames"]) for row in rows] == [256, 512, 768, 1024]  # 2 x 4 robots x 32
    assert all(float(row["loss_critic"]) == float(row["loss_critic"]) for row in rows)  # not NaN
    ckpt = torch.load(out / "latest.pt", weights_only=True)
    assert ckpt["frames"] == 1024 and ckpt["config"]["collector"]["backend"] == "ray"
