"""The PMTG trajectory generator for ONE robot, in numpy, from the exported tg.json.

The twin of pmfsm.runtime.tg.TrajectoryGenerator at N = 1 (the equations are in its
docstring and docs/runtime.md): the phase advances with this step's f, then the targets
are those of the new phase; open loop (contacts and joint angles are not read).
"""
from __future__ import annotations

import math

import numpy as np

f32 = np.float32
TWO_PI = 2.0 * math.pi
PI = f32(math.pi)


def _remainder(x, m: float):
    """x mod m with the sign of m, in float32 (torch.remainder's rule)."""
    return np.remainder(x, f32(m))


class TG:
    """reset(), step(rho [3]) -> targets [L, 3] rad; `features()` -> phase (cos, sin)."""

    def __init__(self, spec: dict, dt: float, nominal: np.ndarray, lower: np.ndarray,
                 upper: np.ndarray):
        self.spec, self.dt, self.legs = spec, float(dt), tuple(spec["legs"])
        offsets = spec["offsets"]
        if not isinstance(offsets, dict):
            raise ValueError("tg.json: offsets must list each leg's phase offset")
        self._offsets = np.array([TWO_PI * float(offsets[leg]) for leg in self.legs], f32)
        r = float(spec["swing_stance_ratio"])
        self._rate_stance = f32(TWO_PI * (r + 1.0) / (2.0 * r))  # rad/s per Hz
        self._rate_swing = f32(TWO_PI * (r + 1.0) / 2.0)
        center = spec.get("center", "nominal")
        L = len(self.legs)
        if center == "nominal":
            self._hip0, self._knee0 = nominal[:, 1].astype(f32), nominal[:, 2].astype(f32)
        else:
            self._hip0 = np.full(L, center["hip"], f32)
            self._knee0 = np.full(L, center["knee"], f32)
        self._abduction = nominal[:, 0].astype(f32)
        self._lower, self._upper = lower.astype(f32), upper.astype(f32)
        self._c = {k: f32(spec[k]) for k in ("swing_center", "alpha", "a_stance", "a_swing",
                                              "hip_per_extension", "knee_per_extension")}
        self.reset()

    def reset(self) -> None:
        self.phase = f32(0.0)
        self._targets = self._joint_targets(self.phase, np.zeros(3, f32))

    def _joint_targets(self, phase, rho) -> np.ndarray:
        c = self._c
        A, h = rho[1], rho[2]
        leg_phase = _remainder(phase + self._offsets, TWO_PI)  # [L]
        swing = A * (c["swing_center"] + c["alpha"] * np.cos(leg_phase))
        amplitude = np.where(leg_phase < PI, c["a_stance"], c["a_swing"])
        extension = h + A * amplitude * np.sin(leg_phase)
        hip = self._hip0 - swing - c["hip_per_extension"] * extension
        knee = self._knee0 + c["knee_per_extension"] * extension
        targets = np.stack((self._abduction, hip, knee), axis=-1)
        return np.clip(targets, self._lower, self._upper)

    def step(self, rho, contacts=None, joint_pos=None, feedback=None, body=None) -> np.ndarray:
        """body (roll, pitch) is accepted for the shared call shape and not used."""
        rate = self._rate_stance if self.phase < PI else self._rate_swing
        self.phase = _remainder(self.phase + rate * rho[0] * f32(self.dt), TWO_PI)
        self._targets = self._joint_targets(self.phase, rho)
        return self._targets

    def targets(self) -> np.ndarray:
        return self._targets

    def features(self) -> dict[str, np.ndarray]:
        return {"phase": np.array([np.cos(self.phase), np.sin(self.phase)], f32)}
