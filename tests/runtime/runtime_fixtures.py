"""Hand-written CompiledFSM dicts and A1-like kinematics for the runtime tests.

The gait and reflex numbers here are the tests' own (not the stock specs'), chosen so the
expected targets can be computed by hand in the tests with `math`.
"""
from __future__ import annotations

import copy
import math

import torch

from pmfsm.dsl.compiled import CompiledFSM
from pmfsm.runtime import LegKinematics

QUAD = ("FL", "FR", "RL", "RR")
THIGH = CALF = 0.2
HIP0, KNEE0 = 0.9, -1.8
DEPTH = THIGH * math.cos(HIP0) + CALF * math.cos(HIP0 + KNEE0)  # H_nom = 0.4 cos 0.9
TOL = 0.05
DURATIONS = {"extension": 0.34, "retraction": 0.16, "support": 0.5}


def kinematics(num_legs: int = 4) -> LegKinematics:
    nominal = torch.tensor([[0.0, HIP0, KNEE0]] * num_legs)
    lower = torch.tensor([[-0.802851, -1.0472, -2.69653]] * num_legs)
    upper = torch.tensor([[0.802851, 4.18879, -0.916298]] * num_legs)
    return LegKinematics(THIGH, CALF, nominal, lower, upper)


def V(name):
    return ["var", name]


def N(x):
    return ["num", x]


# Test poses (per leg the same):
#   extension  hip = 0.9 - A,        lift = h
#   retraction hip = 0.9 - 0.5·A,    lift = 0
#   support    hip = 0.9 + 0.5·A,    knee = -1.8   (a knee pose, to exercise both kinds)
POSES = {
    "extension": {"hip": ["sub", N(HIP0), V("A")], "lift": V("h")},
    "retraction": {"hip": ["sub", N(HIP0), ["mul", N(0.5), V("A")]], "lift": N(0.0)},
    "support": {"hip": ["add", N(HIP0), ["mul", N(0.5), V("A")]], "knee": N(KNEE0)},
}


def ext_hip(A):
    return HIP0 - A


def ret_hip(A):
    return HIP0 - 0.5 * A


def sup_hip(A):
    return HIP0 + 0.5 * A


KNEE_RANGE = (-2.69653, -0.916298)  # the A1's knee limits (rad), as in kinematics() above


def knee_for_lift(hip, lift):
    """The architecture's IK, written out by hand, clamped to the knee's joint range."""
    z = -DEPTH + lift
    knee = -math.acos(max(-1.0, min(1.0, (-z - THIGH * math.cos(hip)) / CALF))) - hip
    return min(max(knee, KNEE_RANGE[0]), KNEE_RANGE[1])


def foot_z(hip, knee):
    return -THIGH * math.cos(hip) - CALF * math.cos(hip + knee)


def gait_dict(name: str, legs, rows, timeout: float = 2.0) -> dict:
    """A compiled gait from a matrix: rows of strings like "TSST" (T transfer, S support)."""
    states = []
    for i, row in enumerate(rows):
        swing = [leg for leg, c in zip(legs, row) if c == "T"]
        for half, exit_ in (("extension", "targets_reached"), ("retraction", "swing_contact")):
            nxt = f"{i}.retraction" if half == "extension" else f"{(i + 1) % len(rows)}.extension"
            states.append({
                "name": f"{i}.{half}", "row": i,
                "phases": {leg: (half if leg in swing else "support") for leg in legs},
                "exit": exit_, "next": nxt, "swing_legs": swing,
            })
    return {
        "gait": name, "legs": list(legs), "start": "0.extension", "states": states,
        "durations": dict(DURATIONS),
        "modulation": {"f": {"min": 1.0, "max": 3.0}, "A": {"min": 0.0, "max": 0.4},
                       "h": {"min": 0.0, "max": 0.1}},
        "feedback_scale": 0.2,
        "poses": {leg: copy.deepcopy(POSES) for leg in legs},
        "tolerance": TOL, "timeout": timeout, "source": f"{name}.test",
    }


TROT_ROWS = ("TSST", "STTS")  # FL+RR swing, then FR+RL
CRAWL_ROWS = ("TSSS", "SSST", "STSS", "SSTS")  # FL, RR, FR, RL
HEXAPOD = ("L1", "R1", "L2", "R2", "L3", "R3")
TRIPOD_ROWS = ("TSSTTS", "STTSST")  # L1 R2 L3, then R1 L2 R3

UPSTAIRS = {
    "id": "upstairs", "code": 1,
    "trigger": {"event": "contact", "state": "extension", "when": "before_targets"},
    "steps": [
        {"actions": [{"kind": "lift", "selector": {"kind": "self"}, "amount": 0.05},
                     {"kind": "retract", "selector": {"kind": "swing"}}],
         "exit": "targets_reached"},
        {"actions": [{"kind": "bend", "selector": {"kind": "legs", "legs": ["RL", "RR"]},
                      "amount": 0.03}],
         "exit": "targets_reached"},
    ],
    "resume": "retry",
}
DOWNSTAIRS = {
    "id": "downstairs", "code": 2,
    "trigger": {"event": "no_contact", "state": "retraction", "when": "at_targets"},
    "steps": [
        {"actions": [{"kind": "extend", "selector": {"kind": "self"}, "amount": 0.04},
                     {"kind": "lower_torso", "selector": {"kind": "all"}, "amount": 0.02}],
         "exit": "contact", "steps": 10},
    ],
    "resume": "continue",
}


def trot(reflexes=(), timeout: float = 2.0) -> CompiledFSM:
    data = gait_dict("trot", QUAD, TROT_ROWS, timeout)
    data["reflexes"] = [copy.deepcopy(r) for r in reflexes]
    return CompiledFSM.from_dict(data)


def crawl() -> CompiledFSM:
    return CompiledFSM.from_dict(gait_dict("crawl", QUAD, CRAWL_ROWS))


def tripod() -> CompiledFSM:
    return CompiledFSM.from_dict(gait_dict("tripod", HEXAPOD, TRIPOD_ROWS))


# ---- expected targets of the test poses, by hand --------------------------------------
def ext_target(A, h):
    return (ext_hip(A), knee_for_lift(ext_hip(A), h))


def ret_target(A, lift=0.0):
    return (ret_hip(A), knee_for_lift(ret_hip(A), lift))


def sup_target(A, lift=0.0):
    """Support pose (hip, knee = -1.8); with a lift offset the knee is re-solved from the
    foot height the pose gives (forward kinematics) plus the offset."""
    hip = sup_hip(A)
    if lift == 0.0:
        return (hip, KNEE0)
    return (hip, knee_for_lift(hip, foot_z(hip, KNEE0) + DEPTH + lift))


def joints(pairs, legs=4):
    """[1, L, 3] joint angles from (hip, knee) per leg (abduction 0); None = nominal."""
    rows = [[0.0, *(p if p is not None else (HIP0, KNEE0))] for p in pairs]
    assert len(rows) == legs
    return torch.tensor([rows])


def contacts(*flags):
    return torch.tensor([list(flags)], dtype=torch.bool)


def rho(f=2.0, A=0.2, h=0.05, n=1):
    return torch.tensor([[f, A, h]] * n)


def gain(distance, n, tol=TOL):
    return 1.0 if distance <= tol else 1.0 - (tol / distance) ** (1.0 / n)


def interpolate(p, e, entry, n, tol=TOL):
    """One step of the paper's interpolation for one joint, by hand."""
    return p + gain(abs(e - entry), n, tol) * (e - p)
