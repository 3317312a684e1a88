"""Robots as data: the typed schema of `envs/robots/<name>.yaml` and its loader.

A robot file sits beside its MuJoCo model (MJCF) and names, by MJCF name, everything the
environment addresses: the trunk body (with the free joint) and its IMU site, and per leg
its three joints (abduction, hip, knee), their position actuators, the foot geom, the
touch sensor that gives the contact flag (optional) and the joints' signs and offsets
against pmfsm's joint convention (optional). Legs are listed by name in the file's order;
that order is the robot's leg order everywhere (joint tensors [N, k, 3], contact flags
[N, k], the action's feedback pairs). Nothing is found by a naming or declaration-order
convention, so another robot is a new pair of files, never new Python.

Unknown keys are refused and every problem is located (file:line:col, a caret), like tasks
(pmfsm.typed_yaml). The checks against the model itself (names exist, one actuator per
joint, the feet reach the ground at the home pose) are pmfsm.envs.robot's, located here
too through `RobotSpec.where`. No torch and no mujoco here. Units: m, kg, rad, N.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Literal

from pydantic import Field, field_validator

from pmfsm import assets
from pmfsm.errors import UserError
from pmfsm.dsl.limits import MAX_FILE_BYTES
from pmfsm.inputs import read_capped
from pmfsm.typed_yaml import Strict, TypedYAMLError, key_span, load_model

ROBOT_HINT = "see docs/robots.md for the robot file's keys"
# the stairs span this many leg lengths (thigh + calf) across y unless the task says: the
# A1's 0.4 m legs get the paper's 4 m wide course
STAIRS_WIDTH_PER_LEG_LENGTH = 10.0


class JointNames(Strict):
    """MJCF names of one leg's three joints (or of their actuators), in the kinematics'
    order: abduction (about x), hip (about y), knee (about y)."""

    abduction: str
    hip: str
    knee: str

    def ordered(self) -> tuple[str, str, str]:
        return (self.abduction, self.hip, self.knee)


class JointSigns(Strict):
    """Per joint +1 or -1: whether the model's joint turns as pmfsm's does (see LegSpec)."""

    abduction: Literal[1, -1] = 1
    hip: Literal[1, -1] = 1
    knee: Literal[1, -1] = 1

    def ordered(self) -> tuple[int, int, int]:
        return (self.abduction, self.hip, self.knee)


class JointOffsets(Strict):
    """Per joint (rad): the model's angle where pmfsm's is 0 (see LegSpec)."""

    abduction: float = Field(0.0, ge=-math.pi, le=math.pi)
    hip: float = Field(0.0, ge=-math.pi, le=math.pi)
    knee: float = Field(0.0, ge=-math.pi, le=math.pi)

    def ordered(self) -> tuple[float, float, float]:
        return (self.abduction, self.hip, self.knee)


class FootBody(Strict):
    """A foot named by its body, for models whose foot geom has no name: the one sphere of
    that body that collides (contype or conaffinity set)."""

    body: str


class LegSpec(Strict):
    joints: JointNames  # MJCF joint names
    # MJCF actuator names; left out: the one actuator that drives each joint
    actuators: JointNames | None = None
    foot: str | FootBody  # the foot geom (a sphere: its radius is the foot's), or its body
    # a touch sensor on the foot: contact = its reading > contact_force. Left out, contact
    # is the normal force of the foot geom's contacts with the terrain (pmfsm.envs.robot)
    contact: str | None = None
    # pmfsm's joint convention (the A1's): abduction about the trunk's +x, hip and knee
    # about its +y (x forward, z up), so a positive hip swings the foot back and a knee
    # behind the hip has a negative angle. A model whose joints differ is bound by
    #     model angle = sign * pmfsm angle + offset        (rad, per joint)
    # applied where targets leave the controller and readings enter it (pmfsm.envs.robot_joints)
    sign: JointSigns = JointSigns()
    offset: JointOffsets = JointOffsets()


class GeometrySpec(Strict):
    """Leg lengths the sagittal kinematics use (m). Left out, each is read from the model:
    thigh = hip joint -> knee joint, calf = knee joint -> foot centre, equal on every leg."""

    thigh: float | None = Field(None, gt=0)
    calf: float | None = Field(None, gt=0)


class FallSpec(Strict):
    """The robot has fallen when the trunk is too low above the ground under it, or tilted.
    The robot file gives the defaults; a task's `fall:` replaces them."""

    min_height: float = Field(gt=0)  # m, trunk origin above the terrain
    max_tilt_deg: float = Field(60.0, gt=0, le=180)  # angle between body z and world z


def escaped(text: str) -> str:
    """`text` with every control and format character (ESC, bidi overrides, NUL...)
    written as a Python escape: safe to print and to store."""
    import unicodedata

    return "".join(c if unicodedata.category(c)[0] != "C" or c == " " else
                   repr(c)[1:-1] for c in text)


class RobotSpec(Strict):
    name: str  # escaped on reading (`escaped`): printed and stored as such
    description: str = ""
    mjcf: str  # the MuJoCo model, relative to this file
    trunk: str  # the body with the free joint
    # a site on the trunk (orientation and angular velocity are the trunk's); left out: the
    # trunk's own frame. Checked to sit on the trunk, nothing reads it yet
    imu: str | None = None
    home: str  # the keyframe: spawn pose (its trunk height) and nominal joint angles
    legs: dict[str, LegSpec]  # leg name -> its parts, in the robot's leg order
    contact_force: float = Field(1.0, gt=0)  # N: a foot touches above this
    geometry: GeometrySpec = GeometrySpec()
    fall: FallSpec
    source: str = Field("", exclude=True)  # the file it came from (filled by the loader)
    text: str = Field("", exclude=True, repr=False)  # its text (checkpoints store it)
    # the MJCF's text when the robot comes from stored texts (a checkpoint): compiled from
    # it, no file opened; "" = read the file at mjcf_path()
    mjcf_text: str = Field("", exclude=True, repr=False)
    # the assets that text names (pmfsm.envs.mjcf.MjcfBundle.assets): key -> bytes
    mjcf_assets: dict[str, bytes] = Field(default_factory=dict, exclude=True, repr=False)

    @field_validator("name", "description")
    @classmethod
    def _escaped(cls, text: str) -> str:
        return escaped(text)

    @field_validator("legs")
    @classmethod
    def _some_legs(cls, legs: dict[str, LegSpec]) -> dict[str, LegSpec]:
        if not legs:
            raise ValueError("a robot needs at least one leg")
        bad = [name for name in legs if not name.isidentifier()]
        if bad:
            raise ValueError(f"leg names must be identifiers (as in a gait's `legs`): {bad}")
        return legs

    # ---- derived -------------------------------------------------------------------
    @property
    def leg_names(self) -> tuple[str, ...]:
        return tuple(self.legs)

    @property
    def num_legs(self) -> int:
        return len(self.legs)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """[3k] MJCF joint names in the env's joint order (leg by leg: abduction, hip, knee)."""
        return tuple(name for leg in self.legs.values() for name in leg.joints.ordered())

    @property
    def joint_signs(self) -> tuple[int, ...]:
        """[3k] +1/-1 in the env's joint order (LegSpec.sign)."""
        return tuple(s for leg in self.legs.values() for s in leg.sign.ordered())

    @property
    def joint_offsets(self) -> tuple[float, ...]:
        """[3k] rad in the env's joint order (LegSpec.offset)."""
        return tuple(o for leg in self.legs.values() for o in leg.offset.ordered())

    def mjcf_path(self) -> Path:
        base = Path(self.source).parent if self.source else Path(".")
        return (base / self.mjcf).resolve()

    def where(self, *loc, value: bool = False) -> tuple[int, int, int]:
        """(line, column, end column) of a key path in the file, e.g. ("legs",) or
        ("legs", "FL", "foot"): the key itself (its value with `value=True`), for carets;
        (1, 1, 2) if not found."""
        return key_span(self.text, loc, value=value)

    def error(self, message: str, *loc, code: str = "E010", hint: str | None = None
              ) -> TypedYAMLError:
        """A located error in this robot file (at the key path `loc`)."""
        line, col, _ = self.where(*loc)
        return RobotError("robot", self.source or "<robot>", [(line, col, message, code, hint)],
                          self.text, ROBOT_HINT)


class RobotError(TypedYAMLError):
    """A bad robot file: every problem as a located diagnostic."""


def parse_robot(text: str, path: str = "<robot>", mjcf_text: str = "",
                mjcf_assets: dict[str, bytes] | None = None) -> RobotSpec:
    """Parse and validate a robot file from YAML text; RobotError with positions.
    mjcf_text, mjcf_assets: its model's text and asset files (stored texts: the model is
    compiled from them)."""
    from pmfsm.typed_yaml import parse_model

    return parse_model(RobotSpec, text, path, "robot", ROBOT_HINT,
                       set_fields={"source": path, "text": text, "mjcf_text": mjcf_text,
                                   "mjcf_assets": dict(mjcf_assets or {})},
                       error=RobotError)


def robot_file(arg: str | Path) -> Path:
    """The robot file of a stock name (`a1`) or a path; an MJCF path (`robots/a1.xml`, as
    tasks named it before robot files) stands for the robot file beside it, same stem."""
    path = assets.resolve(arg, "robot")
    if path.suffix == ".xml":
        path = path.with_suffix(".yaml")
    return path


_ROBOT_KEYS = ("name", "mjcf", "legs")  # top-level keys every robot file has


def refuse_foreign(path: Path, raw: bytes) -> None:
    """A file that is not a robot file (not UTF-8 text, or without the robot file's
    top-level keys) is refused naming what it is, and none of its lines is shown: a
    task's `robot:` may name any file."""
    import re

    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise UserError(f"{path}: not a robot file (not UTF-8 text); its lines are not shown",
                        hint=ROBOT_HINT) from None
    missing = [k for k in _ROBOT_KEYS if not re.search(rf"(?m)^{k}\s*:", text)]
    if missing:
        raise UserError(f"{path}: not a robot file (no top-level "
                        + ", ".join(f"`{k}:`" for k in missing) + "); its lines are not shown",
                        hint=ROBOT_HINT)


def load_robot(arg: str | Path) -> RobotSpec:
    """A robot file by stock name or path (see `robot_file`), validated."""
    path = robot_file(arg)
    if not path.is_file():
        assets.find(str(arg) if assets.is_bare_name(arg) else path, "robot")  # its UserError
        raise UserError(f"robot file not found: {path}")
    # text and source are the program's: load_model passes them as set_fields
    # (a regular file, read to the limit; load_model reads it again and says what is wrong)
    try:
        raw = read_capped(path, MAX_FILE_BYTES)
    except OSError:
        raw = None  # load_model reads it again and says what is wrong
    text = "" if raw is None else raw.decode("utf-8", "replace")
    if raw is not None and len(raw) <= MAX_FILE_BYTES:
        refuse_foreign(path, raw)
    return load_model(RobotSpec, path, "robot", ROBOT_HINT,
                      set_fields={"source": str(path), "text": text}, error=RobotError)
