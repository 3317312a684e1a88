"""The paper's exponential interpolation (III-F), element-wise per joint.

Entering sub-automaton state i from target e_{i-1}, the prior moves each control step by
    p <- p + K_i (e_i - p),   K_i = 1 - (δ / |e_i - e_{i-1}|)^(1/n),
    n = max(1, ⌊T·d_i + 0.5⌋),  T = ⌈1 / (f·dt)⌉,
so that after n steps the open-loop residual is exactly δ. K_i is clamped to [0, 1] and is
1 where |e_i - e_{i-1}| <= δ (the target is already within tolerance: jump to it).
"""
from __future__ import annotations

import torch

# 1/(f·dt) is computed in float32; a value a hair above an integer (rounding error, not
# intent) must not add a whole step to T. 1e-4 steps is far above float32 error for T < 1e3.
CEIL_SLACK = 1e-4


def ideal_cycle_steps(f: torch.Tensor, dt: float) -> torch.Tensor:
    """T = ⌈1/(f·dt)⌉ (float tensor, same shape as f, f in Hz, dt in s); f <= 0 is treated
    as a tiny positive frequency (an enormous T: the state just waits)."""
    return torch.ceil(1.0 / (f.clamp_min(1e-6) * dt) - CEIL_SLACK).clamp_min(1.0)


def interpolation_steps(T: torch.Tensor, d: torch.Tensor) -> torch.Tensor:
    """n = max(1, ⌊T·d + 0.5⌋), broadcast."""
    return torch.floor(T * d + 0.5).clamp_min(1.0)


def gain(distance: torch.Tensor, n: torch.Tensor, tolerance: float) -> torch.Tensor:
    """K = 1 - (δ/|Δe|)^(1/n), clamped to [0, 1], 1 where |Δe| <= δ (no division by 0)."""
    ratio = tolerance / distance.clamp_min(tolerance)  # in (0, 1]; 1 where |Δe| <= δ
    k = 1.0 - torch.pow(ratio, 1.0 / n)
    return torch.where(distance <= tolerance, torch.ones_like(k), k.clamp(0.0, 1.0))
