"""An experiment's training runs: each one resolved object, its id and its folder.

A `TrainRun` is everything that makes a training what it is: the arm's agent, the task,
gait and reflex files *by content*, the robot, the config after the arm's overrides, the
seed and the code commit. Its id is the sha256 of that, so a file that moves, or a second
spelling of one path, is the same run, and a changed file is another one. (The trainer it
launches hashes its own run object, pmfsm.train.resolved.ResolvedRun, from the inputs/
copies: that id is the checkpoints' and run.json's; this one is run.yaml's, kept as is.)

    results/experiments/<experiment>/runs/<arm>/<training task>/s<seed>/
        run.yaml        the resolved run (what the id hashes), written once
        inputs/         the task, gait and reflex files the run trains on, as copies
        config.yaml     what `pmfsm train --config` reads
        latest.pt, progress.csv, run.json, summary.json, train.log    the trainer's
        evals.json      every eval JSON of the run by its key (pmfsm.experiment.evals)

A folder whose run.yaml holds another run is never touched.
"""
from __future__ import annotations

import hashlib
import json
import shutil
from dataclasses import dataclass
from pathlib import Path

from pmfsm import assets
from pmfsm.atomic import write_text
from pmfsm.errors import UsageError, UserError
from pmfsm.experiment.spec import Arm, Experiment
from pmfsm.inputs import json_object, read_capped
from pmfsm.train.config import PPOConfig, load_config

RUN_FILE = "run.yaml"
CONFIG = "config.yaml"
INPUTS = "inputs"
# what the trainer leaves before its first checkpoint; removed to start such a run afresh
TRAINER_FILES = ("run.json", "progress.csv", "summary.json", "tb", "specs")


def results_root(exp: Experiment) -> Path:
    """results/experiments/<name> of the repository the file is in (else beside it)."""
    here = exp.folder.resolve()
    for parent in (here, *here.parents):
        if (parent / ".git").exists() or (parent / "pyproject.toml").is_file():
            return parent / "results" / "experiments" / exp.name
    return here / "results" / exp.name


@dataclass(frozen=True)
class InputFile:
    """A spec file a run reads: its role, file name and sha256; the text lives in the copy."""

    role: str  # task | gait | reflex
    name: str  # the file's name, as copied under inputs/
    sha256: str
    source: Path  # where it was read from (not part of the run's identity)

    def record(self) -> dict:
        return {"name": self.name, "sha256": self.sha256}


def _input(exp: Experiment, role: str, given: str, kind: str, loc: tuple) -> InputFile:
    """A spec file an arm names, resolved and hashed (capped like every spec read); a
    missing one is located at `loc` (its key in the experiment file)."""
    from pmfsm.experiment.values import sha256

    try:
        path = assets.find(exp.path(given), kind)
    except UserError as err:
        raise _located(exp, loc, err.message, (err.hint or "").replace(
            "relative to the working directory", "relative to the experiment file")) from None
    return InputFile(role, path.name, sha256(str(path)), path)


def _located(exp: Experiment, loc: tuple, message: str, hint: str | None,
             code: str = "E006") -> Exception:
    """A problem found after loading, shown at `loc` of the experiment file with a caret
    (E006: a file or stock name an arm gives that is not there)."""
    from pmfsm.typed_yaml import TypedYAMLError, key_span

    text = Path(exp.source).read_text(encoding="utf-8")
    line, col, _ = key_span(text, loc, value=True)
    return TypedYAMLError("experiment", exp.source, [(line, col, message, code, hint or None)], text)


@dataclass(frozen=True)
class TrainRun:
    """One training of one arm: the resolved run (see the module's docstring)."""

    arm: str
    agent: str
    task: InputFile
    gait: InputFile | None
    reflexes: tuple[InputFile, ...]
    robot: str | None
    settings: dict  # the config's keys as the file and the overrides write them (config.yaml)
    config: PPOConfig  # what they make with this checkout's defaults (frames, for status)
    seed: int
    code: str

    @property
    def train_task(self) -> str:
        return Path(self.task.name).stem

    def record(self) -> dict:
        """What the id hashes (JSON types only)."""
        return {"arm": self.arm, "agent": self.agent, "task": self.task.record(),
                "gait": self.gait.record() if self.gait else None,
                "reflexes": [r.record() for r in self.reflexes], "robot": self.robot,
                "config": self.settings, "seed": self.seed,
                "code": self.code}

    @property
    def id(self) -> str:
        text = json.dumps(self.record(), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    @property
    def name(self) -> str:
        return f"{self.arm}/{self.train_task}/s{self.seed}"

    def inputs(self) -> list[InputFile]:
        return [self.task, *([self.gait] if self.gait else []), *self.reflexes]


def _arm_config(exp: Experiment, arm: Arm) -> tuple[dict, PPOConfig]:
    """(the settings config.yaml holds, the config they make): the base config file's keys
    as written, the arm's overrides and the file's frames. A key the file leaves out takes
    the default of the code that trains (the run's commit, part of its id), so a default
    added to PPOConfig later changes no run's id and never reaches an older trainer."""
    import copy

    import yaml
    from pydantic import ValidationError

    from pmfsm.experiment.values import set_dotted

    path = assets.resolve(exp.path(exp.train.config), "config")
    load_config(path)  # located errors for a bad config file
    settings = copy.deepcopy(yaml.safe_load(path.read_text(encoding="utf-8")) or {})
    for key, value in arm.overrides.items():
        set_dotted(settings, key, value)
    if exp.train.frames is not None:
        settings["frames"] = exp.train.frames
    try:
        return settings, PPOConfig.model_validate(settings)
    except ValidationError as exc:
        raise UsageError(f"{exp.source}: the config after the arm's overrides is invalid: "
                         + "; ".join(f"{'.'.join(map(str, e['loc']))}: {e['msg']}"
                                     for e in exc.errors())) from None


def training_tasks(exp: Experiment) -> list[str]:
    """Each training task once (as first written), in the order of the file."""
    seen: dict[str, str] = {}
    for arm in exp.arms.values():
        for task in arm.train_on:
            seen.setdefault(Path(task).stem, task)
    return list(seen.values())


def plan_runs(exp: Experiment, code: str) -> list[TrainRun]:
    """Every training run: training tasks in the file's order, then seeds, then arms, so a
    stopped experiment leaves the first task's arms with equal seeds, give or take one."""
    configs = {name: _arm_config(exp, arm) for name, arm in exp.arms.items()}
    runs = []
    for task_given in training_tasks(exp):
        stem = Path(task_given).stem
        for seed in exp.train.seeds:
            for name, arm in exp.arms.items():
                where = next((i for i, t in enumerate(arm.train_on) if Path(t).stem == stem), None)
                if where is None:
                    continue
                mine = arm.train_on[where]
                # the agent's default files are named, so the id hashes every file read
                tg = arm.agent.startswith("pmtg")
                gait = arm.gait or (assets.DEFAULT_TG if tg else assets.DEFAULT_GAIT)
                reflexes = arm.reflexes if arm.reflexes is not None else (
                    assets.DEFAULT_REFLEXES if arm.agent == "pmfsm-reflex" else ())
                runs.append(TrainRun(
                    arm=name, agent=arm.agent,
                    task=_input(exp, "task", mine, "task", ("arms", name, "train_on", where)),
                    gait=_input(exp, "gait", gait, "tg" if tg else "gait", ("arms", name, "gait")),
                    reflexes=tuple(_input(exp, "reflex", r, "reflex", ("arms", name, "reflexes", i))
                                   for i, r in enumerate(reflexes)),
                    robot=arm.robot, settings=configs[name][0], config=configs[name][1],
                    seed=seed, code=arm.code or code))
    return runs


def run_folder(root: Path, run: TrainRun) -> Path:
    return root / "runs" / run.name


def stored_record(folder: Path) -> dict | None:
    import yaml

    try:
        text = read_capped(folder / RUN_FILE, 1 << 20).decode()
        data = yaml.safe_load(text)
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return None
    return data if isinstance(data, dict) else None


def trained_frames(folder: Path) -> int:
    """Frames of the last checkpoint's session (0: none). A ported run keeps its trainer's
    summary in run.yaml (written by the one-off port of the old sweeps)."""
    summary = json_object(folder / "summary.json") or (stored_record(folder) or {}).get("summary")
    frames = summary.get("frames", 0) if summary else 0
    return frames if isinstance(frames, int) and (folder / "latest.pt").is_file() else 0


def last_progress(folder: Path) -> tuple[int, float]:
    """(frames, frames per second) of the last progress.csv row; (0, 0.0) if none."""
    path = folder / "progress.csv"
    try:
        with path.open("rb") as f:
            f.seek(max(0, path.stat().st_size - 4096))
            lines = f.read().decode(errors="replace").strip().splitlines()
        fields = lines[-1].split(",")
        return int(fields[1]), float(fields[3])
    except (OSError, IndexError, ValueError):
        return 0, 0.0


def state(root: Path, run: TrainRun) -> str:
    """'trained', 'resume' (has a checkpoint), 'train' (nothing yet) or 'refused'."""
    folder = run_folder(root, run)
    stored = stored_record(folder)
    if stored is None:
        return "refused" if folder.exists() and any(folder.iterdir()) else "train"
    if stored.get("migrated_from") and trained_frames(folder) >= run.config.frames:
        return "trained"  # a ported run: its inputs were recorded, not copied; never retrained
    if stored.get("id") != run.id:
        return "refused"
    if trained_frames(folder) >= run.config.frames:
        return "trained"
    return "resume" if (folder / "latest.pt").is_file() else "train"


def refusal(root: Path, run: TrainRun) -> str:
    folder = run_folder(root, run)
    stored = stored_record(folder)
    if stored is None:
        return f"{folder} holds files but no readable {RUN_FILE}; it is left as it is"
    mine = {**run.record(), "id": run.id}
    diff = sorted(k for k in mine if stored.get(k) != mine[k])
    return (f"{folder / RUN_FILE} holds another run (differs in: {', '.join(diff)}); it is "
            "left as it is: give the experiment a new name, or move that folder away")


def prepare(root: Path, run: TrainRun, todo: str) -> Path:
    """Before training: run.yaml, the input copies and config.yaml; a run that never
    checkpointed starts afresh (its partial trainer files are removed)."""
    import yaml

    folder = run_folder(root, run)
    if todo == "refused":
        raise UserError(refusal(root, run))
    folder.mkdir(parents=True, exist_ok=True)
    (folder / INPUTS).mkdir(exist_ok=True)
    for f in run.inputs():
        target = folder / INPUTS / f.name
        if not target.is_file() or hashlib.sha256(target.read_bytes()).hexdigest() != f.sha256:
            shutil.copyfile(f.source, target)
    if stored_record(folder) is None:
        write_text(folder / RUN_FILE, yaml.safe_dump({"id": run.id, **run.record()}, sort_keys=False))
    write_text(folder / CONFIG, yaml.safe_dump(run.settings, sort_keys=False))
    if todo == "train":
        for name in TRAINER_FILES:
            target = folder / name
            if target.is_dir():
                shutil.rmtree(target)
            else:
                target.unlink(missing_ok=True)
    return folder


def train_command(root: Path, run: TrainRun, todo: str) -> list[str]:
    """`pmfsm train` (after `python`) on the copies under inputs/."""
    folder = run_folder(root, run).resolve()
    cmd = ["-m", "pmfsm", "train", "--agent", run.agent,
           "--task", str(folder / INPUTS / run.task.name), "--seed", str(run.seed),
           "--frames", str(run.config.frames), "--out", str(folder),
           "--config", str(folder / CONFIG), "--no-progress"]
    if run.gait:
        cmd += ["--gait", str(folder / INPUTS / run.gait.name)]
    for r in run.reflexes:
        cmd += ["--reflex", str(folder / INPUTS / r.name)]
    if run.robot:
        cmd += ["--robot", run.robot]
    return cmd + (["--resume"] if todo == "resume" else [])


# the progress.csv columns a finished run keeps: what the report's curves read, and the
# batch's episodes and falls (the trainer writes some 60 columns, ~230 KB a run)
PROGRESS_COLUMNS = ("iteration", "frames", "wall_s", "fps", "reward_per_step", "episode_return",
                    "episode_length", "episodes", "falls")


def thin_progress(path: Path) -> None:
    """Cut a finished run's progress.csv to PROGRESS_COLUMNS (in place, atomically)."""
    import csv
    import io

    with path.open(newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    if not rows or set(rows[0]) <= set(PROGRESS_COLUMNS):
        return
    out = io.StringIO()
    writer = csv.DictWriter(out, PROGRESS_COLUMNS, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    write_text(path, out.getvalue())
