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

import math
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


def _check_session(path: Path, session, graph: dict, robots: int) -> None:
    """The graph's declared inputs and outputs are the manifest's, name for name, each
    with the batch (fixed at `robots` for this session) first."""
    for kind, declared in (("inputs", session.get_inputs()), ("outputs", session.get_outputs())):
        want = [(r["name"], ORT_TYPES[r["dtype"]], r["shape"][1:]) for r in graph[kind]]
        got = [(v.name, v.type, list(v.shape[1:])) for v in declared]
        if got != want or any(v.shape[0] not in ("batch", robots) for v in declared):
            first = next((g for g, w in zip(got, want) if g != w), got[len(want):] or want[len(got):])
            raise BundleError(f"{path}: its {kind} are not the ones manifest.json declares "
                              f"(field graph.{kind}; first difference: {str(first)[:120]})",
                              hint="re-export the checkpoint")


class Controller:
    """Build with `Controller.from_bundle(folder)` (robots=B for a batch in one call); then
    `reset()` at the start of a run and `step(sensors)` each control period.

    Speed (docs/deploy.md): every graph input and output is bound once, at construction, to
    a buffer of this object (ONNX Runtime's IOBinding: no array conversion, check or copy
    per step, ~0.2 us per input or output against ~1.3 us through `session.run`). The state
    alternates between two buffers per dtype: the binding of an even step reads A and writes
    B, that of an odd step reads B and writes A, so nothing is rebound or copied."""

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
        # the gait's poses read the trunk's roll and pitch: the quaternion is needed
        self.uses_body = bool(m["prior"].get("uses_body", False))
        options = ort.SessionOptions()
        options.intra_op_num_threads = options.inter_op_num_threads = int(threads)
        options.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
        # the session knows its batch: ONNX Runtime folds the graph's shape arithmetic
        options.add_free_dimension_override_by_name("batch", self.robots)
        path = bundle.graph_path
        try:
            self._session = ort.InferenceSession(str(path), options,
                                                 providers=["CPUExecutionProvider"])
        except Exception as exc:  # onnxruntime raises its own exception types
            raise BundleError(f"{path}: ONNX Runtime cannot load it ({str(exc)[:160]})") from None
        _check_session(path, self._session, m["graph"], self.robots)
        inputs = {r["name"]: r for r in m["graph"]["inputs"]}
        outputs = {r["name"]: r for r in m["graph"]["outputs"]}
        self._packed = [n[6:] for n in inputs if n.startswith("state_")]  # state dtypes
        B, L = self.robots, self.L
        # every float reading in one float64 buffer (one finiteness check), each sensor a
        # contiguous [B, width] block of it (bound to its graph input as it is)
        widths = {"quaternion": 4, "angular_velocity": 3, "forward_velocity": 1,
                  "target_velocity": 1, "joint_pos": 3 * L}
        self._floats = np.zeros(B * sum(widths.values()))
        self._views, at = {}, 0
        for key, width in widths.items():
            self._views[key] = self._floats[at:at + B * width].reshape(B, width)
            at += B * width
        self._float_readings = tuple((k, self._views[k], w) for k, w in widths.items()
                                     if k != "quaternion")
        self._contacts = np.zeros((B, L), bool)
        self._reset = np.ones(B, bool)
        # state: two buffers per dtype (ping-pong); _state[d] is the one the next step reads
        self._state = {d: np.zeros((B, inputs[f"state_{d}"]["shape"][1]), d) for d in self._packed}
        self._spare = {d: np.zeros_like(v) for d, v in self._state.items()}
        self._out = {name: np.zeros([B, *r["shape"][1:]], r["dtype"])
                     for name, r in outputs.items() if not name.startswith("next_")}
        feeds = {k: v for k, v in {**self._views, "contacts": self._contacts}.items()
                 if k in inputs}  # (the TG reads no contacts)
        feeds["reset"] = self._reset
        self._bindings = [self._bind(feeds, self._state, self._spare),
                          self._bind(feeds, self._spare, self._state)]
        self._parity = 0  # which binding the next step runs
        self._nominal = np.asarray(m["robot"]["nominal"], np.float32).reshape(-1)  # [3L] rad
        self._held = np.tile(self._nominal, (B, 1))
        self._pending = True  # a reset flag is set (cleared after the step that takes it)
        self._all_finite = np.zeros(B, bool)  # `nonfinite` after a step where all were finite
        self.nonfinite = self._all_finite  # the last step's graph output was not finite
        self.nonfinite_steps = np.zeros(B, np.int64)  # steps held since the reset
        # the FSM state index (state_names) and the active reflex's code (0: none) of the
        # last step: the graph's output buffers, overwritten by each step
        self.active_state, self.active_reflex = self._out["active_state"], self._out["active_reflex"]

    def _bind(self, feeds: dict, state: dict, nxt: dict):
        """An IOBinding of the session to these buffers (which must outlive it: they do, as
        attributes of this object)."""
        binding = self._session.io_binding()
        for name, array in [*feeds.items(), *((f"state_{d}", a) for d, a in state.items())]:
            binding.bind_input(name, "cpu", 0, array.dtype, array.shape, array.ctypes.data)
        for name, array in [*self._out.items(), *((f"next_{d}", a) for d, a in nxt.items())]:
            binding.bind_output(name, "cpu", 0, array.dtype, array.shape, array.ctypes.data)
        return binding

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
        self._reset |= mask  # in place: the bound buffer
        self._pending = True
        self._held = self._held.copy()  # (the last step's targets belong to its caller)
        self._held[mask] = self._nominal
        self.nonfinite = self.nonfinite & ~mask
        self.nonfinite_steps[mask] = 0

    # ---- readings ------------------------------------------------------------------
    def _read(self, sensors: Mapping) -> None:
        """Copy the readings into the graph's input buffers: one assignment per sensor and
        one finiteness check; anything wrong is diagnosed by `_diagnose`."""
        B = self.robots
        try:
            if "quaternion" in sensors:
                self._views["quaternion"][...] = _shaped(sensors["quaternion"], B, 4)
            elif "body_z_axis" in sensors and not self.uses_body:
                z = np.asarray(sensors["body_z_axis"], np.float64).reshape(B, 3)
                self._views["quaternion"][...] = quaternion_from_z_axis(z)
            else:
                raise KeyError("quaternion")
            for key, view, width in self._float_readings:
                view[...] = _shaped(sensors[key], B, width)
            self._contacts[...] = _shaped(sensors["contacts"], B, self.L)
        except (KeyError, ValueError, TypeError):
            self._diagnose(sensors)
            raise
        # a finite sum has only finite terms (a NaN or an infinity makes it non-finite);
        # only a sum that overflowed needs the exact check (~1 us less per step)
        if not math.isfinite(np.add.reduce(self._floats)) and not np.isfinite(self._floats).all():
            self._diagnose(sensors)

    def _diagnose(self, sensors: Mapping) -> None:
        """Raise a SensorError naming the first bad reading."""
        if "quaternion" in sensors:
            self._reading(sensors, "quaternion", 4)
        elif self.uses_body:
            raise SensorError("sensors lack 'quaternion': this bundle's gait reads the trunk's "
                              "roll and pitch, which the body z axis alone does not give")
        elif "body_z_axis" in sensors:
            self._reading(sensors, "body_z_axis", 3)
        else:
            raise SensorError("sensors lack 'quaternion' (or 'body_z_axis')")
        for key, width in (("angular_velocity", 3), ("forward_velocity", 1),
                           ("target_velocity", 1), ("joint_pos", 3 * self.L)):
            self._reading(sensors, key, width)
        self._reading(sensors, "contacts", self.L, bool)
        raise SensorError("sensors could not be read")  # not reached for a reading named above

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
        if dtype is not bool and not np.isfinite(value).all():
            raise SensorError(f"sensors[{key!r}] is not finite: {value.ravel()[:8]}")
        return value

    # ---- the control step ----------------------------------------------------------------
    def _run(self) -> None:
        """One graph call on the bound buffers (the readings already in them)."""
        try:
            self._session.run_with_iobinding(self._bindings[self._parity])
        except Exception as exc:  # onnxruntime's own types: a graph that cannot run
            raise BundleError(f"{self.bundle.graph_path}: ONNX Runtime failed to run it "
                              f"({str(exc)[:200]})", hint="re-export the checkpoint") from None

    def step(self, sensors: Mapping) -> np.ndarray:
        """sensors -> joint targets float32 rad in robot.joints order: [3L] for one robot,
        [B, 3L] for a batch (docs/deploy.md: the sensor contract). The array is the
        caller's (a new one each step)."""
        self._read(sensors)
        self._run()
        out, ok = self._out, self._out["finite"]
        if ok[0] if self.robots == 1 else ok.all():  # (ok[0]: 0.2 us, ok.all(): 1.4 us)
            self._held = out["joint_targets"].copy()
            if self._pending:  # (clearing the flags only when set: 0.5 us a step)
                self._reset[...] = False
                self._pending = False
            self.nonfinite = self._all_finite
        else:  # hold what was finite; the bad robots' state stays where it was
            bad = ~ok[:, None]
            for dtype, nxt in self._spare.items():
                np.copyto(nxt, self._state[dtype], where=bad)
            self._held = np.where(bad, self._held, out["joint_targets"])
            self.nonfinite_steps += ~ok
            self._reset &= ~ok  # (a reset not taken by a held robot stays pending)
            self._pending = bool(self._reset.any())
            self.nonfinite = ~ok
        self._state, self._spare = self._spare, self._state  # the written buffers are read next
        self._parity ^= 1
        return self._held[0] if self.robots == 1 else self._held

    @property
    def last_observation(self) -> np.ndarray:
        """What the policy read at the last step: [D] (one robot) or [B, D]."""
        obs = self._out["observation"].copy()
        return obs[0] if self.robots == 1 else obs

    @property
    def last_action(self) -> np.ndarray:
        """The policy's raw action at the last step: [3 + 2L] or [B, 3 + 2L]."""
        action = self._out["action"].copy()
        return action[0] if self.robots == 1 else action

    @property
    def state_names(self) -> tuple[str, ...]:
        """The FSM's states (active_state indexes them); () for the TG."""
        return tuple(self.manifest["prior"].get("states", ()))


def _shaped(value, robots: int, width: int):
    """A reading as it is assigned to its [robots, width] buffer: as given for one robot (a
    wrong size fails the assignment), reshaped for a batch (no broadcasting of one robot's
    reading over all)."""
    return value if robots == 1 else np.reshape(value, (robots, width))
