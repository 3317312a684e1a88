"""`pmfsm export`: what a bundle holds, and the checkpoints it refuses (nothing written)."""
from __future__ import annotations

import hashlib
import json
import shutil

import numpy as np
import pytest
import torch

from pmfsm.cli import main


def test_bundle_layout_and_manifest(bundles, checkpoints):
    import onnx

    from pmfsm.deploy.bundle import manifest_digest

    folder = bundles["pmfsm-reflex"]
    assert sorted(p.name for p in folder.iterdir()) == ["controller.onnx", "manifest.json"]
    m = json.loads((folder / "manifest.json").read_text())
    assert m["agent"] == "pmfsm-reflex" and m["digest"] == manifest_digest(m)
    # the gait's states and both reflexes, as the run used them (from the stored texts)
    assert m["prior"]["kind"] == "fsm" and m["prior"]["reflexes"] == ["UR", "DR"]
    assert m["prior"]["uses_body"] is False and len(m["prior"]["states"]) >= 4
    assert m["source"]["sha256"] == hashlib.sha256(checkpoints["pmfsm-reflex"].read_bytes()).hexdigest()
    for name, digest in m["files"].items():
        assert hashlib.sha256((folder / name).read_bytes()).hexdigest() == digest
    robot = m["robot"]
    assert robot["legs"] == ["FL", "FR", "RL", "RR"]  # from the env's robot model
    assert robot["joints"][:3] == ["FL_hip_joint", "FL_thigh_joint", "FL_calf_joint"]
    assert robot["pd"]["kp"] == [100.0] * 12 and len(robot["pd"]["kd"]) == 12
    assert m["control"] == {"hz": 40.0, "dt": 0.025, "trained_hz": 40.0, "physics_dt": 0.005,
                            "stand_below": None, "stand_holds": ["amplitude"]}
    assert [(o["name"], o["start"], o["size"]) for o in m["observation"]] == [
        ("body_z_axis", 0, 3), ("forward_velocity", 3, 1), ("angular_velocity", 4, 3),
        ("target_velocity", 7, 1), ("leg_states", 8, 4), ("reflex", 12, 1)]
    assert [a["name"] for a in m["action"][:4]] == ["f", "A", "h", "FL_hip_feedback"]
    assert m["action"][0]["maps_to"] == [2.0, 4.0] and m["feedback_scale"] == 0.2
    assert [e["name"] for e in m["specs"]["reflexes"]] == ["upstairs.fsm", "downstairs.fsm"]
    model = onnx.load(str(folder / "controller.onnx"))
    onnx.checker.check_model(model, full_check=True)
    assert [v.name for v in model.graph.input] == [r["name"] for r in m["graph"]["inputs"]]
    assert [v.name for v in model.graph.output][:6] == [
        "joint_targets", "finite", "active_state", "active_reflex", "observation", "action"]
    assert {"state_float32", "state_int64", "state_bool"} <= {v.name for v in model.graph.input}
    assert "reflex_row" in [r["name"] for r in m["graph"]["state"]]
    tg = json.loads((bundles["pmtg"] / "manifest.json").read_text())
    assert tg["prior"] == {"kind": "tg"}
    assert [r["name"] for r in tg["graph"]["state"]] == ["feedback", "phase"]
    assert [o["name"] for o in tg["observation"]][-1] == "phase"


@pytest.mark.parametrize("agent", ["pmfsm-reflex", "pmtg"])
def test_the_graphs_policy_is_the_checkpoints(bundles, checkpoints, agent):
    """The graph's action is the checkpoint's deterministic action on the graph's own
    observation (32 robots, tilted and moving, at their first step)."""
    from tensordict import TensorDict
    from tensordict.nn import InteractionType, set_interaction_type

    from pmfsm.deploy import Controller
    from pmfsm.evaluate.episodes import load_policy
    from pmfsm.train.checkpoint import load_checkpoint

    rng = np.random.default_rng(1)
    quat = np.concatenate((np.ones((32, 1)), 0.1 * rng.standard_normal((32, 3))), axis=1)
    sensors = dict(quaternion=quat / np.linalg.norm(quat, axis=1, keepdims=True),
                   angular_velocity=rng.standard_normal((32, 3)),
                   forward_velocity=rng.uniform(-0.5, 1.0, 32),
                   target_velocity=rng.uniform(0.0, 1.0, 32), contacts=rng.random((32, 4)) < 0.5,
                   joint_pos=np.tile([0.0, 0.9, -1.8], (32, 4)))
    c = Controller.from_bundle(bundles[agent], robots=32)
    c.step(sensors)
    obs = torch.from_numpy(c.last_observation.copy())
    with torch.no_grad(), set_interaction_type(InteractionType.DETERMINISTIC):
        want = load_policy(load_checkpoint(checkpoints[agent]))(
            TensorDict({"observation": obs}, [32]))["action"].numpy()
    np.testing.assert_allclose(c.last_action, want, atol=1e-5)
    np.testing.assert_allclose(obs[:, 7].numpy(), sensors["target_velocity"], atol=1e-7)


def _damaged(checkpoints, tmp_path, edit):
    data = torch.load(checkpoints["pmtg"], weights_only=True)
    edit(data["model"])
    path = tmp_path / "damaged.pt"
    torch.save(data, path)
    return path


KEY = "actor.module.0.module.1.module.mlp.0.weight"


@pytest.mark.parametrize("edit, message", [
    (lambda m: m[KEY].__setitem__((0, 0), float("nan")), f"model.{KEY} holds 1 non-finite"),
    (lambda m: m.__setitem__(KEY, torch.zeros(128, 5)), "the weights do not fit the checkpoint's own config"),
    (lambda m: m["normalizer.var"].__setitem__(0, -1.0), "negative variances"),
])
def test_refuses_checkpoints_it_cannot_vouch_for(checkpoints, tmp_path, capsys, edit, message):
    path = _damaged(checkpoints, tmp_path, edit)
    out = tmp_path / "bundles" / "b"
    assert main(["export", str(path), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"error: {path}: ") and message in err and "Traceback" not in err
    # nothing half-done: no bundle and no temporary folder beside it
    assert not out.exists()
    assert not out.parent.exists() or list(out.parent.iterdir()) == []


def test_a_failure_after_the_folder_was_begun_leaves_nothing(checkpoints, tmp_path, capsys):
    """The run's task is gone: refused while building the env, the temporary folder removed."""
    data = torch.load(checkpoints["pmtg"], weights_only=True)
    data["task"] = str(tmp_path / "gone.yaml")
    path = tmp_path / "moved.pt"
    torch.save(data, path)
    out = tmp_path / "bundles" / "b"
    assert main(["export", str(path), "--out", str(out)]) == 1
    assert "gone.yaml" in capsys.readouterr().err
    assert list(out.parent.iterdir()) == []


def test_refuses_truncated_checkpoints_and_used_folders(checkpoints, bundles, tmp_path, capsys):
    cut = tmp_path / "cut.pt"
    cut.write_bytes(checkpoints["pmtg"].read_bytes()[:5000])
    assert main(["export", str(cut), "--out", str(tmp_path / "b")]) == 1
    assert "truncated or damaged" in capsys.readouterr().err
    assert main(["export", str(checkpoints["pmtg"]), "--out", str(bundles["pmtg"])]) == 2
    assert "exists and is not empty" in capsys.readouterr().err


def test_sensor_errors_name_the_reading(bundles):
    from pmfsm.deploy import Controller, SensorError

    c = Controller.from_bundle(bundles["pmtg"])
    good = dict(body_z_axis=[0, 0, 1], angular_velocity=[0, 0, 0], forward_velocity=0.0,
                contacts=[1, 1, 1, 1], joint_pos=[0.0, 0.9, -1.8] * 4, target_velocity=0.0)
    assert c.step(good).shape == (12,)
    with pytest.raises(SensorError, match="joint_pos.*11 values, expected 12"):
        c.step({**good, "joint_pos": [0.0] * 11})
    with pytest.raises(SensorError, match="sensors lack 'angular_velocity'"):
        c.step({k: v for k, v in good.items() if k != "angular_velocity"})
    with pytest.raises(SensorError, match="not finite"):
        c.step({**good, "forward_velocity": float("nan")})


@pytest.mark.parametrize("holds", ["feedback", [], ["feedback", "feedback"], ["frequency"],
                                   [1], [["amplitude"]], None])
def test_a_damaged_stand_holds_is_refused(bundles, tmp_path, holds):
    """manifest.control.stand_holds (what the stand mode holds) must list amplitude and/or
    feedback, each once; anything else is refused when the bundle is loaded."""
    from pmfsm.deploy import BundleError, Controller

    copy = tmp_path / "b"
    shutil.copytree(bundles["pmtg"], copy)
    manifest = json.loads((copy / "manifest.json").read_text())
    manifest["control"]["stand_holds"] = holds
    (copy / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(BundleError, match="control.stand_holds: must list amplitude and/or"):
        Controller.from_bundle(copy)
