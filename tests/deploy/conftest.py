"""Bundles exported once per session from the committed Table I checkpoints."""
from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TABLE1 = ROOT / "results" / "sweeps" / "table1" / "train-stairs"
CHECKPOINTS = {  # agent -> the committed checkpoint the bundle tests use
    "pmfsm-reflex": TABLE1 / "pmfsm-reflex" / "s0" / "latest.pt",
    "pmtg": TABLE1 / "pmtg" / "s0" / "latest.pt",
}


@pytest.fixture(scope="session")
def checkpoints() -> dict[str, Path]:
    return dict(CHECKPOINTS)


@pytest.fixture(scope="session")
def bundles(tmp_path_factory) -> dict[str, Path]:
    """agent -> a bundle folder `pmfsm export` wrote from its checkpoint."""
    pytest.importorskip("onnx")
    pytest.importorskip("onnxruntime")
    from pmfsm.export.bundle import export

    out = tmp_path_factory.mktemp("bundles")
    folders = {}
    for agent, ckpt in CHECKPOINTS.items():
        folders[agent] = out / agent
        export(ckpt, folders[agent])
    return folders
