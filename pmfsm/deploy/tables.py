"""The exported FSM table (fsm.json) -> numpy tables for one robot.

The twins of pmfsm.runtime.states.StateTables, pmfsm.runtime.reflexes.ReflexTables and
pmfsm.runtime.poses.PoseTable, built from the JSON the way those are built from a
CompiledFSM (same row/key layout, same float32 values), without the batch dimension.
Legs are in the table's order, which `pmfsm export` bound to the robot's.
"""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from pmfsm.deploy.expr import ExprBank

SUB_STATES = ("extension", "retraction", "support")
SUB_CODE = {name: i for i, name in enumerate(SUB_STATES)}
LIFT, HIP, RETRACT, HOLD = range(4)
ACTION_EFFECTS = {  # kind -> (lift coef per unit amount, hip coef, retract, hold)
    "lift": (1.0, 0.0, 0.0, 0.0), "extend": (-1.0, 0.0, 0.0, 0.0),
    "bend": (1.0, 0.0, 0.0, 0.0), "lower_torso": (1.0, 0.0, 0.0, 0.0),
    "swing": (0.0, 1.0, 0.0, 0.0), "retract": (0.0, 0.0, 1.0, 0.0),
    "hold": (0.0, 0.0, 0.0, 1.0),
}
f32 = np.float32


def state_tables(fsm: dict, match: np.ndarray | None) -> SimpleNamespace:
    legs, states, d = fsm["legs"], fsm["states"], fsm["durations"]
    index = {s["name"]: i for i, s in enumerate(states)}
    phase = np.array([[SUB_CODE[s["phases"][leg]] for leg in legs] for s in states], np.int64)
    timeout = float(fsm["timeout"])
    return SimpleNamespace(
        phase=phase,  # [S, L]
        not_swing=phase == SUB_CODE["support"],  # [S, L]
        on_targets=np.array([s["exit"] == "targets_reached" for s in states]),  # [S]
        next=np.array([index[s["next"]] for s in states], np.int64),
        limit_per_T=np.array([timeout * (d["extension"] if s["exit"] == "targets_reached"
                                         else d["retraction"]) for s in states], f32),
        d_sub=np.array([d[sub] for sub in SUB_STATES], f32),
        start=index[fsm["start"]],
        match=match,  # [S, R·L] or None
    )


class PoseTable:
    """(hip, knee) targets [L, 2] of every leg in a given sub-state at ρ, clamped to the
    joint limits (pmfsm.runtime.poses.PoseTable for one robot)."""

    def __init__(self, fsm: dict, thigh: float, calf: float, depth: list[float],
                 lower: np.ndarray, upper: np.ndarray):
        hips, seconds, is_lift = [], [], []
        for leg, leg_depth in zip(fsm["legs"], depth):
            row = []
            for sub in SUB_STATES:
                pose = fsm["poses"][leg][sub]
                hips.append(pose["hip"])
                if pose.get("lift") is not None:  # -z/l2 = (H_nom - lift)/l2
                    seconds.append(["div", ["sub", ["num", leg_depth], pose["lift"]], ["num", calf]])
                else:
                    seconds.append(pose["knee"])
                row.append(pose.get("lift") is not None)
            is_lift.append(row)
        self.L = len(fsm["legs"])
        self.bank = ExprBank(hips + seconds)
        self.uses_body = self.bank.uses_body  # some pose reads roll or pitch
        self.is_lift = np.array(is_lift, dtype=bool)  # [L, 3]
        self.all_lift = bool(self.is_lift.all())
        self.ratio, self.inv_calf = f32(thigh / calf), f32(1.0 / calf)
        self.lower, self.upper = lower[:, 1:3], upper[:, 1:3]  # [L, 2]
        self._legs = np.arange(self.L)
        self._out = np.empty((self.L, 2), f32)
        self._picks: dict[tuple, tuple] = {}  # pose index per leg -> flat indices into the bank

    def _pick(self, pose_index: tuple) -> tuple:
        """(hip indices [L], second indices [L], is_lift [L] or None) of the bank's [2·L·3]
        values for these per-leg sub-states: built once per pattern (at most 3^L)."""
        pick = self._picks.get(pose_index)
        if pick is None:
            index = self._legs * 3 + np.asarray(pose_index, np.int64)
            is_lift = None if self.all_lift else self.is_lift[self._legs, list(pose_index)]
            pick = self._picks[pose_index] = (index, index + 3 * self.L, is_lift)
        return pick

    def targets(self, rho, pose_index, lift_offset=None, hip_offset=None, body=None) -> np.ndarray:
        """pose_index [L]: each leg's sub-state (0/1/2; a tuple is fastest); lift_offset,
        hip_offset [L] (m, rad) or None; body [2] rad: the trunk's (roll, pitch), read only
        when a pose does (None: 0). Each of these ops is the one the torch runtime does, in
        float32, in its order; a step is ~20 numpy calls on [L] arrays."""
        if not isinstance(pose_index, tuple):
            pose_index = tuple(np.asarray(pose_index).tolist())
        if self.uses_body:
            body = np.zeros(2, f32) if body is None else np.asarray(body, f32)
            rho = np.concatenate((np.asarray(rho, f32), body))  # [5]: the bank's input
        values = self.bank(rho)  # [2·L·3]: (hip | -z/l2 or knee) x leg x sub-state
        hip_index, second_index, is_lift = self._pick(pose_index)
        hip0 = values.take(hip_index)
        second = values.take(second_index)  # -z/l2 or the knee
        hip = hip0 if hip_offset is None else hip0 + hip_offset
        if self.all_lift:
            depth_term = second
        else:  # -z/l2 of a knee pose by forward kinematics
            fk = np.cos(hip0 + second) + self.ratio * np.cos(hip0)
            depth_term = np.where(is_lift, second, fk)
        if lift_offset is not None:
            depth_term = depth_term - self.inv_calf * lift_offset
        cos_rel = np.minimum(np.maximum(depth_term - self.ratio * np.cos(hip), f32(-1.0)), f32(1.0))
        knee = -np.arccos(cos_rel) - hip
        if not self.all_lift:
            keep = ~is_lift if lift_offset is None else ~is_lift & (lift_offset == 0)
            knee = np.where(keep, second, knee)
        out = self._out
        out[:, 0], out[:, 1] = hip, knee
        return np.minimum(np.maximum(out, self.lower), self.upper)


def _selected(selector: dict, legs, self_leg, swing) -> list[bool]:
    kind = selector["kind"]
    out = []
    for leg in legs:
        me = leg == self_leg
        out.append({"self": me, "others": not me, "swing": leg in swing and not me,
                    "stance": leg not in swing and not me, "all": True,
                    "legs": leg in selector.get("legs", ())}[kind])
    return out


def _step_modifiers(step, s, key, legs, self_leg, swing, t) -> None:
    """The cumulative modifiers of reflex step s at key (row q, state j, self leg me)."""
    q, j, me = key
    L = len(legs)
    cumulative = t.modifiers[q - 1, j, me].copy() if s > 0 else np.zeros((L, 4), f32)
    for action in step["actions"]:
        kind = action["kind"]
        picked = _selected(action["selector"], legs, self_leg, swing)
        lift, hip, ret, hold = ACTION_EFFECTS[kind]
        amount = float(action.get("amount", 0.0))
        for i, leg in enumerate(legs):
            if not picked[i] or (kind == "lower_torso" and leg in swing):
                continue
            t.moved[q, j, me, i] = True
            cumulative[i, LIFT] += lift * amount
            cumulative[i, HIP] += hip * amount
            cumulative[i, RETRACT] = max(cumulative[i, RETRACT], ret)
            cumulative[i, HOLD] = max(cumulative[i, HOLD], hold)
            t.hold_start[q, j, me, i] |= bool(hold)
    t.modifiers[q, j, me] = cumulative
    if step["exit"] == "targets_reached":
        t.exit_free[q, j, me, :, 0] = ~t.moved[q, j, me]
    elif step["exit"] == "contact":
        t.exit_free[q, j, me, me, 1] = False
    else:
        t.exit_free[q, j, me, :, 2] = False


def reflex_tables(fsm: dict, dt: float) -> SimpleNamespace | None:
    """Tables of the reflexes (None without any); dt (s): the control period."""
    if not fsm.get("reflexes"):
        return None
    legs, states = list(fsm["legs"]), fsm["states"]
    reflexes = sorted(fsm["reflexes"], key=lambda r: r["code"])
    R, L, F = len(reflexes), len(legs), len(states)
    S = max([len(r["steps"]) for r in reflexes] + [1])
    Q = 1 + R * S
    limit, next_row, code = [math.inf] + [0.0] * (Q - 1), [0] * Q, [0.0] * Q
    end_retry, end_next = [False] * Q, [False] * Q
    t = SimpleNamespace(modifiers=np.zeros((Q, F, L, L, 4), f32),
                        moved=np.zeros((Q, F, L, L), bool),
                        exit_free=np.ones((Q, F, L, L, 3), bool),
                        hold_start=np.zeros((Q, F, L, L), bool))
    t.exit_free[0, ..., 2] = False
    for r, reflex in enumerate(reflexes):
        for s, step in enumerate(reflex["steps"]):
            q = 1 + r * S + s
            last = s == len(reflex["steps"]) - 1
            limit[q], next_row[q] = float(step.get("steps", 0)), 0 if last else q + 1
            end_retry[q] = last and reflex["resume"] == "retry"
            end_next[q] = last and reflex["resume"] == "next"
            code[q] = float(reflex["code"])
            for j, state in enumerate(states):
                for me, self_leg in enumerate(legs):
                    _step_modifiers(step, s, (q, j, me), legs, self_leg,
                                    set(state["swing_legs"]), t)
    K = Q * F * L
    m = t.modifiers
    out = SimpleNamespace(
        count=R, max_steps=S, ids=tuple(r["id"] for r in reflexes),
        match=np.array([[states[j]["phases"][leg] == rf["trigger"]["state"]
                         for rf in reflexes for leg in legs] for j in range(F)], bool),
        first_row=np.array([1 + r * S for r in range(R) for _ in legs], np.int64),
        fired_leg=np.array([i for _ in range(R) for i in range(L)], np.int64),
        limit=np.array(limit, f32), next_row=np.array(next_row, np.int64),
        code=np.array(code, f32),
        lift=m[..., LIFT].reshape(K, L), hip=m[..., HIP].reshape(K, L),
        retract=(m[..., RETRACT] > 0.5).reshape(K, L), hold=(m[..., HOLD] > 0.5).reshape(K, L),
        exit_free=t.exit_free.reshape(K, L, 3), hold_start=t.hold_start.reshape(K, L),
        uses_lift=bool(m[..., LIFT].any()), uses_hip=bool(m[..., HIP].any()),
        uses_retract=bool(m[..., RETRACT].any()), uses_hold=bool(m[..., HOLD].any()),
        in_reflex=np.arange(Q) > 0, has_limit=np.array(limit) > 0,
        end_retry=np.array(end_retry), end_next=np.array(end_next),
        last=np.array([q > 0 and nxt == 0 for q, nxt in enumerate(next_row)]),
    )
    _triggers(out, reflexes, float(fsm["tolerance"]), dt)
    return out


def _triggers(out, reflexes, tolerance: float, dt: float) -> None:
    rows, threshold, flip, free = [], [], [], []
    for r in reflexes:
        trig = r["trigger"]
        contact = trig["event"] == "contact"
        within = f32(trig.get("within", 0.0) or tolerance)
        min_air = max(1.0, math.ceil(float(trig.get("airborne", 0.0)) / dt - 1e-6))
        rows += [0 if contact else 1, 2, 3]
        threshold += [f32(float(trig.get("dwell", 1))), f32(min_air), -within]
        flip += [False, False, trig["when"] == "before_targets"]
        free += [False, not contact, trig["when"] == "any"]
    out.cond_rows = np.array(rows, np.int64)
    out.cond_threshold = np.array(threshold, f32).reshape(-1, 1)  # [3R, 1]
    out.cond_flip = np.array(flip, bool).reshape(-1, 1)
    out.cond_free = np.array(free, bool).reshape(-1, 1)
