"""The opt-in torch.compile'd executor step (pmfsm.runtime.fused): off unless asked, and
when on it holds the pinned trace (targets to PRIOR_TOL rad, everything discrete exactly:
it is not bit-identical to eager, docs/runtime.md)."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import runtime_fixtures as F  # noqa: E402
import test_executor_trace as T  # noqa: E402
from pmfsm.dsl.compiled import CompiledFSM  # noqa: E402
from pmfsm.runtime import FSMExecutor  # noqa: E402


def test_eager_unless_asked():
    assert FSMExecutor(F.trot([]), 2, T.DT, F.kinematics())._fused is None
    # built lazily: compiled at the first step
    assert FSMExecutor(F.trot([]), 2, T.DT, F.kinematics(), compile=True)._fused is not None


@pytest.mark.slow  # one inductor compile: ~15-40 s on the shared machine
def test_the_compiled_step_holds_the_pinned_trace():
    case, seed = "knee-poses-all-actions", 1  # every action kind, feedback every other step
    compiled = CompiledFSM.from_json(str(T.PINNED[f"{case}/compiled"]))
    want = {f: T.PINNED[f"{case}/{seed}/{f}"] for f in T.FIELDS}
    import torch

    got = T.run_trace(compiled, seed, recorded={k: torch.from_numpy(v) for k, v in want.items()},
                    compile=True)
    for field in T.FIELDS:
        g, w = got[field], want[field]
        bad = np.argwhere(~(np.abs(g - w) <= T.PRIOR_TOL)) if field == "prior" else \
            np.argwhere(g != w)
        assert bad.size == 0, f"{field} differs first at {bad[0].tolist()}"
