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

    folder = bundles["pmfsm-reflex"]
    assert sorted(p.name for p in folder.iterdir()) == \
        ["fsm.json", "manifest.json", "policy.onnx", "policy.pt"]
    m = json.loads((folder / "manifest.json").read_text())
    assert m["agent"] == "pmfsm-reflex" and m["prior"] == {"kind": "fsm", "file": "fsm.json"}
    assert m["source"]["sha256"] == hashlib.sha256(checkpoints["pmfsm-reflex"].read_bytes()).hexdigest()
    for name, digest in m["files"].items():
        assert hashlib.sha256((folder / name).read_bytes()).hexdigest() == digest
    robot = m["robot"]
    assert robot["legs"] == ["FL", "FR", "RL", "RR"]  # from the env's robot model
    assert robot["joints"][:3] == ["FL_hip_joint", "FL_thigh_joint", "FL_calf_joint"]
    assert robot["pd"]["kp"] == [100.0] * 12 and len(robot["pd"]["kd"]) == 12
    assert m["control"] == {"hz": 40, "dt": 0.025, "physics_dt": 0.005, "stand_below": None,
                            "stand_holds": ["amplitude"]}
    assert [(o["name"], o["start"], o["size"]) for o in m["observation"]] == [
        ("body_z_axis", 0, 3), ("forward_velocity", 3, 1), ("angular_velocity", 4, 3),
        ("target_velocity", 7, 1), ("leg_states", 8, 4), ("reflex", 12, 1)]
    assert [a["name"] for a in m["action"][:4]] == ["f", "A", "h", "FL_hip_feedback"]
    assert m["action"][0]["maps_to"] == [2.0, 4.0] and m["feedback_scale"] == 0.2
    # the gait and both reflexes, as the run used them (restored from the stored texts)
    fsm = json.loads((folder / "fsm.json").read_text())
    assert [r["id"] for r in fsm["reflexes"]] == ["UR", "DR"]
    assert [e["name"] for e in m["specs"]["reflexes"]] == ["upstairs.fsm", "downstairs.fsm"]
    onnx.checker.check_model(onnx.load(str(folder / "policy.onnx")), full_check=True)
    tg = json.loads((bundles["pmtg"] / "manifest.json").read_text())
    assert tg["prior"] == {"kind": "tg", "file": "tg.json"}
    assert [o["name"] for o in tg["observation"]][-1] == "phase"


@pytest.mark.parametrize("agent", ["pmfsm-reflex", "pmtg"])
def test_onnx_torchscript_and_the_checkpoint_agree(bundles, checkpoints, agent):
    import onnxruntime as ort
    from tensordict import TensorDict
    from tensordict.nn import InteractionType, set_interaction_type

    from pmfsm.train.checkpoint import load_checkpoint
    from pmfsm.evaluate.episodes import load_policy

    ckpt = load_checkpoint(checkpoints[agent])
    obs = torch.randn(32, ckpt["obs_dim"], generator=torch.Generator().manual_seed(1))
    with torch.no_grad(), set_interaction_type(InteractionType.DETERMINISTIC):
        want = load_policy(ckpt)(TensorDict({"observation": obs}, [32]))["action"].numpy()
        script = torch.jit.load(str(bundles[agent] / "policy.pt"))(obs).numpy()
    session = ort.InferenceSession(str(bundles[agent] / "policy.onnx"),
                                   providers=["CPUExecutionProvider"])
    got = session.run(None, {"observation": obs.numpy()})[0]
    np.testing.assert_array_equal(script, want)
    np.testing.assert_allclose(got, want, atol=1e-5)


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


def test_a_changed_bundle_file_is_refused(bundles, tmp_path):
    from pmfsm.deploy import BundleError, Controller

    copy = tmp_path / "b"
    shutil.copytree(bundles["pmfsm-reflex"], copy)
    table = json.loads((copy / "fsm.json").read_text())
    table["tolerance"] = 0.5
    (copy / "fsm.json").write_text(json.dumps(table))
    with pytest.raises(BundleError, match="fsm.json: its sha256 is not the one manifest.json"):
        Controller.from_bundle(copy)
    (copy / "manifest.json").write_text("{\n  \"format\": ")
    with pytest.raises(BundleError, match=r"manifest.json:2:\d+: not valid JSON"):
        Controller.from_bundle(copy)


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
    with pytest.raises(BundleError, match="control.stand_holds must list amplitude and/or"):
        Controller.from_bundle(copy)


def test_a_bundle_older_than_stand_holds_holds_the_amplitude(bundles, tmp_path):
    from pmfsm.deploy import Controller

    copy = tmp_path / "b"
    shutil.copytree(bundles["pmtg"], copy)
    manifest = json.loads((copy / "manifest.json").read_text())
    del manifest["control"]["stand_holds"]
    (copy / "manifest.json").write_text(json.dumps(manifest))
    assert Controller.from_bundle(copy).stand_holds == {"amplitude"}
