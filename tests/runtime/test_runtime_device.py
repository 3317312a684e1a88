"""Device-agnostic and batched: the step and reset run on the "meta" device, which has no
data, so any `.item()`, data-dependent shape or stray CPU buffer in them would raise; on a
CUDA machine the results match the CPU's."""
from __future__ import annotations

from pathlib import Path

import pytest
import torch

import runtime_fixtures as F
from pmfsm.runtime import ActionMap, FSMExecutor, TrajectoryGenerator, load_tg_spec

TG_SPEC = Path(__file__).resolve().parents[2] / "gaits" / "tg" / "trot.yaml"
KNEE_AND_HOLD = {
    "id": "brace", "code": 4,
    "trigger": {"event": "contact", "state": "extension", "when": "any"},
    "steps": [{"actions": [{"kind": "hold", "selector": {"kind": "stance"}},
                           {"kind": "swing", "selector": {"kind": "self"}, "amount": -0.1}],
               "exit": "steps", "steps": 2}],
    "resume": "next",
}


def inputs(n, device, seed=0, steps=30):
    gen = torch.Generator().manual_seed(seed)
    out = []
    for _ in range(steps):
        rho = torch.tensor([1.0, 0.0, 0.0]) + torch.rand(n, 3, generator=gen) * torch.tensor([2.0, 0.4, 0.1])
        c = torch.rand(n, 4, generator=gen) < 0.5
        q = F.kinematics().nominal + 0.15 * torch.randn(n, 4, 3, generator=gen)
        out.append((rho.to(device), c.to(device), q.to(device)))
    return out


def test_step_and_reset_need_no_data_on_the_device():
    meta = torch.device("meta")
    ex = FSMExecutor(F.trot([F.UPSTAIRS, F.DOWNSTAIRS, KNEE_AND_HOLD]), 8, 0.025, F.kinematics(), device=meta)
    rho, c, q = (torch.zeros(8, 3), torch.zeros(8, 4, dtype=torch.bool), torch.zeros(8, 4, 3))
    out = ex.step(rho.to(meta), c.to(meta), q.to(meta))
    assert out.targets.device == meta and out.targets.shape == (8, 4, 3)
    assert all(v.device == meta for v in out.features.values())
    ex.reset(torch.zeros(8, dtype=torch.bool, device=meta))
    tg = TrajectoryGenerator(load_tg_spec(TG_SPEC), 8, 0.025, F.kinematics(), device=meta)
    assert tg.step(rho.to(meta)).targets.device == meta
    tg.reset(torch.zeros(8, dtype=torch.bool, device=meta))
    am = ActionMap({"f": (1, 3), "A": (0, 0.4), "h": (0, 0.1)}, 0.2, F.kinematics(), device=meta)
    rho2, u_fb = am.split(torch.zeros(8, 11, device=meta))
    assert am.compose(out.targets, u_fb).device == meta


@pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device")
def test_cuda_matches_cpu():
    compiled = F.trot([F.UPSTAIRS, F.DOWNSTAIRS, KNEE_AND_HOLD])
    cpu = FSMExecutor(compiled, 16, 0.025, F.kinematics())
    gpu = FSMExecutor(compiled, 16, 0.025, F.kinematics(), device="cuda")
    for (rho, c, q), (rg, cg, qg) in zip(inputs(16, "cpu"), inputs(16, "cuda")):
        a, b = cpu.step(rho, c, q), gpu.step(rg, cg, qg)
        assert torch.allclose(a.targets, b.targets.cpu(), atol=1e-5)
        assert torch.equal(a.features["state"], b.features["state"].cpu())
        assert torch.equal(a.features["reflex"], b.features["reflex"].cpu())
