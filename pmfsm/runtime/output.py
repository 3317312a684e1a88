"""What a prior (FSM executor or trajectory generator) returns each control step."""
from __future__ import annotations

from dataclasses import dataclass, field

import torch


@dataclass
class PriorOutput:
    """targets: [N, L, 3] joint targets (rad), abduction at its nominal angle.
    features: observed or reported quantities, e.g. "leg_states" [N, L], "reflex" [N, 1],
    "state" [N] for the FSM; "phase" [N, 2] for the trajectory generator."""

    targets: torch.Tensor
    features: dict[str, torch.Tensor] = field(default_factory=dict)
