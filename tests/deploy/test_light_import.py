"""`pmfsm.deploy` runs on a robot's computer with numpy and onnxruntime alone: no torch,
TorchRL, tensordict, MuJoCo, pydantic, lark, PyYAML or onnx is imported (a meta-path
finder refuses them in a fresh interpreter), and it runs in an interpreter whose import
path holds nothing but numpy, onnxruntime (with its own dependencies) and this package."""
from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("torch", "torchrl", "tensordict", "mujoco", "mujoco_warp", "warp", "pydantic",
         "lark", "yaml", "onnx", "ray", "matplotlib")
SENSORS = ("dict(quaternion=[0.999, 0.01, -0.02, 0.0], angular_velocity=[0.1, -0.2, 0.05], "
           "forward_velocity=0.3, contacts=[True, False, False, True], "
           "joint_pos=[0.0, 0.9, -1.8] * 4, target_velocity=0.4)")
RUN = f"""
import json, sys
from pmfsm.deploy import Controller
c = Controller.from_bundle(sys.argv[1])
out = [c.step({SENSORS}).tolist() for _ in range(5)]
heavy = sorted(m for m in sys.modules if m.split('.')[0] in {HEAVY!r})
print(json.dumps({{"targets": out, "heavy": heavy}}))
"""
BLOCKER = f"""
import importlib.abc, sys
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in {HEAVY!r}:
            raise ImportError('blocked for this test: ' + name)
sys.meta_path.insert(0, Block())
"""


def _run(args, env=None) -> dict:
    proc = subprocess.run(args, capture_output=True, text=True, timeout=120, env=env, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _in_process(bundle: Path) -> list:
    from pmfsm.deploy import Controller

    c = Controller.from_bundle(bundle)
    return [c.step(eval(SENSORS)).tolist() for _ in range(5)]


@pytest.mark.parametrize("agent", ["pmfsm-reflex", "pmtg"])
def test_deploy_imports_nothing_heavy(bundles, agent):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    got = _run([sys.executable, "-c", BLOCKER + RUN, str(bundles[agent])], env)
    assert got["heavy"] == []
    assert got["targets"] == _in_process(bundles[agent])


def _dist_folders(module: str) -> list[Path]:
    """The import folder of `module` and the vendored-library folders beside it."""
    spec = importlib.util.find_spec(module)
    assert spec is not None and spec.submodule_search_locations, module
    folder = Path(list(spec.submodule_search_locations)[0])
    return [folder] + sorted(folder.parent.glob(f"{module}.libs"))


def test_deploy_runs_with_only_numpy_and_onnxruntime(bundles, tmp_path):
    """python -S (no site-packages) with an import path of symlinks to numpy, onnxruntime
    and onnxruntime's own requirements (flatbuffers, protobuf, packaging)."""
    pytest.importorskip("onnxruntime")
    site = tmp_path / "site"
    site.mkdir()
    for module in ("numpy", "onnxruntime", "flatbuffers", "google", "packaging"):
        for folder in _dist_folders(module):
            (site / folder.name).symlink_to(folder)
    (site / "pmfsm").symlink_to(ROOT / "pmfsm")
    env = {"PATH": os.environ.get("PATH", ""), "PYTHONPATH": str(site)}
    probe = "import sys; print(__import__('json').dumps({'torch': __import__('importlib.util').util.find_spec('torch') is not None}))"
    assert _run([sys.executable, "-S", "-c", probe], env) == {"torch": False}
    got = _run([sys.executable, "-S", "-c", RUN, str(bundles["pmfsm-reflex"])], env)
    assert got["heavy"] == []
    assert got["targets"] == _in_process(bundles["pmfsm-reflex"])


@pytest.mark.slow
def test_deploy_in_a_fresh_venv_from_the_registry(bundles, tmp_path):
    """A new venv with `pip install numpy onnxruntime` only (needs the package registry)."""
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    python = venv / "bin" / "python"
    subprocess.run([str(python), "-m", "pip", "install", "-q", "numpy", "onnxruntime"],
                   check=True, timeout=600)
    env = {"PATH": os.environ.get("PATH", ""), "PYTHONPATH": str(ROOT)}
    got = _run([str(python), "-c", RUN, str(bundles["pmfsm-reflex"])], env)
    assert got["heavy"] == []
    import numpy as np  # another numpy build may round a transcendental differently

    np.testing.assert_allclose(got["targets"], _in_process(bundles["pmfsm-reflex"]), atol=1e-5)
