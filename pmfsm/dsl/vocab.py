"""The words of the runtime contract (`pmfsm.dsl.compiled`) as `Literal` types.

Kept apart from `compiled` so that checking a spec (`pmfsm.dsl.ir`, `pmfsm compile
--check`) reads the vocabularies without building the compiled table's dataclasses.
"""
from __future__ import annotations

from typing import Literal

SubState = Literal["extension", "retraction", "support"]
SUB_STATES: tuple[SubState, ...] = ("extension", "retraction", "support")
SUB_STATE_CODE: dict[str, int] = {name: i for i, name in enumerate(SUB_STATES)}

ExitCondition = Literal["targets_reached", "swing_contact"]
SelectorKind = Literal["self", "others", "swing", "stance", "all", "legs"]
ActionKind = Literal["lift", "extend", "bend", "lower_torso", "swing", "retract", "hold"]
StepExit = Literal["targets_reached", "contact", "steps"]
TriggerEvent = Literal["contact", "no_contact"]
TriggerWhen = Literal["before_targets", "at_targets", "any"]
Resume = Literal["retry", "next", "continue"]
VARIABLES = ("f", "A", "h")  # the modulation parameters: f (Hz), A (rad), h (m)
# The body's orientation, read by pose expressions at every control step (rad; ZYX Euler
# angles of the trunk in a z-up world): roll > 0 when the left side is up (right-hand
# rule about the body's forward x axis), pitch > 0 when the nose is down (about its left
# y axis). Their ranges are those of the angles themselves, so a pose checked finite over
# them (E125) is checked over every value the runtime can give it.
BODY_VARIABLES = ("roll", "pitch")
BODY_RANGES = {"roll": (-3.141592653589793, 3.141592653589793),
               "pitch": (-1.5707963267948966, 1.5707963267948966)}
# Per-leg constants, folded into each leg's poses at compile time from the gait's groups:
# side = +1 for a leg of group `left`, -1 of `right`; fore = +1 `front`, -1 `rear`
# (0 for a leg in neither: a hexapod's middle legs). Derived groups (FL FR RL RR) or
# declared ones (docs/spec-language.md, "Groups") both work; nothing is robot-specific.
LEG_CONSTANTS = {"side": ("left", "right"), "fore": ("front", "rear")}
