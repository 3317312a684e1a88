"""Checkpoints written before the log-std became TensorDict's AddStateIndependentNormalScale
(state-dict key `...log_std`) still load and act exactly as they did.

fixtures/pmfsm-tiny.pt: `pmfsm.train.ppo.train("pmfsm", "train-flat", cfg, out, seed=3)` (the
API of the time)
with the smoke config, frames 128, actor/critic hidden (16,), written by the code of the
time; fixtures/pmfsm-tiny.expected.json: its deterministic actions, scales and
log-probabilities on a fixed observation, recorded by that same code.
"""
import json
from pathlib import Path

import torch
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type

from pmfsm.train.checkpoint import load_checkpoint
from pmfsm.train.config import PPOConfig
from pmfsm.evaluate.episodes import load_policy
from pmfsm.train.networks import ModelBundle, build_modules

FIXTURES = Path(__file__).parent / "fixtures"
OLD_KEY = "actor.module.0.module.1.module.log_std"
NEW_KEY = "actor.module.0.module.1.module.scale.state_independent_scale"


def test_old_checkpoint_gives_the_recorded_actions():
    ckpt = load_checkpoint(FIXTURES / "pmfsm-tiny.pt")
    assert OLD_KEY in ckpt.model  # really a checkpoint of the old layout
    expected = json.loads((FIXTURES / "pmfsm-tiny.expected.json").read_text())
    actor = load_policy(ckpt)
    obs = torch.tensor(expected["observation"])
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        td = actor(TensorDict({"observation": obs}, batch_size=[obs.shape[0]]))
    for key in ("action", "scale", "action_log_prob"):
        # float32 to a few ulps: another CPU's SIMD kernels round the matmuls differently
        # (measured 1.8e-7 on a newer x86 host); a misloaded weight is off by far more
        torch.testing.assert_close(td[key], torch.tensor(expected[key]), rtol=1e-6, atol=1e-6)


def test_old_log_std_lands_in_the_scale_parameter():
    ckpt = load_checkpoint(FIXTURES / "pmfsm-tiny.pt")
    bundle = ModelBundle(*build_modules(ckpt.run.config, ckpt.obs_dim, ckpt.action_dim))
    bundle.load_state_dict(ckpt.model)  # strict: no key left over or missing
    assert torch.equal(bundle.state_dict()[NEW_KEY], ckpt.model[OLD_KEY])
    assert OLD_KEY not in bundle.state_dict()


def test_initial_log_std_is_the_requested_one():
    cfg = PPOConfig()
    bundle = ModelBundle(*build_modules(cfg, 12, 11, init_log_std=-2.5))
    assert torch.equal(bundle.state_dict()[NEW_KEY], torch.full((11,), -2.5))
