"""`Controller`: a bundle's controller graph (controller.onnx) in an ONNX Runtime session,
with the state it carries from one control step to the next; numpy + onnxruntime only.

Each `step(sensors)` feeds the sensors, the reset flags and the state to the graph, which
does one whole control step of the training env (pmfsm.export.graph: observation, policy,
action map, FSM or TG, composition) and returns the joint targets and the next state. The
graph is the only implementation of the controller; this class keeps its state, checks
the readings and guards the output: a robot whose graph output is not finite keeps its
last finite targets (the home pose before it has any), its state is not advanced, and
`nonfinite` says so (`pmfsm eval --bundle` counts it as a failure).
"""
from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np

from pmfsm.deploy.bundle import Bundle, BundleError, load_bundle

ORT_TYPES = {"float32": "tensor(float)", "float64": "tensor(double)", "bool": "tensor(bool)",
             "int64": "tensor(int64)"}
READINGS = (("angular_velocity", 3), ("forward_velocity", 1), ("target_velocity", 1))


class SensorError(ValueError):
    """A sensor reading missing, of the wrong size, or not finite."""


def quaternion_from_z_axis(z) -> np.ndarray:
    """[B, 4] (w, x, y, z): the smallest rotation taking world z to the body z axis z [B, 3]
    (its yaw is arbitrary; the observation reads only the z axis)."""
    z = z / np.linalg.norm(z, axis=1, keepdims=True)
    q = np.stack((1.0 + z[:, 2], -z[:, 1], z[:, 0], np.zeros(len(z))), axis=1)
    flipped = q[:, 0] < 1e-9  # upside down: a half turn about x
    q[flipped] = (0.0, 1.0, 0.0, 0.0)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _check_session(path: Path, session, graph: dict) -> None:
    """The graph's declared inputs and outputs are the manifest's, name for name."""
    for kind, declared in (("inputs", session.get_inputs()), ("outputs", session.get_outputs())):
        want = [(r["name"], ORT_TYPES[r["dtype"]], r["shape"][1:]) for r in graph[kind]]
        got = [(v.name, v.type, list(v.shape[1:])) for v in declared]
        if got != want or any(not isinstance(v.shape[0], str) for v in declared):
            first = next((g for g, w in zip(got, want) if g != w), got[len(want):] or want[len(got):])
            raise BundleError(f"{path}: its {kind} are not the ones manifest.json declares "
                              f"(field graph.{kind}; first difference: {str(first)[:120]})",
                              hint="re-export the checkpoint")


class Controller:
    """Build with `Controller.from_bundle(folder)` (robots=B for a batch in one call); then
    `reset()` at the start of a run and `step(sensors)` each control period."""

    def __init__(self, bundle: Bundle, robots: int = 1, threads: int = 1):
        import onnxruntime as ort

        m = bundle.manifest
        self.bundle, self.manifest = bundle, m
        self.control_hz = float(m["control"]["hz"])
        self.dt = float(m["control"]["dt"])
        self.legs, self.joints = tuple(m["robot"]["legs"]), tuple(m["robot"]["joints"])
        self.L, self.robots = len(self.legs), int(robots)
        if not 1 <= self.robots <= 1 << 16:
            raise ValueError(f"robots must be in [1, 65536], got {robots}")
        self.stand_below = m["control"]["stand_below"]
        self.stand_holds = frozenset(m["control"]["stand_holds"])
        options = ort.SessionOptions()
        options.intra_op_num_threads = options.inter_op_num_threads = int(threads)
        options.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        path = bundle.graph_path
        try:
            self._session = ort.InferenceSession(str(path), options,
                                                 providers=["CPUExecutionProvider"])
        except Exception as exc:  # onnxruntime raises its own exception types
            raise BundleError(f"{path}: ONNX Runtime cannot load it ({str(exc)[:160]})") from None
        _check_session(path, self._session, m["graph"])
        self._inputs = {r["name"] for r in m["graph"]["inputs"]}
        self._outputs = [r["name"] for r in m["graph"]["outputs"]]
        self._state_names = list(m["graph"]["state"])
        B = self.robots
        specs = {r["name"]: r for r in m["graph"]["inputs"] + m["graph"]["outputs"]}
        self._state = {n: np.zeros([B, *specs[f"next_{n}"]["shape"][1:]], specs[f"next_{n}"]["dtype"])
                       for n in self._state_names}
        self._nominal = np.asarray(m["robot"]["nominal"], np.float32).reshape(-1)  # [3L] rad
        self._reset = np.ones(B, bool)
        self._buf = {"quaternion": np.zeros((B, 4)), "joint_pos": np.zeros((B, 3 * self.L)),
                     **{k: np.zeros((B, w)) for k, w in READINGS}}
        # the gait's poses read the trunk's roll and pitch: the quaternion is needed
        self.uses_body = bool(m["prior"].get("uses_body", False))
        self.reset()

    @classmethod
    def from_bundle(cls, folder: str | Path, control_hz: float | None = None,
                    threads: int = 1, robots: int = 1) -> "Controller":
        """The controller of a `pmfsm export` folder. control_hz: the rate `step` will be
        called at; it must be the bundle's (baked into the graph at export: `pmfsm export
        --control-hz`)."""
        bundle = load_bundle(folder)
        hz = bundle.manifest["control"]["hz"]
        if control_hz is not None and abs(float(control_hz) - hz) > 1e-9 * hz:
            raise BundleError(f"{bundle.folder / 'manifest.json'}: field control.hz: this "
                              f"bundle's controller runs at {hz:g} Hz, not {control_hz:g} Hz",
                              hint=f"export it for that rate: pmfsm export CHECKPOINT --out DIR "
                                   f"--control-hz {control_hz:g}")
        return cls(bundle, robots, threads)

    def reset(self, mask=None) -> None:
        """Start the masked robots ([B] bool; None: all) afresh at their next step: the
        prior's start state at the home pose, nothing commanded yet."""
        mask = np.ones(self.robots, bool) if mask is None else np.asarray(mask, bool).reshape(-1)
        self._reset |= mask
        if not hasattr(self, "_held"):
            self._held = np.tile(self._nominal, (self.robots, 1))
            self.nonfinite = np.zeros(self.robots, bool)
            self.nonfinite_steps = np.zeros(self.robots, np.int64)
            self.active_state = np.zeros(self.robots, np.int64)
            self.active_reflex = np.zeros(self.robots, np.float32)
            D, A = self.manifest["policy"]["obs_dim"], self.manifest["policy"]["action_dim"]
            self._last_obs, self._last_action = np.zeros((self.robots, D), np.float32), \
                np.zeros((self.robots, A), np.float32)
        self._held[mask] = self._nominal
        self.nonfinite[mask] = False
        self.nonfinite_steps[mask] = 0

    # ---- readings ------------------------------------------------------------------
    def _reading(self, sensors: Mapping, key: str, width: int, dtype=np.float64) -> np.ndarray:
        if key not in sensors:
            raise SensorError(f"sensors lack {key!r}")
        try:
            value = np.asarray(sensors[key], dtype=dtype)
        except (TypeError, ValueError):
            raise SensorError(f"sensors[{key!r}] is not numeric") from None
        if value.size != self.robots * width:
            raise SensorError(f"sensors[{key!r}] has {value.size} values, expected "
                              f"{self.robots * width}" + (f" ({self.robots} x {width})"
                                                          if self.robots > 1 else ""))
        value = value.reshape(self.robots, width)
        if dtype is not bool and not np.isfinite(value).all():
            raise SensorError(f"sensors[{key!r}] is not finite: {value.ravel()[:8]}")
        return value

    def _feeds(self, sensors: Mapping) -> dict:
        buf = self._buf
        if "quaternion" in sensors:
            buf["quaternion"][:] = self._reading(sensors, "quaternion", 4)
        elif "body_z_axis" in sensors and not self.uses_body:
            buf["quaternion"][:] = quaternion_from_z_axis(self._reading(sensors, "body_z_axis", 3))
        elif self.uses_body:
            raise SensorError("sensors lack 'quaternion': this bundle's gait reads the trunk's "
                              "roll and pitch, which the body z axis alone does not give")
        else:
            raise SensorError("sensors lack 'quaternion' (or 'body_z_axis')")
        for key, width in READINGS:
            buf[key][:] = self._reading(sensors, key, width)
        buf["joint_pos"][:] = self._reading(sensors, "joint_pos", 3 * self.L)
        feeds = {k: v for k, v in buf.items() if k in self._inputs}
        if "contacts" in self._inputs:
            feeds["contacts"] = self._reading(sensors, "contacts", self.L, bool)
        elif "contacts" not in sensors:
            raise SensorError("sensors lack 'contacts'")
        feeds["reset"] = self._reset
        for name in self._state_names:
            if f"state_{name}" in self._inputs:
                feeds[f"state_{name}"] = self._state[name]
        return feeds

    # ---- the control step ----------------------------------------------------------------
    def step(self, sensors: Mapping) -> np.ndarray:
        """sensors -> joint targets float32 rad in robot.joints order: [3L] for one robot,
        [B, 3L] for a batch (docs/deploy.md: the sensor contract)."""
        feeds = self._feeds(sensors)
        try:
            out = dict(zip(self._outputs, self._session.run(self._outputs, feeds)))
        except Exception as exc:  # onnxruntime's own types: a graph that cannot run
            raise BundleError(f"{self.bundle.graph_path}: ONNX Runtime failed to run it "
                              f"({str(exc)[:200]})", hint="re-export the checkpoint") from None
        ok = out["finite"]
        targets = out["joint_targets"]
        if ok.all():
            for name in self._state_names:
                self._state[name] = out[f"next_{name}"]
            self._held = targets
        else:  # hold what was finite; the bad robots' state stays where it was
            for name in self._state_names:
                self._state[name] = np.where(ok.reshape(-1, *[1] * (self._state[name].ndim - 1)),
                                             out[f"next_{name}"], self._state[name])
            self._held = np.where(ok[:, None], targets, self._held)
            self.nonfinite_steps += ~ok
        self.nonfinite = ~ok
        self._reset &= ~ok  # (a reset not taken by a held robot stays pending)
        self.active_state, self.active_reflex = out["active_state"], out["active_reflex"]
        self._last_obs, self._last_action = out["observation"], out["action"]
        return self._held[0] if self.robots == 1 else self._held

    @property
    def last_observation(self) -> np.ndarray:
        """What the policy read at the last step: [D] (one robot) or [B, D]."""
        return self._last_obs[0] if self.robots == 1 else self._last_obs

    @property
    def last_action(self) -> np.ndarray:
        """The policy's raw action at the last step: [3 + 2L] or [B, 3 + 2L]."""
        return self._last_action[0] if self.robots == 1 else self._last_action

    @property
    def state_names(self) -> tuple[str, ...]:
        """The FSM's states (active_state indexes them); () for the TG."""
        return tuple(self.manifest["prior"].get("states", ()))

