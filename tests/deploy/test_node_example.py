"""The bundle from a second language: examples/node/run_bundle.js (Node.js, onnxruntime-node
from npm) steps the same controller.onnx over a sensor log recorded from the MuJoCo env
(PM-FSM-reflex on stairs, two robots, the upstairs reflex firing), and its joint targets
match the Python controller's and the env's own at every step."""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_lockstep import TARGET_ATOL, lockstep  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "node"


def _node_ready() -> None:
    """Skip without node; install the example's locked packages once if absent (npm ci)."""
    if shutil.which("node") is None:
        pytest.skip("needs Node.js (node) for the second-language example")
    if (EXAMPLE / "node_modules" / "onnxruntime-node").is_dir():
        return
    if shutil.which("npm") is None:
        pytest.skip("needs npm to install examples/node's onnxruntime-node")
    proc = subprocess.run(["npm", "ci", "--no-audit", "--no-fund"], cwd=EXAMPLE,
                          capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        pytest.skip(f"npm ci in examples/node failed (offline?): {proc.stderr[-300:]}")


def test_node_drives_the_bundle_to_the_python_controllers_targets(bundles, checkpoints,
                                                                  tmp_path):
    _node_ready()
    from pmfsm.deploy import Controller

    record: list = []
    worst = lockstep(checkpoints["pmfsm-reflex"], bundles["pmfsm-reflex"], "str", 2, 320, record)
    assert worst["firings"] >= 1, "no reflex fired in the recorded log"
    keys = ("quaternion", "angular_velocity", "forward_velocity", "target_velocity", "contacts",
            "joint_pos")
    log = {"robots": 2, "steps": [
        {k: np.asarray(r[k], bool if k == "contacts" else float).reshape(2, -1).tolist()
         for k in keys} for r in record]}
    (tmp_path / "log.json").write_text(json.dumps(log))
    proc = subprocess.run(["node", str(EXAMPLE / "run_bundle.js"), str(bundles["pmfsm-reflex"]),
                           str(tmp_path / "log.json"), str(tmp_path / "out.json")],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    node = np.asarray(json.loads((tmp_path / "out.json").read_text())["joint_targets"])
    python = Controller.from_bundle(bundles["pmfsm-reflex"], robots=2)
    mine = np.stack([python.step({k: r[k] for k in keys}).copy() for r in record])
    env = np.stack([r["joint_targets"] for r in record])
    assert node.shape == mine.shape == (len(record), 2, 12)
    assert np.abs(node - mine).max() <= TARGET_ATOL
    assert np.abs(node - env).max() <= TARGET_ATOL


def test_node_refuses_a_changed_graph(bundles, tmp_path):
    _node_ready()
    copy = tmp_path / "b"
    shutil.copytree(bundles["pmtg"], copy)
    data = bytearray((copy / "controller.onnx").read_bytes())
    data[-10] ^= 0xFF
    (copy / "controller.onnx").write_bytes(bytes(data))
    (tmp_path / "log.json").write_text(json.dumps({"robots": 1, "steps": []}))
    proc = subprocess.run(["node", str(EXAMPLE / "run_bundle.js"), str(copy),
                           str(tmp_path / "log.json"), str(tmp_path / "out.json")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1
    assert "controller.onnx: its sha256 is not the one manifest.json records" in proc.stderr
