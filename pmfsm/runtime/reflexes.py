"""Reflexes as data: tensor tables built once from a CompiledFSM's `reflexes`.

A robot's reflex situation is one integer, its *row*: 0 = no reflex, 1 + r·S + s = step s
of reflex r (reflexes sorted by code, so a lower r is a lower code and wins ties; S = the
most steps any reflex has). Per-row tables say how the step exits and what follows it.

What a step does to the legs depends only on (row, FSM state, the leg that fired): the FSM
state is frozen while a reflex runs and "self" is fixed when it fires. So the *cumulative*
modifiers of every step (the sum of its own and its earlier steps' actions) are tabulated
once per key = (row·S_fsm + state)·L + self_leg, and a batch of robots, each in its own
reflex, step, state and trigger leg, reads its modifiers with one index op.

Modifiers per leg (tables [K, L]):
  lift     foot lift offset (m, + = foot higher: "lift", "bend", "lower_torso"; − = "extend"),
  hip      hip offset (rad, "swing"),
  retract  aim at the leg's retraction (s2) pose instead of its current one,
  hold     keep the target the leg had when the holding step began.
"lower_torso" applies to the selected legs that are in support; every other action
applies to all the legs its selector picks. When the reflex ends, its last step's lift and hip offsets are *carried*: they stay on each
leg's targets until that leg next enters support (its touchdown), so a retried extension
does not repeat the collision; retract and hold end with the reflex.

Triggers (per reflex r and leg): the event (a contact that began after the leg was off the
ground for `airborne` s, or no contact) must hold `dwell` consecutive control steps, and
"at/before targets" is judged within `within` rad (0: the gait's δ) of the commanded target.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from pmfsm.dsl.compiled import CompiledFSM

LIFT, HIP, RETRACT, HOLD = range(4)  # columns of the modifiers while they are built
ACTION_EFFECTS = {  # kind -> (lift coef per unit amount, hip coef, retract, hold)
    "lift": (1.0, 0.0, 0.0, 0.0),
    "extend": (-1.0, 0.0, 0.0, 0.0),
    "bend": (1.0, 0.0, 0.0, 0.0),
    "lower_torso": (1.0, 0.0, 0.0, 0.0),
    "swing": (0.0, 1.0, 0.0, 0.0),
    "retract": (0.0, 0.0, 1.0, 0.0),
    "hold": (0.0, 0.0, 0.0, 1.0),
}


def _selected(selector, legs, self_leg, swing) -> list[bool]:
    """Which legs a selector picks, given the leg that fired and the state's swing legs."""
    out = []
    for leg in legs:
        me = leg == self_leg
        out.append({
            "self": me,
            "others": not me,
            "swing": leg in swing and not me,
            "stance": leg not in swing and not me,
            "all": True,
            "legs": leg in selector.legs,
        }[selector.kind])
    return out


def _step_modifiers(step, s, key, legs, self_leg, swing, modifiers, moved, exit_free, hold_start):
    """Fill the tables at key = (row q, state j, self leg me) for reflex step number s:
    the cumulative modifiers (this step's actions on top of the earlier steps'), which legs
    it moves, what its exit does not need and which legs it starts holding."""
    q, j, me = key
    L = len(legs)
    cumulative = modifiers[q - 1, j, me].clone() if s > 0 else torch.zeros(L, 4)
    for action in step.actions:
        picked = _selected(action.selector, legs, self_leg, swing)
        lift, hip, ret, hold = ACTION_EFFECTS[action.kind]
        for i, leg in enumerate(legs):
            if not picked[i] or (action.kind == "lower_torso" and leg in swing):
                continue
            moved[q, j, me, i] = True
            cumulative[i, LIFT] += lift * action.amount
            cumulative[i, HIP] += hip * action.amount
            cumulative[i, RETRACT] = max(cumulative[i, RETRACT], ret)
            cumulative[i, HOLD] = max(cumulative[i, HOLD], hold)
            hold_start[q, j, me, i] |= bool(hold)
    modifiers[q, j, me] = cumulative
    if step.exit == "targets_reached":
        exit_free[q, j, me, :, 0] = ~moved[q, j, me]
    elif step.exit == "contact":
        exit_free[q, j, me, me, 1] = False
    else:  # "steps": only the step count ends it
        exit_free[q, j, me, :, 2] = False


@dataclass
class ReflexTables:
    count: int  # R
    max_steps: int  # S
    ids: tuple[str, ...]  # reflex ids in code order
    # triggers: 3 conditions per reflex [3R], each "quantity >= threshold" on one of the
    # per-leg quantities [N, 4, L] the executor stacks (contact run, airborne run, airborne
    # run before the contact, -error), then flipped (before targets: not near) or free
    # (always met)
    cond_rows: torch.Tensor  # [3R] long: the quantity of each condition
    cond_threshold: torch.Tensor  # [3R, 1] float: dwell, min_air (>= 1), -within (rad)
    cond_flip: torch.Tensor  # [3R, 1] bool
    cond_free: torch.Tensor  # [3R, 1] bool
    # per trigger column [R·L] (reflex·L + leg)
    match: torch.Tensor  # [S_fsm, R·L] bool: in this FSM state the leg is in the trigger's sub-state
    # ... and one more column (index R·L) for "nothing fired"; every table read with the
    # column has that row, so no lookup ever needs an index past its end (a gather under a
    # torch.where is still evaluated: torch.compile's kernels bounds-check every lane)
    first_row: torch.Tensor  # [R·L + 1] long: the row of step 0 of the reflex; last 0
    fired_leg: torch.Tensor  # [R·L + 1] long: the leg; last 0
    onehot_or_none: torch.Tensor  # [R·L + 1, R] float: which reflex fired; last row 0
    keeps_unfired: torch.Tensor  # [R·L + 1, R·L] bool: not the same reflex; last row True
    # per row [Q = 1 + R·S]
    row_onehot: torch.Tensor  # [Q, R] float: which reflex a row belongs to (row 0: none)
    limit: torch.Tensor  # float: steps field; exits after it (row 0: inf, never)
    next_row: torch.Tensor  # long: the row after this step (0 after the last step)
    code: torch.Tensor  # float: observed reflex code (0 for row 0)
    # [Q, 6] bool: in a reflex (row > 0), idle (row 0), has a limit (else the frozen
    # state's ideal duration T·d_state), last step with resume = retry (re-enter the FSM
    # state), last step with resume = next (go to the successor), the last step of a reflex
    row_flags: torch.Tensor
    # per key [K = Q·S_fsm·L], cumulative over the reflex's steps so far
    lift: torch.Tensor  # [K, L] float, m
    hip: torch.Tensor  # [K, L] float, rad
    retract: torch.Tensor  # [K, L] bool
    hold: torch.Tensor  # [K, L] bool
    # [K, L, 3] bool: what the step's exit does NOT need, per leg: (0) reached, (1) contact,
    # (2) a third, never-true condition: the step exits when, for every leg, each column is
    # met or free; column 2 is free only for steps that exit on a condition (not "steps")
    exit_free: torch.Tensor
    hold_start: torch.Tensor  # [K, L] bool: this step (not an earlier one) holds the leg
    uses_lift: bool
    uses_hip: bool
    uses_retract: bool
    uses_hold: bool

    @classmethod
    def build(cls, compiled: CompiledFSM, dt: float, device=None) -> "ReflexTables":
        """Tables for the reflexes of `compiled`; dt (s) is the control period."""
        legs, states = list(compiled.legs), compiled.states
        reflexes = sorted(compiled.reflexes, key=lambda r: r.code)
        R, L, F = len(reflexes), len(legs), len(states)
        S = max([len(r.steps) for r in reflexes] + [1])
        Q = 1 + R * S
        limit, next_row, code = [float("inf")] + [0.0] * (Q - 1), [0] * Q, [0.0] * Q
        end_retry, end_next = [False] * Q, [False] * Q
        modifiers = torch.zeros(Q, F, L, L, 4)  # [row, state, self leg, leg, column]
        moved = torch.zeros(Q, F, L, L, dtype=torch.bool)
        exit_free = torch.ones(Q, F, L, L, 3, dtype=torch.bool)
        exit_free[0, ..., 2] = False  # no reflex: nothing to exit
        hold_start = torch.zeros(Q, F, L, L, dtype=torch.bool)
        for r, reflex in enumerate(reflexes):
            for s, step in enumerate(reflex.steps):
                q = 1 + r * S + s
                last = s == len(reflex.steps) - 1
                limit[q], next_row[q] = float(step.steps), 0 if last else q + 1
                end_retry[q] = last and reflex.resume == "retry"
                end_next[q] = last and reflex.resume == "next"
                code[q] = float(reflex.code)
                for j, state in enumerate(states):
                    for me, self_leg in enumerate(legs):
                        _step_modifiers(step, s, (q, j, me), legs, self_leg, set(state.swing_legs),
                                        modifiers, moved, exit_free, hold_start)
        match = torch.tensor([
            [states[j].phases[leg] == reflex.trigger.state for reflex in reflexes for leg in legs]
            for j in range(F)
        ], dtype=torch.bool).view(F, R * L)
        dev = lambda x, dtype=None: torch.tensor(x, dtype=dtype, device=device)  # noqa: E731
        return cls(
            count=R,
            max_steps=S,
            ids=tuple(r.id for r in reflexes),
            row_onehot=torch.cat((torch.zeros(1, R), torch.eye(R).repeat_interleave(S, dim=0)))
            .to(device),
            match=match.to(device),
            first_row=dev([1 + r * S for r in range(R) for _ in legs] + [0], torch.long),
            fired_leg=dev([i for _ in range(R) for i in range(L)] + [0], torch.long),
            limit=dev(limit, torch.float32),
            next_row=dev(next_row, torch.long),
            code=dev(code, torch.float32),
            lift=modifiers[..., LIFT].reshape(Q * F * L, L).to(device),
            hip=modifiers[..., HIP].reshape(Q * F * L, L).to(device),
            retract=(modifiers[..., RETRACT] > 0.5).reshape(Q * F * L, L).to(device),
            hold=(modifiers[..., HOLD] > 0.5).reshape(Q * F * L, L).to(device),
            exit_free=exit_free.view(Q * F * L, L, 3).to(device),
            hold_start=hold_start.view(Q * F * L, L).to(device),
            uses_lift=bool(modifiers[..., LIFT].any()),
            uses_hip=bool(modifiers[..., HIP].any()),
            uses_retract=bool(modifiers[..., RETRACT].any()),
            uses_hold=bool(modifiers[..., HOLD].any()),
            **_trigger_tables(reflexes, compiled.tolerance, dt, device),
            **_column_and_row_tables(R, L, limit, next_row, end_retry, end_next, device),
        )


def _trigger_tables(reflexes, tolerance: float, dt: float, device) -> dict:
    """cond_rows, cond_threshold, cond_flip, cond_free (see ReflexTables)."""
    rows, threshold, flip, free = [], [], [], []
    for r in reflexes:
        t = r.trigger
        contact = t.event == "contact"
        within = torch.tensor(t.within or tolerance, dtype=torch.float32)
        # a contact after lift-off needs at least one airborne step (a contact flicker of
        # one step is filtered by `airborne`, not by this floor)
        min_air = max(1.0, math.ceil(t.airborne / dt - 1e-6))
        rows += [0 if contact else 1, 2, 3]
        threshold += [torch.tensor(float(t.dwell), dtype=torch.float32),
                      torch.tensor(min_air, dtype=torch.float32), -within]
        flip += [False, False, t.when == "before_targets"]
        free += [False, not contact, t.when == "any"]
    column = lambda x, dtype: torch.tensor(x, dtype=dtype).view(-1, 1).to(device)  # noqa: E731
    return dict(
        cond_rows=torch.tensor(rows, dtype=torch.long, device=device),
        cond_threshold=torch.stack(threshold).view(-1, 1).to(device) if reflexes else
        torch.zeros(0, 1, device=device),
        cond_flip=column(flip, torch.bool),
        cond_free=column(free, torch.bool),
    )


def _column_and_row_tables(R: int, L: int, limit, next_row, end_retry, end_next,
                           device) -> dict:
    """onehot_or_none, keeps_unfired (per trigger column + "none") and row_flags."""
    RL = R * L
    same = torch.tensor([[a // L == b // L for b in range(RL)] for a in range(RL)],
                        dtype=torch.bool).view(RL, RL)
    last = [q > 0 and nxt == 0 for q, nxt in enumerate(next_row)]
    return dict(
        onehot_or_none=torch.cat((torch.eye(R).repeat_interleave(L, dim=0), torch.zeros(1, R)))
        .to(device),
        keeps_unfired=torch.cat((~same, torch.ones(1, RL, dtype=torch.bool))).to(device),
        row_flags=torch.tensor([[q > 0 for q in range(len(limit))],
                                [q == 0 for q in range(len(limit))],
                                [x > 0 for x in limit], end_retry, end_next, last],
                               dtype=torch.bool).T.contiguous().to(device),
    )
