"""Every field of a bundle's manifest.json checked on load: typed, finite, within its range,
lower < upper, sizes consistent with each other and with the sensor contract; unknown
fields refused. Each refusal is a BundleError naming the file and the field. Plain Python:
no numpy needed, so that nothing is converted before it is checked.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

from pmfsm.errors import UserError

BUNDLE_FORMAT = "pmfsm-bundle"
BUNDLE_VERSION = 2
MAX_CONTROL_HZ = 1000.0  # Hz
MAX_LEGS = 12
MAX_OBS = 4096
NAME = re.compile(r"^[A-Za-z0-9_.:+-]{1,128}$")  # leg, joint, reflex, state, agent names
HEX64 = re.compile(r"^[0-9a-f]{64}$")
COMMON = ("body_z_axis", "forward_velocity", "angular_velocity", "target_velocity")
FEATURES = ("leg_states", "reflex", "phase", "contacts")
SENSORS = {  # graph input -> (per-robot shape from L, dtype)
    "quaternion": (lambda L: [4], "float64"), "angular_velocity": (lambda L: [3], "float64"),
    "forward_velocity": (lambda L: [1], "float64"), "target_velocity": (lambda L: [1], "float64"),
    "contacts": (lambda L: [L], "bool"), "joint_pos": (lambda L: [3 * L], "float64"),
    "reset": (lambda L: [], "bool"),
}
TELEMETRY = {  # graph output -> (per-robot shape from (L, obs_dim, action_dim), dtype)
    "joint_targets": (lambda L, D, A: [3 * L], "float32"),
    "finite": (lambda L, D, A: [], "bool"), "active_state": (lambda L, D, A: [], "int64"),
    "active_reflex": (lambda L, D, A: [], "float32"),
    "observation": (lambda L, D, A: [D], "float32"), "action": (lambda L, D, A: [A], "float32"),
}
DTYPES = ("float32", "float64", "bool", "int64")
SPECS_DEPTH = 6  # levels of the stored spec texts' record (pmfsm.envs.run_spec)
SPECS_TEXT = 1 << 20  # characters per stored text (a robot's model with its assets)


class BundleError(UserError):
    """A bundle that cannot be used: missing, damaged, tampered with, or of another version."""


class Checker:
    """Field checks of one file; `fail` raises a BundleError naming file and field."""

    def __init__(self, path: Path):
        self.path = path

    def fail(self, field: str, problem: str, hint: str | None = None):
        raise BundleError(f"{self.path}: field {field}: {problem}",
                          hint=hint or "re-export the checkpoint (pmfsm export)")

    def keys(self, value, field: str, required: tuple, optional: tuple = ()) -> dict:
        if not isinstance(value, dict):
            self.fail(field, f"must be an object, got {_kind(value)}")
        for key in required:
            if key not in value:
                self.fail(f"{field}.{key}" if field else key, "missing")
        extra = sorted(set(value) - set(required) - set(optional))
        if extra:
            self.fail(f"{field}.{extra[0]}" if field else extra[0], "not a field of this bundle "
                      f"version (known: {', '.join(required + optional)})")
        return value

    def number(self, value, field: str, low: float, high: float, *, integer: bool = False,
               open_low: bool = False) -> float:
        ok_type = isinstance(value, int) if integer else isinstance(value, (int, float))
        if isinstance(value, bool) or not ok_type:
            self.fail(field, f"must be {'an integer' if integer else 'a number'}, got {_kind(value)}")
        if not math.isfinite(value):
            self.fail(field, f"must be finite, got {value}")
        if value < low or value > high or (open_low and value == low):
            self.fail(field, f"{value:.6g} is out of range {'(' if open_low else '['}{low:g}, {high:g}]")
        return value

    def text(self, value, field: str, max_len: int = 200, pattern: re.Pattern | None = None) -> str:
        if not isinstance(value, str):
            self.fail(field, f"must be a string, got {_kind(value)}")
        if len(value) > max_len:
            self.fail(field, f"is {len(value)} characters long (at most {max_len})")
        if pattern is not None and not pattern.match(value):
            self.fail(field, f"{value[:40]!r} is not a valid name")
        return value

    def array(self, value, field: str, shape: tuple, low: float, high: float) -> list:
        """A nested list of numbers of exactly `shape`, each finite in [low, high]."""
        if not shape:
            return self.number(value, field, low, high)
        if not isinstance(value, list) or len(value) != shape[0]:
            size = len(value) if isinstance(value, list) else _kind(value)
            self.fail(field, f"must be a list of {shape[0]}, got {size}")
        return [self.array(v, f"{field}[{i}]", shape[1:], low, high) for i, v in enumerate(value)]

    def names(self, value, field: str, count: int | None = None, unique: bool = True) -> list:
        if not isinstance(value, list) or (count is not None and len(value) != count):
            self.fail(field, f"must be a list of {count if count is not None else ''} names".replace("  ", " "))
        for i, v in enumerate(value):
            self.text(v, f"{field}[{i}]", 128, NAME)
        if unique and len(set(value)) != len(value):
            self.fail(field, "names a value twice")
        return value


def _kind(value) -> str:
    return "null" if value is None else type(value).__name__


def check_manifest(path: Path, data) -> None:
    """Refuse a manifest any of whose fields is missing, unknown, mistyped, non-finite,
    out of range or inconsistent with the others."""
    c = Checker(path)
    if not isinstance(data, dict) or data.get("format") != BUNDLE_FORMAT:
        raise BundleError(f"{path}: not a pmfsm bundle manifest (no format: {BUNDLE_FORMAT})")
    if data.get("version") != BUNDLE_VERSION:
        raise BundleError(f"{path}: field version: {str(data.get('version'))[:20]!r}; this pmfsm "
                          f"reads bundle version {BUNDLE_VERSION}", hint="re-export the checkpoint")
    c.keys(data, "", ("format", "version", "digest", "agent", "prior", "graph", "policy", "robot",
                      "control", "observation", "action", "feedback_scale", "joint_targets",
                      "specs", "source", "versions", "files"))
    c.text(data["digest"], "digest", 64, HEX64)
    c.text(data["agent"], "agent", 64, NAME)
    L = _robot(c, data["robot"])
    _prior(c, data["prior"])
    D, A = _policy(c, data["policy"], L)
    _control(c, data["control"])
    _observation(c, data["observation"], D)
    _action(c, data["action"], A, c.number(data["feedback_scale"], "feedback_scale", 0, 10,
                                           open_low=True))
    c.keys(data["joint_targets"], "joint_targets", ("order", "unit", "doc"))
    for key in ("order", "unit", "doc"):
        c.text(data["joint_targets"][key], f"joint_targets.{key}")
    _specs(c, data["specs"])
    source = c.keys(data["source"], "source", ("checkpoint", "sha256", "task", "frames", "seed"))
    c.text(source["checkpoint"], "source.checkpoint", 255)
    c.text(source["sha256"], "source.sha256", 64, HEX64)
    c.text(source["task"], "source.task", 4096)
    c.number(source["frames"], "source.frames", 0, 1e15, integer=True)
    c.number(source["seed"], "source.seed", -2**63, 2**63 - 1, integer=True)
    versions = c.keys(data["versions"], "versions", (), tuple(data["versions"])
                      if isinstance(data["versions"], dict) else ())
    for key, value in versions.items():
        c.text(key, "versions", 64, NAME)
        if not isinstance(value, (str, int)) or isinstance(value, bool):
            c.fail(f"versions.{key}", f"must be a string or an integer, got {_kind(value)}")
    _graph(c, data["graph"], data, L, D, A)


def _robot(c: Checker, robot) -> int:
    c.keys(robot, "robot", ("name", "legs", "joints_per_leg", "joints", "thigh_length",
                            "calf_length", "nominal", "lower", "upper", "nominal_depth",
                            "joint_map", "pd"))
    c.text(robot["name"], "robot.name", 128)
    legs = c.names(robot["legs"], "robot.legs")
    L = len(legs)
    if not 1 <= L <= MAX_LEGS:
        c.fail("robot.legs", f"must name 1 to {MAX_LEGS} legs, got {L}")
    if robot["joints_per_leg"] != ["abduction", "hip", "knee"]:
        c.fail("robot.joints_per_leg", "must be [abduction, hip, knee]")
    c.names(robot["joints"], "robot.joints", 3 * L)
    l1 = c.number(robot["thigh_length"], "robot.thigh_length", 0, 5, open_low=True)
    l2 = c.number(robot["calf_length"], "robot.calf_length", 0, 5, open_low=True)
    angles = {k: c.array(robot[k], f"robot.{k}", (L, 3), -2 * math.pi, 2 * math.pi)
              for k in ("nominal", "lower", "upper")}
    for i in range(L):
        for j in range(3):
            lo, hi, nom = angles["lower"][i][j], angles["upper"][i][j], angles["nominal"][i][j]
            if not lo < hi:
                c.fail(f"robot.lower[{i}][{j}]", f"{lo:.6g} is not below robot.upper[{i}][{j}] "
                       f"{hi:.6g} (lower and upper swapped?)")
            if not lo <= nom <= hi:
                c.fail(f"robot.nominal[{i}][{j}]", f"{nom:.6g} is outside the joint limits "
                       f"[{lo:.6g}, {hi:.6g}]")
    c.array(robot["nominal_depth"], "robot.nominal_depth", (L,), 0, l1 + l2)
    jm = c.keys(robot["joint_map"], "robot.joint_map", ("rule", "sign", "offset"))
    c.text(jm["rule"], "robot.joint_map.rule")
    signs = c.array(jm["sign"], "robot.joint_map.sign", (L, 3), -1, 1)
    for i in range(L):
        for j in range(3):
            if signs[i][j] not in (-1, 1):
                c.fail(f"robot.joint_map.sign[{i}][{j}]", f"{signs[i][j]:.6g} is not 1 or -1")
    c.array(jm["offset"], "robot.joint_map.offset", (L, 3), -math.pi, math.pi)
    pd = c.keys(robot["pd"], "robot.pd", ("kind", "kp", "kd", "force_limit"))
    c.text(pd["kind"], "robot.pd.kind")
    c.array(pd["kp"], "robot.pd.kp", (3 * L,), 0, 1e5)
    c.array(pd["kd"], "robot.pd.kd", (3 * L,), 0, 1e4)
    limits = c.array(pd["force_limit"], "robot.pd.force_limit", (3 * L, 2), -1e5, 1e5)
    for i, (lo, hi) in enumerate(limits):
        if not lo < hi:
            c.fail(f"robot.pd.force_limit[{i}]", f"[{lo:.6g}, {hi:.6g}] is empty (low >= high)")
    return L


def _prior(c: Checker, prior) -> None:
    kind = prior.get("kind") if isinstance(prior, dict) else None
    if kind not in ("fsm", "tg"):
        c.fail("prior.kind", "must be fsm or tg")
    if kind == "fsm":
        c.keys(prior, "prior", ("kind", "states", "reflexes", "uses_body"))
        c.names(prior["states"], "prior.states")
        c.names(prior["reflexes"], "prior.reflexes")
        if not isinstance(prior["uses_body"], bool):
            c.fail("prior.uses_body", f"must be true or false, got {_kind(prior['uses_body'])}")
    else:
        c.keys(prior, "prior", ("kind",))


def _policy(c: Checker, policy, L: int) -> tuple[int, int]:
    c.keys(policy, "policy", ("obs_dim", "action_dim", "deterministic"))
    D = c.number(policy["obs_dim"], "policy.obs_dim", 8, MAX_OBS, integer=True)
    A = c.number(policy["action_dim"], "policy.action_dim", 1, MAX_OBS, integer=True)
    if A != 3 + 2 * L:
        c.fail("policy.action_dim", f"{A} is not 3 + 2 x {L} legs")
    c.text(policy["deterministic"], "policy.deterministic")
    return D, A


def _control(c: Checker, control) -> None:
    c.keys(control, "control", ("hz", "dt", "trained_hz", "physics_dt", "stand_below",
                                "stand_holds"))
    hz = c.number(control["hz"], "control.hz", 0, MAX_CONTROL_HZ, open_low=True)
    dt = c.number(control["dt"], "control.dt", 0, 1e3, open_low=True)
    if abs(dt * hz - 1.0) > 1e-9:
        c.fail("control.dt", f"{dt:.6g} s is not 1 / control.hz ({hz:.6g} Hz)")
    c.number(control["trained_hz"], "control.trained_hz", 0, MAX_CONTROL_HZ, open_low=True)
    c.number(control["physics_dt"], "control.physics_dt", 0, 1, open_low=True)
    if control["stand_below"] is not None:
        c.number(control["stand_below"], "control.stand_below", -10, 10)
    holds = control["stand_holds"]
    if (not isinstance(holds, list) or not holds or not all(isinstance(h, str) for h in holds)
            or len(set(holds)) != len(holds) or not set(holds) <= {"amplitude", "feedback"}):
        c.fail("control.stand_holds", "must list amplitude and/or feedback, each once")


def _observation(c: Checker, rows, D: int) -> None:
    if not isinstance(rows, list) or not rows or len(rows) > MAX_OBS:
        c.fail("observation", "must be a non-empty list of {name, start, size, unit, doc}")
    start = 0
    for i, row in enumerate(rows):
        field = f"observation[{i}]"
        c.keys(row, field, ("name", "start", "size", "unit", "doc"))
        name = c.text(row["name"], f"{field}.name", 64)
        expected = COMMON[i] if i < len(COMMON) else None
        if (expected and name != expected) or (not expected and name not in FEATURES):
            c.fail(f"{field}.name", f"{name!r:.40} is not " + (repr(expected) if expected else
                   f"one of the prior's features ({', '.join(FEATURES)})"))
        if c.number(row["start"], f"{field}.start", 0, MAX_OBS, integer=True) != start:
            c.fail(f"{field}.start", f"must be {start} (the rows are contiguous)")
        start += c.number(row["size"], f"{field}.size", 1, MAX_OBS, integer=True)
        c.text(row["unit"], f"{field}.unit", 16)
        c.text(row["doc"], f"{field}.doc", 400)
    if start != D:
        c.fail("observation", f"its rows cover {start} values, policy.obs_dim is {D}")


def _action(c: Checker, rows, A: int, scale: float) -> None:
    if not isinstance(rows, list) or len(rows) != A:
        c.fail("action", f"must list {A} entries (policy.action_dim)")
    for i, row in enumerate(rows):
        field = f"action[{i}]"
        extra = ("maps_to",) if i < 3 else ("scale",)
        c.keys(row, field, ("name", "index", "raw", "unit", "doc") + extra)
        c.text(row["name"], f"{field}.name", 64, NAME)
        if row["index"] != i or isinstance(row["index"], bool):
            c.fail(f"{field}.index", f"must be {i}")
        if row["raw"] != [-1.0, 1.0]:
            c.fail(f"{field}.raw", "must be [-1.0, 1.0]")
        c.text(row["unit"], f"{field}.unit", 16)
        c.text(row["doc"], f"{field}.doc", 400)
        if i < 3:
            lo, hi = c.array(row["maps_to"], f"{field}.maps_to", (2,), -1e3, 1e3)
            if not lo <= hi:
                c.fail(f"{field}.maps_to", f"[{lo:.6g}, {hi:.6g}] is empty (low > high)")
        elif c.number(row["scale"], f"{field}.scale", 0, 10, open_low=True) != scale:
            c.fail(f"{field}.scale", "differs from feedback_scale")


def _specs(c: Checker, specs) -> None:
    """The spec texts the checkpoint stored (task, gait, reflexes, robot, includes ...): a
    record of the training side, whose layout follows it, so checked as plain data: an
    object of strings, numbers (finite), booleans, nulls, lists and objects, at most
    SPECS_DEPTH deep, each string under SPECS_TEXT characters."""
    if not isinstance(specs, dict):
        c.fail("specs", f"must be an object, got {_kind(specs)}")

    def walk(value, field: str, depth: int) -> None:
        if depth > SPECS_DEPTH:
            c.fail(field, f"nested more than {SPECS_DEPTH} deep")
        if isinstance(value, dict):
            for key, item in value.items():
                c.text(key, field, 255)
                walk(item, f"{field}.{key}", depth + 1)
        elif isinstance(value, list):
            for i, item in enumerate(value):
                walk(item, f"{field}[{i}]", depth + 1)
        elif isinstance(value, str):
            c.text(value, field, SPECS_TEXT)
        elif isinstance(value, float):
            c.number(value, field, -1e300, 1e300)
        elif value is not None and not isinstance(value, (bool, int)):
            c.fail(field, f"must be plain data, got {_kind(value)}")

    walk(specs, "specs", 0)


def _graph(c: Checker, graph, data: dict, L: int, D: int, A: int) -> None:
    """The declared inputs and outputs: exactly the sensor contract's and the state's, each
    of the shape the robot's legs and the policy's widths give."""
    c.keys(graph, "graph", ("file", "opset", "inputs", "outputs", "state", "doc"))
    c.text(graph["file"], "graph.file", 128, NAME)
    if not isinstance(data["files"], dict) or graph["file"] not in data["files"]:
        c.fail("graph.file", f"{graph['file']!r} is not among the files")
    c.number(graph["opset"], "graph.opset", 13, 30, integer=True)
    c.text(graph["doc"], "graph.doc", 400)
    widths = _state_layout(c, graph["state"])
    for key in ("inputs", "outputs"):
        rows = graph[key]
        if not isinstance(rows, list) or len(rows) > 256:
            c.fail(f"graph.{key}", "must be a list of {name, shape, dtype}")
        for i, row in enumerate(rows):
            c.keys(row, f"graph.{key}[{i}]", ("name", "shape", "dtype"))
            c.text(row["name"], f"graph.{key}[{i}].name", 128, NAME)
            shape = row["shape"]
            if (not isinstance(shape, list) or not shape or shape[0] != "batch"
                    or not all(isinstance(d, int) and not isinstance(d, bool) and 1 <= d <= MAX_OBS
                               for d in shape[1:])):
                c.fail(f"graph.{key}[{i}].shape", "must be [batch, sizes...] (sizes 1 to 4096)")
            if row["dtype"] not in DTYPES:
                c.fail(f"graph.{key}[{i}].dtype", f"must be one of {', '.join(DTYPES)}")
    inputs = {row["name"]: row for row in graph["inputs"]}
    outputs = {row["name"]: row for row in graph["outputs"]}
    for name, row in inputs.items():
        if name in SENSORS:
            shape, dtype = SENSORS[name][0](L), SENSORS[name][1]
        elif name.startswith("state_") and name[6:] in widths:
            shape, dtype = [widths[name[6:]]], name[6:]
        else:
            c.fail("graph.inputs", f"{name!r} is neither a sensor of the contract nor a state")
        if row["shape"][1:] != shape or row["dtype"] != dtype:
            c.fail(f"graph.inputs.{name}", f"must be [batch{''.join(f', {d}' for d in shape)}] "
                   f"{dtype}")
    for name in ("quaternion", "reset", *(f"state_{d}" for d in widths)):
        if name not in inputs:
            c.fail("graph.inputs", f"lacks {name}")
    for name, (shape_of, dtype) in TELEMETRY.items():
        row = outputs.get(name)
        shape = shape_of(L, D, A)
        if row is None or row["shape"][1:] != shape or row["dtype"] != dtype:
            c.fail(f"graph.outputs.{name}", f"must be [batch{''.join(f', {d}' for d in shape)}] "
                   f"{dtype}")
    for dtype, width in widths.items():
        row = outputs.get(f"next_{dtype}")
        if row is None or row["shape"] != ["batch", width] or row["dtype"] != dtype:
            c.fail(f"graph.outputs.next_{dtype}", f"must be [batch, {width}] {dtype}, as "
                   f"state_{dtype}")
    if set(outputs) != set(TELEMETRY) | {f"next_{d}" for d in widths}:
        c.fail("graph.outputs", "must be the telemetry and next_<dtype> for every state tensor")
    if ("feedback", "float32", [L, 2], 0) not in [(r["name"], r["dtype"], r["shape"], r["offset"])
                                                  for r in graph["state"]]:
        c.fail("graph.state", f"must begin with feedback, float32 [{L}, 2] at offset 0")


def _state_layout(c: Checker, rows) -> dict[str, int]:
    """graph.state: [{name, dtype, shape, offset}], each dtype's parts end to end from 0;
    returns each packed state tensor's width."""
    if not isinstance(rows, list) or not rows or len(rows) > 256:
        c.fail("graph.state", "must be a non-empty list of {name, dtype, shape, offset}")
    widths: dict[str, int] = {}
    for i, row in enumerate(rows):
        field = f"graph.state[{i}]"
        c.keys(row, field, ("name", "dtype", "shape", "offset"))
        c.text(row["name"], f"{field}.name", 128, NAME)
        if row["dtype"] not in DTYPES or row["dtype"] == "float64":
            c.fail(f"{field}.dtype", "must be float32, int64 or bool")
        shape = row["shape"]
        if not isinstance(shape, list) or not all(
                isinstance(d, int) and not isinstance(d, bool) and 1 <= d <= MAX_OBS for d in shape):
            c.fail(f"{field}.shape", "must be a list of sizes (1 to 4096)")
        if row["offset"] != widths.get(row["dtype"], 0) or isinstance(row["offset"], bool):
            c.fail(f"{field}.offset", f"must be {widths.get(row['dtype'], 0)} (the parts of a "
                   "dtype lie end to end)")
        widths[row["dtype"]] = row["offset"] + math.prod(shape)
    if len({r["name"] for r in rows}) != len(rows):
        c.fail("graph.state", "names a part twice")
    return widths
