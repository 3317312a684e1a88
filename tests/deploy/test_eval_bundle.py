"""`pmfsm eval --bundle`: the bundle's own controller drives the simulated robots and is
scored like the checkpoint (and, given the checkpoint too, compared with it episode by
episode); and the robot rate: a bundle trained at 40 Hz, run at 20 Hz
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


def _short_vel(tmp_path, seconds: int, task: str = "vel"):
    """The stock VEL (or `task`) with shorter episodes (the robot model by its stock name)."""
    from pmfsm import assets

    text = (assets.folder("task") / f"{task}.yaml").read_text()
    text = text.replace("robot: robots/a1.xml", "robot: a1")
    assert "episode_seconds: 25" in text
    text = text.replace("episode_seconds: 25", f"episode_seconds: {seconds}")
    path = tmp_path / f"{task}-short.yaml"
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


def test_eval_bundle_with_its_checkpoint_reports_the_mean_difference(bundles, checkpoints,
                                                                      tmp_path, capsys):
    """`pmfsm eval CHECKPOINT --bundle DIR` on STR (3 episodes of 3 s: the first steps):
    both on the same scenarios; the JSON and the summary give the mean per-episode dD
    (bundle - checkpoint, capped D) with its 95 % interval and the max |dD|. A checkpoint
    the bundle was not exported from is refused before anything runs."""
    agent, out = "pmfsm-reflex", tmp_path / "both.json"
    task = str(_short_vel(tmp_path, 3, "str"))
    assert main(["eval", str(checkpoints[agent]), "--bundle", str(bundles[agent]), "--task",
                 task, "--episodes", "3", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    r = json.loads(out.read_text())
    d, n = r["difference"], r["num_episodes"]
    mine = [e["distance_capped"] for e in r["episodes"]]
    theirs = [e["distance_capped"] for e in r["checkpoint"]["episodes"]]
    assert n == 3 and d["per_episode"] == pytest.approx([a - b for a, b in zip(mine, theirs)])
    assert d["mean"] == pytest.approx(sum(d["per_episode"]) / n)
    assert d["ci_low"] <= d["mean"] <= d["ci_high"] and d["confidence"] == 0.95
    assert d["max_abs"] == pytest.approx(max(abs(x) for x in d["per_episode"]))
    assert d["max_abs"] < 0.05  # m: 3 s, no fall; the two agree to float noise
    assert f"mean dD {d['mean']:+.4f} m" in printed and f"max |dD| {d['max_abs']:.4f} m" in printed
    assert main(["eval", str(checkpoints["pmtg"]), "--bundle", str(bundles[agent]),
                 "--task", task, "--episodes", "1"]) == 1
    assert "not the checkpoint" in capsys.readouterr().err


def test_episode_difference_figures():
    """The comparison's figures on known numbers (no simulation)."""
    from pmfsm.report.bundle_difference import episode_difference

    bundle = [{"distance_capped": d, "fell": f} for d, f in ((10.0, False), (4.0, True), (9.0, False))]
    ckpt = [{"distance_capped": d, "fell": f} for d, f in ((10.0, False), (9.5, False), (8.0, True))]
    d = episode_difference(bundle, ckpt)
    assert d["per_episode"] == [0.0, -5.5, 1.0] and d["mean"] == pytest.approx(-1.5)
    assert d["max_abs"] == 5.5 and d["within_1mm"] == 1
    assert d["falls_bundle"] == 1 and d["falls_checkpoint"] == 1
    assert -5.5 <= d["ci_low"] < d["mean"] < d["ci_high"] <= 1.0


@pytest.mark.parametrize("agent", ["pmfsm-reflex", "pmtg"])
def test_a_40hz_policy_exported_for_20hz_walks(checkpoints, tmp_path, agent):
    """`pmfsm export --control-hz 20`: the FSM's ideal step counts, timeouts, guards and the
    TG's phase increments re-derived for 20 Hz in the graph; the robot still walks."""
    from pmfsm.evaluate.bundle_eval import evaluate_bundle

    bundle = tmp_path / "b20"
    assert main(["export", str(checkpoints[agent]), "--out", str(bundle),
                 "--control-hz", "20"]) == 0
    task = tmp_path / "flat-20hz.yaml"
    task.write_text(FLAT_20HZ.format(seconds=8))
    r = evaluate_bundle(bundle, task, episodes=2)
    assert r["control_hz"] == 20 and r["trained_control_hz"] == 40
    assert r["summary"]["falls"] == 0 and r["summary"]["nonfinite"] == 0
    for episode in r["episodes"]:
        assert episode["distance"] > 2.0, episode  # m in 8 s at a target of <= 0.6 m/s
    manifest = json.loads((bundle / "manifest.json").read_text())
    assert manifest["control"]["hz"] == 20.0 and manifest["control"]["dt"] == 0.05
    # the bundle's rate is its graph's: another rate is refused, with the command that fixes it
    from pmfsm.deploy import BundleError, Controller

    with pytest.raises(BundleError, match="runs at 20 Hz, not 40 Hz") as info:
        Controller.from_bundle(bundle, control_hz=40)
    assert "--control-hz 40" in info.value.hint


def test_the_rate_is_in_the_graph(checkpoints, bundles, tmp_path):
    """At 20 Hz one cycle at f = 2 Hz is 10 steps, at 40 Hz 20: the same policy and sensors
    give the same first targets (one interpolation step of a period's n) only where n
    matches, so the two graphs' targets differ."""
    import numpy as np

    from pmfsm.deploy import Controller
    from pmfsm.export.bundle import export

    export(checkpoints["pmfsm-reflex"], tmp_path / "b20", control_hz=20)
    sensors = dict(quaternion=[1.0, 0, 0, 0], angular_velocity=[0, 0, 0], forward_velocity=0.0,
                   contacts=[True] * 4, joint_pos=[0.0, 0.9, -1.8] * 4, target_velocity=0.5)
    a = Controller.from_bundle(bundles["pmfsm-reflex"]).step(sensors)
    b = Controller.from_bundle(tmp_path / "b20").step(sensors)
    assert np.abs(a - b).max() > 1e-3


def test_eval_bundle_refusals(bundles, tmp_path, capsys):
    assert main(["eval", "--bundle", str(tmp_path / "nothing"), "--task", "vel"]) == 1
    assert "no such bundle folder" in capsys.readouterr().err
    assert main(["eval", "--task", "vel"]) == 2
    assert "pass a checkpoint to score, or --bundle DIR" in capsys.readouterr().err
    assert main(["eval", "--bundle", str(bundles["pmtg"]), "--task", "train-flat",
                 "--episodes", "1"]) == 1
    assert "drops control steps" in capsys.readouterr().err
    task = tmp_path / "flat-20hz.yaml"
    task.write_text(FLAT_20HZ.format(seconds=2))
    assert main(["eval", "--bundle", str(bundles["pmtg"]), "--task", str(task),
                 "--episodes", "1"]) == 1
    err = capsys.readouterr().err
    assert "runs at 40 Hz, task 'flat-20hz' at 20 Hz" in err and "--control-hz 20" in err
