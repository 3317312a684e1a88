"""ActionMap: the policy's raw outputs -> (ρ, u_fb), and u = u_prior + u_fb clipped.

Raw actions are [N, 3 + 2L] in [-1, 1] (clamped): first f, A, h, each mapped linearly onto
its declared range (raw -1 -> min, +1 -> max), then (hip, knee) feedback per leg in leg
order, scaled by the declared feedback scale (rad). Abduction gets no feedback: the prior
holds it at its nominal angle.
"""
from __future__ import annotations

from typing import Any, Mapping

import torch

from pmfsm.dsl.compiled import VARIABLES
from pmfsm.runtime.kinematics import LegKinematics


def _bounds(value: Any) -> tuple[float, float]:
    """(min, max) of a Range-like: an object with .min/.max, a mapping, or a pair."""
    if hasattr(value, "min") and hasattr(value, "max"):
        return float(value.min), float(value.max)
    if isinstance(value, Mapping):
        return float(value["min"]), float(value["max"])
    low, high = value
    return float(low), float(high)


class ActionMap:
    def __init__(self, modulation: Mapping[str, Any], feedback_scale: float, kinematics: LegKinematics,
                 device: torch.device | str | None = None):
        missing = [name for name in VARIABLES if name not in modulation]
        if missing:
            raise ValueError(f"modulation ranges missing for {missing}")
        bounds = [_bounds(modulation[name]) for name in VARIABLES]
        for name, (low, high) in zip(VARIABLES, bounds):
            if not low <= high:
                raise ValueError(f"range of {name} is empty: [{low}, {high}]")
        device = torch.device(device) if device is not None else kinematics.nominal.device
        self.low = torch.tensor([b[0] for b in bounds], device=device)  # [3]
        self.span = torch.tensor([b[1] - b[0] for b in bounds], device=device)  # [3]
        self.feedback_scale = float(feedback_scale)
        self.num_legs = kinematics.num_legs
        self.action_dim = 3 + 2 * self.num_legs
        self.lower = kinematics.lower.to(device).unsqueeze(0)  # [1, L, 3]
        self.upper = kinematics.upper.to(device).unsqueeze(0)

    def split(self, raw: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """raw [N, 3+2L] -> (rho [N, 3] physical units, u_fb [N, L, 3] rad, abduction 0)."""
        if raw.shape[-1] != self.action_dim:
            raise ValueError(f"expected actions [N, {self.action_dim}], got {tuple(raw.shape)}")
        raw = raw.clamp(-1.0, 1.0)
        rho = self.low + (raw[:, :3] + 1.0) * 0.5 * self.span
        pitch = raw[:, 3:].reshape(raw.shape[0], self.num_legs, 2) * self.feedback_scale
        u_fb = torch.nn.functional.pad(pitch, (1, 0))  # abduction feedback = 0
        return rho, u_fb

    def hold_for_stand(self, rho: torch.Tensor, u_fb: torch.Tensor, standing: torch.Tensor,
                       holds) -> tuple[torch.Tensor, torch.Tensor]:
        """A stand mode (a task's velocity.stand_below): for the robots `standing` [N] bool,
        ρ [N, 3] with A at the low end of its range where `holds` names "amplitude", and the
        feedback u_fb [N, L, 3] rad at 0 where it names "feedback". The env and the
        exported graph both hold through this."""
        if "amplitude" in holds:
            column = torch.arange(len(VARIABLES), device=rho.device) == VARIABLES.index("A")
            rho = torch.where(standing[:, None] & column, self.low.to(rho.dtype), rho)
        if "feedback" in holds:
            u_fb = torch.where(standing[:, None, None], 0.0, u_fb)
        return rho, u_fb

    def compose(self, prior_targets: torch.Tensor, u_fb: torch.Tensor) -> torch.Tensor:
        """u = u_prior + u_fb, clipped to the joint limits: [N, L, 3] rad."""
        return torch.clamp(prior_targets + u_fb, self.lower, self.upper)
