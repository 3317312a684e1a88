"""Specs from outside the checkpoint (issue 22): a reflex that a stored gait includes is
taken from the checkpoint or refused, never looked up in a folder someone else can write
(the shared temp folder's `reflexes/`). Fixed by the one run resolution of issue 20
(pmfsm/envs/run_spec.py: every spec text stored, restore compiles from stored texts only):
this checkpoint's gait includes a reflex it does not hold, so it is refused (E006)."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import torch

REPO = Path(__file__).resolve().parents[2]
TINY = Path(__file__).parent / "fixtures" / "pmfsm-tiny.pt"
MARKER = "PLANTED_BY_SOMEONE_ELSE"


def test_a_reflex_planted_in_the_shared_temp_folder_is_never_read(tmp_path, command="eval"):
    """(eval; a resume restores the specs through the same code: `RunSpec.restore`)"""
    shared = tmp_path / "tmp"
    (shared / "reflexes").mkdir(parents=True)
    planted = shared / "reflexes" / "sneaky.fsm"
    planted.write_text(f"{MARKER} this is no reflex\n")  # if read: an error quoting it
    state = torch.load(TINY, weights_only=True)
    gait = state["specs"]["gait"]
    text = (gait or {}).get("text") or (REPO / "gaits" / "trot.fsm").read_text()
    state["specs"]["gait"] = {"path": "gaits/trot.fsm", "name": "trot.fsm",
                              "text": text + '\nreflexes sneaky\n'}
    out = tmp_path / "run"
    out.mkdir()
    torch.save(state, out / "latest.pt")
    argv = (["eval", out / "latest.pt", "--task", "vel", "--episodes", "1"] if command == "eval"
            else ["train", "--agent", "pmfsm", "--task", "train-flat", "--out", out,
                  "--resume", "--frames", "256", "--no-progress"])
    r = subprocess.run([sys.executable, "-m", "pmfsm", *map(str, argv)], cwd=tmp_path,
                       env={**os.environ, "PYTHONPATH": str(REPO), "TMPDIR": str(shared)},
                       capture_output=True, text=True, timeout=600)
    assert MARKER not in r.stdout + r.stderr and str(planted) not in r.stderr
    assert "internal error" not in r.stderr and "Traceback" not in r.stderr
