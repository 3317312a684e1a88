"""Target poses of every leg in every sub-automaton state, for a batch, from the spec.

`PoseTable(compiled, kinematics)` compiles the 2·L·3 pose expressions once into one
`ExprBank`. `targets(rho, pose_index, lift_offset, hip_offset, body)` returns the (hip, knee)
target of every leg in the sub-state it is given, [N, L, 2] rad, clamped to the joint
limits:
  * (hip, knee) poses are used as given; (hip, lift) poses solve the knee through the leg's
    kinematics with the hip fixed (lift = foot height above the nominal depth H_nom, m):
        κ = −acos(clamp((−z − l1·cos θ)/l2, −1, 1)) − θ,   z = −H_nom + lift;
    the bank evaluates −z/l2 = (H_nom − lift)/l2 directly (affine in lift, so it folds into
    the bank's one matrix product), leaving cos, acos and three cheap ops per step;
  * reflex modifiers: the hip offset (rad) is added to the hip; a non-zero lift offset (m)
    raises the foot (knee re-solved at the modified hip; for a (hip, knee) pose the foot
    height is first found from the pose by forward kinematics).
"""
from __future__ import annotations

import torch

from pmfsm.dsl.compiled import SUB_STATES, CompiledFSM
from pmfsm.runtime.expr import ExprBank
from pmfsm.runtime.kinematics import HIP, KNEE, LegKinematics


class PoseTable:
    def __init__(self, compiled: CompiledFSM, kinematics: LegKinematics, device=None):
        legs = list(compiled.legs)
        self.kin = kinematics.to(device)
        depth = kinematics.to("cpu").nominal_depth().tolist()  # H_nom per leg, m
        l1, l2 = self.kin.thigh, self.kin.calf
        hips, seconds, is_lift = [], [], []
        for leg, leg_depth in zip(legs, depth):
            by_sub = compiled.poses[leg]  # complete: pmfsm.dsl.decode.check_consistent
            row = []
            for sub in SUB_STATES:
                pose = by_sub[sub]
                hips.append(pose.hip)
                if pose.lift is not None:  # -z/l2 = (H_nom - lift)/l2
                    seconds.append(["div", ["sub", ["num", leg_depth], pose.lift], ["num", l2]])
                else:
                    seconds.append(pose.knee)
                row.append(pose.lift is not None)
            is_lift.append(row)
        self.num_legs = len(legs)
        self.bank = ExprBank(hips + seconds, device=device)
        self.uses_body = self.bank.uses_body  # some pose reads roll or pitch
        self.is_lift = torch.tensor(is_lift, dtype=torch.bool, device=device)  # [L, 3]
        self.all_lift = all(all(row) for row in is_lift)
        self.ratio = l1 / l2
        self.inv_calf = 1.0 / l2
        # joint limits of (hip, knee), broadcast against [N, L, 2]
        self.lower = self.kin.lower[:, HIP : KNEE + 1].reshape(1, -1, 2).contiguous()
        self.upper = self.kin.upper[:, HIP : KNEE + 1].reshape(1, -1, 2).contiguous()

    def targets(self, rho: torch.Tensor, pose_index: torch.Tensor, lift_offset=None, hip_offset=None,
                body: torch.Tensor | None = None):
        """The (hip, knee) target of each leg in the sub-state `pose_index` [N, L] (long
        0/1/2) at ρ = rho [N, 3], [N, L, 2] rad, clamped to the joint limits. The sub-state
        is picked before the kinematics so that only L, not 3·L, knees are solved.
        lift_offset (m) and hip_offset (rad): [N, L] reflex modifiers, or None.
        body [N, 2] rad: (roll, pitch), read only when a pose does (None: level, 0)."""
        n, L = rho.shape[0], self.num_legs
        if self.uses_body:
            body = rho.new_zeros(n, 2) if body is None else body.to(rho.dtype)
            rho = torch.cat((rho, body), dim=1)  # [N, 5]: the bank's input
        values = self.bank(rho).view(-1, 2 * L, 3)  # (hip | lift-or-knee) per leg, sub-state
        # (a 3-D gather with a contiguous index: the 4-D one with an expanded index is ~3x
        # slower on the CPU; the views name no batch size, so the ONNX graph reshapes to
        # constants)
        index = torch.cat((pose_index, pose_index), dim=1).unsqueeze(-1)  # [N, 2L, 1]
        hip0, second = values.gather(2, index).view(-1, 2, L).unbind(1)  # second: -z/l2 or knee
        hip = hip0 if hip_offset is None else hip0 + hip_offset
        if self.all_lift:
            depth_term = second
        else:  # -z/l2 of a knee pose by forward kinematics: (l1 cos θ + l2 cos(θ+κ))/l2
            is_lift = self.is_lift.expand(n, L, 3).gather(2, pose_index.unsqueeze(-1)).squeeze(-1)
            fk = torch.add(torch.cos(hip0 + second), torch.cos(hip0), alpha=self.ratio)
            depth_term = torch.where(is_lift, second, fk)
        if lift_offset is not None:  # foot higher by the offset: -z/l2 smaller by offset/l2
            depth_term = torch.add(depth_term, lift_offset, alpha=-self.inv_calf)
        cos_rel = torch.add(depth_term, torch.cos(hip), alpha=-self.ratio).clamp_(-1.0, 1.0)
        knee = torch.neg(torch.acos(cos_rel)).sub_(hip)
        if not self.all_lift:
            keep = ~is_lift if lift_offset is None else ~is_lift & (lift_offset == 0)
            knee = torch.where(keep, second, knee)
        return torch.clamp(torch.stack((hip, knee), dim=-1), self.lower, self.upper)
