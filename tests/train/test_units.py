"""Pieces of training and evaluation against hand-computed values (no environment)."""
import math
from pathlib import Path

import pytest
import torch
from tensordict import TensorDict

from pmfsm.errors import UserError
from pmfsm.train.checkpoint import load_checkpoint, save_checkpoint
from pmfsm.train.networks import RunningNormalizer


TROT = (Path(__file__).resolve().parents[2] / "gaits" / "trot.fsm").read_text()


def _payload(**kw):
    base = {"agent": "pmfsm", "task": "train-flat", "config": {},
            "specs": {"gait": {"path": "", "name": "trot.fsm", "text": TROT}}, "frames": 10,
            "iteration": 1, "seed": 0, "obs_dim": 12, "action_dim": 11,
            "model": {"w": torch.ones(2)}, "optimizer": {}, "normalizer": {},
            "rng": {"torch": torch.get_rng_state()}}
    base.update(kw)
    return base


def test_checkpoint_round_trip_and_no_temp_left(tmp_path):
    p = save_checkpoint(tmp_path / "a.pt", _payload())
    assert [f.name for f in tmp_path.iterdir()] == ["a.pt"]
    d = load_checkpoint(p, agent="pmfsm", task="train-flat")
    assert d.frames == 10 and torch.equal(d.model["w"], torch.ones(2))
    assert d.run.agent == "pmfsm" and d.run.spec.gait.text == TROT and d.run.code is None


def test_corrupt_truncated_and_foreign_checkpoints_are_refused(tmp_path):
    p = save_checkpoint(tmp_path / "a.pt", _payload())
    (tmp_path / "cut.pt").write_bytes(p.read_bytes()[:200])
    with pytest.raises(UserError, match="not a readable checkpoint"):
        load_checkpoint(tmp_path / "cut.pt")
    torch.save({"weights": torch.zeros(1)}, tmp_path / "other.pt")
    with pytest.raises(UserError, match="not a pmfsm checkpoint"):
        load_checkpoint(tmp_path / "other.pt")
    with pytest.raises(UserError, match="no checkpoint at"):
        load_checkpoint(tmp_path / "missing.pt")


def test_mismatched_agent_or_task_is_refused(tmp_path):
    p = save_checkpoint(tmp_path / "a.pt", _payload())
    with pytest.raises(UserError, match="trained for agent 'pmfsm', not 'pmtg'"):
        load_checkpoint(p, agent="pmtg")
    with pytest.raises(UserError, match="trained on task 'train-flat', not 'train-stairs'"):
        load_checkpoint(p, task="train-stairs")


def test_normalizer_matches_batch_statistics_over_two_updates():
    norm = RunningNormalizer(2)
    a = torch.tensor([[1.0, 10.0], [3.0, 10.0]])
    b = torch.tensor([[5.0, 40.0], [7.0, 40.0]])
    norm.update(a)
    norm.update(b)
    # all four rows: column 0 = 1,3,5,7 -> mean 4, var 5; column 1 = 10,10,40,40 -> 25, 225
    assert torch.allclose(norm.mean, torch.tensor([4.0, 25.0], dtype=torch.float64))
    assert torch.allclose(norm.var, torch.tensor([5.0, 225.0], dtype=torch.float64))
    z = norm(torch.tensor([[4.0 + math.sqrt(5.0), 10.0]]))
    assert torch.allclose(z, torch.tensor([[1.0, -1.0]]), atol=1e-6)


def test_specs_are_restored_from_the_checkpoint_text(tmp_path):
    """The run's texts, not the files on disk (edited since): always from the checkpoint."""
    from pmfsm.envs.run_spec import RunSpec

    gait = tmp_path / "trot.fsm"
    gait.write_text("gait v2")  # edited since training
    specs = {"gait": {"path": str(gait), "name": "trot.fsm", "text": "gait v1"},
             "reflexes": [{"path": str(gait), "name": "up.fsm", "text": "reflex v1"}],
             "gait_arg": None, "reflexes_arg": None}
    run = RunSpec.restore(specs, "pmfsm-reflex")
    assert run.gait.text == "gait v1" and [r.text for r in run.reflexes] == ["reflex v1"]
    assert gait.read_text() == "gait v2" and sorted(tmp_path.iterdir()) == [gait]