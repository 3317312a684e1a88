"""The FSM executor (gait + reflexes) for ONE robot, in numpy, from the exported table.

The twin of pmfsm.runtime.executor.FSMExecutor at N = 1: the same state, the same rules
in the same order, the same float32 arithmetic, so that fed the same sensor readings it
gives the same joint targets (tests/deploy/test_lockstep.py checks it against the torch
runtime inside the MuJoCo env). docs/runtime.md explains the rules; the comments here name
the executor's steps they mirror.
"""
from __future__ import annotations

import numpy as np

from pmfsm.deploy.tables import SUB_CODE, PoseTable, f32, reflex_tables, state_tables

CEIL_SLACK = f32(1e-4)  # pmfsm.runtime.interpolation.CEIL_SLACK
INF = f32(np.inf)


def ideal_cycle_steps(f, dt: float):
    """T = ⌈1/(f·dt)⌉, at least 1 (f = 0: T = inf)."""
    f = f32(f)
    if f == 0:
        return INF
    return max(np.ceil(f32(1.0) / f * f32(1.0 / dt) - CEIL_SLACK), f32(1.0))


def gain(distance: np.ndarray, inv_n: np.ndarray, tolerance: float) -> np.ndarray:
    """K = 1 - (δ/|Δe|)^(1/n), and 1 where |Δe| <= δ (pmfsm.runtime.interpolation.gain):
    δ/|Δe| as torch computes it, (1/|Δe|)·δ; where it is >= 1, K = 1 (0^(1/n) = 0)."""
    far = distance * f32(1.0 / tolerance) > f32(0.5)  # cheap guard: no 1/0 below
    ratio = np.zeros_like(distance)
    np.multiply(np.reciprocal(distance, where=far, out=np.ones_like(distance)), f32(tolerance),
                out=ratio, where=far)
    use = ratio > 0
    use &= ratio < 1.0
    log = np.full_like(distance, -np.inf)
    np.log(ratio, out=log, where=use)
    return f32(1.0) - np.exp(log * inv_n)


class FSM:
    """reset(), step(rho [3], contacts [L] bool, joint_pos [L, 3], feedback [L, 2],
    body [2] rad (roll, pitch) or None) -> targets [L, 3] rad; `features()` -> leg_states
    [L], reflex [1] (observed); `uses_body`: a pose reads the body's roll or pitch."""

    def __init__(self, fsm: dict, dt: float, thigh: float, calf: float, depth,
                 nominal: np.ndarray, lower: np.ndarray, upper: np.ndarray):
        self.dt, self.legs = float(dt), tuple(fsm["legs"])
        self.tolerance, self.timeout = float(fsm["tolerance"]), float(fsm["timeout"])
        self.L = len(self.legs)
        self.reflexes = reflex_tables(fsm, self.dt)
        self.tables = state_tables(fsm, self.reflexes.match if self.reflexes else None)
        self.poses = PoseTable(fsm, thigh, calf, depth, lower, upper)
        self.uses_body = self.poses.uses_body
        self.S = len(fsm["states"])
        self._quantities = np.zeros((4, self.L), f32)
        self._met = np.zeros((self.L, 3), bool)
        self._nominal_pk = nominal[:, 1:3].astype(f32)
        self._abduction = nominal[:, 0:1].astype(f32)
        self.reset()

    def reset(self) -> None:
        L, R = self.L, self.reflexes.count if self.reflexes else 0
        self.state = self.tables.start
        self.sub = self.tables.phase[self.state].copy()
        self.steps = f32(0.0)
        self.prior = self._nominal_pk.copy()  # p [L, 2]
        self.entry = self._nominal_pk.copy()  # e_{i-1}
        self.last_target = np.full((L, 2), INF, f32)  # nothing counts as reached at first
        self.hold_target = self._nominal_pk.copy()
        self.reflex_row = self.reflex_leg = self.reflex_key = 0
        self.reflex_steps = f32(0.0)
        self.unfired = np.ones(R * L, bool)
        self.contact_run, self.air_run, self.last_air = (np.zeros(L, f32) for _ in range(3))
        self.carry_lift, self.carry_hip = np.zeros(L, f32), np.zeros(L, f32)
        self.reflex_firings, self.reflex_steps_total = np.zeros(R, f32), np.zeros(R, f32)

    def features(self) -> dict[str, np.ndarray]:
        code = self.reflexes.code[self.reflex_row] if self.reflexes else f32(0.0)
        return {"leg_states": self.sub.astype(f32), "reflex": np.array([code], f32)}

    def targets(self) -> np.ndarray:
        return np.concatenate((self._abduction, self.prior), axis=1)  # [L, 3]

    def step(self, rho, contacts, joint_pos, feedback, body=None) -> np.ndarray:
        t, tol, state = self.tables, self.tolerance, self.state
        # ---- "reached": hip and knee within δ of the last command ----
        commanded = self.last_target + feedback
        error = np.abs(joint_pos[:, 1:3] - commanded).max(-1)  # [L]
        reached = error <= tol
        not_swing = t.not_swing[state]
        swing = ~not_swing
        T = ideal_cycle_steps(rho[0], self.dt)
        state_limit = T * t.limit_per_T[state]
        exit_ok = bool(((reached if t.on_targets[state] else contacts) | not_swing).all()) \
            or bool(self.steps >= state_limit)
        if self.reflexes is None:
            advance = reenter = exit_ok
        else:
            advance, reenter = self._reflex_update(state, error, reached, contacts, exit_ok,
                                                   state_limit)
        # ---- FSM transition ----
        new_state = int(t.next[state]) if advance else state
        new_sub = t.phase[new_state]
        changed = new_sub != self.sub
        if self.reflexes is not None and reenter:
            changed = changed | swing
        self.steps = (f32(0.0) if reenter else self.steps) + f32(1.0)
        self.entry = np.where(changed[:, None], self.prior, self.entry)
        if self.reflexes is not None:
            rt = self.reflexes
            self.last_air = np.where(changed, f32(0.0), self.last_air)
            touchdown = changed & (new_sub == SUB_CODE["support"])
            if rt.uses_lift:
                self.carry_lift = np.where(touchdown, f32(0.0), self.carry_lift)
            if rt.uses_hip:
                self.carry_hip = np.where(touchdown, f32(0.0), self.carry_hip)
        self.state, self.sub = new_state, new_sub
        # ---- targets and one step of the exponential interpolation ----
        if self.reflexes is None:
            target = self.poses.targets(rho, new_sub, body=body)
        else:
            target = self._reflex_targets(rho, new_sub, body)
        n = np.maximum(np.floor(T * t.d_sub + f32(0.5)), f32(1.0))
        inv_n = np.reciprocal(n)[new_sub]  # [L]
        k = gain(np.abs(target - self.entry), inv_n[:, None], tol)
        self.prior = self.prior + k * (target - self.prior)
        self.last_target = target
        return self.targets()

    def _reflex_update(self, state, error, reached, contacts, exit_ok, state_limit):
        """Triggers, step exits and resumes (FSMExecutor._reflex_update); returns
        (advance, reenter)."""
        rt, L, row, key = self.reflexes, self.L, self.reflex_row, self.reflex_key
        idle = not rt.in_reflex[row]
        fired_now, first, column = self._triggers(error, contacts,
                                                  bool(rt.in_reflex[row]) or exit_ok)
        retracted = rt.retract[key] & contacts
        met = self._met  # [L, 3]: reached (or retracted on touchdown), contact, never
        met[:, 0], met[:, 1] = reached | retracted, contacts
        done = bool((met | rt.exit_free[key]).all())
        step_limit = rt.limit[row] if rt.has_limit[row] else state_limit / f32(self.timeout)
        step_exit = done or bool(self.reflex_steps >= step_limit)
        reenter = step_exit and bool(rt.end_retry[row])
        advance = (exit_ok and idle) or (step_exit and bool(rt.end_next[row]))
        if step_exit and rt.last[row]:  # its lift/hip offsets stay on until touchdown
            if rt.uses_lift:
                self.carry_lift = self.carry_lift + rt.lift[key]
            if rt.uses_hip:
                self.carry_hip = self.carry_hip + rt.hip[key]
        if fired_now:
            new_row = int(rt.first_row[first])
            self.reflex_leg = int(rt.fired_leg[first])
        else:
            new_row = int(rt.next_row[row]) if step_exit else row
        if column is not None:  # a firing uses up its reflex for this visit of the state
            same = np.arange(rt.count * L) // L == column // L
            self.unfired = self.unfired & ~same
            self.reflex_firings[column // L] += f32(1.0)
        if advance:
            self.unfired = np.ones_like(self.unfired)
        if new_row > 0:
            self.reflex_steps_total[(new_row - 1) // rt.max_steps] += f32(1.0)
        new_step = new_row != row
        self.reflex_steps = (f32(0.0) if new_step else self.reflex_steps) + f32(1.0)
        self.reflex_row = new_row
        self.reflex_key = (new_row * self.S + state) * L + self.reflex_leg
        if rt.uses_hold and new_step and new_row > 0:
            start_hold = rt.hold_start[self.reflex_key]
            self.hold_target = np.where(start_hold[:, None], self.prior, self.hold_target)
        return advance, advance or reenter

    def _triggers(self, error, contacts, blocked: bool):
        """Update the contact/airborne runs; (fired_now, first column, column or None)."""
        rt = self.reflexes
        began = contacts & (self.contact_run == 0)
        self.last_air = np.where(began, self.air_run, self.last_air)
        self.contact_run = np.where(contacts, self.contact_run + f32(1.0), f32(0.0))
        self.air_run = np.where(contacts, f32(0.0), self.air_run + f32(1.0))
        q = self._quantities  # [4, L]: contact run, airborne run, airborne before, -error
        q[0], q[1], q[2] = self.contact_run, self.air_run, self.last_air
        np.negative(error, out=q[3])
        met = q[rt.cond_rows] >= rt.cond_threshold  # [3R, L]
        met = (met ^ rt.cond_flip) | rt.cond_free
        fire = met.reshape(rt.count, 3, self.L).all(1).reshape(-1) \
            & rt.match[self.state] & self.unfired
        if blocked or not fire.any():
            return False, 0, None
        first = int(np.argmax(fire))  # lowest code, then lowest leg
        return True, first, first

    def _reflex_targets(self, rho, sub, body=None) -> np.ndarray:
        rt, key = self.reflexes, self.reflex_key
        pose_index = np.where(rt.retract[key], SUB_CODE["retraction"], sub) \
            if rt.uses_retract else sub
        lift = self.carry_lift + rt.lift[key] if rt.uses_lift else None
        hip = self.carry_hip + rt.hip[key] if rt.uses_hip else None
        target = self.poses.targets(rho, pose_index, lift, hip, body)
        if rt.uses_hold:
            target = np.where(rt.hold[key][:, None], self.hold_target, target)
        return target
