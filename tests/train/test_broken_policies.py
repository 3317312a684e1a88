"""A broken policy never scores (issue 22): non-finite actions, observations or rewards end
the episode as a failure, counted in `eval --json`; training that diverges stops with a
message and leaves the last good checkpoint as it was."""
from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from pmfsm.envs.env import A1Env

REPO = Path(__file__).resolve().parents[2]
TINY = Path(__file__).parent / "fixtures" / "pmfsm-tiny.pt"  # pmfsm on train-flat, 128 frames
BAD = [float("nan"), float("inf"), -float("inf")]


def pmfsm(*args, timeout=240):
    return subprocess.run([sys.executable, "-m", "pmfsm", *map(str, args)], cwd=REPO,
                          env={**os.environ, "PYTHONPATH": str(REPO)}, capture_output=True,
                          text=True, timeout=timeout)


def crafted(tmp_path: Path, name: str = "latest.pt", weights=None, **config) -> Path:
    """A copy of the tiny checkpoint, its weights replaced by `weights` (a float) and its
    config updated by `config`."""
    state = torch.load(TINY, weights_only=True)
    if weights is not None:
        state["model"] = {k: torch.full_like(v, weights) if v.is_floating_point() else v
                          for k, v in state["model"].items()}
    state["config"] = {**state["config"], **config}
    path = tmp_path / name
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save(state, path)
    return path


@pytest.mark.parametrize("bad", BAD)
def test_a_non_finite_action_ends_that_episode_as_a_failure(bad):
    from pmfsm import make_env

    env = make_env("vel", "pmfsm", num_envs=3, seed=0)
    td = env.reset()
    td["action"] = torch.zeros(3, 11)
    td["action"][0, 4] = bad  # one component of robot 0
    td["action"][1] = bad  # every component of robot 1
    out = env.step(td)["next"]
    assert out["info", "nonfinite"].view(-1).tolist() == [1.0, 1.0, 0.0]
    assert out["terminated"].view(-1).tolist() == [True, True, False]
    assert out["info", "fell"].view(-1).tolist() == [1.0, 1.0, 0.0]
    assert torch.isfinite(out["observation"]).all() and torch.isfinite(out["reward"]).all()
    assert torch.isfinite(torch.as_tensor(env.sim.qpos)).all()  # nothing reached MuJoCo


@pytest.mark.parametrize("bad", BAD)
def test_a_non_finite_observation_or_reward_fails_only_that_robot(bad):
    seen = {"observation": torch.zeros(3, 5), "reward": torch.zeros(3, 1),
            "fell": torch.zeros(3, dtype=torch.bool)}
    seen["observation"][0, 2] = bad
    seen["reward"][2, 0] = bad
    nonfinite = A1Env._finite_or_failed(seen, torch.zeros(3, dtype=torch.bool))
    assert nonfinite.tolist() == [True, False, True] == seen["fell"].tolist()
    assert torch.isfinite(seen["observation"]).all() and torch.isfinite(seen["reward"]).all()


def test_eval_of_a_broken_policy_counts_every_episode_as_a_failure(tmp_path):
    ckpt = crafted(tmp_path, weights=float("nan"))
    r = pmfsm("eval", ckpt, "--task", "vel", "--episodes", "2", "--json", tmp_path / "e.json")
    assert r.returncode == 0, r.stderr
    result = json.loads((tmp_path / "e.json").read_text())
    s = result["summary"]
    assert s["nonfinite"] == 2 and s["falls"] == 2 and s["success_rate"] == 0
    assert all(e["nonfinite"] and e["fell"] and not e["reached_end"] for e in result["episodes"])
    assert "non-finite" in r.stderr and "falls 2/2" in r.stdout
    # E_v is honest: the horizon after its one step counts as standing still, so the error
    # is about the mean target speed (target_distance / 25 s), never near 0
    for e in result["episodes"]:
        assert e["steps"] == 1 and e["standing_steps"] == 999
        mean_target = e["target_distance"] / 25.0  # m/s over vel's 25 s
        assert mean_target > 0.2
        assert e["velocity_error"] == pytest.approx(mean_target, abs=0.01)
        assert e["velocity_error_stride"] == pytest.approx(mean_target, abs=0.02)
    assert s["value"] > 0.2 and s["velocity_error_after_end"] == "standing"


def _train(out, cfg, *extra):
    from pmfsm.cli import main

    return main(["train", "--agent", "pmfsm", "--task", "train-flat", "--config", str(cfg),
                 "--out", str(out), "--no-progress", *extra])


def _config(tmp_path, **values) -> Path:
    import yaml

    cfg = yaml.safe_load((REPO / "configs" / "smoke.yaml").read_text())
    path = tmp_path / f"cfg-{len(list(tmp_path.glob('cfg-*')))}.yaml"
    path.write_text(yaml.safe_dump({**cfg, **values}))
    return path


def test_diverging_training_stops_and_keeps_the_last_good_checkpoint(tmp_path, capsys):
    out = tmp_path / "run"
    assert _train(out, _config(tmp_path, frames=128)) == 0  # one good batch, latest.pt
    good = out / "latest.pt"
    state = torch.load(good, weights_only=True)
    state["config"].update(learning_rate=1e30, frames=512)  # the next update diverges
    torch.save(state, good)
    before = good.read_bytes()
    capsys.readouterr()
    assert _train(out, _config(tmp_path, frames=512, learning_rate=1e30), "--resume") == 1
    err = capsys.readouterr().err
    assert "training diverged at batch 2" in err and "not finite" in err, err
    assert "learning_rate" in err and str(good) in err
    assert good.read_bytes() == before  # the last good checkpoint, untouched
    assert not list(out.glob("ckpt-*.pt"))


def test_diverging_fresh_training_saves_no_weights_and_the_folder_stays_usable(tmp_path, capsys):
    out, hot = tmp_path / "run", _config(tmp_path, learning_rate=1e30)
    assert _train(out, hot) == 1
    assert "training diverged at batch 1" in capsys.readouterr().err
    assert not list(out.glob("*.pt"))
    assert _train(out, hot) == 1  # not "already holds a run": nothing was trained there
    err = capsys.readouterr().err
    assert "already holds a run" not in err and "training diverged" in err


def test_the_loss_check_reads_every_stored_tensor():
    from types import SimpleNamespace

    from pmfsm.errors import UserError
    from pmfsm.train.config import PPOConfig
    from pmfsm.train.loop import TrainState, check_finite
    from pmfsm.train.update import build_learner

    learner = build_learner(PPOConfig(actor_hidden=(4,), critic_hidden=(4,)), 12, 11, -1.0)
    run = SimpleNamespace(out=Path("/nonexistent"), cfg=PPOConfig())
    check_finite(learner, {"loss_objective": 0.1}, TrainState(), run)  # sound: passes
    for losses in ({"loss_objective": math.nan}, {"loss_critic": math.inf}):
        with pytest.raises(UserError, match="diverged"):
            check_finite(learner, losses, TrainState(), run)
    buffers = [t for t in learner.bundle.state_dict().values() if t.is_floating_point()]
    for tensor in (buffers[0], buffers[-1]):
        saved = tensor.clone()
        tensor.view(-1)[0] = math.nan
        with pytest.raises(UserError, match="a weight is not finite"):
            check_finite(learner, {}, TrainState(), run)
        tensor.copy_(saved)
