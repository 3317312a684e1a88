"""The server stays on the compiler's light import path: a full check of the stock trot
with both reflexes, through the server's own analysis, imports neither torch nor MuJoCo."""
from __future__ import annotations

import subprocess
import sys

from lsp_helpers import REPO

SCRIPT = """
import sys
from pathlib import Path
from pmfsm.lsp import server
from pmfsm.lsp.analysis import analyze
gait = Path(sys.argv[1])
a = analyze(gait, gait.read_text() + "reflexes upstairs downstairs\\n", 1, lambda p: None, 40.0, 100000)
assert a.bounds is not None and len(a.fsm.reflexes) == 2, a.diagnostics
from pmfsm.lsp.analysis import analyze_experiment
e = Path(sys.argv[2])
assert analyze_experiment(e, e.read_text(), 1).diagnostics == []
heavy = sorted(m for m in sys.modules if m.split(".")[0] in ("torch", "mujoco", "tensordict", "torchrl"))
print(heavy)
"""


def test_the_server_never_imports_torch_or_mujoco():
    run = subprocess.run([sys.executable, "-c", SCRIPT, str(REPO / "gaits/trot.fsm"),
                          str(REPO / "experiments/table1.yaml")],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "[]"


def test_without_the_extra_it_says_what_to_install():
    code = ("import sys; sys.modules['pygls'] = None; from pmfsm.cli import main; "
            "raise SystemExit(main(['lsp']))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, stdin=subprocess.DEVNULL)
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert "pmfsm lsp needs pygls" in run.stderr and "pip install -e '.[lsp]'" in run.stderr
