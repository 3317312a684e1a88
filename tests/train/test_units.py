"""Pieces of training and evaluation against hand-computed values (no environment)."""
import math
from pathlib import Path

import pytest
import torch
from tensordict import TensorDict

from pmfsm.errors import UserError
from pmfsm.train.checkpoint import load_checkpoint, save_checkpoint
from pmfsm.train.evaluate import EpisodeScore, foot_xz
from pmfsm.train.networks import RunningNormalizer


def _payload(**kw):
    base = {"agent": "pmfsm", "task": "train-flat", "config": {}, "specs": {}, "frames": 10,
            "iteration": 1, "seed": 0, "obs_dim": 12, "action_dim": 11,
            "model": {"w": torch.ones(2)}, "optimizer": {}, "normalizer": {},
            "rng": {"torch": torch.get_rng_state()}}
    base.update(kw)
    return base


def test_checkpoint_round_trip_and_no_temp_left(tmp_path):
    p = save_checkpoint(tmp_path / "a.pt", _payload())
    assert [f.name for f in tmp_path.iterdir()] == ["a.pt"]
    d = load_checkpoint(p, agent="pmfsm", task="train-flat")
    assert d["frames"] == 10 and torch.equal(d["model"]["w"], torch.ones(2))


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


def test_foot_under_hip_in_home_pose():
    x, z = foot_xz(0.9, -1.8, 0.2, 0.2)  # docs/architecture.md: H_nom = 2 * 0.2 * cos 0.9
    assert abs(x) < 1e-12 and z == pytest.approx(-2 * 0.2 * math.cos(0.9))
    x, z = foot_xz(0.0, 0.0, 0.2, 0.2)  # straight leg: foot 0.4 m below the hip
    assert x == pytest.approx(0.0) and z == pytest.approx(-0.4)


def test_episode_score_stops_counting_at_the_first_done():
    score = EpisodeScore(2)

    def step(v, vt, dist, fell, done):
        info = TensorDict({k: torch.tensor(x, dtype=torch.float32).view(2, 1) for k, x in
                           {"forward_velocity": v, "target_velocity": vt, "distance": dist,
                            "fell": fell}.items()}, batch_size=[2])
        score.update(info, torch.tensor(done).view(2, 1))

    step([0.5, 0.2], [0.6, 0.6], [0.1, 0.05], [0, 0], [False, False])
    step([0.7, 0.0], [0.6, 0.6], [0.2, 0.06], [0, 1], [False, True])  # robot 1 falls
    step([0.6, 9.0], [0.6, 0.6], [0.3, 5.00], [0, 0], [True, False])  # robot 0 ends
    assert score.e_v() == pytest.approx([(0.1 + 0.1 + 0.0) / 3, (0.4 + 0.6) / 2])
    assert score.distance.tolist() == pytest.approx([0.3, 0.06])
    assert score.fell.tolist() == [0.0, 1.0]
    assert not score.alive.any()


def test_specs_are_restored_from_the_checkpoint_text(tmp_path):
    """The run's texts, not the files on disk (edited since): always from the checkpoint."""
    from pmfsm.train.specs import materialize

    gait = tmp_path / "trot.fsm"
    gait.write_text("gait v2")  # edited since training
    specs = {"gait": {"path": str(gait), "name": "trot.fsm", "text": "gait v1"},
             "reflexes": [{"path": str(gait), "name": "up.fsm", "text": "reflex v1"}],
             "gait_arg": None, "reflexes_arg": None}
    g, refl = materialize(specs, tmp_path / "out")
    assert Path(g).read_text() == "gait v1" and Path(g).parent == tmp_path / "out"
    assert [Path(p).read_text() for p in refl] == ["reflex v1"]
    assert gait.read_text() == "gait v2"
