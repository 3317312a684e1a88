"""Reflexes on the hand-written trot: triggers, step actions on the targets, step exits,
resumes, several robots in different reflexes, ties, and a reflex that is neither UR nor
DR. Expected targets are worked out by hand (runtime_fixtures)."""
from __future__ import annotations

import copy

import pytest
import torch

import runtime_fixtures as F
from pmfsm.dsl.compiled import CompiledFSM
from pmfsm.runtime import FSMExecutor

DT, A, H = 0.025, 0.2, 0.05
NOM = (F.HIP0, F.KNEE0)
STAND = F.contacts(True, True, True, True)
FL_RR_AIR = F.contacts(False, True, True, False)


def make(reflexes=(F.UPSTAIRS, F.DOWNSTAIRS), n=1, compiled=None):
    return FSMExecutor(compiled or F.trot(list(reflexes)), n, DT, F.kinematics())


def leg(out, i):
    return out.targets[0, i, 1:].tolist()


def test_early_contact_in_extension_fires_the_upstairs_reflex_and_moves_the_targets():
    ex = make()
    home = F.joints([NOM] * 4)
    out = ex.step(F.rho(), STAND, home)  # feet still down at the start of s1: no reflex
    assert out.features["reflex"].tolist() == [[0.0]]
    p1 = out.targets[0, :, 1:].tolist()
    out = ex.step(F.rho(), FL_RR_AIR, home)  # FL, RR lift off
    assert out.features["reflex"].tolist() == [[0.0]]
    p2 = out.targets[0, :, 1:].tolist()
    # FL touches a stair edge before its targets: UR (code 1), self = FL
    out = ex.step(F.rho(), F.contacts(True, True, True, False), home)
    assert out.features["reflex"].tolist() == [[1.0]]
    assert out.features["state"].tolist() == [0]  # the FSM waits in 0.extension
    assert out.features["leg_states"].tolist() == [[0, 2, 2, 0]]
    # step 1: FL lifted 0.05 m higher; RR (the other extending leg) aims at its s2 pose;
    # both keep interpolating with the gain of their s1 entry (from home, n = 7)
    fl = (F.ext_hip(A), F.knee_for_lift(F.ext_hip(A), H + 0.05))
    rr = F.ret_target(A)
    for i, target in ((0, fl), (3, rr)):
        for j in range(2):
            expected = F.interpolate(p2[i][j], target[j], NOM[j], 7)
            assert out.targets[0, i, 1 + j].item() == pytest.approx(expected, abs=1e-6)
    for i in (1, 2):  # support legs untouched: their s3 pose
        expected = F.interpolate(p2[i][0], F.sup_hip(A), F.HIP0, 10)
        assert out.targets[0, i, 1].item() == pytest.approx(expected, abs=1e-6)
    assert p1 != p2
    p3 = out.targets[0, :, 1:].tolist()
    # step 1 exits when the legs it moves (FL, RR) reach their new targets; step 2 bends
    # the rear legs by 0.03 m (RL support pose + 0.03, RR retraction pose + 0.03)
    out = ex.step(F.rho(), F.contacts(True, True, True, False), F.joints([fl, None, None, rr]))
    assert out.features["reflex"].tolist() == [[1.0]]
    rl = F.sup_target(A, lift=0.03)
    rr2 = F.ret_target(A, lift=0.03)
    assert out.targets[0, 2, 2].item() == pytest.approx(
        F.interpolate(p3[2][1], rl[1], F.KNEE0, 10), abs=1e-6)
    assert out.targets[0, 3, 2].item() == pytest.approx(
        F.interpolate(p3[3][1], rr2[1], NOM[1], 7), abs=1e-6)
    assert out.targets[0, 0, 2].item() == pytest.approx(  # FL still lifted
        F.interpolate(p3[0][1], fl[1], NOM[1], 7), abs=1e-6)
    p4 = out.targets[0, :, 1:].tolist()
    # step 2 exits when RL and RR reach theirs; the reflex ends: retry 0.extension from its
    # entry, i.e. FL and RR re-enter s1 from where they are (gain from |e1 - p4|). The
    # reflex's lift and bend stay on each leg until it next enters support: FL aims 0.05 m
    # higher, RR 0.03 m (bent), RL keeps its bend while it stands
    out = ex.step(F.rho(), STAND, F.joints([None, None, rl, rr2]))
    assert out.features["reflex"].tolist() == [[0.0]]
    assert out.features["state"].tolist() == [0]
    e1 = {0: F.ext_target(A, H + 0.05), 3: F.ext_target(A, H + 0.03)}
    for i in (0, 3):
        for j in range(2):
            expected = F.interpolate(p4[i][j], e1[i][j], p4[i][j], 7)
            assert out.targets[0, i, 1 + j].item() == pytest.approx(expected, abs=1e-6)
    assert out.targets[0, 2, 2].item() == pytest.approx(
        F.interpolate(p4[2][1], rl[1], F.KNEE0, 10), abs=1e-6)
    assert ex.carry_lift[0].tolist() == pytest.approx([0.05, 0.0, 0.03, 0.03])
    # the retried state counts its steps afresh: 14 more blocked steps before the timeout
    blocked = (F.rho(), FL_RR_AIR, F.joints([NOM] * 4))
    names = [ex.step(*blocked).features["state"].item() for _ in range(14)]
    assert names == [0] * 13 + [1]


def test_a_contact_after_the_targets_are_reached_is_no_upstairs_trigger():
    ex = make()
    ext = F.ext_target(A, H)
    ex.step(F.rho(), FL_RR_AIR, F.joints([NOM] * 4))
    out = ex.step(F.rho(), F.contacts(True, True, True, False), F.joints([ext, None, None, ext]))
    assert out.features["reflex"].tolist() == [[0.0]]
    assert out.features["state"].tolist() == [1]  # on to retraction


def to_retraction(ex, n=1):
    ext = F.ext_target(A, H)
    air = FL_RR_AIR.expand(n, 4)
    ex.step(F.rho(n=n), air, F.joints([NOM] * 4).expand(n, 4, 3))
    out = ex.step(F.rho(n=n), air, F.joints([ext, None, None, ext]).expand(n, 4, 3))
    assert out.features["state"].tolist() == [1] * n
    return out


def test_a_dangling_leg_at_the_end_of_retraction_fires_the_downstairs_reflex():
    ex = make()
    p = to_retraction(ex).targets[0, :, 1:].tolist()
    ret = F.ret_target(A)
    # FL at its s2 targets with no contact (the ground is lower); RR touched down
    out = ex.step(F.rho(), F.contacts(False, True, True, True), F.joints([ret, None, None, ret]))
    assert out.features["reflex"].tolist() == [[2.0]]
    # FL extends 0.05 m... here the fixture's 0.04 m: lift -0.04 on its s2 pose; lower_torso
    # bends the support legs FR, RL by 0.02 m; RR (a swing leg) is left alone
    fl = F.ret_target(A, lift=-0.04)
    sup = F.sup_target(A, lift=0.02)
    p_entry_fl = F.interpolate(NOM[1], F.ext_target(A, H)[1], NOM[1], 7)  # knee after s1 step 1
    assert out.targets[0, 0, 2].item() == pytest.approx(
        F.interpolate(p[0][1], fl[1], p_entry_fl, 3), abs=1e-6)
    for i in (1, 2):
        assert out.targets[0, i, 2].item() == pytest.approx(
            F.interpolate(p[i][1], sup[1], F.KNEE0, 10), abs=1e-6)
    assert out.targets[0, 3, 2].item() == pytest.approx(
        F.interpolate(p[3][1], ret[1], p_entry_fl, 3), abs=1e-6)
    # FL touches down: the step exits; resume "continue": still 0.retraction, no reflex
    out = ex.step(F.rho(), STAND, F.joints([NOM] * 4))
    assert out.features["reflex"].tolist() == [[0.0]]
    assert out.features["state"].tolist() == [1]
    out = ex.step(F.rho(), STAND, F.joints([NOM] * 4))  # every swing leg in contact
    assert out.features["state"].tolist() == [2]


def test_a_reflex_step_times_out_after_its_steps_and_the_state_timeout_wins_a_refire():
    ex = make()
    to_retraction(ex)
    ret = F.ret_target(A)
    dangling = (F.rho(), F.contacts(False, True, True, True), F.joints([ret, None, None, ret]))
    codes = [ex.step(*dangling).features["reflex"].item() for _ in range(11)]
    assert codes == [2.0] * 10 + [0.0]  # the step's 10 steps, then it ends with no contact
    # 12 steps in 0.retraction by now (> 6.4): the state times out instead of re-firing
    out = ex.step(*dangling)
    assert out.features["reflex"].tolist() == [[0.0]]
    assert out.features["state"].tolist() == [2]


def test_robots_in_different_reflexes_at_once():
    ex = make(n=3)
    home = F.joints([NOM] * 4).expand(3, 4, 3)
    ex.step(F.rho(n=3), STAND.expand(3, 4), home)
    ex.step(F.rho(n=3), FL_RR_AIR.expand(3, 4), home)
    ext, ret = F.ext_target(A, H), F.ret_target(A)
    # robot 0: RR hits something (UR, self = RR); robot 1 reaches its s1 targets;
    # robot 2 keeps extending
    c = torch.tensor([[False, True, True, True], [False, True, True, False], [False, True, True, False]])
    q = torch.cat([F.joints([NOM] * 4), F.joints([ext, None, None, ext]), F.joints([NOM] * 4)])
    out = ex.step(F.rho(n=3), c, q)
    assert out.features["reflex"][:, 0].tolist() == [1.0, 0.0, 0.0]
    assert out.features["state"].tolist() == [0, 1, 0]
    # robot 1's FL dangles at its s2 target: DR; robot 0 stays in UR step 1
    c = torch.tensor([[False, True, True, True], [False, True, True, True], [False, True, True, False]])
    q = torch.cat([F.joints([NOM] * 4), F.joints([ret, None, None, ret]), F.joints([NOM] * 4)])
    out = ex.step(F.rho(n=3), c, q)
    assert out.features["reflex"][:, 0].tolist() == [1.0, 2.0, 0.0]
    # robot 0's lifted leg is RR (self), and FL is the retracted one
    rr_lifted = F.knee_for_lift(F.ext_hip(A), H + 0.05)
    assert abs(ex.last_target[0, 3, 1].item() - rr_lifted) < 1e-5
    assert abs(ex.last_target[0, 0, 0].item() - F.ret_hip(A)) < 1e-6


def test_lowest_code_then_lowest_leg_wins_a_tie():
    ext_any = lambda code, lift: {  # noqa: E731
        "id": f"r{code}", "code": code,
        "trigger": {"event": "no_contact", "state": "extension", "when": "any"},
        "steps": [{"actions": [{"kind": "lift", "selector": {"kind": "self"}, "amount": lift}],
                   "exit": "steps", "steps": 3}],
        "resume": "continue",
    }
    ex = make(reflexes=[ext_any(7, 0.01), ext_any(3, 0.06)])
    out = ex.step(F.rho(), FL_RR_AIR, F.joints([NOM] * 4))  # FL and RR both fire both
    assert out.features["reflex"].tolist() == [[3.0]]
    fl_target = F.knee_for_lift(F.ext_hip(A), H + 0.06)
    assert ex.last_target[0, 0, 1].item() == pytest.approx(fl_target, abs=1e-5)
    assert ex.last_target[0, 3, 1].item() == pytest.approx(F.ext_target(A, H)[1], abs=1e-5)


def test_any_compiled_reflex_runs_hold_swing_and_resume_next():
    reflex = {
        "id": "brace", "code": 5,
        "trigger": {"event": "contact", "state": "extension", "when": "any"},
        "steps": [
            {"actions": [{"kind": "hold", "selector": {"kind": "stance"}},
                         {"kind": "swing", "selector": {"kind": "self"}, "amount": -0.1}],
             "exit": "steps", "steps": 2},
            {"actions": [{"kind": "lift", "selector": {"kind": "others"}, "amount": 0.02}],
             "exit": "steps", "steps": 1},
        ],
        "resume": "next",
    }
    ex = make(reflexes=[reflex])
    home = F.joints([NOM] * 4)
    ex.step(F.rho(), FL_RR_AIR, home)
    p = ex.observe().targets[0, :, 1:].clone()
    out = ex.step(F.rho(), F.contacts(False, True, True, True), home)  # RR touches: fires
    assert out.features["reflex"].tolist() == [[5.0]]
    # support legs FR, RL hold the target they had; RR swings its hip 0.1 rad forward
    assert torch.equal(out.targets[0, 1:3, 1:], p[1:3])
    rr_hip = F.ext_hip(A) - 0.1
    assert ex.last_target[0, 3, 0].item() == pytest.approx(rr_hip, abs=1e-6)
    assert ex.last_target[0, 3, 1].item() == pytest.approx(F.knee_for_lift(rr_hip, H), abs=1e-5)
    out = ex.step(F.rho(), STAND, home)
    assert torch.equal(out.targets[0, 1:3, 1:], p[1:3])
    out = ex.step(F.rho(), STAND, home)  # step 2: the others (FL, FR, RL) lifted 0.02 m
    assert out.features["reflex"].tolist() == [[5.0]]
    assert ex.last_target[0, 0, 1].item() == pytest.approx(
        F.knee_for_lift(F.ext_hip(A), H + 0.02), abs=1e-5)
    out = ex.step(F.rho(), STAND, home)  # done after 1 step: resume next -> 0.retraction
    assert out.features["reflex"].tolist() == [[0.0]]
    assert out.features["state"].tolist() == [1]


def test_reflex_tables_tolerate_a_spec_round_trip():
    compiled = F.trot([F.UPSTAIRS, F.DOWNSTAIRS])
    again = CompiledFSM.from_json(compiled.to_json())
    a, b = make(compiled=compiled), make(compiled=again)
    for _ in range(3):
        assert torch.equal(a.step(F.rho(), FL_RR_AIR, F.joints([NOM] * 4)).targets,
                           b.step(F.rho(), FL_RR_AIR, F.joints([NOM] * 4)).targets)
    assert copy.deepcopy(compiled) == compiled


def test_a_reflex_fires_once_per_visit_so_a_leg_that_keeps_colliding_cannot_freeze_the_fsm():
    ex = make()
    home = F.joints([NOM] * 4)
    fl_hits = F.contacts(True, True, True, False)
    ex.step(F.rho(), FL_RR_AIR, home)
    codes = [ex.step(F.rho(), fl_hits, home).features["reflex"].item()]  # UR fires
    # the UR steps time out (no steps field: timeout·T·d = 13.6, so 14 steps each), then
    # retry; FL lifts off and hits again: no second UR in this visit, the state times out
    for _ in range(60):
        out = ex.step(F.rho(), FL_RR_AIR, home)
        out = ex.step(F.rho(), fl_hits, home)
        codes.append(out.features["reflex"].item())
        if out.features["state"].item() != 0:
            break
    assert codes[0] == 1.0 and 0.0 in codes
    assert codes.index(0.0) < len(codes) - 1 and set(codes[codes.index(0.0):]) == {0.0}
    assert out.features["state"].tolist() == [1]  # 0.extension ended by its timeout
    # a new visit of an extension state may fire UR again
    ex.step(F.rho(), STAND, F.joints([F.ret_target(A), None, None, F.ret_target(A)]))
    ex.step(F.rho(), F.contacts(True, False, False, True), home)
    out = ex.step(F.rho(), F.contacts(True, True, False, True), home)  # FR hits in 1.extension
    assert out.features["reflex"].tolist() == [[1.0]]
