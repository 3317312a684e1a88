"""A run is one object (issue 37): `ResolvedRun`'s id is a hash of its content, not of any
path, and the run a checkpoint stores comes back as the object that trained it."""
from __future__ import annotations

import json
import shutil
from dataclasses import replace
from pathlib import Path

import pytest
import torch

from pmfsm.train.checkpoint import load_checkpoint
from pmfsm.train.config import PPOConfig, load_config
from pmfsm.train.resolved import ResolvedRun

REPO = Path(__file__).resolve().parents[2]
TINY = Path(__file__).parent / "fixtures" / "pmfsm-tiny.pt"


def _copies(folder: Path, gait_name: str = "trot.fsm") -> dict:
    """The task, gait and a reflex copied into `folder` (the gait under `gait_name`)."""
    folder.mkdir(parents=True)
    task = shutil.copy(REPO / "envs" / "train-flat.yaml", folder / "train-flat.yaml")
    gait = shutil.copy(REPO / "gaits" / "trot.fsm", folder / gait_name)
    reflex = shutil.copy(REPO / "reflexes" / "upstairs.fsm", folder / "upstairs.fsm")
    return {"task": str(task), "gait": str(gait), "reflexes": [str(reflex)]}


def _resolve(files: dict, **kw) -> ResolvedRun:
    return ResolvedRun.resolve("pmfsm-reflex", files["task"], kw.pop("config", PPOConfig()),
                               gait=files["gait"], reflexes=files["reflexes"], **kw)


def test_the_id_is_the_content_not_the_path(tmp_path):
    here = _resolve(_copies(tmp_path / "a"))
    there = _copies(tmp_path / "b" / "deeper", gait_name="my_trot.fsm")
    moved = _resolve(there)
    assert moved.task != here.task  # other paths, other names ...
    assert moved.id == here.id and moved == here  # ... the same run
    assert len(here.id) == 16 and int(here.id, 16) >= 0
    assert not any(str(tmp_path) in json.dumps(c) for c in (here.content(), moved.content()))
    gait = Path(there["gait"])
    gait.write_text(gait.read_text() + "\n# tuned\n")
    assert _resolve(there).id != here.id  # a changed gait text is another run


def test_seed_config_and_budget_are_part_of_the_id_and_the_cluster_is_not(tmp_path):
    files = _copies(tmp_path / "a")
    run = _resolve(files)
    assert _resolve(files, seed=1).id != run.id
    assert _resolve(files, config=PPOConfig(learning_rate=1e-3)).id != run.id
    assert run.with_budget(4096).id != run.id  # the learning rate anneals over the budget
    assert run.with_budget(4096).with_budget(run.config.frames) == run
    ray = {"backend": "ray", "ray": {"address": "10.0.0.1:6379"}}
    far = replace(run, config=PPOConfig(collector=ray))
    assert far == replace(run, config=PPOConfig(collector={"backend": "ray"}))


@pytest.mark.parametrize("agent", ["pmfsm-reflex", "pmtg"])
def test_a_checkpoint_gives_back_the_run_that_wrote_it(tmp_path, agent):
    """The trainer's writer (pmfsm.train.loop.checkpoint) stores the run; load_checkpoint's
    `.run` is that run (texts, config, seed, code), and its stored id is the same."""
    from pmfsm.train.loop import TrainState, checkpoint
    from pmfsm.train.run import open_run
    from pmfsm.train.update import build_learner

    run = ResolvedRun.resolve(agent, "train-stairs", load_config("smoke"), seed=7)
    session = open_run(run, tmp_path)
    learner = build_learner(run.config, session.obs_dim, session.action_dim, -1.0)
    checkpoint(session, learner, TrainState(frames=128, iteration=1))
    ckpt = load_checkpoint(tmp_path / "latest.pt", agent=agent, task="train-stairs")
    assert ckpt.run == run and ckpt.run.content() == run.content()
    assert (ckpt.run.seed, ckpt.run.code, ckpt.run.task) == (7, run.code, "train-stairs")
    assert ckpt.run.config == run.config and ckpt.frames == 128
    assert [r.text for r in ckpt.run.spec.reflexes] == [r.text for r in run.spec.reflexes]
    assert torch.load(tmp_path / "latest.pt", weights_only=True)["run_id"] == run.id


def test_training_stores_the_run_and_resume_continues_it(tmp_path):
    from pmfsm.train.ppo import train
    from pmfsm.train.resume import resume_checkpoint

    out = tmp_path / "run"
    run = ResolvedRun.resolve("pmfsm", "train-flat", load_config("smoke", frames=64, num_envs=4))
    train(run, out, progress=False)
    ckpt = load_checkpoint(out / "latest.pt")
    assert ckpt.run == run and ckpt.frames == 128  # one whole batch of 4 x 32
    assert json.loads((out / "run.json").read_text())["id"] == run.id
    longer, stored = resume_checkpoint(out, "pmfsm", "train-flat", frames=256)
    assert stored.run == run and longer != run and longer.with_budget(64) == run
    train(longer, out, progress=False, resume=stored)
    assert load_checkpoint(out / "latest.pt").run == longer
    with pytest.raises(ValueError, match="is not the run of"):
        train(_resolve(_copies(tmp_path / "other")), out, progress=False, resume=stored)


def test_a_checkpoint_from_before_the_run_was_stored_still_loads():
    """No code, no id stored: the code is unknown and the id is hashed from the content."""
    assert "code" not in torch.load(TINY, weights_only=True)
    run = load_checkpoint(TINY).run
    assert run.code is None and run.seed == 3 and run.agent == "pmfsm"
    assert run.id == load_checkpoint(TINY).run.id
