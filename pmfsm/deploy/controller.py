"""`Controller`: one robot's whole PM-FSM / PMTG controller from a bundle, numpy + ONNX.

Each `step(sensors)` does what one control step of the training env does (pmfsm/envs/env.py):

    observation [D] from the sensors and the prior's last features (manifest.observation)
    ONNX policy -> raw action [3 + 2L] in (-1, 1)
    raw -> ρ = (f, A, h) on their ranges, feedback = raw[3:] x feedback_scale (hip, knee)
    the FSM (or TG) steps with ρ, the contacts, the joint angles, the last command's
    feedback (and the trunk's roll and pitch, when the gait's poses read them) -> prior
    targets [L, 3]
    joint targets = prior + feedback, clipped to the joint limits   [3L] rad, robot.joints order

The robot is expected to send the returned targets to its position servos (manifest.robot.pd)
and to call `step` once per control period (1 / control_hz s).
"""
from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np

from pmfsm.deploy.bundle import Bundle, BundleError, load_bundle, stand_holds
from pmfsm.deploy.fsm import FSM
from pmfsm.deploy.tg import TG

f32 = np.float32


COMMON = ("body_z_axis", "forward_velocity", "angular_velocity", "target_velocity")


class SensorError(ValueError):
    """A sensor reading missing, of the wrong size, or not finite."""


def body_z_axis(quat) -> np.ndarray:
    """The body z axis in world coordinates from a (w, x, y, z) body-to-world quaternion
    (float64, as the env computes it)."""
    w, x, y, z = np.asarray(quat, dtype=np.float64).tolist()
    return np.array((2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)))


def body_roll_pitch(quat) -> np.ndarray:
    """[2] rad: (roll, pitch), the ZYX Euler angles of a (w, x, y, z) body-to-world
    quaternion (roll > 0 left side up, pitch > 0 nose down), as the training env reads
    them (pmfsm.envs.env.body_roll_pitch)."""
    w, x, y, z = np.asarray(quat, dtype=np.float64).tolist()
    return np.array([np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)),
                     np.arcsin(np.clip(2 * (w * y - x * z), -1.0, 1.0))])


def _vector(sensors: Mapping, key: str, size: int, dtype=np.float64) -> np.ndarray:
    if key not in sensors:
        raise SensorError(f"sensors lack {key!r}")
    value = np.asarray(sensors[key], dtype=dtype).reshape(-1)
    if value.size != size:
        raise SensorError(f"sensors[{key!r}] has {value.size} values, expected {size}")
    if dtype is not bool and not np.isfinite(value).all():
        raise SensorError(f"sensors[{key!r}] is not finite: {value}")
    return value


class Controller:
    """Build with `Controller.from_bundle(folder)`; then `reset()` at the start of a run
    and `step(sensors)` each control period. See docs/deploy.md for the sensor contract."""

    def __init__(self, bundle: Bundle, control_hz: float | None = None, threads: int = 1):
        import onnxruntime as ort

        m = bundle.manifest
        self.bundle, self.manifest = bundle, m
        self.trained_hz = float(m["control"]["hz"])
        self.control_hz = self.trained_hz if control_hz is None else float(control_hz)
        if not 0 < self.control_hz <= 1000:
            raise BundleError(f"control_hz must be in (0, 1000] Hz, got {control_hz}")
        self.dt = 1.0 / self.control_hz  # s: the FSM's ideal step counts follow from it
        robot = m["robot"]
        self.legs, self.joints = tuple(robot["legs"]), tuple(robot["joints"])
        self.L = len(self.legs)
        nominal, lower, upper = (bundle.robot_array(k) for k in ("nominal", "lower", "upper"))
        self._lower, self._upper = lower, upper
        if bundle.kind == "fsm":
            depth = robot.get("nominal_depth") or _nominal_depth(robot, nominal)
            self.prior = FSM(bundle.prior, self.dt, robot["thigh_length"],
                             robot["calf_length"], depth, nominal, lower, upper)
        else:
            self.prior = TG(bundle.prior, self.dt, nominal, lower, upper)
        ranges = [row["maps_to"] for row in m["action"][:3]]
        self._low = np.array([lo for lo, _ in ranges], f32)
        self._span = np.array([hi - lo for lo, hi in ranges], f32)
        self.feedback_scale = float(m["feedback_scale"])
        # m/s: the stand mode (the task's velocity.stand_below): at a commanded speed at or
        # below it, A is held at its range's low end, as the training env does; None: off
        stand = m["control"].get("stand_below")
        self.stand_below = None if stand is None else f32(stand)
        # what the stand mode holds there: A at its low end, and/or the feedback at 0
        self.stand_holds = frozenset(stand_holds(m))
        self._layout = [(row["name"], row["start"], row["size"]) for row in m["observation"]]
        if [row[0] for row in self._layout[:4]] != list(COMMON):
            raise BundleError(f"{bundle.folder / 'manifest.json'}: observation must begin with "
                              f"{', '.join(COMMON)}")
        self.obs_dim = int(m["policy"]["obs_dim"])
        options = ort.SessionOptions()
        options.intra_op_num_threads = options.inter_op_num_threads = int(threads)
        options.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        try:
            self._session = ort.InferenceSession(str(bundle.folder / m["policy"]["onnx"]),
                                                 options, providers=["CPUExecutionProvider"])
        except Exception as exc:  # onnxruntime raises its own exception types
            raise BundleError(f"{bundle.folder / m['policy']['onnx']}: ONNX Runtime cannot "
                              f"load it ({str(exc)[:160]})") from None
        self._obs = np.zeros((1, self.obs_dim), f32)
        self._buf = np.zeros(8 + 3 * self.L)  # float64 readings (see _read)
        self._contacts = np.zeros(self.L, bool)
        # the gait's poses read the trunk's (roll, pitch): sensors must give the orientation
        self.uses_body = bool(getattr(self.prior, "uses_body", False))
        self._body = np.zeros(2, f32)  # rad
        self._u_fb = np.zeros((self.L, 3), f32)  # abduction feedback stays 0
        self.reset()

    @classmethod
    def from_bundle(cls, folder: str | Path, control_hz: float | None = None,
                    threads: int = 1) -> "Controller":
        """The controller of a `pmfsm export` folder. control_hz: the rate `step` will be
        called at (default: the trained rate, manifest.control.hz); another rate re-derives
        the FSM's ideal step counts and the TG's phase increments from it."""
        return cls(load_bundle(folder), control_hz, threads)

    def reset(self) -> None:
        """The prior's start state at the home pose; nothing was commanded yet."""
        self.prior.reset()
        self._feedback = np.zeros((self.L, 2), f32)  # [L, 2] rad the last command added
        self.last_action = np.zeros(3 + 2 * self.L, f32)
        self.last_observation = self._obs[0].copy()

    def _read(self, sensors: Mapping) -> None:
        """Copy the float readings into one float64 buffer, checked finite at once:
        [z axis (3) | forward velocity | angular velocity (3) | target velocity | joints]."""
        buf = self._buf
        try:
            if "body_z_axis" in sensors:
                buf[0:3] = sensors["body_z_axis"]
            else:
                buf[0:3] = body_z_axis(sensors["quaternion"])
            buf[3] = sensors["forward_velocity"]
            buf[4:7] = sensors["angular_velocity"]
            buf[7] = sensors["target_velocity"]
            buf[8:] = np.ravel(sensors["joint_pos"])
            self._contacts[:] = np.ravel(sensors["contacts"])
            if self.uses_body:
                self._body[:] = (np.ravel(sensors["roll_pitch"]) if "roll_pitch" in sensors
                                 else body_roll_pitch(sensors["quaternion"]))
        except (KeyError, ValueError, TypeError):
            self._diagnose(sensors)
            raise
        if not np.isfinite(buf).all() or not np.isfinite(self._body).all():
            self._diagnose(sensors)

    def _diagnose(self, sensors: Mapping) -> None:
        """Raise a SensorError naming the first bad reading."""
        if "body_z_axis" in sensors:
            _vector(sensors, "body_z_axis", 3)
        else:
            _vector(sensors, "quaternion", 4)
        if self.uses_body and "roll_pitch" in sensors:
            _vector(sensors, "roll_pitch", 2)
        elif self.uses_body:
            if "quaternion" not in sensors:
                raise SensorError("sensors lack 'quaternion': this bundle's gait reads the "
                                  "trunk's roll and pitch (give 'quaternion' or 'roll_pitch')")
            _vector(sensors, "quaternion", 4)
        for key, size in (("forward_velocity", 1), ("angular_velocity", 3),
                          ("target_velocity", 1), ("joint_pos", 3 * self.L)):
            _vector(sensors, key, size)
        _vector(sensors, "contacts", self.L, bool)

    def observation(self, sensors: Mapping) -> np.ndarray:
        """[1, D] float32: what the policy reads (manifest.observation)."""
        self._read(sensors)
        return self._observe()

    def _observe(self) -> np.ndarray:
        buf, obs = self._buf, self._obs
        obs[0, 0:8] = buf[0:8]  # z axis, forward velocity, angular velocity, target velocity
        obs[0, 7] = f32(buf[7])  # (the target as the env holds it: float32)
        features = self.prior.features()
        for name, start, size in self._layout[4:]:
            obs[0, start:start + size] = self._contacts if name == "contacts" else features[name]
        return obs

    def step(self, sensors: Mapping) -> np.ndarray:
        """sensors -> joint targets [3L] float32 rad in robot.joints order (docs/deploy.md)."""
        self._read(sensors)
        obs = self._observe()
        raw = self._session.run(None, {"observation": obs})[0][0]
        raw = np.minimum(np.maximum(raw, f32(-1.0)), f32(1.0))
        rho = self._low + (raw[:3] + f32(1.0)) * f32(0.5) * self._span
        standing = self.stand_below is not None and obs[0, 7] <= self.stand_below  # command seen
        if standing and "amplitude" in self.stand_holds:
            rho[1] = self._low[1]
        u_fb = self._u_fb
        u_fb[:, 1:3] = raw[3:].reshape(self.L, 2) * f32(self.feedback_scale)
        if standing and "feedback" in self.stand_holds:
            u_fb[:, 1:3] = f32(0.0)
        joint_pos = self._buf[8:].astype(f32).reshape(self.L, 3)
        prior = self.prior.step(rho, self._contacts.copy(), joint_pos, self._feedback,
                                self._body if self.uses_body else None)
        ctrl = np.minimum(np.maximum(prior + u_fb, self._lower), self._upper)
        self._feedback = (ctrl - prior)[:, 1:3]
        self.last_action, self.last_observation = raw, obs[0].copy()
        return ctrl.reshape(-1)


def _nominal_depth(robot: dict, nominal: np.ndarray) -> list[float]:
    """H_nom per leg (m): the foot's depth below the hip at the home pose (float32)."""
    l1, l2 = f32(robot["thigh_length"]), f32(robot["calf_length"])
    hip, knee = nominal[:, 1], nominal[:, 2]
    return (l1 * np.cos(hip) + l2 * np.cos(hip + knee)).tolist()
