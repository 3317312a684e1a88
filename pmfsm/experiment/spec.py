"""What an experiment file says: arms, training, tests, priors and claims (typed, no torch).

An experiment file (docs/experiments.md) declares a comparison once:

* `arms:` one entry per controller under test (agent, gait, reflexes, robot, config
  overrides) and the training tasks it is trained on;
* `train:` the seeds, the budget and the base config every arm shares (the fair rule: a
  knob not under test is the same for all arms);
* `tests:` each a test task scored on the checkpoints of one training task, with its
  episodes and scenario seeds, optionally as a ladder (push impulse, riser height);
* `priors:` the open-loop grid each arm's own prior is searched on;
* `claims:` `X > Y` (or `X < Y`) on one test's metric, one-sided, confirmatory or
  exploratory;
* `code:` the commit the runs train from (a frozen worktree of it), recorded.

Every key is checked; unknown keys, unknown arms or tests in a claim, and a test scored on
a training task no arm trains on are refused with file:line:col (pmfsm.typed_yaml).
"""
from __future__ import annotations

import re
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, field_validator, model_validator

from pmfsm.dsl.diagnostics import did_you_mean
from pmfsm.dsl.limits import MAX_ROBOTS
from pmfsm.experiment.values import FILE_KEYS, config_keys, parse_seeds
from pmfsm.typed_yaml import Strict, TypedYAMLError, key_span, load_model, read_limited, parse_model

AGENT = Literal["pmtg", "pmtg-contact", "pmfsm", "pmfsm-reflex"]  # pmfsm.train.config.AGENTS
NAME = r"[a-z0-9][a-z0-9_.-]{0,47}"  # an arm's or a test's name: a folder name too
# metric -> (what it is, lower is better); the keys of an eval JSON's summary
METRICS = {
    "distance": ("capped distance D (m), STR and PER", False),
    "E_v": ("velocity-tracking error (m/s), VEL", True),
    "success": ("fraction of episodes that reach the target without a fall", False),
    "falls": ("fraction of episodes that fall", True),
}
MAX_RUNGS = 32


class Arm(Strict):
    """One controller under test; trained once per (training task, seed)."""

    agent: AGENT
    gait: str | None = None  # stock gait name or a path (relative to the experiment file)
    # stock reflex names or paths; None: the agent's default (pmfsm-reflex: UR and DR)
    reflexes: tuple[str, ...] | None = None
    robot: str | None = None  # stock robot name or robot YAML path; None: the task's
    train_on: tuple[str, ...] = Field(min_length=1)  # training tasks: stock names or paths
    # PPOConfig keys (dotted) -> one value each; the fair rule says: only the knob under test
    overrides: dict[str, Any] = Field(default_factory=dict)
    label: str | None = None  # shown in tables (default: the arm's name)
    # the commit this arm's runs trained from, where it is not the experiment's `code:`
    # (a ported study whose arms came from two commits); shown in the report
    code: str | None = Field(None, pattern=r"^[0-9a-f]{40}$")

    @field_validator("overrides")
    @classmethod
    def _known_keys(cls, v: dict) -> dict:
        known = config_keys()
        for key in v:
            if key in FILE_KEYS:
                raise ValueError(f"{key!r} is an arm's own key here: write `gait:` or `reflexes:`")
            if key not in known:
                hint = did_you_mean(str(key), known) or "the keys of PPOConfig (pmfsm/train/config.py)"
                raise ValueError(f"unknown config key {key!r} ({hint})")
        return v

    @model_validator(mode="after")
    def _reflexes_need_fsm(self) -> "Arm":
        if self.reflexes and self.agent != "pmfsm-reflex":
            raise ValueError(f"reflexes are for the pmfsm-reflex agent, not {self.agent}")
        return self


class Train(Strict):
    """What every arm's training shares."""

    seeds: tuple[int, ...] = Field(min_length=1)  # '20-24', '0,3' or a list
    frames: int | None = Field(None, ge=1)  # None: the config's (configs/ppo.yaml: 2 M)
    config: str = "ppo"  # stock config name or a YAML path (relative to the experiment file)

    @field_validator("seeds", mode="before")
    @classmethod
    def _seeds(cls, v):
        return parse_seeds(v)


class Ladder(Strict):
    """A test swept along one quantity, with fixed scenario seeds."""

    kind: Literal["riser", "push"]
    # riser: the STR course's largest rise between neighbouring steps, m, one rung each
    rises: tuple[float, ...] = ()
    # push: robots per impulse rung (pmfsm.evaluate.robustness's ladder)
    reps: int = Field(6, ge=1, le=MAX_ROBOTS)

    @model_validator(mode="after")
    def _rungs(self) -> "Ladder":
        if self.kind == "riser":
            if not 1 <= len(self.rises) <= MAX_RUNGS:
                raise ValueError(f"a riser ladder needs 1 to {MAX_RUNGS} rises (m)")
            if any(not 0 <= r <= 0.2 for r in self.rises) or list(self.rises) != sorted(set(self.rises)):
                raise ValueError("rises are increasing heights in [0, 0.2] m")
        elif self.rises:
            raise ValueError("`rises` is for a riser ladder")
        return self


class Test(Strict):
    """A test task scored on every checkpoint of one training task."""

    task: str  # stock test task (vel, per, str) or a task YAML path
    trained_on: str  # the training task whose checkpoints are scored (an arm's train_on)
    episodes: int = Field(20, ge=1, le=MAX_ROBOTS)  # per scenario seed (and per rung)
    # `pmfsm eval --scenario-seed` values; each adds `episodes` episodes
    scenario_seeds: tuple[int, ...] = (0,)
    ladder: Ladder | None = None
    note: str | None = None  # printed under the test's heading in the report

    @field_validator("scenario_seeds", mode="before")
    @classmethod
    def _seeds(cls, v):
        return parse_seeds(v)


class Priors(Strict):
    """Each arm's own open-loop prior: the best constant ρ of a grid, chosen on selection
    scenarios, then scored on every test exactly as the arm's checkpoints are."""

    levels: int = Field(3, ge=1, le=9)  # grid points per component of ρ
    episodes: int = Field(16, ge=1, le=MAX_ROBOTS)  # per point, for the choice
    scenario_seeds: tuple[int, ...] = (900,)  # the choice's scenarios, none of a test's

    @field_validator("scenario_seeds", mode="before")
    @classmethod
    def _seeds(cls, v):
        return parse_seeds(v)


CLAIM = re.compile(rf"^\s*({NAME})\s*([<>])\s*({NAME})\s*$")


class Claim(Strict):
    """`better: "X > Y"`: X's metric exceeds Y's (`<`: is below), one-sided, over seeds."""

    id: str = Field(pattern=NAME)
    says: str  # 'X > Y' or 'X < Y', arm names
    test: str  # a test's name
    metric: Literal[tuple(METRICS)] = "distance"  # type: ignore[valid-type]
    kind: Literal["confirmatory", "exploratory"]
    # a riser ladder's claim is on the mean over rungs whose rise is at least this (m)
    rises_from: float | None = Field(None, ge=0, le=0.2)
    note: str | None = None

    @field_validator("says")
    @classmethod
    def _ordering(cls, v: str) -> str:
        if not CLAIM.match(v):
            raise ValueError(f"a claim says 'ARM > ARM' or 'ARM < ARM', not {v!r}")
        return v

    @property
    def sides(self) -> tuple[str, str, str]:
        x, op, y = CLAIM.match(self.says).groups()
        return x, op, y


class Experiment(Strict):
    """An experiment file."""

    name: str = Field(pattern=NAME)  # its results live in results/experiments/<name>/
    description: str = ""
    # the commit the runs train from (40 hex digits); None: this checkout's HEAD, which
    # must then be clean
    code: str | None = Field(None, pattern=r"^[0-9a-f]{40}$")
    train: Train
    arms: dict[str, Arm] = Field(min_length=1)
    tests: dict[str, Test] = Field(min_length=1)
    priors: Priors | None = None
    claims: tuple[Claim, ...] = ()
    source: str = ""  # the file it was read from (set by the loader)

    @field_validator("arms", "tests")
    @classmethod
    def _names(cls, v: dict) -> dict:
        for name in v:
            if not re.fullmatch(NAME, name):
                raise ValueError(f"{name!r} is not a name: lower-case letters, digits, '_', "
                                 "'-' and '.', starting with a letter or digit")
        return v

    @property
    def folder(self) -> Path:
        """Where the file's paths are relative to."""
        return Path(self.source).parent if self.source else Path.cwd()

    def path(self, given: str) -> str:
        """A stock name as it is; a path resolved against the experiment file's folder."""
        from pmfsm import assets

        return given if assets.is_bare_name(given) else str((self.folder / given).resolve())

    def arms_on(self, training_task: str) -> list[str]:
        return [a for a, arm in self.arms.items()
                if any(_stem(t) == _stem(training_task) for t in arm.train_on)]


def _stem(task: str) -> str:
    return Path(task).stem


def _cross_references(exp: Experiment) -> list[tuple[tuple, str, str | None]]:
    """(location, message, hint) for each name the file uses that it does not declare."""
    problems = []
    trained = {_stem(t) for arm in exp.arms.values() for t in arm.train_on}
    for name, test in exp.tests.items():
        if _stem(test.trained_on) not in trained:
            problems.append((("tests", name, "trained_on"),
                             f"no arm trains on {test.trained_on!r}",
                             f"the arms train on {', '.join(sorted(trained))}"))
        if test.ladder and test.ladder.kind == "riser" and _stem(test.task) != "str":
            problems.append((("tests", name, "task"), "a riser ladder is built on the str task",
                             "write `task: str`"))
    seen = set()
    for i, claim in enumerate(exp.claims):
        if claim.id in seen:
            problems.append((("claims", i, "id"), f"claim id {claim.id!r} is used twice", None))
        seen.add(claim.id)
        x, _, y = claim.sides
        test = exp.tests.get(claim.test)
        if test is None:
            problems.append((("claims", i, "test"), f"unknown test {claim.test!r}",
                             did_you_mean(claim.test, list(exp.tests))))
            continue
        for arm in (x, y):
            if arm not in exp.arms:
                problems.append((("claims", i, "says"), f"unknown arm {arm!r}",
                                 did_you_mean(arm, list(exp.arms))))
            elif arm not in exp.arms_on(test.trained_on):
                problems.append((("claims", i, "says"),
                                 f"arm {arm!r} is not trained on {test.trained_on!r}, which "
                                 f"test {claim.test!r} scores", None))
        if x == y:
            problems.append((("claims", i, "says"), "a claim compares two different arms", None))
        riser = test.ladder is not None and test.ladder.kind == "riser"
        if (claim.rises_from is not None) != riser:
            problems.append((("claims", i, "rises_from" if claim.rises_from is not None else "test"),
                             "`rises_from` goes with a riser-ladder test, and such a test needs it",
                             None))
        elif riser and not any(r >= claim.rises_from for r in test.ladder.rises):
            problems.append((("claims", i, "rises_from"), "no rung of the ladder is that high", None))
        if test.ladder and test.ladder.kind == "push":
            problems.append((("claims", i, "test"), "a push ladder has no per-seed metric to "
                             "claim on (it reports the 50 % fall impulse per checkpoint)", None))
    return problems


def load(path: str | Path) -> Experiment:
    """Read and check an experiment file (TypedYAMLError with every problem located)."""
    return parse(read_limited(path, "experiment"), path)


def parse(text: str, path: str | Path, shown: str | None = None) -> Experiment:
    """Check the text of the experiment file `path` (its paths resolve against `path`'s
    folder): every problem located in a TypedYAMLError naming the file `shown` (default:
    `path` as given). `load` reads the file; `pmfsm lsp` passes an editor's unsaved text."""
    shown = str(path) if shown is None else shown
    hint = "the keys are documented in docs/experiments.md (`pmfsm schema --kind experiment`)"
    exp = parse_model(Experiment, text, shown, "experiment", hint,
                      set_fields={"source": str(Path(path).resolve())})
    problems = _cross_references(exp)
    if problems:
        located = []
        for loc, message, own_hint in problems:
            line, col, _ = key_span(text, loc, value=True)
            located.append((line, col, message, "E009", own_hint))
        raise TypedYAMLError("experiment", shown, located, text, hint)
    return exp
