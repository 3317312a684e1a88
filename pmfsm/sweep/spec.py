"""What a sweep is: agents x training tasks x seeds x config overrides (typed, no torch).

A sweep comes from the command line (`--agents pmfsm,pmtg --seeds 0-4 --set
learning_rate=3e-4,1e-4`) or from a sweep YAML file with the same keys; flags given beside a
file replace the file's values. Unknown keys are refused with file:line:col (pmfsm.typed_yaml).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, field_validator

from pmfsm.dsl.diagnostics import did_you_mean
from pmfsm.dsl.limits import MAX_ROBOTS
from pmfsm.errors import UsageError
from pmfsm.train.config import AGENTS, SEED_MAX, PPOConfig
from pmfsm.typed_yaml import Strict, load_model

# --set keys that are not PPOConfig fields: the spec files a run reads
FILE_KEYS = ("gait.file", "reflex.file")


def config_keys(model=PPOConfig, prefix: str = "") -> list[str]:
    """Every settable dotted key of the training config, e.g. 'collector.ray.num_collectors'."""
    keys = []
    for name, f in model.model_fields.items():
        sub = f.annotation
        if isinstance(sub, type) and issubclass(sub, Strict):
            keys += config_keys(sub, f"{prefix}{name}.")
        else:
            keys.append(prefix + name)
    return keys


MAX_SEEDS = 10_000  # per sweep: a typo such as '0-99999999' would plan 10^8 runs
MAX_RUNS = 10_000  # per sweep, the whole grid: each is a training run (hours)


def parse_seeds(value) -> tuple[int, ...]:
    """'0,1,5' or '0-4' (inclusive) or a mix '0-2,7', or a list of ints -> sorted unique ints."""
    parts = value if isinstance(value, (list, tuple)) else str(value).split(",")
    seeds: list[int] = []
    for part in parts:
        text = str(part).strip()
        lo, sep, hi = text.partition("-")
        try:
            if isinstance(part, bool) or not isinstance(part, (int, str)):
                raise ValueError
            first, last = (int(lo), int(hi)) if sep and lo else (int(text), int(text))
        except ValueError:
            raise ValueError(f"bad seed {text!r}: give integers '0,1,2' or a range '0-4'") from None
        if not 0 <= first <= last <= SEED_MAX:
            raise ValueError(f"bad seed {text!r}: seeds are 0 to {SEED_MAX} (2**32 - 1), a range "
                             "goes up ('0-4')")
        if last - first >= MAX_SEEDS - len(seeds):
            raise ValueError(f"more than {MAX_SEEDS} seeds (each is a training run)")
        seeds += range(first, last + 1)
    if not seeds:
        raise ValueError("no seeds")
    return tuple(sorted(set(seeds)))


class SweepSpec(Strict):
    """A sweep file's keys (also the command line's flags)."""

    agents: tuple[Literal["pmtg", "pmtg-contact", "pmfsm", "pmfsm-reflex"], ...] = Field(
        min_length=1)  # the names of pmfsm.train.config.AGENTS
    tasks: tuple[str, ...] = Field(min_length=1)  # stock training tasks or task YAML paths
    seeds: tuple[int, ...] = (0,)
    frames: int | None = Field(None, ge=1)  # training budget (default: the config's)
    config: str | None = None  # base hyper-parameters YAML (default configs/ppo.yaml)
    # key -> alternatives; each run takes one alternative of every key (cross product)
    overrides: dict[str, tuple[Any, ...]] = Field(default_factory=dict, alias="set")
    # training task (its file's stem) -> test tasks; default pmfsm.report.table.TESTS
    tests: dict[str, tuple[Literal["vel", "per", "str"], ...]] = Field(default_factory=dict)
    episodes: int = Field(10, ge=1, le=MAX_ROBOTS)  # evaluation episodes per test task (robots)
    out: str | None = None
    cpus_per_run: float = Field(2.0, gt=0)  # Ray CPUs one run reserves
    address: str | None = None  # Ray cluster; None: $RAY_ADDRESS or a local Ray

    @field_validator("seeds", mode="before")
    @classmethod
    def _seeds(cls, v):
        return parse_seeds(v)

    @field_validator("overrides", mode="before")
    @classmethod
    def _overrides(cls, v):
        if not isinstance(v, dict):
            return v
        known = config_keys() + list(FILE_KEYS)
        for key in v:
            if key not in known:
                hint = did_you_mean(str(key), known) or "see PPOConfig in pmfsm/train/config.py"
                raise ValueError(f"unknown config key {key!r} ({hint})")
        return {k: tuple(a) if isinstance(a, (list, tuple)) else (a,) for k, a in v.items()}


@dataclass(frozen=True)
class Run:
    """One cell of the grid: one training, then its evaluations."""

    agent: str
    task: str  # as given: a stock name or a task YAML path
    seed: int
    overrides: dict = field(default_factory=dict)  # dotted key -> one value

    @property
    def train_task(self) -> str:
        return Path(self.task).stem

    @property
    def variant(self) -> str:
        """'' without overrides, else a short hash of them (part of the folder name)."""
        if not self.overrides:
            return ""
        import hashlib

        text = json.dumps(self.overrides, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:8]

    @property
    def name(self) -> str:
        """<train_task>/<agent>/s<seed>[-<hash>]: the run folder under the sweep's out."""
        return f"{self.train_task}/{self.agent}/s{self.seed}" + (f"-{self.variant}" if self.variant else "")


def grid(spec: SweepSpec) -> list[Run]:
    """The cross product, seeds outermost (then tasks, agents, overrides), so that a sweep
    stopped part-way leaves every cell with the same number of seeds, give or take one."""
    import itertools

    keys = sorted(spec.overrides)
    size = len(spec.seeds) * len(spec.tasks) * len(spec.agents)
    for key in keys:
        size *= len(spec.overrides[key])
    if size > MAX_RUNS:
        raise UsageError(f"the sweep has {size} runs (seeds x tasks x agents x the --set "
                         f"alternatives); at most {MAX_RUNS}",
                         hint="split it into several sweeps, or give fewer alternatives")
    combos = [dict(zip(keys, values))
              for values in itertools.product(*(spec.overrides[k] for k in keys))]
    return [Run(agent, task, seed, combo)
            for seed in spec.seeds for task in spec.tasks for agent in spec.agents
            for combo in combos]


def split_alternatives(text: str) -> list[str]:
    """'3e-4,1e-4' -> ['3e-4', '1e-4']; commas inside [...] stay ('[64,64],[128,64]')."""
    parts, depth, cur = [], 0, ""
    for ch in text:
        depth += ch == "["
        depth -= ch == "]"
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
        else:
            cur += ch
    return parts + [cur]


def parse_value(text: str):
    """A command-line value: int, float (3e-4 too, which YAML 1.1 reads as a string),
    true/false/null, a [list], else the string itself."""
    import yaml

    text = text.strip()
    for convert in (int, float):
        try:
            return convert(text)
        except ValueError:
            pass
    if text.startswith("[") or text in ("true", "false", "null"):
        return yaml.safe_load(text)
    return text


def parse_set_flags(flags: list[str]) -> dict[str, list]:
    """['learning_rate=3e-4,1e-4', 'num_envs=8'] -> {'learning_rate': [3e-4, 1e-4], ...}."""
    out: dict[str, list] = {}
    for flag in flags:
        key, eq, values = flag.partition("=")
        if not eq or not key.strip() or not values.strip():
            raise UsageError(f"--set {flag!r}: expected KEY=VALUE[,VALUE...]",
                             hint="e.g. --set learning_rate=3e-4,1e-4 --set num_envs=8")
        if key.strip() in out:
            raise UsageError(f"--set {key.strip()} given twice", hint="list its values once, comma-separated")
        out[key.strip()] = [parse_value(v) for v in split_alternatives(values)]
    return out


def load_spec(path: str | Path | None, flags: dict[str, Any]) -> SweepSpec:
    """The sweep from a file (flags replace its keys) or from flags alone."""
    flags = {k: v for k, v in flags.items() if v is not None}
    if path is not None:
        return load_model(SweepSpec, path, "sweep", set_fields=flags,
                          hint="the keys are those of SweepSpec in pmfsm/sweep/spec.py")
    from pydantic import ValidationError

    try:
        return SweepSpec.model_validate(flags)
    except ValidationError as exc:
        errors = exc.errors()
        # a bad item also empties the tuple: its "too short" would only repeat the error
        named = {e["loc"][:1] for e in errors if e["type"] != "too_short"}
        errors = [e for e in errors if e["type"] != "too_short" or e["loc"][:1] not in named]
        raise UsageError("; ".join(
            f"--{'-'.join(map(str, e['loc'][:1])).replace('_', '-')}: "
            f"{e['msg'].removeprefix('Value error, ')}"
            + (f", not {e['input']!r}" if e["type"] == "literal_error" else "") for e in errors),
            hint="pmfsm sweep --help") from None
