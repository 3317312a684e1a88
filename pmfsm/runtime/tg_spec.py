"""The PMTG trajectory generator's spec: data in `gaits/tg/*.yaml`, typed, unknown keys
rejected. The equations it parameterizes are in pmfsm.runtime.tg and docs/runtime.md."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Literal, Union

from pydantic import Field, model_validator

from pmfsm.dsl.compiled import CompiledFSM
from pmfsm.errors import UserError
from pmfsm.typed_yaml import Interval, Strict, load_model


class TGCenter(Strict):
    """Joint angles (rad) the TG oscillates about; "nominal" = the robot's home pose."""

    hip: float
    knee: float


class TGSpec(Strict):
    name: str
    legs: tuple[str, ...]
    # leg -> phase offset as a fraction of the period, or "gait": from a gait spec's matrix
    offsets: Union[dict[str, float], Literal["gait"]]
    swing_stance_ratio: float = Field(1.0, gt=0)  # r: swing speed / stance speed
    alpha: float = 0.5  # swing amplitude factor
    swing_center: float = 0.0  # c_s
    a_stance: float = -0.02  # extension amplitude in stance (φ_leg < π)
    a_swing: float = 0.9  # extension amplitude in swing (φ_leg >= π)
    hip_per_extension: float = 0.5  # hip = hip0 - s - hip_per_extension·e
    knee_per_extension: float = 1.0  # knee = knee0 + knee_per_extension·e
    center: Union[TGCenter, Literal["nominal"]] = "nominal"
    modulation: dict[Literal["f", "A", "h"], Interval]  # f Hz, A (intensity), h (extension)
    feedback_scale: float = Field(gt=0)  # rad per unit raw action

    @model_validator(mode="after")
    def _consistent(self):
        if len(set(self.legs)) != len(self.legs) or not self.legs:
            raise ValueError("legs must be a non-empty list of distinct names")
        if isinstance(self.offsets, dict) and set(self.offsets) != set(self.legs):
            raise ValueError(f"offsets must give exactly the legs {list(self.legs)}")
        if set(self.modulation) != {"f", "A", "h"}:
            raise ValueError("modulation must give the ranges of f, A and h")
        if self.modulation["f"].min <= 0:
            raise ValueError("the range of f must be positive (Hz)")
        return self


def offsets_from_gait(compiled: CompiledFSM) -> dict[str, float]:
    """Per-leg phase offsets from a gait's matrix: the row where the leg first swings,
    divided by the number of rows (trot -> 0, 0.5, 0.5, 0; a 4-row crawl -> quarters)."""
    rows = sorted({s.row for s in compiled.states})
    offsets = {}
    for leg in compiled.legs:
        swing_rows = [s.row for s in compiled.states if s.phases[leg] == "extension"]
        offsets[leg] = rows.index(min(swing_rows)) / len(rows) if swing_rows else 0.0
    return offsets


def refuse_gait_spec(name: str | Path) -> None:
    """A `.fsm` file is the FSM agents' gait language, not a TG's YAML: say so (one check,
    for a TG spec read from a file or restored from its stored text)."""
    if str(name).lower().endswith(".fsm"):
        from pmfsm.errors import UserError

        raise UserError(f"{name} is a gait spec for the FSM agents (pmfsm, pmfsm-reflex); "
                        "the PMTG agents take a trajectory generator (TG) spec",
                        hint="a TG spec YAML such as gaits/tg/trot.yaml (docs/runtime.md), "
                             "or --agent pmfsm for this gait")


def load_tg_spec(path: str | Path) -> TGSpec:
    """Read and validate a TG spec YAML; every problem with file:line:col and a caret."""
    refuse_gait_spec(path)
    return load_model(TGSpec, path, "trajectory generator spec",
                      hint="see gaits/tg/trot.yaml and docs/runtime.md for the keys")


TWO_PI = 2.0 * math.pi
