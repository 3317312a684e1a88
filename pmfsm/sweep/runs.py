"""Run folders: what a run is (params.json), where it lives, how far it got (no torch).

A run folder `OUT/<train_task>/<agent>/s<seed>[-<hash of overrides>]` holds:

* `params.json`: agent, task, seed, frames, the config after overrides, the gait/reflex
  files given and their sha256: what makes the training what it is. A folder whose
  params.json differs from the run's is never touched (no mixing of runs);
* `config.yaml`: the config that `pmfsm train --config` reads;
* the trainer's files (`latest.pt`, `progress.csv`, `summary.json`, ...) and `train.log`;
* `eval/<test>.json` (`pmfsm eval --json`) and `eval/<test>.log`.
"""
from __future__ import annotations

import copy
import functools
import hashlib
import json
import shutil
from dataclasses import dataclass
from pathlib import Path

from pmfsm.atomic import write_text
from pmfsm.errors import UsageError, UserError
from pmfsm.inputs import json_object, read_capped
from pmfsm.report.aggregate import episode_count
from pmfsm.sweep.spec import FILE_KEYS, Run, SweepSpec
from pmfsm.train.config import PPOConfig, load_config

PARAMS = "params.json"
CONFIG = "config.yaml"
# what the trainer leaves before its first checkpoint; removed to start such a run afresh
TRAINER_FILES = ("run.json", "progress.csv", "summary.json", "tb", "specs")


def sha256(path: str) -> str:
    from pmfsm.dsl.limits import MAX_FILE_BYTES

    try:  # a spec file: regular, and no larger than any spec may be
        data = read_capped(path, MAX_FILE_BYTES)
    except OSError as exc:
        raise UsageError(f"cannot read {path}: {exc.strerror}") from None
    if len(data) > MAX_FILE_BYTES:
        raise UsageError(f"{path} is larger than a spec file may be ({MAX_FILE_BYTES >> 10} KiB)")
    return hashlib.sha256(data).hexdigest()


def set_dotted(data: dict, key: str, value) -> None:
    *parents, last = key.split(".")
    for p in parents:
        data = data.setdefault(p, {})
    data[last] = value


def _stamp(config: str | None) -> tuple:
    """Which version of the config file `config` names: a changed file is read again."""
    from pmfsm import assets

    try:
        info = assets.resolve(assets.DEFAULT_CONFIG if config is None else config,
                              "config").stat()
        return (info.st_mtime_ns, info.st_size, info.st_ino)
    except (OSError, UserError):
        return ()  # load_config says what is wrong


def run_config(spec: SweepSpec, run: Run) -> PPOConfig:
    """The base config (file:line:col errors) with the run's overrides and frames. Read
    and validated once per distinct override set: a grid of 10^4 runs shares a few."""
    overrides = json.dumps(run.overrides, sort_keys=True, default=str)
    try:
        return _run_config(spec.config, _stamp(spec.config), overrides, spec.frames)
    except _Invalid as exc:
        given = ", ".join(f"{k}={v!r}" for k, v in run.overrides.items()) or "none"
        raise UsageError(f"run {run.name}: the config after the overrides ({given}) is "
                         f"invalid: {exc}") from None


class _Invalid(Exception):
    """The overrides make the config invalid (the message lists the problems)."""


@functools.lru_cache(maxsize=1024)  # a failure is not cached: it is raised again
def _run_config(config: str | None, stamp: tuple, overrides_json: str,
                frames: int | None) -> PPOConfig:
    data = copy.deepcopy(_base_config(config, stamp))
    overrides = json.loads(overrides_json)
    for key, value in overrides.items():
        if key not in FILE_KEYS:
            set_dotted(data, key, value)
    if frames is not None:
        data["frames"] = frames
    from pydantic import ValidationError

    try:
        return PPOConfig.model_validate(data)
    except ValidationError as exc:
        raise _Invalid("; ".join(f"{'.'.join(map(str, e['loc']))}: "
                                 f"{e['msg'].removeprefix('Value error, ')}"
                                 for e in exc.errors())) from None


@functools.lru_cache(maxsize=16)
def _base_config(config: str | None, stamp: tuple) -> dict:
    return load_config(config).model_dump(mode="json")


def spec_files(run: Run) -> tuple[str | None, list[str]]:
    """The gait file and reflex files ('a.fsm+b.fsm') the run's overrides name."""
    gait = run.overrides.get("gait.file")
    reflex = run.overrides.get("reflex.file")
    reflexes = [r for r in str(reflex).split("+") if r] if reflex else []
    return (str(gait) if gait else None), reflexes


def params_for(spec: SweepSpec, run: Run) -> dict:
    cfg = run_config(spec, run)
    gait, reflexes = spec_files(run)
    params = {
        "agent": run.agent, "task": run.task, "train_task": run.train_task, "seed": run.seed,
        "frames": cfg.frames, "overrides": run.overrides, "config": cfg.model_dump(mode="json"),
        "gait": {"path": gait, "sha256": sha256(gait)} if gait else None,
        "reflexes": [{"path": r, "sha256": sha256(r)} for r in reflexes],
    }
    return json.loads(json.dumps(params))  # as stored: tuples become lists


@dataclass
class Planned:
    """A run, its folder and what is left to do: 'done', 'eval', 'resume', 'train' or 'refused'."""

    run: Run
    folder: Path
    params: dict
    todo: str
    tests: tuple[str, ...]
    reason: str = ""


def eval_json(folder: Path, test: str) -> Path:
    return folder / "eval" / f"{test}.json"


def _evals_done(folder: Path, tests, episodes: int) -> bool:
    for test in tests:
        r = json_object(eval_json(folder, test))
        if r is None or episode_count(r.get("episodes")) != episodes:
            return False
    return True


def trained(folder: Path, frames: int) -> bool:
    """The final checkpoint is there: latest.pt, and the last session reached the budget."""
    summary = json_object(folder / "summary.json")
    done = summary.get("frames", 0) if summary else 0
    return (folder / "latest.pt").is_file() and isinstance(done, int) and done >= frames


def tests_for(spec: SweepSpec, train_task: str) -> tuple[str, ...]:
    """The test tasks a run of `train_task` is scored on: the sweep file's, else Table I's."""
    from pmfsm.report.table import TESTS

    tests = spec.tests.get(train_task) or TESTS.get(train_task)
    if not tests:
        raise UsageError(f"no test tasks are known for the training task '{train_task}'",
                         hint=f"add `tests: {{{train_task}: [vel, per]}}` to the sweep file")
    return tuple(tests)


def plan(out: Path, spec: SweepSpec, run: Run, tests: tuple[str, ...]) -> Planned:
    folder = out / run.name
    params = params_for(spec, run)
    p = Planned(run, folder, params, "train", tests)
    stored_path = folder / PARAMS
    if stored_path.exists():
        stored = json_object(stored_path)  # None: damaged, refused below
        if stored != params:
            diff = sorted(k for k in params if not stored or stored.get(k) != params[k])
            p.todo, p.reason = "refused", (
                f"{stored_path} holds a run with other parameters (differs in: "
                f"{', '.join(diff) or 'unreadable file'}); it is left as it is")
        elif trained(folder, params["frames"]):
            p.todo = "done" if _evals_done(folder, tests, spec.episodes) else "eval"
        elif (folder / "latest.pt").is_file():
            p.todo = "resume"
    elif folder.exists() and any(folder.iterdir()):
        p.todo, p.reason = "refused", f"{folder} holds files but no {PARAMS}; it is left as it is"
    return p


def prepare_folder(p: Planned) -> None:
    """Before training: params.json and config.yaml; a run that never checkpointed starts
    afresh (its partial trainer files are removed); stale eval JSONs are removed."""
    import yaml

    if p.todo == "refused":
        raise UserError(p.reason)
    p.folder.mkdir(parents=True, exist_ok=True)
    if not (p.folder / PARAMS).exists():
        write_text(p.folder / PARAMS, json.dumps(p.params, indent=2))
    write_text(p.folder / CONFIG, yaml.safe_dump(p.params["config"], sort_keys=False))
    if p.todo == "train":
        for name in TRAINER_FILES:
            target = p.folder / name
            if target.is_dir():
                shutil.rmtree(target)
            else:
                target.unlink(missing_ok=True)
    if p.todo in ("train", "resume"):
        shutil.rmtree(p.folder / "eval", ignore_errors=True)
