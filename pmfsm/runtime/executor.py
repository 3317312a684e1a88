"""FSMExecutor: a CompiledFSM (gait + reflexes) run for a batch of N robots in torch.

Per robot it holds the FSM state, each leg's sub-automaton state (s1 extension 0,
s2 retraction 1, s3 support 2), the steps spent in the state, the active reflex, its step
and the leg that fired it, and per leg the previous prior target p, the target e_{i-1} the
leg had when it entered its sub-state and the target it was last driven to. Each `step`:

1. "reached" per leg: hip and knee measured within δ of the target of the last step;
2. reflex triggers (robots in no reflex), reflex step exits, FSM transitions (extension ->
   retraction when every swing leg reached its targets, retraction -> next row when every
   swing leg is in contact, or a timeout after timeout·T·d_state steps);
3. the targets of the (new) state from the current ρ = (f, A, h), modified by the active
   reflex, and one step of the exponential interpolation (pmfsm.runtime.interpolation).

Everything is a tensor op over the batch: no loop over robots, no `.item()`, no
data-dependent shape. docs/runtime.md gives the readings of the paper behind each rule.
"""
from __future__ import annotations

import torch

from pmfsm.dsl.compiled import SUB_STATE_CODE, SUB_STATES, CompiledFSM
from pmfsm.errors import UserError
from pmfsm.runtime.interpolation import gain, ideal_cycle_steps, interpolation_steps
from pmfsm.runtime.kinematics import LegKinematics
from pmfsm.runtime.output import PriorOutput
from pmfsm.runtime.poses import PoseTable
from pmfsm.runtime.reflexes import RESUMES, STEP_EXITS, ReflexTables

_TARGETS_EXIT = STEP_EXITS.index("targets_reached")
_CONTACT_EXIT = STEP_EXITS.index("contact")
_RETRY, _NEXT = RESUMES.index("retry"), RESUMES.index("next")
_LIFT, _HIP, _RETRACT, _HOLD = range(4)  # columns of the reflex modifiers [N, L, 4]


def _check(compiled: CompiledFSM, kinematics: LegKinematics, num_envs: int, dt: float) -> None:
    where = compiled.source or compiled.gait
    if kinematics.num_legs != len(compiled.legs):
        raise UserError(
            f"{where}: the gait has {len(compiled.legs)} legs ({' '.join(compiled.legs)}) but the "
            f"robot has {kinematics.num_legs}",
            hint="use a gait written for this robot's legs",
        )
    if num_envs < 1 or dt <= 0:
        raise ValueError(f"need num_envs >= 1 and dt > 0, got {num_envs}, {dt}")
    if compiled.tolerance <= 0 or compiled.timeout <= 0:
        raise UserError(f"{where}: tolerance and timeout must be positive")
    if not compiled.states:
        raise UserError(f"{where}: the gait has no states")
    names = [s.name for s in compiled.states]
    for name in [compiled.start] + [s.next for s in compiled.states]:
        if name not in names:
            raise UserError(f"{where}: state {name!r} is referenced but not defined")
    for state in compiled.states:
        missing = set(compiled.legs) - set(state.phases)
        if missing:
            raise UserError(f"{where}: state {state.name} gives no phase for {sorted(missing)}")
    for sub in SUB_STATES:
        if compiled.durations.get(sub, 0) <= 0:
            raise UserError(f"{where}: the duration of {sub} must be positive")


class FSMExecutor:
    """Batched executor of a CompiledFSM; see the module docstring and docs/runtime.md."""

    def __init__(self, compiled: CompiledFSM, num_envs: int, dt: float, kinematics: LegKinematics,
                 device: torch.device | str | None = None):
        _check(compiled, kinematics, num_envs, dt)
        self.compiled = compiled
        self.device = torch.device(device) if device is not None else kinematics.nominal.device
        self.num_envs, self.dt = int(num_envs), float(dt)
        self.legs = tuple(compiled.legs)
        self.tolerance, self.timeout = float(compiled.tolerance), float(compiled.timeout)
        dev, L = self.device, len(self.legs)
        self.kinematics = kinematics.to(dev)
        states = compiled.states
        self.state_names = tuple(s.name for s in states)
        # ---- state tables [S, ...] ----
        self._phase = torch.tensor(
            [[SUB_STATE_CODE[s.phases[leg]] for leg in self.legs] for s in states], device=dev
        )  # [S, L] long
        self._swing = self._phase != SUB_STATE_CODE["support"]  # [S, L]
        self._next = torch.tensor([compiled.state_index(s.next) for s in states], device=dev)
        self._exit_on_targets = torch.tensor([s.exit == "targets_reached" for s in states], device=dev)
        d = compiled.durations
        self._d_state = torch.tensor(
            [d["extension"] if s.exit == "targets_reached" else d["retraction"] for s in states], device=dev
        )  # [S] fraction of the cycle the state ideally lasts
        self._d_sub = torch.tensor([d[sub] for sub in SUB_STATES], device=dev)  # [3]
        self._start = compiled.state_index(compiled.start)
        self.poses = PoseTable(compiled, self.kinematics, device=dev)
        self.reflexes = ReflexTables.build(compiled, device=dev) if compiled.reflexes else None
        self._rows = torch.arange(self.num_envs, device=dev)
        nominal = self.kinematics.nominal
        self._nominal_pk = nominal[:, 1:3].unsqueeze(0)  # [1, L, 2] hip, knee
        self._abduction = nominal[:, 0:1].unsqueeze(0).expand(self.num_envs, L, 1)  # [N, L, 1]
        self._allocate()
        self.reset()

    # ---- per-robot state ---------------------------------------------------------------
    def _allocate(self) -> None:
        N, L, dev = self.num_envs, len(self.legs), self.device
        R = self.reflexes.count if self.reflexes is not None else 0
        self.state = torch.zeros(N, dtype=torch.long, device=dev)  # FSM state index
        self.sub = torch.zeros(N, L, dtype=torch.long, device=dev)  # leg sub-states 0/1/2
        self.steps = torch.zeros(N, device=dev)  # control steps spent in the state
        self.prior = torch.zeros(N, L, 2, device=dev)  # p: previous prior target (rad)
        self.entry = torch.zeros(N, L, 2, device=dev)  # e_{i-1}: target at sub-state entry
        self.last_target = torch.zeros(N, L, 2, device=dev)  # e_i driven to at the last step
        self.airborne = torch.zeros(N, L, dtype=torch.bool, device=dev)  # lost contact in s1/s2
        self.reflex = torch.zeros(N, dtype=torch.long, device=dev)  # 1 + reflex index, 0 none
        self.reflex_step = torch.zeros(N, dtype=torch.long, device=dev)
        self.reflex_steps = torch.zeros(N, device=dev)  # control steps spent in the step
        self.reflex_leg = torch.zeros(N, L, dtype=torch.bool, device=dev)  # "self", one-hot
        self.modifiers = torch.zeros(N, L, 4, device=dev)  # lift m, hip rad, retract, hold
        self.moved = torch.zeros(N, L, dtype=torch.bool, device=dev)  # legs the step moves
        self.hold_target = torch.zeros(N, L, 2, device=dev)
        self.fired = torch.zeros(N, max(R, 1), dtype=torch.bool, device=dev)  # this visit

    @torch.no_grad()
    def reset(self, mask: torch.Tensor | None = None) -> None:
        """Reset the masked robots (all if None) to the start state at the nominal pose.
        The first step after a reset cannot count targets as reached (last target = inf)."""
        fresh = {
            "state": torch.full_like(self.state, self._start),
            "sub": self._phase[self._start].expand_as(self.sub),
            "steps": torch.zeros_like(self.steps),
            "prior": self._nominal_pk.expand_as(self.prior),
            "entry": self._nominal_pk.expand_as(self.entry),
            "last_target": torch.full_like(self.last_target, float("inf")),
            "airborne": torch.zeros_like(self.airborne),
            "reflex": torch.zeros_like(self.reflex),
            "reflex_step": torch.zeros_like(self.reflex_step),
            "reflex_steps": torch.zeros_like(self.reflex_steps),
            "reflex_leg": torch.zeros_like(self.reflex_leg),
            "modifiers": torch.zeros_like(self.modifiers),
            "moved": torch.zeros_like(self.moved),
            "hold_target": self._nominal_pk.expand_as(self.hold_target),
            "fired": torch.zeros_like(self.fired),
        }
        for name, value in fresh.items():
            if mask is None:
                setattr(self, name, value.clone())
            else:
                current = getattr(self, name)
                m = mask.to(self.device).view(-1, *([1] * (current.ndim - 1)))
                setattr(self, name, torch.where(m, value, current))

    # ---- the control step ----------------------------------------------------------------
    @torch.no_grad()
    def step(self, rho: torch.Tensor, contacts: torch.Tensor, joint_pos: torch.Tensor) -> PriorOutput:
        """rho [N, 3] (f Hz, A rad, h m); contacts [N, L] bool; joint_pos [N, L, 3] rad."""
        if contacts.dtype != torch.bool:
            contacts = contacts > 0.5
        rho = rho.to(self.prior.dtype)
        N, L, tol = self.num_envs, len(self.legs), self.tolerance
        state, sub, prior = self.state, self.sub, self.prior
        swing = self._swing[state]  # [N, L]
        reached = ((joint_pos[..., 1:3] - self.last_target).abs() <= tol).all(-1)  # [N, L]
        airborne = self.airborne | ~contacts
        T = ideal_cycle_steps(rho[:, 0], self.dt)  # [N]
        state_limit = self.timeout * T * self._d_state[state]
        exit_ok = torch.where(
            self._exit_on_targets[state], (reached | ~swing).all(-1), (contacts | ~swing).all(-1)
        ) | (self.steps >= state_limit)
        modifiers = self.modifiers
        if self.reflexes is None:
            advance, retry = exit_ok, None
        else:
            advance, retry, modifiers = self._reflex_update(
                swing, sub, reached, contacts, airborne, exit_ok, state_limit
            )
        # ---- FSM transition ----
        new_state = torch.where(advance, self._next[state], state)
        new_sub = self._phase[new_state]
        changed = new_sub != sub
        if retry is not None:
            reenter = advance | retry
            changed = changed | (retry.unsqueeze(-1) & swing)
            self.fired = self.fired & ~reenter.unsqueeze(-1)
        else:
            reenter = advance
        self.steps = torch.where(reenter, 0.0, self.steps) + 1.0
        self.entry = torch.where(changed.unsqueeze(-1), prior, self.entry)
        self.airborne = airborne & ~changed
        self.state, self.sub = new_state, new_sub
        # ---- targets and interpolation ----
        if self.reflexes is None:
            table = self.poses.targets(rho)  # [N, L, 3, 2]
            pose_index = new_sub
        else:
            table = self.poses.targets(rho, modifiers[..., _LIFT], modifiers[..., _HIP])
            pose_index = torch.where(modifiers[..., _RETRACT] > 0.5, SUB_STATE_CODE["retraction"], new_sub)
        target = table.gather(2, pose_index.view(N, L, 1, 1).expand(N, L, 1, 2)).squeeze(2)
        if self.reflexes is not None:
            target = torch.where((modifiers[..., _HOLD] > 0.5).unsqueeze(-1), self.hold_target, target)
        n = interpolation_steps(T.unsqueeze(-1), self._d_sub[new_sub]).unsqueeze(-1)  # [N, L, 1]
        k = gain((target - self.entry).abs(), n, tol)
        self.prior = prior + k * (target - prior)
        self.last_target = target
        return self.observe()

    def _reflex_update(self, swing, sub, reached, contacts, airborne, exit_ok, state_limit):
        """Triggers, reflex step exits and resumes; updates the reflex buffers and returns
        (advance [N], retry [N], modifiers [N, L, 4] for this step's targets)."""
        tables, N, L = self.reflexes, self.num_envs, len(self.legs)
        in_reflex = self.reflex > 0
        # -- triggers (robots in no reflex; each reflex at most once per state visit) --
        allowed = ~self.fired & ~in_reflex.unsqueeze(-1)  # [N, R]
        fire = tables.fire(sub, contacts & airborne, ~contacts, reached, allowed)  # [N, R, L]
        fire_r = fire.any(-1)  # [N, R]
        first_r = fire_r & (fire_r.cumsum(-1) == 1)  # lowest code firing, one-hot [N, R]
        fired_now = fire_r.any(-1)  # [N]
        fire_legs = (fire & first_r.unsqueeze(-1)).any(1)  # legs firing that reflex [N, L]
        self_leg = fire_legs & (fire_legs.cumsum(-1) == 1)  # lowest-index leg, one-hot
        # -- the active reflex's step: exit, next step, resume --
        r_cur = (self.reflex - 1).clamp_min(0)
        row = r_cur * tables.max_steps + self.reflex_step
        kind = tables.step_exit[row]
        step_limit = tables.step_limit[row]
        step_limit = torch.where(step_limit > 0, step_limit, state_limit)
        done = torch.where(
            kind == _TARGETS_EXIT,
            (reached | ~self.moved).all(-1),
            (kind == _CONTACT_EXIT) & (contacts & self.reflex_leg).any(-1),
        ) | (self.reflex_steps >= step_limit)
        step_exit = in_reflex & done
        next_step = self.reflex_step + step_exit.long()
        finished = step_exit & (next_step >= tables.num_steps[r_cur])
        resume = tables.resume[r_cur]
        retry = finished & (resume == _RETRY)
        advance = (~in_reflex & ~fired_now & exit_ok) | (finished & (resume == _NEXT))
        # -- new reflex / step bookkeeping --
        entering = fired_now | (step_exit & ~finished)  # robots starting a reflex step
        r_index = torch.where(fired_now, first_r.long().argmax(-1) + 1, self.reflex)
        self.reflex = torch.where(finished, 0, r_index)
        self.reflex_step = torch.where(fired_now | finished, 0, next_step)
        self.reflex_steps = torch.where(entering, 0.0, self.reflex_steps) + 1.0
        self.reflex_leg = torch.where(fired_now.unsqueeze(-1), self_leg, self.reflex_leg)
        self.fired = self.fired | first_r
        new_row = (self.reflex - 1).clamp_min(0) * tables.max_steps + self.reflex_step
        effect, moved = tables.step_effects(new_row, self.reflex_leg, swing)
        keep = (~(fired_now | finished)).to(effect.dtype).view(N, 1, 1)  # same reflex goes on
        modifiers = self.modifiers * keep
        modifiers = torch.where(entering.view(N, 1, 1), modifiers + effect, modifiers)
        new_hold = entering.unsqueeze(-1) & (effect[..., _HOLD] > 0.5)
        self.hold_target = torch.where(new_hold.unsqueeze(-1), self.prior, self.hold_target)
        self.moved = torch.where(entering.unsqueeze(-1), moved, self.moved)
        self.modifiers = modifiers
        return advance, retry, modifiers

    # ---- observation -------------------------------------------------------------------
    def initial_features(self) -> dict[str, torch.Tensor]:
        """The features of a robot right after a reset, for all N (the start state)."""
        N = self.num_envs
        return {
            "leg_states": self._phase[self._start].to(torch.float32).expand(N, -1).clone(),
            "reflex": torch.zeros(N, 1, device=self.device),
            "state": torch.full((N,), self._start, dtype=torch.long, device=self.device),
        }

    def observe(self) -> PriorOutput:
        """The current prior targets [N, L, 3] and features, without stepping."""
        targets = torch.cat((self._abduction, self.prior), dim=-1)
        if self.reflexes is None:
            reflex = torch.zeros(self.num_envs, 1, device=self.device)
        else:
            reflex = self.reflexes.codes[self.reflex].unsqueeze(-1)
        return PriorOutput(
            targets=targets,
            features={"leg_states": self.sub.to(targets.dtype), "reflex": reflex, "state": self.state},
        )
