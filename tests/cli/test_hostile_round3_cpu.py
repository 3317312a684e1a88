"""Hostile input, round 3 (issue 38): the suite holds on any x86-64 CPU.

No test compares a float from libm or a SIMD kernel bit for bit, even when the vector unit
(`torch.backends.cpu.get_cpu_capability()`) matches the recording's; provenance tells two
hosts apart by the CPU model as well as the capability. The slow test reruns the pinned
executor trace with torch's kernels forced to other vector units (ATEN_CPU_CAPABILITY).
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from pmfsm.provenance import cpu, provenance

REPO = Path(__file__).resolve().parents[2]


def test_provenance_records_the_cpu_model_and_capability():
    record = provenance()["cpu"]
    assert record["capability"] == torch.backends.cpu.get_cpu_capability()
    assert record.get("name") or record.get("model")  # something names the CPU
    if Path("/proc/cpuinfo").is_file():
        assert {"vendor", "family", "model"} <= set(record)
    assert cpu() == record  # read afresh: the capability is the current one


@pytest.mark.slow  # two pytest subprocesses over the pinned trace: ~1 min
@pytest.mark.parametrize("capability", ["default", "avx2"])
def test_the_pinned_trace_holds_on_other_vector_units(capability):
    env = {**os.environ, "ATEN_CPU_CAPABILITY": capability}
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-n", "0", "-p", "no:cacheprovider",
                        "tests/runtime/test_executor_trace.py", "tests/train/test_old_checkpoints.py"],
                       cwd=REPO, env=env, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout[-3000:]
