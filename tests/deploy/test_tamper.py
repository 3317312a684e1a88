"""Bundles tampered with, by class: each is refused when it is loaded, with a BundleError
naming the file and the field (and `pmfsm eval --bundle` exits 1 without a traceback), or,
for a graph whose output is not finite at run time, held and flagged."""
from __future__ import annotations

import json
import os
import shutil

import numpy as np
import pytest

from pmfsm.cli import main
from pmfsm.deploy import BundleError, Controller
from pmfsm.deploy.bundle import manifest_digest, sha256_file


def _copy(bundles, tmp_path, agent="pmfsm-reflex"):
    copy = tmp_path / "b"
    shutil.copytree(bundles[agent], copy)
    return copy


def _edit(folder, edit, redigest=True):
    """Change the manifest; redigest: as a careful tamperer would, so that the field check
    (not the digest) is what refuses it."""
    path = folder / "manifest.json"
    data = json.loads(path.read_text())
    edit(data)
    if redigest:
        data["digest"] = manifest_digest(data)
    path.write_text(json.dumps(data, indent=1))


def _refused(folder, *fragments):
    with pytest.raises(BundleError) as info:
        Controller.from_bundle(folder)
    message = str(info.value)
    for fragment in fragments:
        assert fragment in message, message
    return message


def _set(path, value):
    def edit(data):
        node = data
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
    return edit


# ---- values: typed, finite, in range, consistent -------------------------------------------
@pytest.mark.parametrize("path, value, message", [
    (("feedback_scale",), "0.2", "field feedback_scale: must be a number, got str"),
    (("feedback_scale",), -0.2, "field feedback_scale: -0.2 is out of range"),
    (("action", 0, "maps_to"), [4.0, 2.0], "field action[0].maps_to: [4, 2] is empty"),
    (("robot", "thigh_length"), "0.2", "field robot.thigh_length: must be a number, got str"),
    (("robot", "thigh_length"), True, "field robot.thigh_length: must be a number, got bool"),
    (("robot", "calf_length"), 0.0, "field robot.calf_length: 0 is out of range"),
    (("robot", "nominal", 0), [0.0, 0.9], "field robot.nominal[0]: must be a list of 3, got 2"),
    (("robot", "joints"), ["j"] * 12, "field robot.joints: names a value twice"),
    (("robot", "pd", "kp", 0), -1.0, "field robot.pd.kp[0]: -1 is out of range"),
    (("robot", "joint_map", "sign", 0, 1), 0.5, "field robot.joint_map.sign[0][1]: 0.5 is not 1 or -1"),
    (("robot", "joint_map", "offset", 1, 2), 4.0, "field robot.joint_map.offset[1][2]: 4 is out of range"),
    (("policy", "obs_dim"), 14, "field observation: its rows cover 13 values, policy.obs_dim is 14"),
    (("policy", "action_dim"), 12, "field policy.action_dim: 12 is not 3 + 2 x 4 legs"),
    (("control", "hz"), 0, "field control.hz: 0 is out of range"),
    (("control", "dt"), 0.05, "field control.dt: 0.05 s is not 1 / control.hz"),
    (("control", "stand_below"), "slow", "field control.stand_below: must be a number"),
    (("observation", 4, "name"), "phase_x", "field observation[4].name"),
    (("graph", "inputs", 0, "dtype"), "float16", "field graph.inputs[0].dtype"),
    (("graph", "inputs", 5, "shape"), ["batch", 11], "field graph.inputs.joint_pos: must be [batch, 12]"),
    (("graph", "outputs", 0, "shape"), ["batch", 13], "field graph.outputs.joint_targets"),
    (("prior", "kind"), "cpg", "field prior.kind: must be fsm or tg"),
    (("source", "sha256"), "abc", "field source.sha256"),
    (("specs", "gait", "text"), {"a": [[[[[[["deep"]]]]]]]}, "nested more than 6 deep"),
    (("agent",), "../x", "field agent"),
])
def test_a_bad_value_is_refused_naming_its_field(bundles, tmp_path, path, value, message):
    copy = _copy(bundles, tmp_path)
    _edit(copy, _set(path, value))
    _refused(copy, str(copy / "manifest.json"), message)


def test_swapped_joint_limits_are_refused(bundles, tmp_path):
    copy = _copy(bundles, tmp_path)

    def swap(data):
        robot = data["robot"]
        robot["lower"][1], robot["upper"][1] = robot["upper"][1], robot["lower"][1]
    _edit(copy, swap)
    _refused(copy, "field robot.lower[1][0]", "lower and upper swapped?")


def test_a_nominal_pose_outside_the_limits_is_refused(bundles, tmp_path):
    copy = _copy(bundles, tmp_path)
    _edit(copy, lambda d: d["robot"]["nominal"][2].__setitem__(2, 3.0))
    _refused(copy, "field robot.nominal[2][2]: 3 is outside the joint limits")


@pytest.mark.parametrize("spelling", ["NaN", "Infinity", "-Infinity", "1e999"])
@pytest.mark.parametrize("field", ["feedback_scale", "maps_to"])
def test_non_finite_numbers_are_refused(bundles, tmp_path, spelling, field):
    """NaN and Infinity are not JSON; 1e999 is JSON and reads as inf: refused as not finite."""
    copy = _copy(bundles, tmp_path)
    path = copy / "manifest.json"
    data = json.loads(path.read_text())
    marker = 123.456
    if field == "feedback_scale":
        data["feedback_scale"] = marker
    else:
        data["action"][1]["maps_to"][1] = marker
    path.write_text(json.dumps(data).replace(str(marker), spelling))
    message = _refused(copy, str(path))
    assert ("not strict JSON" in message) if spelling != "1e999" else ("must be finite" in message)


def test_unknown_and_missing_fields_are_refused(bundles, tmp_path):
    copy = _copy(bundles, tmp_path)
    _edit(copy, lambda d: d["robot"].__setitem__("mass", 12.0))
    _refused(copy, "field robot.mass: not a field of this bundle version")
    copy2 = tmp_path / "c"
    shutil.copytree(bundles["pmtg"], copy2)
    _edit(copy2, lambda d: d["control"].pop("stand_holds"))
    _refused(copy2, "field control.stand_holds: missing")


def test_a_key_given_twice_and_deep_nesting_are_refused(bundles, tmp_path):
    copy = _copy(bundles, tmp_path)
    path = copy / "manifest.json"
    text = path.read_text()
    path.write_text(text.replace('"agent": ', '"agent": "pmtg", "agent": ', 1))
    _refused(copy, "the key 'agent' is given twice")
    path.write_text("[" * 100_000 + "]" * 100_000)
    _refused(copy, "manifest.json")


def test_a_version_1_bundle_is_refused_with_a_hint(bundles, tmp_path):
    copy = _copy(bundles, tmp_path)
    _edit(copy, _set(("version",), 1))
    with pytest.raises(BundleError, match="field version: '1'; this pmfsm reads bundle version 2") as info:
        Controller.from_bundle(copy)
    assert "re-export" in info.value.hint


# ---- digests and size caps ---------------------------------------------------------------
def test_a_changed_manifest_field_breaks_its_digest(bundles, tmp_path):
    """A valid value, changed without the digest: refused (the digest covers every field)."""
    copy = _copy(bundles, tmp_path)
    _edit(copy, lambda d: d["source"].__setitem__("frames", d["source"]["frames"] + 1),
          redigest=False)
    _refused(copy, "field digest: not the digest of the manifest's other fields")


def test_a_changed_graph_is_refused_by_its_sha256(bundles, tmp_path):
    copy = _copy(bundles, tmp_path)
    data = bytearray((copy / "controller.onnx").read_bytes())
    data[len(data) // 2] ^= 0x01
    (copy / "controller.onnx").write_bytes(bytes(data))
    _refused(copy, "controller.onnx: its sha256 is not the one manifest.json records",
             "files.controller.onnx")


def test_an_unlisted_or_missing_file_is_refused(bundles, tmp_path):
    copy = _copy(bundles, tmp_path)
    (copy / "fsm.json").write_text("{}")
    _refused(copy, "fsm.json: not listed in manifest.json's files")
    (copy / "fsm.json").unlink()
    (copy / "controller.onnx").unlink()
    _refused(copy, "controller.onnx: missing")


def test_oversized_files_are_refused_without_being_read_whole(bundles, tmp_path):
    copy = _copy(bundles, tmp_path)
    manifest = copy / "manifest.json"
    manifest.write_text(manifest.read_text() + " " * (2 << 20))  # 2 MiB: over the 1 MiB cap
    _refused(copy, "manifest.json: larger than 1 MiB")
    copy2 = tmp_path / "c"
    shutil.copytree(bundles["pmtg"], copy2)
    with open(copy2 / "controller.onnx", "r+b") as f:  # sparse: 240 MB on no disk
        f.truncate(240 << 20)
    _refused(copy2, "controller.onnx: larger than 64 MiB")


def test_a_graph_of_another_shape_is_refused(bundles, tmp_path):
    """The PMTG bundle's graph in the PM-FSM bundle, its sha256 and the digest updated: its
    declared inputs and outputs are not the manifest's."""
    copy = _copy(bundles, tmp_path)
    shutil.copy(bundles["pmtg"] / "controller.onnx", copy / "controller.onnx")
    _edit(copy, _set(("files", "controller.onnx"), sha256_file(copy / "controller.onnx")))
    _refused(copy, "controller.onnx: its inputs are not the ones manifest.json declares",
             "graph.inputs")


# ---- the CLI: exit 1, located, no traceback ----------------------------------------------
def test_eval_bundle_refuses_a_tampered_bundle_with_exit_1(bundles, tmp_path, capsys):
    copy = _copy(bundles, tmp_path)
    _edit(copy, _set(("robot", "thigh_length"), "long"))
    assert main(["eval", "--bundle", str(copy), "--task", "vel", "--episodes", "1"]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"error: {copy / 'manifest.json'}: field robot.thigh_length")
    assert "Traceback" not in err


# ---- a graph that outputs NaN at run time --------------------------------------------------
def _nan_policy(bundles, tmp_path):
    """The bundle with one weight of the policy's first layer NaN, its sha256 and digest
    updated (a tamperer who recomputes them): every action is NaN."""
    import onnx
    from onnx import numpy_helper

    copy = _copy(bundles, tmp_path)
    model = onnx.load(str(copy / "controller.onnx"))
    weights = [i for i in model.graph.initializer if len(i.dims) == 2 and i.data_type == 1]
    first = max(weights, key=lambda i: int(np.prod(i.dims)))
    array = numpy_helper.to_array(first).copy()
    array.flat[0] = np.nan
    first.CopyFrom(numpy_helper.from_array(array, first.name))
    onnx.save(model, str(copy / "controller.onnx"))
    _edit(copy, _set(("files", "controller.onnx"), sha256_file(copy / "controller.onnx")))
    return copy


def test_a_non_finite_output_is_held_and_flagged(bundles, tmp_path):
    copy = _nan_policy(bundles, tmp_path)
    c = Controller.from_bundle(copy, robots=2)
    sensors = dict(quaternion=[[1.0, 0, 0, 0]] * 2, angular_velocity=np.zeros((2, 3)),
                   forward_velocity=[0.0, 0.0], target_velocity=[0.5, 0.5],
                   contacts=np.ones((2, 4), bool), joint_pos=np.tile([0.0, 0.9, -1.8], (2, 4)))
    nominal = np.asarray(c.manifest["robot"]["nominal"], np.float32).reshape(-1)
    for _ in range(3):
        targets = c.step(sensors)
        assert np.isfinite(targets).all()
        assert (targets == nominal).all()  # no finite targets yet: the home pose
    assert c.nonfinite.tolist() == [True, True] and c.nonfinite_steps.tolist() == [3, 3]
    c.reset()
    assert c.nonfinite_steps.tolist() == [0, 0]


def test_eval_bundle_counts_a_non_finite_output_as_a_failure(bundles, tmp_path, capsys):
    copy = _nan_policy(bundles, tmp_path)
    out = tmp_path / "r.json"
    assert main(["eval", "--bundle", str(copy), "--task", "vel", "--episodes", "2",
                 "--json", str(out)]) == 0
    summary = json.loads(out.read_text())["summary"]
    assert summary["falls"] == 2 and summary["nonfinite"] == 2
    assert "ended on a non-finite action" in capsys.readouterr().err


def test_the_deploy_package_holds_no_fsm_of_its_own():
    """One source of the FSM's semantics: pmfsm.deploy reads bundles and runs their graph."""
    import pmfsm.deploy

    folder = os.path.dirname(pmfsm.deploy.__file__)
    assert sorted(f for f in os.listdir(folder) if f.endswith(".py")) == \
        ["__init__.py", "bundle.py", "controller.py", "schema.py"]
