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
TINY = np.finfo(np.float32).tiny  # rad: below any δ/2, so 1/TINY·δ >= 1 and K = 1 there


def ideal_cycle_steps(f, dt: float):
    """T = ⌈1/(f·dt)⌉, at least 1 (f = 0: T = inf)."""
    return _cycle_steps(f, f32(1.0 / dt))


def _cycle_steps(f, inv_dt):
    f = f32(f)
    if f == 0:
        return INF
    return max(np.ceil(f32(1.0) / f * inv_dt - CEIL_SLACK), f32(1.0))


def gain(distance: np.ndarray, inv_n: np.ndarray, tolerance: float) -> np.ndarray:
    """K = 1 - (δ/|Δe|)^(1/n), and 1 where |Δe| <= δ (pmfsm.runtime.interpolation.gain):
    δ/|Δe| as torch computes it, (1/|Δe|)·δ; where it is >= 1 (or |Δe| = 0, or NaN), K = 1
    (log -inf, exp 0). The same float32 ops on the entries that use them as torch's;
    8 numpy calls on [L, 2], no warning filter (np.errstate costs as much as 3 calls)."""
    ratio = np.reciprocal(np.maximum(distance, TINY)) * f32(tolerance)  # |Δe| = 0: huge, K = 1
    log = np.where(ratio < 1.0, np.log(ratio), -INF)
    return f32(1.0) - np.exp(log * inv_n)


class FSM:
    """reset(), step(rho [3], contacts [L] bool, joint_pos [L, 3], feedback [L, 2],
    body [2] rad (roll, pitch) or None) -> targets [L, 3] rad; `features()` -> leg_states
    [L], reflex [1] (observed); `uses_body`: a pose reads the body's roll or pitch.

    One robot: the rules' bookkeeping (states, per-leg flags, step counters, reflex rows)
    is plain Python on the tables read into lists once; the float32 arithmetic (errors,
    poses, interpolation) stays numpy on [L] / [L, 2] arrays, the ops torch does. Counters
    are small integers (exact in float32 and float64 alike)."""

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
        self._nominal_pk = nominal[:, 1:3].astype(f32)
        self._abduction = nominal[:, 0:1].astype(f32)
        self._inv_dt = f32(1.0 / self.dt)
        self._inv_n: dict = {}  # (T, sub-states) -> [L, 1] 1/n of each leg's sub-state
        self._lists()
        self.reset()

    def _lists(self) -> None:
        """The tables as Python lists and tuples, read per step by index."""
        t = self.tables
        self._phase = [tuple(row) for row in t.phase.tolist()]  # [S] -> per-leg sub-state
        self._swing = [tuple(not x for x in row) for row in t.not_swing.tolist()]
        self._on_targets, self._next = t.on_targets.tolist(), t.next.tolist()
        self._limit_per_T = list(t.limit_per_T)  # float32 scalars
        leg_states = [row.astype(f32) for row in t.phase]
        for row in leg_states:
            row.setflags(write=False)
        self._leg_states = leg_states
        rt = self.reflexes
        if rt is None:
            self._code = [np.zeros(1, f32)]
            return
        self._code = [np.array([c], f32) for c in rt.code]
        for row in self._code:
            row.setflags(write=False)
        self._in_reflex, self._has_limit = rt.in_reflex.tolist(), rt.has_limit.tolist()
        self._limit = list(rt.limit)  # float32 scalars
        self._end_retry, self._end_next = rt.end_retry.tolist(), rt.end_next.tolist()
        self._last, self._next_row = rt.last.tolist(), rt.next_row.tolist()
        self._first_row, self._fired_leg = rt.first_row.tolist(), rt.fired_leg.tolist()
        self._retract = [tuple(row) for row in rt.retract.tolist()]  # [K] -> [L]
        self._retract_any = rt.retract.any(1).tolist()
        self._exit_free = [tuple(map(tuple, legs)) for legs in rt.exit_free.tolist()]  # [K][L][3]
        self._lift_any, self._hip_any = rt.lift.any(1).tolist(), rt.hip.any(1).tolist()
        self._hold_any = rt.hold.any(1).tolist()
        self._match = rt.match.tolist()  # [S][R·L]
        # per reflex its 3 conditions: (quantity row, threshold, flipped, free); quantity rows
        # 0 contact run, 1 airborne run, 2 airborne before, 3 -error (pmfsm.runtime.reflexes)
        rows, thr = rt.cond_rows.tolist(), rt.cond_threshold[:, 0].tolist()
        flip, free = rt.cond_flip[:, 0].tolist(), rt.cond_free[:, 0].tolist()
        self._conds = [tuple((rows[c], thr[c], flip[c], free[c]) for c in range(3 * r, 3 * r + 3))
                       for r in range(rt.count)]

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
        self.unfired = [True] * (R * L)
        # control steps (counts) in contact, airborne, airborne before the last touchdown
        self.contact_run, self.air_run, self.last_air = [0.0] * L, [0.0] * L, [0.0] * L
        self.carry_lift, self.carry_hip = np.zeros(L, f32), np.zeros(L, f32)
        self._carrying = False  # carry_lift or carry_hip holds a nonzero offset
        self.reflex_firings, self.reflex_steps_total = np.zeros(R, f32), np.zeros(R, f32)

    def features(self) -> dict[str, np.ndarray]:
        """Read-only arrays (the tables' own): leg_states [L] 0/1/2, reflex [1] code."""
        return {"leg_states": self._leg_states[self.state], "reflex": self._code[self.reflex_row]}

    def targets(self) -> np.ndarray:
        return np.concatenate((self._abduction, self.prior), axis=1)  # [L, 3]

    def _inverse_steps(self, T, sub: tuple) -> np.ndarray:
        """[L, 1] 1/n, n = max(⌊T·d_sub + 1/2⌋, 1) steps of each leg's sub-state."""
        key = (float(T), sub)
        inv = self._inv_n.get(key)
        if inv is None:
            n = np.maximum(np.floor(T * self.tables.d_sub + f32(0.5)), f32(1.0))
            inv = np.reciprocal(n)[list(sub)][:, None]
            if len(self._inv_n) > 1024 or T != T:  # a wild f: keep the cache small
                self._inv_n.clear()
            self._inv_n[key] = inv
        return inv

    def step(self, rho, contacts, joint_pos, feedback, body=None) -> np.ndarray:
        state = self.state
        # ---- "reached": hip and knee within δ of the last command ----
        d = np.abs(joint_pos[:, 1:3] - (self.last_target + feedback))
        error = np.maximum(d[:, 0], d[:, 1])  # [L]
        reached = (error <= self.tolerance).tolist()
        contacts = np.asarray(contacts).tolist()
        swing = self._swing[state]
        T = _cycle_steps(rho[0], self._inv_dt)
        state_limit = T * self._limit_per_T[state]
        done = reached if self._on_targets[state] else contacts
        exit_ok = all(ok or not s for ok, s in zip(done, swing)) \
            or bool(self.steps >= state_limit)
        if self.reflexes is None:
            advance = reenter = exit_ok
        else:
            advance, reenter = self._reflex_update(state, error, reached, contacts, exit_ok,
                                                   state_limit)
        # ---- FSM transition ----
        new_state = self._next[state] if advance else state
        new_sub = self._phase[new_state]
        changed = [a != b for a, b in zip(new_sub, self._phase[state])]
        if self.reflexes is not None and reenter:
            changed = [c or s for c, s in zip(changed, swing)]
        self.steps = (f32(0.0) if reenter else self.steps) + f32(1.0)
        if any(changed):
            self.entry = np.where(np.array(changed)[:, None], self.prior, self.entry)
            if self.reflexes is not None:
                self._entered(changed, new_sub)
        self.state, self.sub = new_state, self.tables.phase[new_state]
        # ---- targets and one step of the exponential interpolation ----
        if self.reflexes is None:
            target = self.poses.targets(rho, new_sub, body=body)
        else:
            target = self._reflex_targets(rho, new_sub, body)
        k = gain(np.abs(target - self.entry), self._inverse_steps(T, new_sub), self.tolerance)
        self.prior = self.prior + k * (target - self.prior)
        self.last_target = target
        return self.targets()

    def _entered(self, changed: list, new_sub: tuple) -> None:
        """Legs that changed sub-state: airborne-before count cleared; a touchdown ends
        the offsets a finished reflex carried."""
        rt = self.reflexes
        touchdown = []
        for i, c in enumerate(changed):
            if c:
                self.last_air[i] = 0.0
            touchdown.append(c and new_sub[i] == SUB_CODE["support"])
        if self._carrying and any(touchdown):
            if rt.uses_lift:
                self.carry_lift = np.where(touchdown, f32(0.0), self.carry_lift)
            if rt.uses_hip:
                self.carry_hip = np.where(touchdown, f32(0.0), self.carry_hip)
            self._carrying = bool(self.carry_lift.any() or self.carry_hip.any())

    def _reflex_update(self, state, error, reached, contacts, exit_ok, state_limit):
        """Triggers, step exits and resumes (FSMExecutor._reflex_update); returns
        (advance, reenter)."""
        rt, L, row, key = self.reflexes, self.L, self.reflex_row, self.reflex_key
        in_reflex = self._in_reflex[row]
        column = self._triggers(error, contacts, in_reflex or exit_ok)
        # met per leg: reached (or retracted on touchdown), contact, never; or exit-free
        done = all((r or (t and c) or f0) and (c or f1) and f2 for r, t, c, (f0, f1, f2)
                   in zip(reached, self._retract[key], contacts, self._exit_free[key]))
        step_limit = self._limit[row] if self._has_limit[row] else state_limit / f32(self.timeout)
        step_exit = done or bool(self.reflex_steps >= step_limit)
        reenter = step_exit and self._end_retry[row]
        advance = (exit_ok and not in_reflex) or (step_exit and self._end_next[row])
        if step_exit and self._last[row]:  # its lift/hip offsets stay on until touchdown
            if rt.uses_lift:
                self.carry_lift = self.carry_lift + rt.lift[key]
            if rt.uses_hip:
                self.carry_hip = self.carry_hip + rt.hip[key]
            self._carrying = bool(self.carry_lift.any() or self.carry_hip.any())
        if column is not None:
            new_row = self._first_row[column]
            self.reflex_leg = self._fired_leg[column]
            r = column // L  # a firing uses up its reflex for this visit of the state
            self.unfired[r * L:(r + 1) * L] = [False] * L
            self.reflex_firings[r] += f32(1.0)
        else:
            new_row = self._next_row[row] if step_exit else row
        if advance:
            self.unfired = [True] * len(self.unfired)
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
        """Update the contact/airborne runs; the trigger column (reflex·L + leg) that fires,
        or None: the lowest code, then the lowest leg, among the unblocked ones."""
        runs, air, before = self.contact_run, self.air_run, self.last_air
        for i, c in enumerate(contacts):
            if c:
                if runs[i] == 0:
                    before[i] = air[i]  # a touchdown: the airborne run it ended
                runs[i], air[i] = runs[i] + 1.0, 0.0
            else:
                runs[i], air[i] = 0.0, air[i] + 1.0
        if blocked:
            return None
        q = (runs, air, before, [-e for e in error.tolist()])
        match, unfired, L = self._match[self.state], self.unfired, self.L
        for r, conds in enumerate(self._conds):
            for leg in range(L):
                column = r * L + leg
                if match[column] and unfired[column] and all(
                        free or ((q[row][leg] >= thr) != flip) for row, thr, flip, free in conds):
                    return column
        return None

    def _reflex_targets(self, rho, sub: tuple, body=None) -> np.ndarray:
        rt, key = self.reflexes, self.reflex_key
        if rt.uses_retract and self._retract_any[key]:
            pose_index = tuple(SUB_CODE["retraction"] if r else s
                               for r, s in zip(self._retract[key], sub))
        else:
            pose_index = sub
        lift = hip = None  # an all-zero offset changes no target: left out
        if rt.uses_lift and (self._carrying or self._lift_any[key]):
            lift = self.carry_lift + rt.lift[key]
        if rt.uses_hip and (self._carrying or self._hip_any[key]):
            hip = self.carry_hip + rt.hip[key]
        target = self.poses.targets(rho, pose_index, lift, hip, body)
        if rt.uses_hold and self._hold_any[key]:
            target = np.where(rt.hold[key][:, None], self.hold_target, target)
        return target
