"""Target poses of every leg in every sub-automaton state, for a batch, from the spec.

`PoseTable(compiled, kinematics)` compiles the 2·L·3 pose expressions into one `ExprBank`.
`targets(rho, lift_offset, hip_offset)` returns the (hip, knee) target of every leg in every
sub-state, [N, L, 3, 2] rad, clamped to the joint limits:
  * (hip, knee) poses are used as given; (hip, lift) poses solve the knee through the leg's
    kinematics with the hip fixed (lift = foot height above the nominal depth, m);
  * reflex modifiers: the hip offset (rad) is added to the hip; a non-zero lift offset (m)
    moves the foot up (knee re-solved at the modified hip; for a (hip, knee) pose the foot
    height is first computed from the pose by forward kinematics).
"""
from __future__ import annotations

import torch

from pmfsm.dsl.compiled import SUB_STATES, CompiledFSM
from pmfsm.errors import UserError
from pmfsm.runtime.expr import ExprBank
from pmfsm.runtime.kinematics import HIP, KNEE, LegKinematics


class PoseTable:
    def __init__(self, compiled: CompiledFSM, kinematics: LegKinematics, device=None):
        legs = list(compiled.legs)
        hips, seconds, is_lift = [], [], []
        for leg in legs:
            by_sub = compiled.poses.get(leg, {})
            row = []
            for sub in SUB_STATES:
                pose = by_sub.get(sub)
                if pose is None:
                    raise UserError(f"{compiled.source or compiled.gait}: leg {leg} has no {sub} pose")
                if (pose.knee is None) == (pose.lift is None):
                    raise UserError(
                        f"{compiled.source or compiled.gait}: the {sub} pose of leg {leg} must set "
                        "exactly one of knee and lift"
                    )
                hips.append(pose.hip)
                seconds.append(pose.lift if pose.lift is not None else pose.knee)
                row.append(pose.lift is not None)
            is_lift.append(row)
        self.num_legs = len(legs)
        self.bank = ExprBank(hips + seconds, device=device)
        self.is_lift = torch.tensor(is_lift, dtype=torch.bool, device=device)  # [L, 3]
        self.all_lift = bool(self.is_lift.all())
        self.kin = kinematics.to(device)
        self.depth = self.kin.nominal_depth().view(-1, 1)  # [L, 1] m
        # joint limits of (hip, knee), broadcast against [N, L, 3, 2]
        self.lower = self.kin.lower[:, HIP : KNEE + 1].reshape(1, -1, 1, 2).contiguous()
        self.upper = self.kin.upper[:, HIP : KNEE + 1].reshape(1, -1, 1, 2).contiguous()

    def targets(self, rho: torch.Tensor, lift_offset=None, hip_offset=None) -> torch.Tensor:
        """rho [N, 3] (f, A, h); offsets [N, L] or None -> [N, L, 3, 2] (hip, knee) rad."""
        n, L = rho.shape[0], self.num_legs
        values = self.bank(rho)  # [N, 2·L·3]
        hip0 = values[:, : L * 3].reshape(n, L, 3)
        second = values[:, L * 3 :].reshape(n, L, 3)  # lift (m) or knee (rad)
        hip = hip0 if hip_offset is None else hip0 + hip_offset.unsqueeze(-1)
        if self.all_lift:
            z = second - self.depth
        else:
            z = torch.where(self.is_lift, second - self.depth, self.kin.foot_z(hip0, second))
        if lift_offset is not None:
            z = z + lift_offset.unsqueeze(-1)
        knee = self.kin.knee_for_z(hip, z)
        if not self.all_lift:
            keep = ~self.is_lift if lift_offset is None else ~self.is_lift & (lift_offset.unsqueeze(-1) == 0)
            knee = torch.where(keep, second, knee)
        return torch.clamp(torch.stack((hip, knee), dim=-1), self.lower, self.upper)
