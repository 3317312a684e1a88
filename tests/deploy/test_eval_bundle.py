"""`pmfsm eval --bundle`: the bundle's own controller drives the simulated robots and is
scored like the checkpoint; and the robot rate: a bundle trained at 40 Hz, run at 20 Hz
(`control_hz=20`, the FSM's ideal step counts re-derived), still walks."""
from __future__ import annotations

import json

import pytest

from pmfsm.cli import main

FLAT_20HZ = """\
name: flat-20hz
description: the real robot's control rate on flat ground, no pushes
robot: a1
control_hz: 20
physics_dt: 0.005
episode_seconds: {seconds}
terrain: {{kind: flat, friction: 0.8}}
velocity:
  v_max: {{min: 0.6, max: 0.6}}
  ramp_up: {{min: 1.0, max: 2.0}}
  hold: {{min: 20.0, max: 20.0}}
  ramp_down: {{min: 1.0, max: 2.0}}
reward: {{c_tau: 0.0001, fall_penalty: 0.5}}
metric: {{kind: distance, stride_seconds: 0.5}}
"""


def _short_vel(tmp_path, seconds: int):
    """The stock VEL task with shorter episodes (the robot model by its stock name)."""
    from pmfsm import assets

    text = (assets.folder("task") / "vel.yaml").read_text()
    text = text.replace("robot: robots/a1.xml", "robot: a1")
    text = text.replace("episode_seconds: 25", f"episode_seconds: {seconds}")
    path = tmp_path / "vel-short.yaml"
    path.write_text(text)
    return path


def test_eval_bundle_reproduces_the_checkpoint_figures(bundles, checkpoints, tmp_path, capsys):
    """VEL (8 s episodes), 2 episodes, same scenarios: on flat ground the two runs stay
    within float noise of each other (on stairs a 1e-6 rad difference can decide a fall:
    docs/deploy.md)."""
    agent = "pmfsm-reflex"
    a, b = tmp_path / "ckpt.json", tmp_path / "bundle.json"
    task = str(_short_vel(tmp_path, 8))
    assert main(["eval", str(checkpoints[agent]), "--task", task, "--episodes", "2",
                 "--json", str(a)]) == 0
    assert main(["eval", "--bundle", str(bundles[agent]), "--task", task, "--episodes", "2",
                 "--json", str(b)]) == 0
    out = capsys.readouterr().out
    assert "at 40 Hz" in out and "E_v" in out
    ckpt, bundle = json.loads(a.read_text()), json.loads(b.read_text())
    assert bundle["scenario_seed"] == ckpt["scenario_seed"]
    assert bundle["summary"]["falls"] == ckpt["summary"]["falls"] == 0
    for mine, theirs in zip(bundle["episodes"], ckpt["episodes"]):
        assert mine["target_distance"] == theirs["target_distance"]  # the same scenario
        assert mine["distance"] == pytest.approx(theirs["distance"], abs=0.05)
        assert mine["velocity_error"] == pytest.approx(theirs["velocity_error"], abs=0.005)
    assert bundle["summary"]["value"] == pytest.approx(ckpt["summary"]["value"], abs=0.005)


@pytest.mark.parametrize("agent", ["pmfsm-reflex", "pmtg"])
def test_a_40hz_bundle_walks_at_20hz(bundles, tmp_path, agent):
    from pmfsm.evaluate.bundle_eval import evaluate_bundle

    task = tmp_path / "flat-20hz.yaml"
    task.write_text(FLAT_20HZ.format(seconds=8))
    r = evaluate_bundle(bundles[agent], task, episodes=2)
    assert r["control_hz"] == 20 and r["trained_control_hz"] == 40
    assert r["summary"]["falls"] == 0
    for episode in r["episodes"]:
        assert episode["distance"] > 2.0, episode  # m in 8 s at a target of <= 0.6 m/s


def test_control_hz_rederives_the_fsm_step_counts(bundles):
    from pmfsm.deploy import Controller
    from pmfsm.deploy.fsm import ideal_cycle_steps

    c40 = Controller.from_bundle(bundles["pmfsm-reflex"])
    c20 = Controller.from_bundle(bundles["pmfsm-reflex"], control_hz=20)
    assert (c40.control_hz, c40.dt, c20.dt) == (40.0, 0.025, 0.05)
    assert ideal_cycle_steps(2.0, c40.prior.dt) == 20 and ideal_cycle_steps(2.0, c20.prior.dt) == 10
    # the reflexes' airborne guard (0.05 s) is 2 steps at 40 Hz, 1 at 20 Hz
    assert c40.prior.reflexes.cond_threshold[1, 0] == 2
    assert c20.prior.reflexes.cond_threshold[1, 0] == 1
    tg = Controller.from_bundle(bundles["pmtg"], control_hz=20)
    assert tg.prior.dt == 0.05


def test_eval_bundle_refusals(bundles, tmp_path, capsys):
    assert main(["eval", "--bundle", str(tmp_path / "nothing"), "--task", "vel"]) == 1
    assert "no such bundle folder" in capsys.readouterr().err
    assert main(["eval", "--task", "vel"]) == 2
    assert "pass a checkpoint to score, or --bundle DIR" in capsys.readouterr().err
    assert main(["eval", "--bundle", str(bundles["pmtg"]), "--task", "train-flat",
                 "--episodes", "1"]) == 1
    assert "drops control steps" in capsys.readouterr().err
