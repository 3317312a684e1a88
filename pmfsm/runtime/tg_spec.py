"""The PMTG trajectory generator's spec: data in `gaits/tg/*.yaml`, typed, unknown keys
rejected. The equations it parameterizes are in pmfsm.runtime.tg and docs/runtime.md."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Literal, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from pmfsm.dsl.compiled import CompiledFSM
from pmfsm.errors import UserError


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class TGRange(_Strict):
    min: float
    max: float

    @model_validator(mode="after")
    def _ordered(self):
        if self.min > self.max:
            raise ValueError(f"min {self.min} is above max {self.max}")
        return self


class TGCenter(_Strict):
    """Joint angles (rad) the TG oscillates about; "nominal" = the robot's home pose."""

    hip: float
    knee: float


class TGSpec(_Strict):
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
    modulation: dict[Literal["f", "A", "h"], TGRange]  # f Hz, A (intensity), h (extension)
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


def _locate(path: Path, text: str, loc: tuple) -> str:
    """"file:line:col" of the YAML key at pydantic location `loc`, with the source line
    and a caret under it (best effort: the file name alone when it cannot be found)."""
    import yaml

    try:
        node, mark = yaml.compose(text), None
        for key in loc:
            if isinstance(node, yaml.MappingNode):
                key_node, node = next((k, v) for k, v in node.value if k.value == str(key))
                mark = key_node.start_mark
            elif isinstance(node, yaml.SequenceNode) and isinstance(key, int):
                node = node.value[key]
                mark = node.start_mark
            else:
                break
        line = text.splitlines()[mark.line]
        return f"{path}:{mark.line + 1}:{mark.column + 1}", f"\n  {line}\n  {' ' * mark.column}^"
    except Exception:  # the location is a courtesy; the message stands without it
        return str(path), ""


def load_tg_spec(path: str | Path) -> TGSpec:
    """Read and validate a TG spec YAML; UserError (file:line:col) on any problem."""
    import yaml

    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise UserError(f"cannot read trajectory generator spec {path}: {err.strerror}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark else str(path)
        raise UserError(f"{where}: invalid YAML: {getattr(err, 'problem', err)}") from None
    if not isinstance(data, dict):
        raise UserError(f"{path}: a trajectory generator spec is a mapping of keys")
    try:
        return TGSpec.model_validate(data)
    except ValidationError as err:
        first = err.errors()[0]
        loc = tuple(first["loc"])
        field = ".".join(str(p) for p in loc) or "spec"
        where, excerpt = _locate(path, text, loc)
        raise UserError(
            f"{where}: {field}: {first['msg']}{excerpt}",
            hint=f"{len(err.errors())} problem(s) in total" if len(err.errors()) > 1 else None,
        ) from None


TWO_PI = 2.0 * math.pi
