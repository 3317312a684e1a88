"""Sagittal leg kinematics: lengths and limits from the robot model, never from constants.

Conventions (docs/architecture.md): per leg three joints (abduction, hip, knee); with hip
angle θ, knee angle κ, thigh l1 and calf l2 the foot relative to the hip joint is
    x = −l1·sin θ − l2·sin(θ+κ),   z = −l1·cos θ − l2·cos(θ+κ)      (x forward, z up).
A pose's `lift` is the foot's height above the nominal standing depth H_nom (the foot depth
at the nominal joint angles), with the hip fixed; the knee is solved as
    κ = −acos(clamp((−z − l1·cos θ)/l2, −1, 1)) − θ.
"""
from __future__ import annotations

from dataclasses import dataclass

import torch

HIP, KNEE = 1, 2  # joint indices in the last axis of [.., 3] joint tensors (0 = abduction)


@dataclass
class LegKinematics:
    """Leg geometry (m) and joint nominal angles / limits (rad), [L, 3] each, legs in the
    order of the gait spec, joints (abduction, hip, knee)."""

    thigh: float
    calf: float
    nominal: torch.Tensor
    lower: torch.Tensor
    upper: torch.Tensor

    def __post_init__(self) -> None:
        if self.thigh <= 0 or self.calf <= 0:
            raise ValueError(f"leg lengths must be positive, got {self.thigh}, {self.calf}")
        self.nominal = torch.as_tensor(self.nominal, dtype=torch.float32)
        self.lower = torch.as_tensor(self.lower, dtype=torch.float32, device=self.nominal.device)
        self.upper = torch.as_tensor(self.upper, dtype=torch.float32, device=self.nominal.device)
        for name in ("nominal", "lower", "upper"):
            value = getattr(self, name)
            if value.ndim != 2 or value.shape[1] != 3:
                raise ValueError(f"LegKinematics.{name} must be [legs, 3], got {tuple(value.shape)}")
        if not (self.nominal.shape == self.lower.shape == self.upper.shape):
            raise ValueError("LegKinematics nominal/lower/upper must have the same shape")

    @property
    def num_legs(self) -> int:
        return int(self.nominal.shape[0])

    def to(self, device: torch.device | str | None) -> "LegKinematics":
        return LegKinematics(
            self.thigh, self.calf, self.nominal.to(device), self.lower.to(device), self.upper.to(device)
        )

    def nominal_depth(self) -> torch.Tensor:
        """H_nom per leg [L] (m): depth of the foot below the hip at the nominal angles."""
        return -self.foot_z(self.nominal[:, HIP], self.nominal[:, KNEE])

    def foot_z(self, hip: torch.Tensor, knee: torch.Tensor) -> torch.Tensor:
        """Foot height relative to the hip joint (m, up positive), element-wise."""
        return -self.thigh * torch.cos(hip) - self.calf * torch.cos(hip + knee)

    def foot_x(self, hip: torch.Tensor, knee: torch.Tensor) -> torch.Tensor:
        """Foot position forward of the hip joint (m), element-wise."""
        return -self.thigh * torch.sin(hip) - self.calf * torch.sin(hip + knee)

    def knee_for_z(self, hip: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        """Knee angle (rad) that puts the foot at height z (m, relative to the hip) with the
        hip held at `hip`; unreachable heights clamp to the straight / folded leg."""
        cos_rel = ((-z - self.thigh * torch.cos(hip)) / self.calf).clamp(-1.0, 1.0)
        return -torch.acos(cos_rel) - hip

    def knee_for_lift(self, hip: torch.Tensor, lift: torch.Tensor, depth: torch.Tensor) -> torch.Tensor:
        """Knee angle for a foot `lift` m above the nominal depth `depth` (broadcast)."""
        return self.knee_for_z(hip, lift - depth)
