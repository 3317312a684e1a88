"""A training run as one object: `ResolvedRun`, built once and hashed for its id.

It holds everything that makes a training what it is: the agent, the task, robot, gait
and reflexes *by content* (a `RunSpec`, pmfsm/envs/run_spec.py: every text the run read),
the PPO config after every override, the seed and the code commit where known. It is
built once per run: from what a person names (`ResolvedRun.resolve`, the CLI's flags), or
from a checkpoint (`pmfsm.train.checkpoint.load_checkpoint(...).run`); training
(`pmfsm.train.ppo.train`), evaluation, export and the push ladder take it, never loose
parameters or a checkpoint's dict.

Its `id` is the sha256 of a canonical JSON of its content (`content()`): no path, no file
name (a suffix only: it picks the parser), no Ray address (where a run trains, not what).
A file that moves, or a second spelling of one path, is the same run; a changed text,
setting, seed or commit is another one. The frame budget is part of it (the learning
rate anneals over it), so a budget raised on --resume is a longer run with its own id.

The experiment runner's `pmfsm.experiment.runs.TrainRun` is the same idea one layer up:
its record (the arm, the files' sha256, the config as written) names an experiment's run
folder before any training, and its id is kept as it is (committed run.yaml files hold
it); the trainer it launches builds this object from the folder's inputs/ copies, and its
id is the one in the checkpoints and run.json.

No torch here (the DSL and pydantic only).
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field, replace
from pathlib import Path

from pmfsm.envs.run_spec import RunSpec, SpecText
from pmfsm.train.config import PPOConfig

ID_CHARS = 16  # hex digits of the sha256 an id keeps (64 bits, as TrainRun's)


def _sha256(data: str | bytes) -> str:
    return hashlib.sha256(data.encode() if isinstance(data, str) else data).hexdigest()


def _text(spec: SpecText | None) -> dict | None:
    """A spec file by content: its suffix (the parser) and its text's sha256."""
    return None if spec is None else {"suffix": spec.suffix, "sha256": _sha256(spec.text)}


def code_commit() -> str | None:
    """The git commit of this pmfsm's checkout, `<commit>+dirty` when its tracked files
    under pmfsm/ differ from it; None where unknown (an installed wheel, no git)."""
    from pmfsm.provenance import code_version

    code = code_version()
    if code["commit"] is None:
        return None
    return code["commit"] + ("+dirty" if code["dirty"] else "")


@dataclass(frozen=True, eq=False)
class ResolvedRun:
    """One training run (see the module doc). Two runs are equal when their ids are."""

    spec: RunSpec  # agent, task, robot, gait, includes and reflexes, as texts
    task: str  # the task as named (a stock name or a task YAML's path): the env reads it
    config: PPOConfig  # after the config file, the flags and any overrides
    seed: int = 0
    code: str | None = None  # the commit the run started on (None: not known)
    # --robot as named (a stock name or a path: the env reads the file); None: the run's
    # own (a fresh run's task's robot, a restored run's stored texts). Not part of the id:
    # the robot's texts are, in `spec`
    robot: str | None = field(default=None)

    @classmethod
    def resolve(cls, agent: str, task: str | Path, config: PPOConfig, *, seed: int = 0,
                gait: str | Path | None = None, reflexes=None,
                robot: str | Path | None = None) -> ResolvedRun:
        """The run these names make (pmfsm.envs.run_spec.resolve_run: the defaults and
        rules; every file read once, a bad spec refused here with its diagnostics)."""
        from pmfsm.envs.run_spec import resolve_run

        spec = resolve_run(agent, task, gait, reflexes, robot=robot)
        return cls(spec, str(task), config, seed, code_commit(),
                   None if robot is None else str(robot))

    @property
    def agent(self) -> str:
        return self.spec.agent

    def content(self) -> dict:
        """What the id hashes (JSON types only)."""
        s = self.spec
        config = self.config.model_dump(mode="json")
        config["collector"]["ray"].pop("address", None)  # where it trains, not what
        return {
            "agent": s.agent, "task": _text(s.task), "robot": _text(s.robot),
            "robot_mjcf": _text(s.robot_mjcf),
            "robot_assets": {key: _sha256(data) for key, data in s.robot_assets},
            "gait": _text(s.gait), "includes": {name: _text(t) for name, t in s.includes},
            "reflexes": [_text(r) for r in s.reflexes],
            "config": config, "seed": self.seed, "code": self.code,
        }

    @property
    def id(self) -> str:
        text = json.dumps(self.content(), sort_keys=True, separators=(",", ":"))
        return _sha256(text)[:ID_CHARS]

    def with_budget(self, frames: int) -> ResolvedRun:
        """The same run with a frame budget of `frames` (--frames on --resume)."""
        return replace(self, config=self.config.model_copy(update={"frames": frames}))

    def __eq__(self, other) -> bool:
        return isinstance(other, ResolvedRun) and other.id == self.id

    def __hash__(self) -> int:
        return hash(self.id)
