"""The bundle's controller graph agrees with training: the MuJoCo env runs with the
checkpoint's torch policy and torch prior, and in lockstep the bundle's Controller (one
ONNX Runtime call for all the robots) gets the same sensor readings; the observations,
actions and joint targets must agree to float32 tolerance at every step, on flat ground
with pushes and on stairs with reflexes firing, for PM-FSM-reflex and PMTG."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import torch

TARGET_ATOL = 1e-5  # rad: the graph's float32 arithmetic in ONNX Runtime against torch's
ACTION_ATOL = 1e-5  # raw action units: ONNX Runtime against torch


def lockstep(ckpt_path: Path, bundle: Path, task: str, robots: int, steps: int,
             record: list | None = None) -> dict:
    """Run `steps` control steps; return the worst differences and the reflex firings.
    record: if given, each step's sensor readings and the env's joint targets are appended."""
    from tensordict.nn import InteractionType, set_interaction_type
    from torchrl.envs.utils import step_mdp

    from pmfsm.deploy import Controller
    from pmfsm.envs import make_env
    from pmfsm.evaluate.bundle_eval import robot_sensors
    from pmfsm.train.checkpoint import load_checkpoint
    from pmfsm.evaluate.episodes import SCENARIO_SEED_BASE, load_policy

    ckpt = load_checkpoint(ckpt_path)
    actor = load_policy(ckpt)
    env = make_env(task, ckpt.run.agent, num_envs=robots, seed=SCENARIO_SEED_BASE,
                   run=ckpt.run.spec)
    controller = Controller.from_bundle(bundle, robots=robots)
    worst = {"targets": 0.0, "observation": 0.0, "action": 0.0, "state": 0}
    alive = np.ones(robots, bool)
    td = env.reset()
    with torch.no_grad(), set_interaction_type(InteractionType.DETERMINISTIC):
        for t in range(steps):
            sensors = {k: np.array(v) for k, v in robot_sensors(env, td).items()}  # copies
            mine = controller.step(sensors).copy()
            td = actor(td)
            diffs = {"observation": controller.last_observation - td["observation"].numpy(),
                     "action": controller.last_action - td["action"].numpy()}
            td = env.step(td)
            diffs["targets"] = mine - env._prev_ctrl.numpy()  # what the env sent the servos
            if record is not None:
                record.append({**sensors, "joint_targets": env._prev_ctrl.numpy().copy()})
            for key, d in diffs.items():
                worst[key] = max(worst[key], float(np.abs(d[alive]).max(initial=0.0)))
            if hasattr(env.prior, "state"):  # the FSM state the graph reports is the env's
                worst["state"] += int((controller.active_state != env.prior.state.numpy())[alive].sum())
            assert worst["targets"] <= TARGET_ATOL, f"step {t}: {worst}"
            alive &= ~td["next", "done"].numpy()[:, 0]
            if not alive.any():
                break
            td = step_mdp(td)
    firings = getattr(env.prior, "reflex_firings", None)
    worst["firings"] = float(firings.sum()) if firings is not None else 0.0
    worst["steps"] = t + 1
    env.close()
    return worst


@pytest.mark.parametrize("agent, task, robots, steps", [
    ("pmfsm-reflex", "str", 3, 320),  # the first stairs: the upstairs reflex fires
    ("pmfsm-reflex", "per", 2, 120),
    ("pmtg", "str", 2, 150),
    ("pmtg", "per", 2, 120),
])
def test_bundle_agrees_with_the_torch_runtime(bundles, checkpoints, agent, task, robots, steps):
    worst = lockstep(checkpoints[agent], bundles[agent], task, robots, steps)
    print(f"\n{agent} on {task}, {robots} robots: {worst}")  # the measured agreement (-s)
    assert worst["steps"] == steps  # nobody fell before the end: every step compared
    assert worst["observation"] <= 1e-5 and worst["action"] <= ACTION_ATOL, worst
    assert worst["targets"] <= TARGET_ATOL and worst["state"] == 0, worst
    if agent == "pmfsm-reflex" and task == "str":
        assert worst["firings"] >= 1, "no reflex fired: the reflex path went untested"


@pytest.mark.slow
@pytest.mark.parametrize("agent", ["pmfsm-reflex", "pmtg"])
@pytest.mark.parametrize("task", ["str", "per"])
def test_bundle_agrees_over_whole_episodes(bundles, checkpoints, agent, task):
    """Six full 25 s episodes each (minutes); both reflexes fire on str."""
    worst = lockstep(checkpoints[agent], bundles[agent], task, 6, 1000)
    print(f"\n{agent} on {task}, 6 robots: {worst}")  # the measured agreement (-s shows it)
    assert worst["targets"] <= TARGET_ATOL and worst["state"] == 0, worst
    if agent == "pmfsm-reflex" and task == "str":
        assert worst["firings"] >= 2, worst


def test_a_gait_reading_the_body_agrees_in_lockstep(checkpoints, tmp_path):
    """The levelling trot (gaits/trot_level.fsm: stance lifts from the trunk's roll and
    pitch) under the committed reflex policy: the bundle's controller reads roll and pitch
    from the quaternion as the env does, and every target agrees."""
    pytest.importorskip("onnxruntime")
    from pmfsm.train.checkpoint import save_checkpoint
    from pmfsm.export.bundle import export

    root = Path(__file__).resolve().parents[2]
    ckpt = torch.load(checkpoints["pmfsm-reflex"], weights_only=True)  # the stored dict
    gait = root / "gaits" / "trot_level.fsm"
    ckpt["specs"]["gait"] = {"path": str(gait), "name": "trot_level.fsm", "text": gait.read_text()}
    path = save_checkpoint(tmp_path / "level.pt", ckpt)
    export(path, tmp_path / "bundle")
    worst = lockstep(path, tmp_path / "bundle", "str", 2, 160)
    assert worst["targets"] <= TARGET_ATOL and worst["action"] <= ACTION_ATOL, worst


def test_a_bundle_whose_gait_reads_the_body_needs_the_orientation(checkpoints, tmp_path):
    pytest.importorskip("onnxruntime")
    from pmfsm.deploy import Controller, SensorError
    from pmfsm.train.checkpoint import save_checkpoint
    from pmfsm.export.bundle import export

    root = Path(__file__).resolve().parents[2]
    ckpt = torch.load(checkpoints["pmfsm-reflex"], weights_only=True)  # the stored dict
    gait = root / "gaits" / "trot_level.fsm"
    ckpt["specs"]["gait"] = {"path": str(gait), "name": "trot_level.fsm", "text": gait.read_text()}
    export(save_checkpoint(tmp_path / "level.pt", ckpt), tmp_path / "bundle")
    c = Controller.from_bundle(tmp_path / "bundle")
    assert c.uses_body
    sensors = {"body_z_axis": [0, 0, 1], "forward_velocity": 0.0, "angular_velocity": [0, 0, 0],
               "target_velocity": 0.5, "joint_pos": [0.0, 0.9, -1.8] * 4, "contacts": [1] * 4}
    with pytest.raises(SensorError, match="quaternion"):
        c.step(sensors)
    # the roll the quaternion gives moves the levelling stance legs' targets
    level = c.step({**sensors, "quaternion": [1.0, 0.0, 0.0, 0.0]})
    c.reset()
    q = [math.cos(0.05), math.sin(0.05), 0.0, 0.0]  # roll 0.1 rad
    rolled = c.step({**sensors, "quaternion": q})
    assert np.abs(level - rolled).max() > 1e-3


@pytest.mark.parametrize("agent, holds", [("pmfsm-reflex", ["amplitude", "feedback"]),
                                          ("pmtg", ["amplitude"])])
def test_a_stand_mode_bundle_agrees_in_lockstep(checkpoints, tmp_path, agent, holds):
    """A run whose task has a stand mode (velocity.stand_below, stand_holds): the manifest
    carries it and the controller holds A low (and the feedback at 0) at a stopped command as
    the env does, past the profile's stop (1.5 s here); a damaged figure is refused when the
    bundle is loaded."""
    pytest.importorskip("onnxruntime")
    import json

    from pmfsm.deploy import BundleError, Controller
    from pmfsm.export.bundle import export
    from pmfsm.train.checkpoint import save_checkpoint

    root = Path(__file__).resolve().parents[2]
    text = (root / "envs" / "per.yaml").read_text()  # no dropped steps: the env's alone
    start, end = text.index("velocity:\n"), text.index("pushes:\n")
    text = text[:start] + (f"velocity:\n  stand_below: 0.0\n  stand_holds: {holds}\n"
                           "  v_max: {min: 0.6, max: 0.6}\n"
                           "  ramp_up: {min: 0.5, max: 0.5}\n  hold: {min: 0.5, max: 0.5}\n"
                           "  ramp_down: {min: 0.5, max: 0.5}\n") + text[end:]
    task = tmp_path / "per-stand.yaml"
    task.write_text(text.replace("robot: a1", f"robot: {root / 'envs' / 'robots' / 'a1.yaml'}", 1))
    ckpt = torch.load(checkpoints[agent], weights_only=True)  # the stored dict
    ckpt["task"] = str(task)
    ckpt["specs"]["task"] = {"path": str(task), "name": task.name, "text": task.read_text()}
    path = save_checkpoint(tmp_path / "stand.pt", ckpt)
    export(path, tmp_path / "bundle")
    manifest = json.loads((tmp_path / "bundle" / "manifest.json").read_text())
    assert manifest["control"]["stand_below"] == 0.0 and manifest["control"]["stand_holds"] == holds
    controller = Controller.from_bundle(tmp_path / "bundle")
    assert controller.stand_below == 0.0 and controller.stand_holds == set(holds)
    worst = lockstep(path, tmp_path / "bundle", str(task), 2, 120)  # 60 steps past the stop
    assert worst["steps"] > 60 and worst["targets"] <= TARGET_ATOL, worst
    manifest["control"]["stand_below"] = "slow"
    (tmp_path / "bundle" / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(BundleError, match="stand_below"):
        Controller.from_bundle(tmp_path / "bundle")
    manifest["control"].update(stand_below=0.0, stand_holds=["feedback", "frequency"])
    (tmp_path / "bundle" / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(BundleError, match="stand_holds"):
        Controller.from_bundle(tmp_path / "bundle")
