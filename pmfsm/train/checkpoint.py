"""Checkpoints: one `torch.save`d dict per file, written atomically, validated on load.

A checkpoint carries everything needed to resume or re-evaluate a run without the files it
was trained with: the run (pmfsm.train.resolved.ResolvedRun: the agent and task names,
the config, the seed, the code commit, and the TEXT of every spec file the run read,
`RunSpec.stored()`, pmfsm/envs/run_spec.py: task, robot, gait, its includes, every
--reflex) and its id, the network (observation normaliser included) and optimiser states,
the frame counter and the RNG state. Only tensors, numbers, strings, lists and dicts are
stored, so it loads with `torch.load(weights_only=True)` (no pickled code is ever run).

A checkpoint is untrusted input (they are shared between people): `load_checkpoint`
validates it against the `CheckpointFile` model (pydantic, strict types) and names every
field of the wrong type or range, and each way a file can be unreadable gets its own
one-line message. It returns a `Checkpoint`: the run, rebuilt once from the stored texts
(nothing of the file becomes a path), and where that run stands. Checkpoints written
before the code and the id were stored load too (their code is unknown: None).
"""
from __future__ import annotations

import stat
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import torch
from pydantic import BaseModel, ConfigDict, Field, StrictInt, StrictStr, ValidationError, field_validator

from pmfsm import atomic
from pmfsm.errors import UserError
from pmfsm.train.resolved import ResolvedRun

FORMAT = "pmfsm-checkpoint"
FORMAT_VERSION = 1
LATEST = "latest.pt"  # name of the newest checkpoint in a run's folder
ZIP_MAGIC = b"PK\x03\x04"  # torch.save writes a zip archive
MAX_DIM = 100_000  # observation / action widths beyond this are not a real checkpoint


class _Loose(BaseModel):
    """Strict types (no coercion: 10 is not "10", True is not 1); keys beyond the declared
    ones are kept (a newer pmfsm may add some)."""

    model_config = ConfigDict(strict=True, extra="allow", arbitrary_types_allowed=True)


class SpecEntry(_Loose):
    """One stored spec file (pmfsm.envs.run_spec.SpecText.entry)."""

    path: StrictStr = ""
    name: StrictStr = ""
    text: StrictStr | None = None  # None: the file could not be read when stored


def _no_empty_entries(value):
    if isinstance(value, (list, dict)):
        entries = value if isinstance(value, list) else list(value.values())
        if not all(entries):
            raise ValueError("an empty spec entry")
    return value or None  # a falsy value (0, "", {}) is "none stored", as written before


class StoredSpecs(_Loose):
    """The spec texts of the run (RunSpec.stored())."""

    task: SpecEntry | None = None
    gait: SpecEntry | None = None
    robot: SpecEntry | None = None  # the robot file (envs/robots/<name>.yaml)
    robot_mjcf: SpecEntry | None = None  # its MJCF
    robot_arg: StrictStr | None = None  # --robot as given
    reflexes: list[SpecEntry] | None = None
    includes: dict[StrictStr, SpecEntry] | None = None  # since includes are stored
    gait_arg: StrictStr | None = None
    reflexes_arg: list[StrictStr] | None = None

    @field_validator("reflexes", "includes", mode="before")
    @classmethod
    def _entries(cls, value):
        return _no_empty_entries(value)


class RngState(_Loose):
    torch: torch.Tensor

    @field_validator("torch")
    @classmethod
    def _bytes(cls, value: torch.Tensor) -> torch.Tensor:
        if value.dtype != torch.uint8:
            raise ValueError("the torch RNG state is a uint8 tensor")
        return value


Count = Annotated[StrictInt, Field(ge=0, le=2**62)]
Width = Annotated[StrictInt, Field(ge=1, le=MAX_DIM)]


class CheckpointFile(_Loose):
    """What a checkpoint file holds; `load_checkpoint` validates a loaded file against it
    and names each field of the wrong type or range."""

    format: Literal["pmfsm-checkpoint"]
    version: Literal[1]
    agent: StrictStr
    task: StrictStr
    config: dict  # a PPOConfig's dump, validated as one after the fields
    specs: StoredSpecs
    frames: Count
    iteration: Count
    seed: Annotated[StrictInt, Field(ge=0, le=2**63)]
    obs_dim: Width
    action_dim: Width
    model: dict[StrictStr, torch.Tensor]  # the ModelBundle's state_dict (normaliser too)
    optimizer: dict
    rng: RngState
    code: StrictStr | None = None  # the commit the run started on (since it is stored)
    run_id: StrictStr | None = None  # ResolvedRun.id when written: a record for other
    # readers (pmfsm hashes the run's content again on load)


FIELDS = tuple(CheckpointFile.model_fields)
REQUIRED_KEYS = tuple(k for k, f in CheckpointFile.model_fields.items() if f.is_required())


@dataclass(frozen=True)
class Checkpoint:
    """A loaded, validated checkpoint: the run it is of, and where that run stands."""

    path: Path  # the file it was read from
    run: ResolvedRun  # the run, rebuilt from the stored texts, config, seed and code
    specs: dict  # the spec entries as stored (RunSpec.stored()): written back unchanged
    # on --resume and copied into a bundle's manifest; a record, never opened as a path
    frames: int  # env steps trained, all robots together
    iteration: int  # batches trained
    obs_dim: int  # D, the observation's width
    action_dim: int  # 2k + 3, the action's width
    model: dict  # the ModelBundle's state_dict: name -> tensor (the normaliser too)
    optimizer: dict  # Adam's state_dict
    rng: dict  # {"torch": the torch RNG state, a uint8 tensor}
    timers: dict  # seconds so far: sim_s, policy_s, update_s ({} if not stored)


def save_checkpoint(path: str | Path, payload: dict[str, Any]) -> Path:
    """Write `payload` to `path` atomically (pmfsm.atomic: temp file, fsync, rename)."""
    path = Path(path)
    data = {"format": FORMAT, "version": FORMAT_VERSION, **payload}
    missing = [k for k in REQUIRED_KEYS if k not in data]
    if missing:  # a bug in the caller, not a user error
        raise ValueError(f"checkpoint payload lacks {missing}")
    with atomic.replacing(path, fsync=True) as tmp:
        torch.save(data, tmp)
    return path


def _read_torch_file(path: Path) -> Any:
    """torch.load(weights_only=True) with a precise message for each unreadable file."""
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        raise UserError(f"no checkpoint at {path}") from None
    except OSError as exc:
        raise UserError(f"cannot read checkpoint {path}: {exc.strerror}") from None
    if stat.S_ISDIR(mode):
        raise UserError(f"{path} is a directory, not a checkpoint",
                        hint=f"pass the checkpoint file in it, e.g. {path / LATEST}")
    if not stat.S_ISREG(mode):
        raise UserError(f"{path} is not a regular file (a checkpoint is a file torch.save wrote)")
    try:
        with path.open("rb") as f:
            head = f.read(len(ZIP_MAGIC))
    except OSError as exc:  # permission denied, I/O error
        raise UserError(f"cannot read checkpoint {path}: {exc.strerror}") from None
    if not head:
        raise UserError(f"{path} is empty, not a checkpoint")
    if head != ZIP_MAGIC:
        raise UserError(f"{path} is not a PyTorch checkpoint file (torch.save writes a zip "
                        f"archive; this file starts with {head!r})")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # zip/pickle/EOF errors
        text = str(exc).strip()
        reason = text.splitlines()[0].split(". ")[0] if text else type(exc).__name__
        if "Weights only load failed" in text or "Unsupported global" in text:
            raise UserError(f"{path} holds objects other than tensors, numbers and strings; "
                            "refused without running them (weights_only)") from None
        raise UserError(
            f"{path} is not a readable checkpoint (truncated or damaged: {reason[:120]})",
            hint="delete it, or resume from an earlier checkpoint (ckpt-*.pt in the same folder)",
        ) from None


def _bad_fields(data: dict) -> list[str]:
    """Names of fields whose type or range no checkpoint we write could have, in the
    order of `Checkpoint`'s fields."""
    try:
        CheckpointFile.model_validate(data)
    except ValidationError as exc:
        bad = {str(err["loc"][0]) for err in exc.errors() if err["loc"]}
        return [name for name in FIELDS if name in bad]
    return []


def load_checkpoint(path: str | Path, agent: str | None = None,
                    task: str | None = None) -> Checkpoint:
    """Load and validate a checkpoint; refuse (UserError) a corrupt, foreign or mismatched one.

    `agent` / `task`, when given, must match what the checkpoint was trained with.
    """
    from pmfsm.train.config import PPOConfig

    path = Path(path)
    data = _read_torch_file(path)
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise UserError(f"{path} is not a pmfsm checkpoint (no '{FORMAT}' marker)")
    if data.get("version") != FORMAT_VERSION:
        raise UserError(
            f"{path} has checkpoint format version {data.get('version')!r:.40}; "
            f"this pmfsm reads version {FORMAT_VERSION}"
        )
    missing = [k for k in REQUIRED_KEYS if k not in data]
    if missing:
        raise UserError(f"{path} is an incomplete checkpoint: it lacks {', '.join(missing)}")
    bad = _bad_fields(data)
    if bad:
        raise UserError(f"{path} is a damaged checkpoint: wrong type or value in "
                        f"{', '.join(bad)}")
    try:
        config = PPOConfig.model_validate(data["config"])
    except ValidationError as exc:
        raise UserError(f"{path} is a damaged checkpoint: its config is invalid "
                        f"({exc.error_count()} problem(s), first: {exc.errors()[0]['msg']})") from None
    if agent is not None and data["agent"] != agent:
        raise UserError(
            f"{path} was trained for agent '{data['agent']:.40}', not '{agent}'",
            hint="pass the same --agent, or a different --out for a new run",
        )
    if task is not None and data["task"] != task:
        raise UserError(
            f"{path} was trained on task '{data['task']:.80}', not '{task}'",
            hint="pass the same --task, or a different --out for a new run",
        )
    return Checkpoint(path, _stored_run(path, data, config), data["specs"], data["frames"],
                      data["iteration"], data["obs_dim"], data["action_dim"], data["model"],
                      data["optimizer"], data["rng"], data.get("timers") or {})


def _stored_run(path: Path, data: dict, config) -> ResolvedRun:
    """The run a validated checkpoint stored, from its texts only (RunSpec.restore: no
    file is opened; a damaged text is refused here, naming the file)."""
    from pmfsm.envs.run_spec import RunSpec

    try:
        spec = RunSpec.restore(data["specs"], data["agent"])
    except UserError as err:
        raise UserError(f"{path}: {err.message}", hint=err.hint) from None
    return ResolvedRun(spec, data["task"], config, data["seed"], data.get("code"))


def payload(run: ResolvedRun, specs: dict, **state) -> dict:
    """The dict `save_checkpoint` writes for `run` at `state` (frames, iteration,
    obs_dim, action_dim, model, optimizer, rng, timers); specs: the run's stored texts."""
    return {"agent": run.agent, "task": run.task, "config": run.config.model_dump(mode="json"),
            "specs": specs, "seed": run.seed, "code": run.code, "run_id": run.id, **state}


def latest_checkpoint(run_dir: str | Path) -> Path | None:
    path = Path(run_dir) / LATEST
    return path if path.exists() else None
