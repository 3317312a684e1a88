"""The stock specs (gaits/*.fsm, reflexes/*) compiled by pmfsm.dsl and run by the runtime.

Expected targets are computed here from the stock poses with plain `math` (a small AST
walk independent of pmfsm.runtime.expr) and the hand-written IK of runtime_fixtures, so
the tests follow the spec files when their numbers are retuned.
"""
from __future__ import annotations

import math
from pathlib import Path

import pytest
import torch

import runtime_fixtures as F
from pmfsm.dsl import compile_file
from pmfsm.runtime import FSMExecutor, TrajectoryGenerator, load_tg_spec, offsets_from_gait

REPO = Path(__file__).resolve().parents[2]
GAITS, REFLEXES = REPO / "gaits", REPO / "reflexes"
DT, A, H = 0.025, 0.2, 0.05
UR_DR = (REFLEXES / "upstairs.fsm", REFLEXES / "downstairs.fsm")
OPS = {"add": lambda a, b: a + b, "sub": lambda a, b: a - b, "mul": lambda a, b: a * b,
       "div": lambda a, b: a / b, "pow": lambda a, b: a**b}


def ev(expr, A=A, h=H, f=2.0):
    op = expr[0]
    if op == "num":
        return expr[1]
    if op == "var":
        return {"A": A, "h": h, "f": f}[expr[1]]
    if op == "neg":
        return -ev(expr[1], A, h, f)
    if op == "call":
        args = [ev(a, A, h, f) for a in expr[2]]
        return {"min": min, "max": max, "abs": abs, "sin": math.sin, "cos": math.cos,
                "sqrt": math.sqrt, "clip": lambda x, lo, hi: min(max(x, lo), hi)}[expr[1]](*args)
    return OPS[op](ev(expr[1], A, h, f), ev(expr[2], A, h, f))


POSES = compile_file(GAITS / "trot.fsm").poses["FL"]  # every stock leg has these poses


def pose(sub, extra_lift=0.0, A=A, h=H, poses=None):
    """(hip, knee) of a stock lift pose, the foot `extra_lift` m higher."""
    p = (poses or POSES)[sub]
    hip = ev(p.hip, A, h)
    assert p.lift is not None, "the stock poses give lifts"
    return hip, F.knee_for_lift(hip, ev(p.lift, A, h) + extra_lift)


def stock_ext(poses=None):
    return pose("extension", poses=poses)


def stock_ret(lift=0.0, poses=None):
    return pose("retraction", lift, poses=poses)


def stock_sup(lift=0.0, poses=None):
    return pose("support", lift, poses=poses)


def amount(compiled, code, step, kind):
    """The magnitude (m) of a stock reflex action, read from the compiled spec."""
    reflex = next(r for r in compiled.reflexes if r.code == code)
    return next(a.amount for a in reflex.steps[step].actions if a.kind == kind)


def make(path, reflexes=(), n=1):
    compiled = compile_file(path, reflexes=reflexes)
    return FSMExecutor(compiled, n, DT, F.kinematics(len(compiled.legs)))


def perfect_cycle(ex, cycles=2):
    """A robot that tracks every target exactly and touches down at the end of each
    retraction (feet up in s1/s2, down in s3). Returns the visited state names."""
    L, seen = len(ex.legs), []
    rho = F.rho(A=A, h=H)
    out = ex.step(rho, torch.ones(1, L, dtype=torch.bool), F.joints([None] * L, L))
    for _ in range(cycles * len(ex.state_names)):
        q = torch.nn.functional.pad(ex.last_target, (1, 0))  # joints at the targets
        sub = out.features["leg_states"][0]
        contact = (sub == 2).unsqueeze(0) | torch.tensor([[out.features["state"].item() % 2 == 1] * L])
        out = ex.step(rho, contact, q)
        seen.append(ex.state_names[out.features["state"].item()])
    return seen


@pytest.mark.parametrize("name, rows", [("trot", 2), ("pace", 2), ("bound", 2), ("crawl", 4),
                                        ("hexapod_tripod", 2)])
def test_stock_gaits_cycle_through_their_states(name, rows):
    ex = make(GAITS / f"{name}.fsm")
    expected = [f"{i}.{half}" for i in range(rows) for half in ("extension", "retraction")]
    expected = (expected[1:] + expected[:1]) * 2
    assert perfect_cycle(ex) == expected
    assert (ex.observe().features["reflex"] == 0).all()


def test_stock_trot_targets_are_the_spec_poses():
    ex = make(GAITS / "trot.fsm")
    ex.step(F.rho(A=A, h=H), F.contacts(False, True, True, False), F.joints([None] * 4))
    assert torch.allclose(ex.last_target[0, 0], torch.tensor(stock_ext()), atol=1e-5)
    assert torch.allclose(ex.last_target[0, 1], torch.tensor(stock_sup()), atol=1e-5)
    assert ex.tolerance == compile_file(GAITS / "trot.fsm").tolerance


def test_stock_upstairs_reflex_lifts_the_collided_leg_and_retries():
    ex = make(GAITS / "trot.fsm", UR_DR)
    home = F.joints([None] * 4)
    for _ in range(2):  # 0.05 s off the ground: the stock trigger's airborne guard
        ex.step(F.rho(), F.contacts(False, True, True, False), home)
    out = ex.step(F.rho(), F.contacts(False, True, True, True), home)  # RR hits a stair edge
    assert out.features["reflex"].tolist() == [[0.0]]  # one step of contact may be a flicker
    out = ex.step(F.rho(), F.contacts(False, True, True, True), home)  # dwell: 2 steps
    assert out.features["reflex"].tolist() == [[1.0]]
    lift, bend = amount(ex.compiled, 1, 0, "lift"), amount(ex.compiled, 1, 1, "bend")
    rr = pose("extension", lift)  # the collided leg lifted higher
    fl = stock_ret()  # the other extending leg retracts
    assert torch.allclose(ex.last_target[0, 3], torch.tensor(rr), atol=1e-5)
    assert torch.allclose(ex.last_target[0, 0], torch.tensor(fl), atol=1e-5)
    # step 1 reached -> step 2: bend the rear legs (RL support, RR)
    out = ex.step(F.rho(), F.contacts(False, True, True, True), F.joints([fl, None, None, rr]))
    assert out.features["reflex"].tolist() == [[1.0]]
    rl = stock_sup(lift=bend)
    rr2 = pose("extension", lift + bend)
    assert torch.allclose(ex.last_target[0, 2], torch.tensor(rl), atol=1e-5)
    assert torch.allclose(ex.last_target[0, 3], torch.tensor(rr2), atol=1e-5)
    out = ex.step(F.rho(), F.contacts(False, True, True, True), F.joints([None, None, rl, rr2]))
    assert out.features["reflex"].tolist() == [[0.0]]  # retry 0.extension
    assert ex.state_names[out.features["state"].item()] == "0.extension"
    # the retried extension keeps the lift and the bend until RR touches down
    assert torch.allclose(ex.last_target[0, 3], torch.tensor(rr2), atol=1e-5)


def test_stock_downstairs_reflex_extends_the_dangling_leg_then_goes_on():
    ex = make(GAITS / "trot.fsm", UR_DR)
    poses = ex.compiled.poses["FL"]
    extend, lower = amount(ex.compiled, 2, 0, "extend"), amount(ex.compiled, 2, 0, "lower_torso")
    ext = stock_ext(poses)
    ex.step(F.rho(), F.contacts(False, True, True, False), F.joints([None] * 4))
    ex.step(F.rho(), F.contacts(False, True, True, False), F.joints([ext, None, None, ext]))
    ret = stock_ret(poses=poses)
    out = ex.step(F.rho(), F.contacts(False, True, True, True), F.joints([ret, None, None, ret]))
    assert out.features["reflex"].tolist() == [[2.0]]
    assert torch.allclose(ex.last_target[0, 0], torch.tensor(stock_ret(-extend, poses)), atol=1e-5)
    for i in (1, 2):  # the stance legs bend: the torso goes down
        assert torch.allclose(ex.last_target[0, i], torch.tensor(stock_sup(lower, poses)), atol=1e-5)
    assert torch.allclose(ex.last_target[0, 3], torch.tensor(ret), atol=1e-5)
    out = ex.step(F.rho(), F.contacts(True, True, True, True), F.joints([None] * 4))
    assert out.features["reflex"].tolist() == [[0.0]]  # touched down: resume next
    assert ex.state_names[out.features["state"].item()] == "1.extension"


def test_yaml_and_fsm_reflex_specs_run_alike():
    a = make(GAITS / "trot.fsm", (REFLEXES / "upstairs.fsm",))
    b = make(GAITS / "trot.fsm", (REFLEXES / "upstairs.yaml",))
    gen = torch.Generator().manual_seed(5)
    for _ in range(40):
        c = torch.rand(1, 4, generator=gen) < 0.5
        q = torch.nn.functional.pad(a.last_target.nan_to_num(0.0, 0.0, 0.0), (1, 0))
        q = q + 0.05 * torch.randn(1, 4, 3, generator=gen)
        oa, ob = a.step(F.rho(), c, q), b.step(F.rho(), c, q)
        assert torch.equal(oa.targets, ob.targets)
        assert torch.equal(oa.features["reflex"], ob.features["reflex"])


def test_the_tg_takes_its_offsets_from_the_stock_crawl():
    crawl = compile_file(GAITS / "crawl.fsm")
    # rows S S T S / T S S S / S S S T / S T S S: RL, FL, RR, FR swing in turn
    assert offsets_from_gait(crawl) == {"FL": 0.25, "FR": 0.75, "RL": 0.0, "RR": 0.5}
    tg = TrajectoryGenerator(load_tg_spec(GAITS / "tg" / "from-gait.yaml"), 1, DT, F.kinematics(), gait=crawl)
    assert tg.step(F.rho()).targets.shape == (1, 4, 3)
