"""What a checkpoint or a flag may not choose (issue 22): a checkpoint never picks a network
peer; an unreachable cluster fails in seconds; --resume refuses a --config or a --frames
that would silently change the run; a folder without a checkpoint is not "a run"."""
from __future__ import annotations

import socket
import time
from dataclasses import replace
from pathlib import Path

import pytest
import torch

from pmfsm.errors import UserError
from pmfsm.train.checkpoint import load_checkpoint
from pmfsm.train.config import PPOConfig
from pmfsm.train.distributed import check_reachable
from pmfsm.train.resume import check_resume_conflicts, resume_checkpoint
from pmfsm.train.run import RUN_FILE, open_run, prepare_out

REPO = Path(__file__).resolve().parents[2]
TINY = Path(__file__).parent / "fixtures" / "pmfsm-tiny.pt"


def closed_port() -> int:
    """A port on 127.0.0.1 that nothing listens on (bound, then released)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def crafted_run(tmp_path: Path, **collector) -> Path:
    state = torch.load(TINY, weights_only=True)
    state["config"]["collector"] = {**state["config"]["collector"], **collector}
    out = tmp_path / "run"
    out.mkdir()
    torch.save(state, out / "latest.pt")
    return out


@pytest.mark.parametrize("address", ["127.0.0.1:{port}", "ray://127.0.0.1:{port}",
                                     "evil.example:6379"])
def test_a_stored_cluster_address_is_never_used(tmp_path, monkeypatch, capsys, address):
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    address = address.format(port=closed_port())
    out = crafted_run(tmp_path, backend="ray", ray={"address": address, "num_collectors": 2,
                                                    "num_cpus_per_collector": 1.0})
    run, ckpt = resume_checkpoint(out, "pmfsm", "train-flat")
    session = open_run(run, out, resume=ckpt)
    assert session.cfg.collector.backend == "ray" and session.cfg.collector.ray.address is None
    assert run == ckpt.run  # the address is no part of the run's id
    err = capsys.readouterr().err
    assert address[:40] in err and "ignored" in err and "local Ray" in err


def test_on_resume_the_cluster_is_the_persons_own_choice(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("RAY_ADDRESS", "auto")
    out = crafted_run(tmp_path, backend="ray", ray={"address": "10.9.9.9:6379"})
    run, ckpt = resume_checkpoint(out, "pmfsm", "train-flat")
    assert open_run(run, out, resume=ckpt).cfg.collector.ray.address == "auto"
    assert "joining $RAY_ADDRESS (auto)" in capsys.readouterr().err


@pytest.mark.parametrize("form", ["127.0.0.1:{port}", "ray://127.0.0.1:{port}"])
def test_an_unreachable_cluster_fails_in_seconds(form):
    address = form.format(port=closed_port())
    t0 = time.monotonic()
    with pytest.raises(UserError, match=f"cannot reach the Ray cluster at {address}"):
        check_reachable(address)
    assert time.monotonic() - t0 < 20


@pytest.mark.parametrize("address", ["nonsense", "127.0.0.1:", "127.0.0.1:99999", ":6379"])
def test_an_address_that_is_no_host_port_is_refused(address):
    with pytest.raises(UserError, match="is not host:port"):
        check_reachable(address)



def _state(**config):
    """A checkpoint of 256 frames trained of a 1024-frame budget (the default config)."""
    ckpt = load_checkpoint(TINY)
    run = replace(ckpt.run, config=PPOConfig(**{"frames": 1024, **config}))
    return replace(ckpt, run=run, frames=256)


def test_resume_refuses_a_config_with_other_hyper_parameters(tmp_path):
    state = _state()
    same = PPOConfig(frames=4096, num_envs=8)  # frames / num_envs: their own flags
    check_resume_conflicts(state, tmp_path, None, None, None, None, same)
    for change in ({"learning_rate": 1e-3}, {"actor_hidden": (64,)}, {"gamma": 0.9}):
        with pytest.raises(UserError, match=f"--config gives other.*{next(iter(change))}"):
            check_resume_conflicts(state, tmp_path, None, None, None, None, PPOConfig(**change))


@pytest.mark.parametrize("frames, ok", [(255, False), (256, False), (1023, False), (1024, True),
                                        (5000, True)])
def test_resume_refuses_frames_below_the_stored_budget(tmp_path, frames, ok):
    if ok:
        check_resume_conflicts(_state(), tmp_path, None, None, None, frames)
    else:
        with pytest.raises(UserError, match=f"--frames {frames} is below"):
            check_resume_conflicts(_state(), tmp_path, None, None, None, frames)


def test_cli_resume_with_another_config_is_refused(tmp_path, capsys):
    from pmfsm.cli import main

    out = tmp_path / "run"
    out.mkdir()
    (out / "latest.pt").write_bytes(TINY.read_bytes())
    other = tmp_path / "other.yaml"
    other.write_text("learning_rate: 0.01\n")
    code = main(["train", "--agent", "pmfsm", "--task", "train-flat", "--out", str(out),
                 "--resume", "--config", str(other)])
    assert code == 1 and "--config gives other hyper-parameters" in capsys.readouterr().err


@pytest.mark.parametrize("left", [[RUN_FILE], [RUN_FILE, "progress.csv"], []])
def test_a_folder_without_a_checkpoint_can_be_used_again(tmp_path, left):
    for name in left:
        (tmp_path / name).write_text("{not json")
    assert prepare_out(tmp_path, resume=False) is None
    with pytest.raises(UserError, match="no checkpoint"):
        prepare_out(tmp_path, resume=True)


@pytest.mark.parametrize("ckpt", ["latest.pt", "ckpt-000000128.pt"])
def test_a_folder_with_a_checkpoint_still_holds_a_run(tmp_path, ckpt):
    (tmp_path / ckpt).write_bytes(b"x")
    (tmp_path / RUN_FILE).write_text('{"agent": "pmtg", "task": [1]}')
    with pytest.raises(UserError, match="already holds a run"):
        prepare_out(tmp_path, resume=False)


def _learner_and_state():
    from pmfsm.train.update import build_learner

    state = torch.load(TINY, weights_only=True)
    cfg = PPOConfig.model_validate(state["config"])
    return build_learner(cfg, state["obs_dim"], state["action_dim"], -1.0), state


def _checkpoint(state: dict):
    """The fixture's Checkpoint with the (damaged) parts of `state` in place of its own."""
    parts = ("model", "optimizer", "rng", "frames", "iteration")
    return replace(load_checkpoint(TINY), **{k: state[k] for k in parts})


@pytest.mark.parametrize("part, damage", [
    ("rng", lambda s: s["rng"].update(torch=torch.zeros(7, dtype=torch.uint8))),
    ("rng", lambda s: s["rng"].update(torch=torch.zeros(0, dtype=torch.uint8))),
    ("optimiser", lambda s: s.update(optimizer={"state": {"0": 5}, "param_groups": []})),
    ("optimiser", lambda s: s.update(optimizer={"state": {"x": {}}, "param_groups": []})),
    ("optimiser", lambda s: s.update(optimizer={"state": {}, "param_groups": [{"params": [0]}]})),
    ("optimiser", lambda s: s.update(optimizer={})),
    ("weights", lambda s: s["model"].pop(next(iter(s["model"])))),
])
def test_damaged_state_in_a_checkpoint_is_refused_on_restore(part, damage):
    from pmfsm.train.loop import restore

    learner, state = _learner_and_state()
    state["optimizer"] = learner.optimizer.state_dict()  # a sound one for this version
    damage(state)
    with pytest.raises(UserError, match="damaged|does not match"):
        restore(learner, _checkpoint(state))


def test_a_sound_state_restores():
    from pmfsm.train.loop import restore

    learner, state = _learner_and_state()
    state["optimizer"] = learner.optimizer.state_dict()
    assert restore(learner, _checkpoint(state)).frames == state["frames"]
