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
    """T = ⌈1/(f·dt)⌉ (float tensor shaped like f; f in Hz, dt in s), at least 1.
    f = 0 gives T = inf: the FSM never times out and the interpolation stands still."""
    return f.reciprocal().mul_(1.0 / dt).sub_(CEIL_SLACK).ceil_().clamp_min_(1.0)


def inverse_steps(T: torch.Tensor, d: torch.Tensor) -> torch.Tensor:
    """1/n with n = max(1, ⌊T·d + 0.5⌋), broadcast (T [N, 1] and d [3] -> [N, 3])."""
    return torch.mul(T, d).add_(0.5).floor_().clamp_min_(1.0).reciprocal_()


def gain(distance: torch.Tensor, inv_n: torch.Tensor, tolerance: float) -> torch.Tensor:
    """K = 1 - (δ/|Δe|)^(1/n) in [0, 1], and 1 where |Δe| <= δ (|Δe| = 0 included)."""
    ratio = distance.reciprocal().mul_(tolerance)  # δ/|Δe|, inf at 0
    ratio.masked_fill_(ratio >= 1.0, 0.0)  # within tolerance: 0^(1/n) = 0, so K = 1
    # ratio^(1/n) as exp(log(ratio)/n) (log 0 = -inf -> 0): several times faster than a
    # tensor-exponent pow on the CPU
    return torch.exp(ratio.log_().mul_(inv_n)).neg_().add_(1.0)
