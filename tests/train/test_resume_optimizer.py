"""Resuming refuses an optimiser state whose parameter order differs from this version's
(Adam's moments are positional: loading them would crash at the first update)."""
from dataclasses import replace
from pathlib import Path

import pytest
import torch

from pmfsm.errors import UserError
from pmfsm.train.checkpoint import load_checkpoint
from pmfsm.train.config import PPOConfig
from pmfsm.train.loop import restore
from pmfsm.train.update import build_learner

TINY = Path(__file__).parent / "fixtures" / "pmfsm-tiny.pt"


def _ckpt(learner):
    # one update so that Adam has moments to save
    loss = sum(p.sum() for p in learner.bundle.parameters() if p.requires_grad)
    loss.backward()
    learner.optimizer.step()
    return replace(load_checkpoint(TINY), model=learner.bundle.state_dict(),
                   optimizer=learner.optimizer.state_dict(),
                   rng={"torch": torch.get_rng_state()}, frames=100, iteration=1)


def test_a_matching_state_resumes():
    cfg = PPOConfig()
    ckpt = _ckpt(build_learner(cfg, 10, 4, -1.0))
    state = restore(build_learner(cfg, 10, 4, -1.0), ckpt)
    assert (state.frames, state.iteration) == (100, 1)


def test_a_permuted_state_is_refused_with_a_hint():
    cfg = PPOConfig()
    ckpt = _ckpt(build_learner(cfg, 10, 4, -1.0))
    moments = ckpt.optimizer["state"]
    keys = sorted(moments)
    ckpt.optimizer["state"] = {k: moments[keys[(i + 1) % len(keys)]] for i, k in enumerate(keys)}
    with pytest.raises(UserError) as info:
        restore(build_learner(cfg, 10, 4, -1.0), ckpt)
    assert "cannot be resumed" in info.value.message and "pmfsm eval" in info.value.hint
