"""The A1 env's reward, in named terms ([N] per robot: numpy float64, or torch tensors).

    r = speed [+ distance] + torque + fall
    speed  = v_max * exp(-(v_R - v_T)^2 / (2 sigma^2))   (the PMTG speed term, m/s;
                                                          sigma = v_max there, or the task's)
    distance = w * exp(-(x_T - D)^2 / (2 s^2))           (only where the task has
                                                          reward.distance: x_T the profile's
                                                          distance so far, D the walked, m)
    torque = -c_tau * ||tau||^2                          (tau [N,3k] N*m)
    fall   = -fall_penalty * [fell]

Each term is reported per step as ("reward_terms", name) and logged by training as
`reward/<name>`.
"""
from __future__ import annotations

import numpy as np
import torch

REWARD_TERMS = ("speed", "distance", "torque", "fall")  # the order they are added in


# The per-step arithmetic runs in numpy on the simulator's float64 arrays: on [N, <=3k]
# arrays a numpy op costs about 1 us against 3-5 us for a torch op, and the results become
# tensors once, at the end (measured: 63 us against 219 us for the whole read-out, N = 64).
# The same functions take torch tensors: the env on a device backend (warp) reads its
# physics in torch on the device.
def speed_reward(v_robot, v_target, v_max, sigma=None):
    """The PMTG speed term: v_max * exp(-(v_R - v_T)^2 / (2 sigma^2)) (m/s, [N]); sigma
    (m/s, scalar or [N]) is v_max where None, as in PMTG and the paper."""
    exp = torch.exp if isinstance(v_robot, torch.Tensor) else np.exp
    sigma = v_max if sigma is None else sigma
    return v_max * exp(-((v_robot - v_target) ** 2) / (2.0 * sigma**2))


def reward_terms(v_robot, v_target, v_max, torque, fell, c_tau: float,
                 fall_penalty: float, speed_sigma: float | None = None,
                 distance_error=None, distance=None) -> dict[str, np.ndarray]:
    """The reward's named terms [N], signed as they are added (`REWARD_TERMS` order): speed
    (width speed_sigma m/s, v_max where None), distance = distance.weight *
    exp(-distance_error^2 / (2 distance.sigma^2)) where `distance` (a
    pmfsm.envs.task.DistanceTerm) is given (distance_error [N] m: the profile's distance so
    far minus the distance walked), torque = -c_tau * ||tau||^2 (torque [N,3k] N*m),
    fall = -fall_penalty * [fell]."""
    terms = {"speed": speed_reward(v_robot, v_target, v_max, speed_sigma)}
    if distance is not None:
        exp = torch.exp if isinstance(distance_error, torch.Tensor) else np.exp
        terms["distance"] = distance.weight * exp(-(distance_error**2) / (2.0 * distance.sigma**2))
    terms["torque"] = -c_tau * (torque * torque).sum(-1)
    terms["fall"] = -fall_penalty * fell
    return terms


def total_reward(terms: dict[str, np.ndarray]) -> np.ndarray:
    """r = speed [+ distance] + torque + fall, summed in the terms' (`REWARD_TERMS`) order."""
    names = iter(terms)
    total = terms[next(names)]
    for name in names:
        total = total + terms[name]
    return total
