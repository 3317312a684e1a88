"""Reflexes as data: tensor tables built once from a CompiledFSM's `reflexes`.

Indices: R reflexes (sorted by code, so a lower index is a lower code and wins ties),
S = the most steps any reflex has, A = the most actions any step has, L legs. Every
(reflex, step) pair is flattened to one row `r * S + s` of the per-step tables so a batch
of robots, each in its own reflex and step, gathers its row with one index op.

An action changes the *modifiers* of the legs it selects: a foot-lift offset (m), a hip
offset (rad), "use the retraction pose instead of the current one", "hold the target it
had when the step began". Modifiers accumulate over the steps of one reflex and are
cleared when the reflex ends. See docs/runtime.md.
"""
from __future__ import annotations

from dataclasses import dataclass

import torch

from pmfsm.dsl.compiled import SUB_STATE_CODE, CompiledFSM

SELECTOR_KINDS = ("self", "others", "swing", "stance", "all")  # "legs" is the fixed mask
EVENTS = ("contact", "no_contact")
WHEN = ("before_targets", "at_targets", "any")
STEP_EXITS = ("targets_reached", "contact", "steps")
RESUMES = ("retry", "next", "continue")
# per action kind: (lift coefficient: m of foot lift per unit amount, hip coefficient,
# retract, hold, only support legs)
ACTION_EFFECTS = {
    "lift": (1.0, 0.0, 0.0, 0.0, False),
    "extend": (-1.0, 0.0, 0.0, 0.0, False),
    "bend": (1.0, 0.0, 0.0, 0.0, False),
    "lower_torso": (1.0, 0.0, 0.0, 0.0, True),
    "swing": (0.0, 1.0, 0.0, 0.0, False),
    "retract": (0.0, 0.0, 1.0, 0.0, False),
    "hold": (0.0, 0.0, 0.0, 1.0, False),
}
EFFECTS = 4  # columns of `effect`: lift (m), hip (rad), retract (flag), hold (flag)


@dataclass
class ReflexTables:
    """All reflex data as tensors (see the module docstring for R, S, A, L)."""

    count: int  # R
    max_steps: int  # S
    codes: torch.Tensor  # [R+1] float, codes[0] = 0 (no reflex), codes[1 + r] = code of r
    trigger_sub: torch.Tensor  # [R] long: sub-state the leg must be in
    trigger_event: torch.Tensor  # [R] long: index into EVENTS
    trigger_when: torch.Tensor  # [R] long: index into WHEN
    resume: torch.Tensor  # [R] long: index into RESUMES
    num_steps: torch.Tensor  # [R] long
    step_exit: torch.Tensor  # [R*S] long: index into STEP_EXITS
    step_limit: torch.Tensor  # [R*S] float: the step's `steps` (0 = default timeout)
    selector: torch.Tensor  # [R*S, A, 5] float: one-hot over SELECTOR_KINDS
    fixed_legs: torch.Tensor  # [R*S, A, L] bool: legs of a "legs" selector
    support_only: torch.Tensor  # [R*S, A] bool: the action applies to support legs only
    effect: torch.Tensor  # [R*S, A, 4] float: lift coef*amount, hip coef*amount, retract, hold

    @classmethod
    def build(cls, compiled: CompiledFSM, device=None) -> "ReflexTables":
        legs = list(compiled.legs)
        reflexes = sorted(compiled.reflexes, key=lambda r: r.code)
        R = len(reflexes)
        S = max([len(r.steps) for r in reflexes] + [1])
        A = max([len(st.actions) for r in reflexes for st in r.steps] + [1])
        L = len(legs)
        step_exit = torch.zeros(R * S, dtype=torch.long)
        step_limit = torch.zeros(R * S)
        selector = torch.zeros(R * S, A, len(SELECTOR_KINDS))
        fixed = torch.zeros(R * S, A, L, dtype=torch.bool)
        support_only = torch.zeros(R * S, A, dtype=torch.bool)
        effect = torch.zeros(R * S, A, EFFECTS)
        for r, reflex in enumerate(reflexes):
            if not reflex.steps:
                raise ValueError(f"reflex {reflex.id!r} has no steps")
            for s, step in enumerate(reflex.steps):
                row = r * S + s
                step_exit[row] = STEP_EXITS.index(step.exit)
                step_limit[row] = float(step.steps)
                for a, action in enumerate(step.actions):
                    kind = action.selector.kind
                    if kind == "legs":
                        for leg in action.selector.legs:
                            fixed[row, a, legs.index(leg)] = True
                    else:
                        selector[row, a, SELECTOR_KINDS.index(kind)] = 1.0
                    lift, hip, retract, hold, only_support = ACTION_EFFECTS[action.kind]
                    effect[row, a] = torch.tensor(
                        [lift * action.amount, hip * action.amount, retract, hold]
                    )
                    support_only[row, a] = only_support
        long = lambda values: torch.tensor(values, dtype=torch.long, device=device)
        return cls(
            count=R,
            max_steps=S,
            codes=torch.tensor([0.0] + [float(r.code) for r in reflexes], device=device),
            trigger_sub=long([SUB_STATE_CODE[r.trigger.state] for r in reflexes]),
            trigger_event=long([EVENTS.index(r.trigger.event) for r in reflexes]),
            trigger_when=long([WHEN.index(r.trigger.when) for r in reflexes]),
            resume=long([RESUMES.index(r.resume) for r in reflexes]),
            num_steps=long([len(r.steps) for r in reflexes]),
            step_exit=step_exit.to(device),
            step_limit=step_limit.to(device),
            selector=selector.to(device),
            fixed_legs=fixed.to(device),
            support_only=support_only.to(device),
            effect=effect.to(device),
        )

    def fire(self, sub, contact_event, no_contact_event, reached, allowed):
        """Which (reflex, leg) pairs fire: [N, R, L] bool.

        sub [N, L] long; contact_event, no_contact_event, reached [N, L] bool;
        allowed [N, R] bool (robot not in a reflex and reflex not fired this visit).
        """
        events = torch.stack((contact_event, no_contact_event))  # [2, N, L]
        when = torch.stack((~reached, reached, torch.ones_like(reached)))  # [3, N, L]
        ok = events[self.trigger_event] & when[self.trigger_when]  # [R, N, L]
        ok = ok.transpose(0, 1) & (sub.unsqueeze(1) == self.trigger_sub.view(1, -1, 1))
        return ok & allowed.unsqueeze(-1)

    def step_effects(self, row, self_leg_mask, swing):
        """The modifier changes of entering step `row` [N] (flattened index):
        returns (effect [N, L, 4], moved [N, L] bool). self_leg_mask, swing: [N, L] bool."""
        not_self = ~self_leg_mask
        basis = torch.stack(
            (self_leg_mask, not_self, swing & not_self, ~swing & not_self, torch.ones_like(swing)),
            dim=1,
        ).to(self.selector.dtype)  # [N, 5, L]
        mask = torch.bmm(self.selector[row], basis) > 0.5  # [N, A, L]
        mask = mask | self.fixed_legs[row]
        mask = mask & ~(self.support_only[row].unsqueeze(-1) & swing.unsqueeze(1))
        maskf = mask.to(self.effect.dtype)
        effect = torch.bmm(maskf.transpose(1, 2), self.effect[row])  # [N, L, 4]
        moved = mask.any(dim=1)
        return effect, moved
