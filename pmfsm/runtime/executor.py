"""FSMExecutor: a CompiledFSM (gait + reflexes) run for a batch of N robots in torch.

Per robot it holds the FSM state, each leg's sub-automaton state (s1 extension 0,
s2 retraction 1, s3 support 2), the steps spent in the state, the active reflex, its step
and the leg that fired it, and per leg the previous prior target p, the target e_{i-1} the
leg had when it entered its sub-state and the target it was last driven to. Each `step`:

1. "reached" per leg: hip and knee measured within δ of what was commanded at the last
   step: its target plus the feedback the policy added (`feedback`, clipped as applied);
2. reflex triggers (robots in no reflex), reflex step exits, FSM transitions (extension ->
   retraction when every swing leg reached its targets, retraction -> next row when every
   swing leg is in contact, or a timeout after timeout·T·d_state steps);
3. the targets of the (new) state from the current ρ = (f, A, h), modified by the active
   reflex (or the offsets a finished reflex carries until touchdown), and one step of the
   exponential interpolation (pmfsm.runtime.interpolation).

Telemetry per robot since its reset: `reflex_firings` [N, R] and `reflex_steps` [N, R]
(control steps spent in each reflex), R = reflexes in code order (`reflexes.ids`).

Everything is a tensor op over the batch: no loop over robots, no `.item()`, no
data-dependent shape, and no size but the inputs' own: `transition(state, ...)` is the same
step as a pure function (state tensors in, state tensors out), which `pmfsm export` traces
into the bundle's one ONNX graph (pmfsm.export.graph). docs/runtime.md gives the readings
of the paper behind each rule.
"""
from __future__ import annotations

import torch
from tensordict import TensorDict

from pmfsm.dsl.compiled import SUB_STATE_CODE, CompiledFSM
from pmfsm.errors import UserError
from pmfsm.runtime import fused
from pmfsm.runtime.interpolation import gain, ideal_cycle_steps, inverse_steps
from pmfsm.runtime.kinematics import LegKinematics
from pmfsm.runtime.output import PriorOutput
from pmfsm.runtime.prior import PriorTelemetry
from pmfsm.runtime.poses import PoseTable
from pmfsm.runtime.reflexes import ReflexTables
from pmfsm.runtime.states import StateTables

# the per-robot state, [N, ...] each: what `transition` takes and returns (and reset restores)
STATE = ("state", "sub", "steps", "prior", "entry", "last_target", "reflex_row", "reflex_leg",
         "reflex_steps", "reflex_key", "unfired", "hold_target", "contact_run", "air_run",
         "last_air", "carry_lift", "carry_hip", "reflex_firings", "reflex_steps_total")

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
    # nothing of the FSM itself is checked here: a CompiledFSM is compiled from a validated
    # spec (pmfsm.dsl.compile) or decoded from JSON by CompiledFSM.from_dict, which checks
    # its integrity (pmfsm.dsl.decode); the executor trusts it


class FSMExecutor:
    """Batched executor of a CompiledFSM; see the module docstring and docs/runtime.md."""

    def __init__(self, compiled: CompiledFSM, num_envs: int, dt: float, kinematics: LegKinematics,
                 device: torch.device | str | None = None, compile: bool = False):
        """compile: run `step` as the torch.compile'd `transition` (pmfsm.runtime.fused;
        CPU only; off by default and in every env: not bit-identical to eager)."""
        _check(compiled, kinematics, num_envs, dt)
        self.compiled = compiled
        self.device = torch.device(device) if device is not None else kinematics.nominal.device
        self.num_envs, self.dt = int(num_envs), float(dt)
        self.legs = tuple(compiled.legs)
        self.tolerance, self.timeout = float(compiled.tolerance), float(compiled.timeout)
        dev, L = self.device, len(self.legs)
        self.kinematics = kinematics.to(dev)
        self.state_names = tuple(s.name for s in compiled.states)
        self.poses = PoseTable(compiled, kinematics, device=dev)
        self.reflexes = (ReflexTables.build(compiled, self.dt, device=dev)
                         if compiled.reflexes else None)
        self.state_tables = StateTables.build(
            compiled, self.reflexes.match if self.reflexes is not None else None, device=dev)
        self._start = self.state_tables.start
        self._nothing_fired = torch.tensor(self.reflexes.count * L if self.reflexes else 0,
                                           device=dev)  # the "none" trigger column
        # observed reflex code per row, [Q, 1]
        self._code = self.reflexes.code.view(-1, 1) if self.reflexes is not None else None
        nominal = self.kinematics.nominal
        self._nominal_pk = nominal[:, 1:3].unsqueeze(0)  # [1, L, 2] hip, knee
        # (the step's constants carry no batch size: it follows the inputs, so the traced
        # graph takes any batch)
        self._abduction = nominal[:, 0:1].unsqueeze(0)  # [1, L, 1]
        self._allocate()
        self._fresh = self._fresh_state()
        self.reset()
        on = compile and self.device.type == "cpu"
        self._fused = fused.fused_transition(self) if on else None

    # ---- per-robot state ---------------------------------------------------------------
    def _allocate(self) -> None:
        N, L, dev = self.num_envs, len(self.legs), self.device
        self.state = torch.zeros(N, dtype=torch.long, device=dev)  # FSM state index
        self.sub = torch.zeros(N, L, dtype=torch.long, device=dev)  # leg sub-states 0/1/2
        self.steps = torch.zeros(N, device=dev)  # control steps spent in the state
        self.prior = torch.zeros(N, L, 2, device=dev)  # p: previous prior target (rad)
        self.entry = torch.zeros(N, L, 2, device=dev)  # e_{i-1}: target at sub-state entry
        self.last_target = torch.zeros(N, L, 2, device=dev)  # e_i driven to at the last step
        self.reflex_row = torch.zeros(N, dtype=torch.long, device=dev)  # 0, or 1 + r·S + step
        self.reflex_leg = torch.zeros(N, dtype=torch.long, device=dev)  # the leg that fired
        self.reflex_steps = torch.zeros(N, device=dev)  # control steps spent in the step
        self.reflex_key = torch.zeros(N, dtype=torch.long, device=dev)  # (row·S + state)·L + leg
        R = self.reflexes.count if self.reflexes is not None else 0
        # [N, R·L]: reflexes that have NOT fired in this visit of the state (a retry is the
        # same visit); kept as the complement, which is what the triggers read
        self.unfired = torch.ones(N, R * L, dtype=torch.bool, device=dev)
        self.hold_target = torch.zeros(N, L, 2, device=dev)
        # trigger guards: per leg, consecutive control steps in / out of contact, and the
        # length of the airborne run that ended when the current contact began (0 after a
        # sub-state change: a contact counts only after lift-off in this sub-state)
        self.contact_run = torch.zeros(N, L, device=dev)
        self.air_run = torch.zeros(N, L, device=dev)
        self.last_air = torch.zeros(N, L, device=dev)
        # offsets (m, rad) a finished reflex leaves on a leg until it next enters support
        self.carry_lift = torch.zeros(N, L, device=dev)
        self.carry_hip = torch.zeros(N, L, device=dev)
        self.reflex_firings = torch.zeros(N, R, device=dev)  # per reflex, since reset
        self.reflex_steps_total = torch.zeros(N, R, device=dev)  # control steps in each

    @torch.no_grad()
    def reset(self, mask: torch.Tensor | None = None) -> None:
        """Reset the masked robots (all if None) to the start state at the nominal pose.
        The first step after a reset counts no target as reached (last target = inf)."""
        # The fresh state is a TensorDict built once; the masked select stays one torch.where
        # per buffer: one TensorDict.where over the same buffers measured 2.5x slower (78 vs
        # 193 us at N = 64, benchmarks/bench_executor_reset.py), and a reset runs whenever a
        # robot's episode ends
        if mask is None:
            for name, value in self._fresh.items():
                setattr(self, name, value.clone())
            return
        mask = mask.to(self.device)
        for name, value in self._fresh.items():
            current = getattr(self, name)
            setattr(self, name, torch.where(mask.view(-1, *([1] * (current.ndim - 1))), value, current))

    def fresh_state(self) -> dict[str, torch.Tensor]:
        """One robot's state right after a reset, [1, ...] per name of STATE."""
        return {name: self._fresh[name][:1].clone() for name in STATE}

    def transition(self, state: dict[str, torch.Tensor], rho: torch.Tensor,
                   contacts: torch.Tensor, joint_pos: torch.Tensor,
                   feedback: torch.Tensor | None = None, body: torch.Tensor | None = None
                   ) -> tuple[dict[str, torch.Tensor], PriorOutput]:
        """The control step as a pure function: (the state [B, ...] per name of STATE, the
        inputs of `step`) -> (the next state, the PriorOutput). The same code as `step`
        (which is this on the executor's own buffers); the executor's buffers are left as
        they were. Any batch B, not only num_envs: `pmfsm export` traces it."""
        own = {name: getattr(self, name) for name in STATE}
        try:
            for name in STATE:
                setattr(self, name, state[name])
            out = self._step(rho, contacts, joint_pos, feedback, body)
            return {name: getattr(self, name) for name in STATE}, out
        finally:
            for name, value in own.items():
                setattr(self, name, value)

    def _fresh_state(self) -> TensorDict:
        """Every per-robot buffer as it is right after a reset, [N, ...], built once."""
        zeros = {k: torch.zeros_like(getattr(self, k)) for k in (
            "steps", "reflex_row", "reflex_leg", "reflex_steps", "reflex_key",
            "contact_run", "air_run", "last_air", "carry_lift", "carry_hip",
            "reflex_firings", "reflex_steps_total")}
        return TensorDict({
            **zeros,
            "unfired": torch.ones_like(self.unfired),
            "state": torch.full_like(self.state, self._start),
            "sub": self.state_tables.phase[self._start].expand_as(self.sub).clone(),
            "prior": self._nominal_pk.expand_as(self.prior).clone(),
            "entry": self._nominal_pk.expand_as(self.entry).clone(),
            "last_target": torch.full_like(self.last_target, float("inf")),
            "hold_target": self._nominal_pk.expand_as(self.hold_target).clone(),
        }, batch_size=[self.num_envs], device=self.device)

    # ---- the control step ----------------------------------------------------------------
    # inference mode, not no_grad: no version counters or view tracking on the ~150 ops
    # (the prior step inside the env 5-21 % faster at N = 64, results/bench/env_breakdown.txt;
    # env steps/s before/after in results/bench/env.txt). Safe because the state is changed in
    # place only here, and what leaves the step reaches the policy's graph only through
    # numpy copies (the mujoco backend) or out-of-place torch ops (a device backend), which
    # give normal tensors.
    @torch.inference_mode()
    def step(self, rho: torch.Tensor, contacts: torch.Tensor, joint_pos: torch.Tensor,
             feedback: torch.Tensor | None = None, body: torch.Tensor | None = None) -> PriorOutput:
        """rho [N, 3] (f Hz, A rad, h m); contacts [N, L] bool; joint_pos [N, L, 3] rad;
        feedback [N, L, 2] rad: what was added to the last step's hip and knee targets
        before they were sent (None: nothing), so "reached" is judged against the command;
        body [N, 2] rad: the trunk's (roll, pitch), read by poses that name them (None:
        level)."""
        if self._fused is not None:  # the compiled `transition` (pmfsm.runtime.fused)
            return fused.step(self, STATE, rho, contacts, joint_pos, feedback, body)
        return self._step(rho, contacts, joint_pos, feedback, body)

    def _step(self, rho, contacts, joint_pos, feedback, body) -> PriorOutput:
        """The body of `step` (and `transition`): reads and replaces the state buffers
        (never changes one in place: `transition` hands them in)."""
        if contacts.dtype != torch.bool:
            contacts = contacts > 0.5
        if rho.dtype != self.prior.dtype:
            rho = rho.to(self.prior.dtype)
        # (table lookups use index_select: several times faster than tensor[index] on CPU;
        # each op costs a few µs at N = 64 whatever its size, so the step is written in as
        # few ops as it can be: results/bench/executor_ops.txt)
        tol, state, sub, prior = self.tolerance, self.state, self.sub, self.prior
        # ---- what the sensors say about the targets of the last step ----
        commanded = self.last_target if feedback is None else self.last_target + feedback
        error = (joint_pos[..., 1:3] - commanded).abs_().amax(-1)  # [N, L] rad, worst joint
        reached = error <= tol  # [N, L]
        tables = self.state_tables
        flags = tables.flags.index_select(0, state).split(tables.flag_sizes, dim=1)
        not_swing, swing, on_targets = flags[0], flags[1], flags[2]  # [N, L] x 2, [N, 1]
        T = ideal_cycle_steps(rho[:, 0], self.dt)  # [N]
        state_limit = T * tables.limit_per_T.index_select(0, state)
        # extension states exit when every swing leg reached its targets, retraction states
        # when every swing leg touches down
        exit_ok = (torch.where(on_targets, reached, contacts) | not_swing).all(-1) \
            | (self.steps >= state_limit)
        if self.reflexes is None:
            advance = reenter = exit_ok
        else:
            advance, reenter = self._reflex_update(
                state, error, reached, contacts, exit_ok, state_limit, flags[3]
            )
        # ---- FSM transition ----
        new_state = torch.where(advance, tables.next.index_select(0, state), state)
        new_sub = tables.phase.index_select(0, new_state)
        changed = new_sub != sub  # legs entering a sub-state (re-entered on a retry)
        if self.reflexes is not None:
            changed = changed | (reenter.unsqueeze(-1) & swing)
        self.steps = torch.where(reenter, 0.0, self.steps).add_(1.0)
        self.entry = torch.where(changed.unsqueeze(-1), prior, self.entry)
        if self.reflexes is not None:
            reflexes = self.reflexes
            self.last_air = torch.where(changed, 0.0, self.last_air)
            if reflexes.uses_lift or reflexes.uses_hip:  # carried offsets end at touchdown
                touchdown = changed & (new_sub == SUB_STATE_CODE["support"])
            if reflexes.uses_lift:
                self.carry_lift = torch.where(touchdown, 0.0, self.carry_lift)
            if reflexes.uses_hip:
                self.carry_hip = torch.where(touchdown, 0.0, self.carry_hip)
        self.state, self.sub = new_state, new_sub
        # ---- targets and interpolation ----
        if self.reflexes is None:
            target = self.poses.targets(rho, new_sub, body=body)  # [N, L, 2]
        else:
            target = self._reflex_targets(rho, new_sub, body)
        inv_n = inverse_steps(T.unsqueeze(-1), tables.d_sub).gather(1, new_sub)  # [N, L]
        k = gain((target - self.entry).abs_(), inv_n.unsqueeze(-1), tol)
        self.prior = torch.addcmul(prior, k, target - prior)
        self.last_target = target
        return self.observe()

    def _reflex_update(self, state, error, reached, contacts, exit_ok, state_limit, match):
        """Triggers, reflex step exits and resumes; updates the reflex buffers (row, leg,
        steps, key, guards, carried offsets, telemetry) and returns (advance [N], reenter
        [N]: advance or retry). error [N, L] rad: worst joint's distance to the command;
        match [N, R·L]: the trigger columns whose sub-state the legs are in."""
        tables, L = self.reflexes, len(self.legs)
        row, key = self.reflex_row, self.reflex_key
        in_reflex, idle, has_limit, end_retry, end_next, last = \
            tables.row_flags.index_select(0, row).unbind(1)
        fired_now, column = self._triggers(error, contacts, in_reflex | exit_ok, match)
        # -- the active step: exit (a retracted leg is done on touchdown), next step, resume;
        # a step without a declared timeout lasts at most the frozen state's ideal duration --
        retracted = tables.retract.index_select(0, key) & contacts
        # (column 2 never met: error is >= 0 or NaN; a comparison is one op where zeros_like
        # exports as Shape + ConstantOfShape; the reshapes name no batch size, so the ONNX
        # graph reshapes to constants instead of computing each shape from the batch's)
        met = torch.stack((reached | retracted, contacts, error < 0.0), dim=-1)  # [N, L, 3]
        done = (met | tables.exit_free.index_select(0, key)).view(-1, 3 * L).all(-1)
        step_limit = torch.where(has_limit, tables.limit.index_select(0, row),
                                 state_limit / self.timeout)
        step_exit = done | (self.reflex_steps >= step_limit)
        reenter = step_exit & end_retry
        advance = (exit_ok & idle) | (step_exit & end_next)
        # -- a finishing reflex leaves its lift/hip offsets on the legs until touchdown --
        ending = (step_exit & last).unsqueeze(-1)
        if tables.uses_lift:
            self.carry_lift = torch.where(
                ending, self.carry_lift + tables.lift.index_select(0, key), self.carry_lift)
        if tables.uses_hip:
            self.carry_hip = torch.where(
                ending, self.carry_hip + tables.hip.index_select(0, key), self.carry_hip)
        # -- bookkeeping --
        new_row = torch.where(
            fired_now,
            tables.first_row.index_select(0, column),
            torch.where(step_exit, tables.next_row.index_select(0, row), row),
        )
        self.reflex_leg = torch.where(fired_now, tables.fired_leg.index_select(0, column),
                                      self.reflex_leg)
        # a new visit of a state starts afresh; a firing uses up its reflex for the visit
        self.unfired = (self.unfired & tables.keeps_unfired.index_select(0, column)) \
            | advance.unsqueeze(-1)
        self.reflex_firings = self.reflex_firings + tables.onehot_or_none.index_select(0, column)
        self.reflex_steps_total = self.reflex_steps_total + \
            tables.row_onehot.index_select(0, new_row)
        same_step = new_row == row  # (the complement of "a new step": one op fewer in ONNX)
        self.reflex_steps = torch.where(same_step, self.reflex_steps, 0.0).add_(1.0)
        self.reflex_row = new_row
        # the FSM state is frozen in a reflex, so (row, state, leg) finds its modifiers
        key = torch.add(self.reflex_leg, state, alpha=L)
        self.reflex_key = torch.add(key, new_row, alpha=len(self.state_names) * L)
        if tables.uses_hold:
            starts = (~same_step & (new_row > 0)).unsqueeze(-1)
            start_hold = starts & tables.hold_start.index_select(0, self.reflex_key)
            self.hold_target = torch.where(start_hold.unsqueeze(-1), self.prior, self.hold_target)
        return advance, advance | reenter

    def _triggers(self, error, contacts, blocked, match):
        """Update the per-leg contact/airborne runs and return (fired_now [N], column [N]:
        the trigger column, reflex·L + leg, that fires, or R·L where nothing fires).
        blocked [N]: robots already in a reflex or leaving their state this step, which
        fire nothing."""
        tables, L = self.reflexes, len(self.legs)
        # -- trigger guards: contact / airborne runs per leg (control steps) --
        began = contacts & (self.contact_run == 0)
        self.last_air = torch.where(began, self.air_run, self.last_air)
        self.contact_run = torch.where(contacts, self.contact_run + 1.0, 0.0)
        self.air_run = torch.where(contacts, 0.0, self.air_run + 1.0)
        # -- triggers [N, R, L], each three conditions (ReflexTables.cond_*): the event's
        # run lasts `dwell` steps, a contact came after `min_air` steps off the ground, and
        # the leg is near its target (at) or not (before) within `within` (-e >= -w is
        # e <= w exactly, NaN included) --
        quantities = torch.stack((self.contact_run, self.air_run, self.last_air, error.neg()), 1)
        met = quantities.index_select(1, tables.cond_rows) >= tables.cond_threshold  # [N, 3R, L]
        met = (met ^ tables.cond_flip) | tables.cond_free
        # each reflex at most once per visit of the state (a retry is the same visit)
        R = tables.count
        fire = met.view(-1, R, 3, L).all(2).view(-1, R * L) & match & self.unfired
        # lowest code, then lowest leg index (argmax returns the first maximum;
        # Tensor.max(dim) is far slower on CPU)
        # (any = the uint8 max, above `blocked` exactly when some column fires and the robot
        # is not blocked: two ops where any, ~ and & are five in ONNX, the cast shared)
        fire = fire.to(torch.uint8)
        fired_now = fire.amax(-1) > blocked
        first = fire.argmax(-1)
        return fired_now, torch.where(fired_now, first, self._nothing_fired)

    def _reflex_targets(self, rho, sub, body=None):
        """Targets [N, L, 2] with the active reflex's modifiers (looked up by its key)."""
        tables, key = self.reflexes, self.reflex_key
        pose_index = sub
        if tables.uses_retract:
            pose_index = torch.where(tables.retract.index_select(0, key),
                                     SUB_STATE_CODE["retraction"], sub)
        lift = self.carry_lift + tables.lift.index_select(0, key) if tables.uses_lift else None
        hip = self.carry_hip + tables.hip.index_select(0, key) if tables.uses_hip else None
        target = self.poses.targets(rho, pose_index, lift, hip, body)
        if tables.uses_hold:
            held = tables.hold.index_select(0, key).unsqueeze(-1)
            target = torch.where(held, self.hold_target, target)
        return target

    # ---- observation -------------------------------------------------------------------
    def initial_features(self) -> dict[str, torch.Tensor]:
        """The features of a robot right after a reset, for all N (the start state)."""
        N = self.num_envs
        return {
            "leg_states": self.state_tables.phase[self._start].to(torch.float32)
            .expand(N, -1).clone(),
            "reflex": torch.zeros(N, 1, device=self.device),
            "state": torch.full((N,), self._start, dtype=torch.long, device=self.device),
        }

    @property
    def reflex_ids(self) -> tuple[str, ...]:
        """The reflexes' ids in code order; () without reflexes (pmfsm.runtime.prior)."""
        return self.reflexes.ids if self.reflexes is not None else ()

    def telemetry(self) -> PriorTelemetry:
        """The active reflex's code [N, 1] and each reflex's firings and steps [N, R]."""
        code = torch.zeros(self.num_envs, 1, device=self.device) if self.reflexes is None \
            else self._code.index_select(0, self.reflex_row)
        return PriorTelemetry(code, self.reflex_firings, self.reflex_steps_total)

    def observe(self) -> PriorOutput:
        """The current prior targets [N, L, 3] and features, without stepping."""
        targets = torch.cat((self._abduction.expand_as(self.prior[..., :1]), self.prior), dim=-1)
        if self.reflexes is None:
            reflex = torch.zeros_like(self.steps).unsqueeze(-1)
        else:
            reflex = self._code.index_select(0, self.reflex_row)
        return PriorOutput(
            targets=targets,
            features={"leg_states": self.sub.to(targets.dtype), "reflex": reflex, "state": self.state},
        )
