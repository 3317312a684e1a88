"""Typed PPO hyper-parameters, read from `configs/*.yaml` (unknown keys are refused).

No torch here: `pmfsm train --help` and config validation stay light. A bad file gives a
`UserError` that names file:line:col of the offending key with a caret under it.
"""
from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from pmfsm.errors import UserError

AGENTS = ("pmtg", "pmtg-contact", "pmfsm", "pmfsm-reflex")
REPO_ROOT = Path(__file__).resolve().parents[2]
DEFAULT_CONFIG = REPO_ROOT / "configs" / "ppo.yaml"


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class RayConfig(_Strict):
    """Where a Ray cluster is and how many remote collectors to start on it."""

    address: str | None = None  # None: start a local Ray instance; "auto": join a running one
    num_collectors: int = Field(2, ge=1)
    num_cpus_per_collector: float = Field(1.0, gt=0)


class CollectorConfig(_Strict):
    """How frames are collected.

    backend "local": one process collects (`torchrl.collectors.Collector`) when
    `processes` is 1, else a `MultiSyncCollector` with `processes` workers on this machine,
    each simulating num_envs / processes robots. backend "ray": a
    `torchrl.collectors.distributed.RayCollector` (see docs/training.md).
    """

    backend: Literal["local", "ray"] = "local"
    processes: int = Field(1, ge=1)
    ray: RayConfig = RayConfig()


class PPOConfig(_Strict):
    frames: int = Field(2_000_000, ge=1)  # paper: 2000 rollouts x 25 s x 40 Hz
    num_envs: int = Field(64, ge=1)  # robots simulated in one batched MuJoCo env
    steps_per_env: int = Field(128, ge=1)  # control steps per robot per batch
    epochs: int = Field(5, ge=1)  # PPO passes over each batch
    minibatch_size: int = Field(2048, ge=1)  # frames per gradient step
    learning_rate: float = Field(3e-4, gt=0)
    anneal_lr: bool = True  # linear decay to 0 over the budget (as CleanRL)
    gamma: float = Field(0.99, gt=0, le=1)
    gae_lambda: float = Field(0.95, ge=0, le=1)
    clip_epsilon: float = Field(0.2, gt=0)
    entropy_coeff: float = Field(0.0, ge=0)
    critic_coeff: float = Field(0.5, ge=0)
    loss_critic_type: Literal["l2", "smooth_l1"] = "l2"
    max_grad_norm: float = Field(0.5, gt=0)
    normalize_advantage: bool = True
    actor_hidden: tuple[int, ...] = (128, 64)  # paper: 128-64 for actor and critic
    critic_hidden: tuple[int, ...] = (128, 64)
    activation: Literal["tanh", "elu", "relu"] = "tanh"
    init_log_std: float = -1.0  # initial exploration std exp(-1) = 0.37 in action units
    normalize_observations: bool = True  # running mean/std, frozen during each update
    reward_scale: float = Field(1.0, gt=0)  # rewards are multiplied by this for PPO only
    checkpoint_every: int = Field(200_000, ge=1)  # frames between periodic checkpoints
    # torch intra-op threads for the learner. 1: the MLPs are tiny and MuJoCo's stepping
    # threads use the cores; 2 torch threads on this 2-core box were 10-50x slower.
    torch_threads: int = Field(1, ge=1)
    collector: CollectorConfig = CollectorConfig()

    @model_validator(mode="after")
    def _consistent(self) -> "PPOConfig":
        if self.num_envs % self.collector.processes:
            raise ValueError(
                f"num_envs ({self.num_envs}) must be a multiple of collector.processes "
                f"({self.collector.processes})"
            )
        return self

    @property
    def frames_per_batch(self) -> int:
        return self.num_envs * self.steps_per_env


def _key_marks(text: str) -> dict[tuple, object]:
    """Map each key path of a YAML mapping to the yaml Mark of its key (for diagnostics)."""
    import yaml

    marks: dict[tuple, object] = {}

    def walk(node, path):
        if isinstance(node, yaml.MappingNode):
            for key, value in node.value:
                p = path + (key.value,)
                marks[p] = key.start_mark
                walk(value, p)

    try:
        walk(yaml.compose(text), ())
    except yaml.YAMLError:
        pass
    return marks


def _render_at(path: Path, text: str, mark, message: str) -> str:
    if mark is None:
        return f"{path}: {message}"
    line = text.splitlines()[mark.line] if mark.line < len(text.splitlines()) else ""
    caret = " " * mark.column + "^"
    return f"{path}:{mark.line + 1}:{mark.column + 1}: {message}\n    {line}\n    {caret}"


def load_config(path: str | Path | None = None, **overrides) -> PPOConfig:
    """Read a config YAML (default configs/ppo.yaml), apply non-None overrides, validate."""
    import yaml

    path = Path(path) if path is not None else DEFAULT_CONFIG
    try:
        text = path.read_text()
    except OSError as exc:
        raise UserError(f"cannot read config {path}: {exc.strerror}") from None
    try:
        data = yaml.safe_load(text) or {}
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        raise UserError(_render_at(path, text, mark, f"not valid YAML ({exc.problem})")) from None
    if not isinstance(data, dict):
        raise UserError(f"{path}: a config is a mapping of keys to values")
    data.update({k: v for k, v in overrides.items() if v is not None})
    try:
        return PPOConfig.model_validate(data)
    except ValidationError as exc:
        marks = _key_marks(text)
        lines = []
        for err in exc.errors():
            loc = tuple(str(p) for p in err["loc"])
            mark = next((marks[loc[:i]] for i in range(len(loc), 0, -1) if loc[:i] in marks), None)
            what = "unknown key" if err["type"] == "extra_forbidden" else err["msg"]
            lines.append(_render_at(path, text, mark, f"{'.'.join(loc) or 'config'}: {what}"))
        raise UserError(
            "\n".join(lines),
            hint=f"the keys and their types are those of PPOConfig in {Path(__file__).name}",
        ) from None
