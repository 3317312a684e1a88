"""Binding a spec's legs to a robot's, checked before the env steps: located errors.

A gait (or TG spec) names its legs; the robot file names the robot's. They bind by name
(or through the task's `leg_map`, pmfsm.dsl.compiled.bind_legs). When they do not
correspond, the error shows both sides with carets: the spec file's `legs` line and the
robot file's `legs:` list, and says which legs are missing, extra, or how the counts
differ. No torch and no mujoco here.
"""
from __future__ import annotations

import re
from pathlib import Path

from pmfsm.dsl.diagnostics import Diagnostic, SpecError, Span
from pmfsm.typed_yaml import key_span

BINDING_HINT = ("name the spec's legs after the robot's, or map them with "
                "`leg_map: {SPEC_LEG: ROBOT_LEG, ...}` in the task file")


class LegBindingError(SpecError):
    """The spec's legs are not the robot's: one diagnostic in each file."""

    def __init__(self, diagnostics: list[Diagnostic], sources: dict[str, str], message: str):
        super().__init__(diagnostics, sources)
        self.message, self.hint = message, BINDING_HINT

    def render(self) -> str:
        from pmfsm.dsl.diagnostics import render_all

        return f"{render_all(self.diagnostics, self.sources)}\nerror: {self.message}"


def _spec_legs_span(path: str, text: str) -> Span:
    """The `legs` line of a gait/TG spec: `legs A B C` (.fsm) or `legs:` (YAML)."""
    if Path(path).suffix == ".fsm":
        for number, line in enumerate(text.splitlines(), 1):
            match = re.match(r"\s*(legs)\b", line)
            if match:
                return Span(number, match.start(1) + 1, end_column=len(line.rstrip()) + 1)
        return Span(1, 1)
    line, col, _ = key_span(text, ("legs",))
    return Span(line, col, end_column=col + 4)


def binding_error(spec_path, spec_legs, robot, why: str,
                  spec_text: str | None = None) -> LegBindingError:
    """The located error for spec legs `spec_legs` (from file `spec_path`, whose text is
    `spec_text`; None: read from the file) that do not bind to `robot`'s (a RobotSpec),
    `why` being bind_legs' reason."""
    spec_legs, robot_legs = tuple(spec_legs), robot.leg_names
    missing = [leg for leg in spec_legs if leg not in robot_legs]
    extra = [leg for leg in robot_legs if leg not in spec_legs]
    details = []
    if len(spec_legs) != len(robot_legs):
        details.append(f"the spec has {len(spec_legs)} legs, robot {robot.name!r} has "
                       f"{len(robot_legs)}")
    if missing:
        details.append(f"robot {robot.name!r} has no leg {' '.join(missing)}")
    if extra:
        details.append(f"the spec leaves out the robot's leg {' '.join(extra)}")
    detail = f" ({'; '.join(details)})" if details else ""
    spec_path = str(spec_path)
    if spec_text is None:
        try:
            spec_text = Path(spec_path).read_text(encoding="utf-8")
        except OSError:
            spec_text = ""
    line, col, _ = robot.where("legs")
    diagnostics = [
        Diagnostic("E501", f"{why}{detail}", file=spec_path,
                   span=_spec_legs_span(spec_path, spec_text), hint=BINDING_HINT),
        Diagnostic("E501", f"robot {robot.name!r} declares its legs {' '.join(robot_legs)} here",
                   file=robot.source or "<robot>", span=Span(line, col, end_column=col + 4)),
    ]
    return LegBindingError(diagnostics, {spec_path: spec_text, robot.source: robot.text},
                           f"{spec_path}: {why}{detail}")
