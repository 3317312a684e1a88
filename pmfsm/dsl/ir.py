"""The intermediate representation of specs: pydantic models, unknown fields rejected
(declared here, made on first validation: pmfsm.dsl.node).

Both surface syntaxes (`.fsm`, YAML) build this IR (through `pmfsm.dsl.build`). Every node
keeps the source span of its value, and `spans` the span of each field's value, so that
semantic checks (`pmfsm.dsl.validate`) point at the right place. Defaults reproduce the
paper (durations 0.34 / 0.16 / 0.50, Section III-F) and the project's settled readings
(docs/runtime.md).
"""
from __future__ import annotations

from typing import Any, get_args

from pmfsm.dsl import vocab
from pmfsm.dsl.diagnostics import Span
from pmfsm.dsl.node import Field, Node  # noqa: F401  (Node: the base of every class here)

# ---- vocabularies, taken from the runtime contract (compiled.py, through vocab.py) --------
SUB_STATES: tuple[str, ...] = vocab.SUB_STATES
POSE_FIELDS = ("hip", "knee", "lift")
ACTIONS: tuple[str, ...] = get_args(vocab.ActionKind)
SELECTOR_WORDS: tuple[str, ...] = tuple(k for k in get_args(vocab.SelectorKind) if k != "legs")
EVENTS: tuple[str, ...] = get_args(vocab.TriggerEvent)
WHENS: tuple[str, ...] = get_args(vocab.TriggerWhen)
STEP_EXITS: tuple[str, ...] = get_args(vocab.StepExit)
RESUMES: tuple[str, ...] = get_args(vocab.Resume)
VARIABLES: tuple[str, ...] = vocab.VARIABLES
BODY_VARIABLES: tuple[str, ...] = vocab.BODY_VARIABLES
LEG_CONSTANTS: tuple[str, ...] = tuple(vocab.LEG_CONSTANTS)
POSE_VARIABLES = (*VARIABLES, *BODY_VARIABLES, *LEG_CONSTANTS)  # what a pose may read
# actions that move a target by a distance (m) and so need `by`; `swing` takes rad
AMOUNT_ACTIONS = ("lift", "extend", "bend", "lower_torso", "swing")

# ---- defaults ----------------------------------------------------------------------------
DEFAULT_CONSTANTS = {"hip_nom": 0.9, "knee_nom": -1.8}  # A1 home pose, rad
DEFAULT_POSES = {  # expression text per sub-state (hip rad, lift m)
    "extension": {"hip": "hip_nom - 1.5*A", "lift": "h"},
    "retraction": {"hip": "hip_nom - 0.5*A", "lift": "-0.02"},
    "support": {"hip": "hip_nom + 0.5*A", "lift": "0"},
}


class Name(Node):
    value: str


class Cell(Node):
    symbol: str  # "S" or "T" once valid


class Row(Node):
    cells: list[Cell]


class Durations(Node):
    extension: float = 0.34
    retraction: float = 0.16
    support: float = 0.50


class Range(Node):
    min: float
    max: float


def _range(lo: float, hi: float) -> Range:
    return Range.of(min=lo, max=hi)


class Modulation(Node):
    f: Range = Field(default_factory=lambda: _range(1.0, 3.0))  # Hz
    A: Range = Field(default_factory=lambda: _range(0.0, 0.5))  # rad
    h: Range = Field(default_factory=lambda: _range(0.02, 0.10))  # m


class Expression(Node):
    text: str  # as written; parsed and folded by pmfsm.dsl.expr
    # `.fsm`: lark's subtree of `text` from the file's one parse (positions in the file),
    # folded as it is; None (YAML, defaults): pmfsm.dsl.expr parses `text`
    tree: Any = Field(default=None, exclude=True, repr=False)


class Pose(Node):
    hip: Expression | None = None
    knee: Expression | None = None
    lift: Expression | None = None


class PoseOverride(Node):
    target: Name  # a group or a leg
    state: str
    pose: Pose


class Group(Node):
    name: str
    legs: list[Name]


class Constant(Node):
    name: str
    expr: Expression


class Invariant(Node):
    """`require support >= 2`: checked over every reachable configuration (modelcheck)."""

    name: str  # what is counted: "support" (legs on the ground)
    at_least: int


class GaitSpec(Node):
    gait: str
    description: str = ""
    legs: list[Name]
    matrix: list[Row]
    durations: Durations = Field(default_factory=Durations.of)
    modulation: Modulation = Field(default_factory=Modulation.of)
    feedback_scale: float = 0.2  # rad
    tolerance: float = 0.1  # rad
    timeout: float = 2.0  # x a state's ideal steps
    constants: list[Constant] = Field(default_factory=list)
    poses: dict[str, Pose] = Field(default_factory=dict)  # sub-state -> pose (declared)
    overrides: list[PoseOverride] = Field(default_factory=list)
    groups: list[Group] = Field(default_factory=list)
    reflexes: list[Name] = Field(default_factory=list)  # paths of included reflex specs
    requires: list[Invariant] = Field(default_factory=list)
    source: str = ""


class Action(Node):
    do: str
    legs: list[Name]
    by: float | None = None


class Step(Node):
    number: int | None = None
    actions: list[Action]
    exit: str = "targets_reached"
    steps: int | None = None  # the count for exit "steps"
    timeout: int | None = None  # control steps


class Trigger(Node):
    event: str
    state: str
    when: str = "any"
    airborne: float = 0.0  # s off the ground before a contact counts (contact events)
    dwell: int = 1  # control steps the event must hold before the reflex fires
    within: float | None = None  # rad, tolerance of at/before targets; None: the gait's


class ReflexSpec(Node):
    reflex: str  # its id, e.g. "UR"
    description: str = ""
    code: int | None = None
    trigger: Trigger
    steps: list[Step]
    resume: str
    source: str = ""


Spec = GaitSpec | ReflexSpec
