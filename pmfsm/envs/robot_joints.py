"""A robot's joints in pmfsm's convention: the one map between the model's joint angles and
the controller's.

pmfsm's controllers (FSM poses, TG, kinematics, policies) are written in one convention,
the A1's: per leg abduction about the trunk's +x, hip and knee about its +y (x forward,
z up), a positive hip swinging the foot back, a knee behind the hip at a negative angle
(pmfsm.runtime.kinematics). A published model may turn a joint the other way, or put its
zero elsewhere; its robot file says so per joint (`sign`, `offset`: pmfsm.envs.robot_spec),
and

    model angle = sign * pmfsm angle + offset          (rad; sign +1 or -1)
    pmfsm angle = sign * (model angle - offset)
    pmfsm torque = sign * model torque                  (N·m)

The simulators apply it where joint targets leave the controller (ctrl) and joint readings
enter it (joint_pos, joint_torque), and `pmfsm.envs.robot.leg_kinematics` to the home pose
and the joint limits; nothing else sees the model's convention. A robot whose joints all
have sign +1 and offset 0 (every stock robot) is `identity`: no arithmetic at all, so its
results are bit-identical to a robot file without these keys. Batched: [N, 3k] arrays or
tensors, one multiply-add, no per-robot loop.
"""
from __future__ import annotations

import numpy as np


class JointMap:
    """sign [3k] (+1/-1) and offset [3k] rad, in the robot file's joint order."""

    def __init__(self, sign, offset):
        self.sign = np.asarray(sign, dtype=np.float64)
        self.offset = np.asarray(offset, dtype=np.float64)
        if self.sign.shape != self.offset.shape or self.sign.ndim != 1:
            raise ValueError(f"sign {self.sign.shape} and offset {self.offset.shape} must be [3k]")
        self.identity = bool((self.sign == 1.0).all() and (self.offset == 0.0).all())
        self._tensors: dict = {}  # (device, dtype) -> (sign, offset) tensors

    @classmethod
    def of(cls, robot) -> "JointMap":
        """The map of a RobotSpec (its legs' `sign` and `offset`)."""
        return cls(robot.joint_signs, robot.joint_offsets)

    def _like(self, values):
        """(sign, offset) as values' kind: numpy arrays, or tensors on its device and dtype."""
        if isinstance(values, np.ndarray):
            return self.sign, self.offset
        key = (values.device, values.dtype)
        if key not in self._tensors:
            import torch

            self._tensors[key] = tuple(torch.as_tensor(a, device=values.device, dtype=values.dtype)
                                       for a in (self.sign, self.offset))
        return self._tensors[key]

    def to_model(self, angles):
        """[..., 3k] pmfsm angles (rad) -> the model's (ctrl targets)."""
        if self.identity:
            return angles
        sign, offset = self._like(angles)
        return angles * sign + offset

    def from_model(self, angles):
        """[..., 3k] the model's joint angles (rad) -> pmfsm's."""
        if self.identity:
            return angles
        sign, offset = self._like(angles)
        return (angles - offset) * sign

    def torque_from_model(self, torque):
        """[..., 3k] the model's joint torques (N·m) -> pmfsm's."""
        if self.identity:
            return torque
        sign, _ = self._like(torque)
        return torque * sign

    def limits_from_model(self, lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """[3k] joint ranges of the model (rad) -> pmfsm's (a sign -1 swaps the ends)."""
        a, b = self.from_model(np.asarray(lower)), self.from_model(np.asarray(upper))
        return np.minimum(a, b), np.maximum(a, b)
