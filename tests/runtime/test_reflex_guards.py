"""Reflex semantics that hold up on a robot: trigger guards (airborne time, dwell, within),
"reached" against the command (target + feedback), the default step timeout (the frozen
state's ideal duration), retracted legs done on touchdown, and telemetry.

Trot at f = 2 Hz, dt = 0.025 s: T = 20 steps per cycle, extension lasts 0.34·T = 6.8 steps.
"""
from __future__ import annotations

import copy

import pytest
import torch

import runtime_fixtures as F
from pmfsm.runtime import FSMExecutor

DT, A, H = 0.025, 0.2, 0.05
HOME = F.joints([None] * 4)
AIR = F.contacts(False, True, True, False)  # FL, RR swing
FL_TOUCH = F.contacts(True, True, True, False)


def upstairs(**trigger):
    r = copy.deepcopy(F.UPSTAIRS)
    r["trigger"].update(trigger)
    return r


def make(*reflexes):
    return FSMExecutor(F.trot(list(reflexes)), 1, DT, F.kinematics())


def code(out):
    return out.features["reflex"].item()


def test_a_contact_needs_the_airborne_time_before_it():
    ex = make(upstairs(airborne=0.05))  # 2 control steps
    ex.step(F.rho(), AIR, HOME)  # 1 step off the ground
    assert code(ex.step(F.rho(), FL_TOUCH, HOME)) == 0  # a flicker, not a stair edge
    ex.step(F.rho(), AIR, HOME)
    ex.step(F.rho(), AIR, HOME)  # now 2 steps airborne
    assert code(ex.step(F.rho(), FL_TOUCH, HOME)) == 1


def test_the_event_must_last_the_dwell():
    ex = make(upstairs(dwell=3))
    ex.step(F.rho(), AIR, HOME)
    assert [code(ex.step(F.rho(), FL_TOUCH, HOME)) for _ in range(3)] == [0, 0, 1]


def test_within_tightens_at_targets_for_the_downstairs_trigger():
    dr = copy.deepcopy(F.DOWNSTAIRS)
    dr["trigger"].update(within=0.02, dwell=1)
    ex = make(dr)
    ext = F.ext_target(A, H)
    ex.step(F.rho(), AIR, HOME)
    ex.step(F.rho(), AIR, F.joints([ext, None, None, ext]))  # -> 0.retraction
    assert ex.state_names[ex.state.item()] == "0.retraction"
    ret = F.ret_target(A)
    near = (ret[0] + 0.05, ret[1])  # within δ = 0.1 of the target but not within 0.02
    assert code(ex.step(F.rho(), AIR, F.joints([near, None, None, near]))) == 0
    assert code(ex.step(F.rho(), AIR, F.joints([ret, None, None, ret]))) == 2


def test_reached_is_judged_against_target_plus_feedback():
    ex = make()
    ext = F.ext_target(A, H)
    fb = torch.zeros(1, 4, 2)
    fb[0, :, 0] = 0.15  # the policy adds 0.15 rad to every hip target (> δ = 0.1)
    ex.step(F.rho(), AIR, HOME, fb)
    out = ex.step(F.rho(), AIR, F.joints([ext, None, None, ext]), fb)
    assert ex.state_names[out.features["state"].item()] == "0.extension"  # not reached
    at_command = F.joints([(ext[0] + 0.15, ext[1]), None, None, (ext[0] + 0.15, ext[1])])
    out = ex.step(F.rho(), AIR, at_command, fb)
    assert ex.state_names[out.features["state"].item()] == "0.retraction"


def test_a_step_without_timeout_lasts_the_frozen_states_ideal_duration():
    ex = make(upstairs())  # its steps declare no timeout
    ex.step(F.rho(), AIR, HOME)
    rows = [ex.step(F.rho(), FL_TOUCH, HOME).features["reflex"].item()]  # fires
    rows += [ex.step(F.rho(), FL_TOUCH, HOME).features["reflex"].item() for _ in range(7)]
    # step 1 never reaches its targets: it ends after 0.34·T = 6.8 -> 7 steps, not 20
    assert ex.reflex_row.item() == 2  # the second step of the reflex
    assert rows == [1.0] * 8


def test_a_retracted_leg_is_done_when_it_touches_down():
    ex = make(upstairs())
    ex.step(F.rho(), AIR, HOME)
    ex.step(F.rho(), FL_TOUCH, HOME)  # UR: FL lifted, RR retracts
    assert ex.reflex_row.item() == 1
    fl = (F.ext_hip(A), F.knee_for_lift(F.ext_hip(A), H + 0.05))
    # FL at its lifted target, RR short of its retraction pose but on the ground
    ex.step(F.rho(), F.contacts(True, True, True, True), F.joints([fl, None, None, None]))
    assert ex.reflex_row.item() == 2  # step 1 done


def test_firings_and_time_in_each_reflex_are_counted_until_reset():
    ex = make(upstairs(), copy.deepcopy(F.DOWNSTAIRS))
    assert ex.reflexes.ids == ("upstairs", "downstairs")
    ex.step(F.rho(), AIR, HOME)
    for _ in range(3):
        ex.step(F.rho(), FL_TOUCH, HOME)
    assert ex.reflex_firings.tolist() == [[1.0, 0.0]]
    assert ex.reflex_steps_total.tolist() == [[3.0, 0.0]]
    ex.reset()
    assert ex.reflex_firings.sum() == 0 and ex.reflex_steps_total.sum() == 0
    assert ex.carry_lift.abs().sum() == 0


@pytest.mark.parametrize("n", [3])
def test_guards_are_per_robot_in_a_batch(n):
    ex = FSMExecutor(F.trot([upstairs(airborne=0.05)]), n, DT, F.kinematics())
    home = HOME.expand(n, 4, 3)
    ex.step(F.rho(n=n), AIR.expand(n, 4), home)
    # robot 0 touches after 1 airborne step, robots 1 and 2 stay up one more step
    ex.step(F.rho(n=n), torch.cat((FL_TOUCH, AIR, AIR)), home)
    out = ex.step(F.rho(n=n), torch.cat((AIR, FL_TOUCH, AIR)), home)
    assert out.features["reflex"].view(-1).tolist() == [0.0, 1.0, 0.0]
