"""The FSM executor's outputs on a fixed random input sequence, pinned.

`executor_trace.npz` holds, for each case, the CompiledFSM (as JSON, so later edits of the
stock specs or the test fixtures do not move the pin), the batch size and, per control
step, what the executor returned: the (hip, knee) prior targets [N, L, 2] (rad), the leg
sub-states, the active reflex code and the FSM state, and at the end the reflex telemetry.
The inputs are regenerated from a seed (Python's `random`, stable across versions) and
from the *recorded* outputs of the step before (joint angles near the last targets,
contacts likelier on support legs), so a difference shows at the step that caused it.
Robots are reset at random steps (and all at once, once). Every reflex action kind,
trigger guards, knee and lift poses, feedback and none are exercised.

Recorded on the CPU. The float outputs of cos/acos/exp/log come from libm and SIMD kernels
that differ in the last bit between CPUs, even between two whose vector unit
(`torch.backends.cpu.get_cpu_capability()`) is the same (an AVX512 AMD CPU of another
family differed by 1 ulp, 1.2e-7 rad, issue 38), so the targets are always compared to
PRIOR_TOL rad and only the discrete outputs (sub-states, reflex codes, FSM states,
telemetry counts) exactly. Re-record only for an intended change of behaviour:

    python tests/runtime/test_executor_trace.py --record
"""
from __future__ import annotations

import json
import random
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import runtime_fixtures as F  # noqa: E402
from pmfsm.dsl.compiled import CompiledFSM  # noqa: E402
from pmfsm.runtime import FSMExecutor  # noqa: E402

TRACE = HERE / "executor_trace.npz"
REPO = HERE.parents[1]
DT = 0.025  # s, the env's control period
N, STEPS = 6, 120
BRACE = {  # hold and swing, the two actions the stock reflexes do not use
    "id": "brace", "code": 3,
    "trigger": {"event": "contact", "state": "retraction", "when": "any", "dwell": 2},
    "steps": [{"actions": [{"kind": "hold", "selector": {"kind": "stance"}},
                           {"kind": "swing", "selector": {"kind": "self"}, "amount": -0.1}],
               "exit": "steps", "steps": 3},
              {"actions": [{"kind": "lift", "selector": {"kind": "others"}, "amount": 0.02}],
               "exit": "targets_reached", "steps": 4}],
    "resume": "next",
}


def _cases() -> dict[str, CompiledFSM]:
    """The FSMs the trace was recorded with (used only by --record)."""
    from pmfsm.dsl import compile_file

    stock = [REPO / "reflexes" / "upstairs.fsm", REPO / "reflexes" / "downstairs.fsm"]
    return {
        "stock-trot": compile_file(REPO / "gaits" / "trot.fsm"),
        "stock-trot-reflexes": compile_file(REPO / "gaits" / "trot.fsm", reflexes=stock),
        "knee-poses-all-actions": F.trot([F.UPSTAIRS, F.DOWNSTAIRS, BRACE]),
    }


def _inputs(rng: random.Random, compiled: CompiledFSM, prev: dict, t: int, with_feedback: bool):
    """rho [N, 3], contacts [N, L], joint_pos [N, L, 3], feedback, reset mask for step t,
    from the seeded `rng` and the outputs `prev` of step t - 1."""
    L = len(compiled.legs)
    m = compiled.modulation
    rho = [[rng.uniform(m[k].min, m[k].max) for k in ("f", "A", "h")] for _ in range(N)]
    sub, target = prev["leg_states"], prev["prior"]
    contacts, joints = [], []
    for i in range(N):
        # support legs mostly touch, swinging legs mostly do not
        contacts.append([rng.random() < (0.9 if sub[i][j] == 2 else 0.3) for j in range(L)])
        near = rng.random() < 0.6  # this robot tracks its targets (targets reached)
        spread = 0.03 if near else 0.3
        joints.append([[0.0] + [float(target[i][j][k]) + rng.uniform(-spread, spread)
                                for k in range(2)] for j in range(L)])
    feedback = None
    if with_feedback and t % 2:
        feedback = torch.tensor([[[rng.uniform(-0.04, 0.04) for _ in range(2)] for _ in range(L)]
                                 for _ in range(N)])
    reset = [rng.random() < 0.03 for _ in range(N)]
    return (torch.tensor(rho), torch.tensor(contacts), torch.tensor(joints), feedback,
            torch.tensor(reset))


def run_trace(compiled: CompiledFSM, seed: int, recorded: dict | None = None,
              compile: bool = False) -> dict:
    """The executor's outputs per step; inputs follow `recorded` (the pinned trace) when
    given, else the outputs of this run itself (recording). compile: the torch.compile'd
    step (pmfsm.runtime.fused)."""
    ex = FSMExecutor(compiled, N, DT, F.kinematics(len(compiled.legs)), compile=compile)
    rng = random.Random(seed)
    first = ex.initial_features()
    prev = {"leg_states": first["leg_states"].tolist(),
            "prior": ex.observe().targets[..., 1:3].tolist()}
    out: dict[str, list] = {"prior": [], "leg_states": [], "reflex": [], "state": [],
                            "abduction_ok": []}
    nominal_abduction = F.kinematics(len(compiled.legs)).nominal[:, 0]
    for t in range(STEPS):
        rho, contacts, joints, feedback, reset = _inputs(rng, compiled, prev, t, seed % 2 == 1)
        if t == STEPS // 2:
            ex.reset()
        elif reset.any():
            ex.reset(reset)
        step = ex.step(rho, contacts, joints, feedback)
        out["prior"].append(step.targets[..., 1:3].clone())
        out["abduction_ok"].append(bool(torch.allclose(  # held at nominal (to PRIOR_TOL rad)
            step.targets[..., 0], nominal_abduction.expand(N, -1), rtol=0.0, atol=PRIOR_TOL)))
        for name in ("leg_states", "reflex", "state"):
            out[name].append(step.features[name].clone())
        source = recorded if recorded is not None else {k: out[k] for k in ("leg_states", "prior")}
        prev = {"leg_states": source["leg_states"][t].tolist(), "prior": source["prior"][t].tolist()}
    result = {k: torch.stack(v).numpy() for k, v in out.items() if k != "abduction_ok"}
    result["abduction_ok"] = np.array(out["abduction_ok"])
    result["reflex_firings"] = ex.reflex_firings.numpy().copy()
    result["reflex_steps_total"] = ex.reflex_steps_total.numpy().copy()
    return result


FIELDS = ("prior", "leg_states", "reflex", "state", "reflex_firings", "reflex_steps_total")
PRIOR_TOL = 1e-5  # rad: ~80 ulp of a 1 rad float32 target, far below any behaviour change
SEEDS = (0, 1)  # seed 1: with feedback every other step


def record() -> None:
    arrays: dict[str, np.ndarray] = {}  # no CPU label: the floats are compared to PRIOR_TOL anyway
    for name, compiled in _cases().items():
        arrays[f"{name}/compiled"] = np.array(compiled.to_json(indent=None))
        for seed in SEEDS:
            trace = run_trace(compiled, seed)
            assert trace["abduction_ok"].all()
            for field in FIELDS:
                arrays[f"{name}/{seed}/{field}"] = trace[field]
            codes = np.unique(trace["reflex"]).tolist()
            print(f"{name} seed {seed}: reflex codes seen {codes}, "
                  f"distinct FSM states {len(np.unique(trace['state']))}")
    np.savez_compressed(TRACE, **arrays)
    print(f"wrote {TRACE} ({TRACE.stat().st_size} bytes)")


def _pinned():
    with np.load(TRACE, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}


PINNED = _pinned() if TRACE.exists() else {}
CASES = sorted({k.split("/")[0] for k in PINNED if "/" in k})


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("case", CASES)
def test_executor_outputs_match_the_pinned_trace(case, seed):
    compiled = CompiledFSM.from_json(str(PINNED[f"{case}/compiled"]))
    want = {f: PINNED[f"{case}/{seed}/{f}"] for f in FIELDS}
    got = run_trace(compiled, seed, recorded={k: torch.from_numpy(v) for k, v in want.items()})
    assert got["abduction_ok"].all()
    for field in FIELDS:
        g, w = got[field], want[field]
        assert g.shape == w.shape and g.dtype == w.dtype, field
        if field == "prior":  # libm/SIMD floats: a tolerance, whatever the capability says
            bad = np.argwhere(~(np.abs(g - w) <= PRIOR_TOL))  # a NaN is a difference too
        else:
            bad = np.argwhere(g != w)
        assert bad.size == 0, f"{case} seed {seed}: {field} differs first at index {bad[0].tolist()}"


def test_the_trace_exercises_reflexes_and_transitions():
    """The pin means something: reflexes fire, states change, robots are reset."""
    assert len(CASES) == 3
    for case in CASES:
        for seed in SEEDS:
            state = PINNED[f"{case}/{seed}/state"]
            assert len(np.unique(state)) >= 4, case
            compiled = CompiledFSM.from_json(str(PINNED[f"{case}/compiled"]))
            codes = set(np.unique(PINNED[f"{case}/{seed}/reflex"]).tolist())
            assert codes == {0.0} | {float(r.code) for r in compiled.reflexes}, (case, seed)


if __name__ == "__main__":
    if sys.argv[1:] == ["--record"]:
        record()
    else:
        sys.exit("usage: python tests/runtime/test_executor_trace.py --record")
