"""One run's specs, resolved once: the agent, the task, the robot, the gait, every reflex the
prior runs (the gait's includes too) as TEXTS. (A training run is these with its config,
seed and code: pmfsm.train.resolved.ResolvedRun, which holds a RunSpec.)

`resolve_run` turns what a person names (stock names, paths, None for "the default") into
a `RunSpec`, reading every file exactly once; `RunSpec.restore` rebuilds the one a
checkpoint stored, from the stored texts only (nothing on the filesystem is opened: not
the stock files, not a `reflexes/` folder above some temporary folder). `train`, `eval`,
`experiment` and `demo` all go through here, and so does `pmfsm.make_env`; the env compiles
its prior from `RunSpec.compiled()` / `RunSpec.tg_spec()`, never from a path.

The rules live here and nowhere else:

* Defaults: `gait=None` is the stock gait of the agent's prior (gaits/trot.fsm, or
  gaits/tg/trot.yaml for the PMTG agents); `reflexes=None` is the stock upstairs +
  downstairs for `pmfsm-reflex`, and nothing for the other agents; `reflexes=[]` (or
  `()`) is "no reflexes beyond the gait's own includes", for every agent.
* Only `pmfsm-reflex` observes a reflex state, so only it may run reflexes: reflexes
  passed to another agent are a usage error, and a gait that *includes* a reflex, given
  to another agent, is refused at the include (file:line:col, caret): the policy must
  never be blind to a reflex that acts.

No torch here (the DSL and pydantic only), so the command line can resolve a run before
the simulation stack is imported.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from pmfsm import assets
from pmfsm.envs.agents import agent_spec
from pmfsm.errors import UsageError, UserError

SPEC_SUFFIXES = (".fsm", ".yaml", ".yml")
SAFE_CHARS = re.compile(r"[^A-Za-z0-9_-]+")


@dataclass(frozen=True)
class SpecText:
    """One file a run reads: its name (the suffix picks the parser), its text, and where it
    was read. `path` is shown in messages and compared on --resume; once stored in a
    checkpoint it is never opened again."""

    name: str
    text: str
    path: str = ""  # as found ("" for a text restored from a checkpoint)

    @property
    def suffix(self) -> str:
        return Path(self.name).suffix.lower()

    def entry(self) -> dict:
        """The checkpoint's form: {"path", "name", "text"}."""
        return {"path": self.path, "name": self.name, "text": self.text}


@dataclass(frozen=True)
class RunSpec:
    """Everything a run is, as data. Built by `resolve_run` or `RunSpec.restore`."""

    agent: str
    task: SpecText | None  # the task YAML (None: a TaskSpec built in code, tests)
    gait: SpecText  # the gait spec (FSM agents) or the TG spec (PMTG agents)
    reflexes: tuple[SpecText, ...] = ()  # the reflexes given besides the gait's includes
    includes: tuple[tuple[str, SpecText], ...] = ()  # include name as written -> its text
    robot: SpecText | None = None  # the robot file (envs/robots/<name>.yaml): the task's
    # `robot:` or the one named instead (--robot), and its MJCF's text
    robot_mjcf: SpecText | None = None
    robot_arg: str | None = None  # --robot as given
    # the MJCF's asset files (pmfsm.envs.mjcf.MjcfBundle.assets): stored key -> bytes
    robot_assets: tuple[tuple[str, bytes], ...] = ()
    gait_arg: str | None = None  # the arguments as given, kept in the checkpoint
    reflexes_arg: tuple[str, ...] | None = None
    _compiled: Any = field(default=None, compare=False, repr=False)  # CompiledFSM cache

    @property
    def fsm(self) -> bool:
        return agent_spec(self.agent).prior == "fsm"

    @property
    def observes_reflexes(self) -> bool:
        return agent_spec(self.agent).reflexes

    # ---- what the env builds its prior from ----------------------------------------
    def compiled(self):
        """The gait with every reflex compiled in (`CompiledFSM`), from the texts; checked
        once per RunSpec (a fresh run's was checked when its files were read)."""
        if self._compiled is None:
            object.__setattr__(self, "_compiled", _compile_texts(self))
        return self._compiled

    def tg_spec(self):
        """The PMTG agents' trajectory generator spec (`TGSpec`), from its text."""
        from pmfsm.runtime.tg_spec import TGSpec, refuse_gait_spec
        from pmfsm.typed_yaml import parse_model

        refuse_gait_spec(self.gait.path or self.gait.name)
        return parse_model(TGSpec, self.gait.text, self.gait.path or self.gait.name,
                           "trajectory generator spec",
                           hint="see gaits/tg/trot.yaml and docs/runtime.md for the keys")

    def robot_spec(self):
        """The robot (a RobotSpec) compiled from the stored texts (no file opened), or
        None without them (a checkpoint older than robot files: its task's, the A1)."""
        return restore_robot(self.stored())

    def num_legs(self) -> int:
        """k: the robot's legs (its robot file; without one, the stock robot's)."""
        from pmfsm.envs.robot_spec import load_robot, parse_robot

        if self.robot is None:
            return len(load_robot(assets.DEFAULT_ROBOT).leg_names)
        return len(parse_robot(self.robot.text, self.robot.path or self.robot.name).leg_names)

    def obs_dim(self) -> int:
        """D: the observation's width for this agent on this robot (as the env's)."""
        return agent_spec(self.agent).obs_dim(self.num_legs())

    def action_dim(self) -> int:
        """2k + 3: (f, A, h) and a hip and knee feedback per leg (pmfsm.runtime.ActionMap)."""
        return 3 + 2 * self.num_legs()

    def gait_label(self) -> str:
        """The gait's file as messages name it."""
        return self.gait.path or self.gait.name

    # ---- the checkpoint's copy -----------------------------------------------------
    def stored(self) -> dict:
        """What a checkpoint keeps (its `specs`): every text the run read, includes too."""
        return {
            "task": None if self.task is None else self.task.entry(),
            "gait": self.gait.entry(),
            "reflexes": [r.entry() for r in self.reflexes],
            "includes": {name: r.entry() for name, r in self.includes},
            "robot": None if self.robot is None else self.robot.entry(),
            "robot_mjcf": None if self.robot_mjcf is None else self.robot_mjcf.entry(),
            "robot_arg": self.robot_arg,
            "robot_assets": dict(self.robot_assets),
            "gait_arg": self.gait_arg,
            "reflexes_arg": None if self.reflexes_arg is None else list(self.reflexes_arg),
        }

    @classmethod
    def restore(cls, specs: object, agent: str) -> RunSpec:
        """The run a checkpoint stored, from its texts only. The stored names and paths are
        never used as paths (a checkpoint is untrusted input); a checkpoint written before
        includes were stored holds none, and a gait of it that includes a reflex is
        refused when compiled (E006: not in the checkpoint). The robot comes back from its
        stored texts too (`robot_spec()`; none stored: the task's, the A1)."""
        if not isinstance(specs, dict):
            raise UserError("the checkpoint's spec texts are damaged (specs is not a table)")
        entries = specs.get("reflexes") or []
        if not isinstance(entries, list):
            raise UserError("the checkpoint's spec texts are damaged (reflexes is not a list)")
        includes = specs.get("includes") or {}
        if not isinstance(includes, dict):
            raise UserError("the checkpoint's spec texts are damaged (includes is not a table)")
        task = specs.get("task")
        args = specs.get("reflexes_arg")
        return cls(
            agent=agent,
            task=None if not isinstance(task, dict) or not isinstance(task.get("text"), str)
            else SpecText(str(task.get("name", "")), task["text"], str(task.get("path", ""))),
            gait=_stored(specs.get("gait"), "gait"),
            reflexes=tuple(_stored(e, f"reflex{i + 1}") for i, e in enumerate(entries)),
            includes=tuple((str(name), _stored(e, f"include-{name}"))
                           for name, e in includes.items()),
            robot=_stored_robot(specs.get("robot"), specs.get("robot_mjcf"))[0],
            robot_mjcf=_stored_robot(specs.get("robot"), specs.get("robot_mjcf"))[1],
            robot_arg=specs.get("robot_arg") if isinstance(specs.get("robot_arg"), str) else None,
            robot_assets=tuple(_stored_assets(specs).items()),
            gait_arg=specs.get("gait_arg") if isinstance(specs.get("gait_arg"), str) else None,
            reflexes_arg=tuple(args) if isinstance(args, list) else None,
        )


def _safe_name(stored: object, role: str) -> str:
    """A name for a spec text restored from a checkpoint: `<role>-<stem><suffix>` with only
    [A-Za-z0-9_-] in the stem. Nothing of the stored name is used as a path."""
    name = stored if isinstance(stored, str) else ""
    suffix = next((s for s in SPEC_SUFFIXES if name.lower().endswith(s)), None)
    if suffix is None:
        raise UserError(f"the checkpoint names its {role} spec {name[:60]!r}: not a spec file "
                        f"name (expected {', '.join(SPEC_SUFFIXES)})")
    role = SAFE_CHARS.sub("_", role)[:40]
    stem = SAFE_CHARS.sub("_", name[: -len(suffix)]).strip("_")[:60] or "spec"
    return f"{role}-{stem}{suffix}"


def _stored_robot(entry: object, mjcf: object) -> tuple[SpecText | None, SpecText | None]:
    """The stored robot file and MJCF texts (both or neither)."""
    if entry is None:
        return None, None
    if not all(isinstance(e, dict) and isinstance(e.get("text"), str) for e in (entry, mjcf)):
        raise UserError("the checkpoint's robot texts are damaged")
    path = entry.get("path") if isinstance(entry.get("path"), str) else ""
    return (SpecText(str(entry.get("name", "robot.yaml")), entry["text"], path),
            SpecText(str(mjcf.get("name", "robot.xml")), mjcf["text"]))


def restore_robot(specs: object):
    """The robot a checkpoint was trained on (a RobotSpec compiled from its stored texts:
    no file opened), or None for a checkpoint older than robot files (the task's, A1)."""
    if not isinstance(specs, dict):
        return None
    robot, mjcf = _stored_robot(specs.get("robot"), specs.get("robot_mjcf"))
    if robot is None:
        return None
    from pmfsm.envs.robot_spec import parse_robot

    return parse_robot(robot.text, f"{robot.path or robot.name} (stored in the checkpoint)",
                       mjcf.text, _stored_assets(specs))


def _stored_assets(specs: dict) -> dict[str, bytes]:
    """The stored MJCF's asset files (none in a checkpoint older than stored assets, whose
    MJCF text then compiles alone, as it did when it was written)."""
    from pmfsm.envs.mjcf import MAX_ASSET_BYTES

    stored = specs.get("robot_assets") or {}
    if not isinstance(stored, dict) or not all(
            isinstance(k, str) and isinstance(v, bytes) for k, v in stored.items()) \
            or sum(len(v) for v in stored.values()) > MAX_ASSET_BYTES:
        raise UserError("the checkpoint's robot assets are damaged")
    return dict(stored)


def _stored(entry: object, role: str) -> SpecText:
    """One stored spec: its text, under a sanitized name (the stored path is not kept:
    nothing of a checkpoint becomes a path, not even in a message)."""
    if not isinstance(entry, dict) or not isinstance(entry.get("text"), str):
        raise UserError(f"the checkpoint does not hold the text of its {role} spec",
                        hint="a checkpoint written by `pmfsm train` always does: is it damaged?")
    return SpecText(_safe_name(entry.get("name"), role), entry["text"])


# ---- resolving what a person names --------------------------------------------------
def task_path(task: str | Path) -> Path:
    """A stock task name or a path to a task YAML -> the file."""
    return assets.resolve(task, "task")


def check_task_name(task: str) -> None:
    """A stock task or an existing file, else a UserError naming the stock tasks."""
    assets.find(task, "task")


def check_reflexes_allowed(agent: str, reflexes) -> None:
    """Reflexes only for an agent that observes the reflex state (a UsageError)."""
    if reflexes and not agent_spec(agent).reflexes:
        # the other agents do not observe the reflex state, so a reflex would act unseen
        # by the policy and change what the agent is: refused rather than compiled in
        raise UsageError(f"--reflex needs --agent pmfsm-reflex (agent {agent} runs no "
                         "reflexes and does not observe a reflex state)")


def warn_if_task_changed(stored: SpecText | None, task: str | None = None) -> None:
    """The task YAML is read from disk (its robot path is relative to it): say if the file
    differs from the text stored at training (`stored`: a restored RunSpec's `task`; None:
    none stored). `task` is the task as the user names it now (a stock name or a path);
    without it only a stock task is compared. The stored path is never opened (it comes
    from the checkpoint)."""
    import sys

    if stored is None:
        return
    if task is None:
        task = stored.name.removesuffix(".yaml")
        if task not in assets.STOCK_TASKS:
            return
    path = task_path(task)
    try:
        changed = path.is_file() and path.read_text(encoding="utf-8") != stored.text
    except (OSError, UnicodeDecodeError):
        return  # loading the task reports it
    if changed:
        print(f"warning: {path} changed since the checkpoint was written; using the file as it "
              "is now (the stored text is in the checkpoint's specs.task)", file=sys.stderr)


def _read(path: Path) -> SpecText:
    from pmfsm.dsl.loader import read_text

    return SpecText(path.name, read_text(path), str(path))


def resolve_run(agent: str, task: str | Path | None, gait: str | Path | None = None,
                reflexes=None, robot: str | Path | None = None) -> RunSpec:
    """The run these arguments name (see the module doc for the defaults and the rules).
    A fresh FSM run's specs are checked (and compiled) here, once: a bad spec is a
    SpecError with every diagnostic before anything is built. robot: a robot file in
    place of the task's (`pmfsm demo --robot`)."""
    spec = agent_spec(agent)
    check_reflexes_allowed(agent, reflexes)
    task_text = None
    if task is not None:
        from pmfsm.typed_yaml import read_limited

        path = assets.find(task, "task")
        task_text = SpecText(path.name, read_limited(path, "task"), str(path))
    gait_arg = None if gait is None else str(gait)
    reflexes_arg = None if reflexes is None else tuple(str(r) for r in reflexes)
    if spec.prior != "fsm":
        tg = assets.find(gait or assets.DEFAULT_TG, "tg")
        run = RunSpec(agent, task_text, _tg_text(tg), **_robot(task_text, robot),
                      gait_arg=gait_arg, reflexes_arg=reflexes_arg)
        run.tg_spec()  # a bad TG spec: its located error now, before anything is built
        return run
    if reflexes is None:
        reflexes = assets.DEFAULT_REFLEXES if spec.reflexes else ()
    gait_path = assets.find(gait or assets.DEFAULT_GAIT, "gait")
    reflex_paths = [assets.find(r, "reflex") for r in reflexes]
    return _checked_fsm_run(agent, task_text, gait_path, reflex_paths, gait_arg,
                            reflexes_arg, _robot(task_text, robot))


def swap_reflexes(run: RunSpec, reflexes) -> RunSpec:
    """The same run with `reflexes` (stock names or paths; () for none) in place of the
    reflexes it was given: an ablation of a trained FSM agent (`pmfsm eval --reflex`,
    `--no-reflexes`). The gait's own includes stay. Any FSM agent may take one: a `pmfsm`
    policy does not observe the reflex state, a `pmfsm-reflex` one sees it stay 0 without
    reflexes. The new set is checked with the stored gait here (a SpecError, located)."""
    if not run.fsm:
        raise UsageError(f"--reflex/--no-reflexes swap an FSM's reflexes; agent {run.agent} "
                         "runs a trajectory generator")
    texts = tuple(_read(assets.find(r, "reflex")) for r in reflexes)
    swapped = replace(run, reflexes=texts, reflexes_arg=tuple(str(r) for r in reflexes),
                      _compiled=None)
    swapped.compiled()
    return swapped


def _robot(task: SpecText | None, robot: str | Path | None = None) -> dict:
    """The robot file named (--robot: a stock name or a path, validated here), else the
    task's, with its MJCF: RunSpec's robot, robot_mjcf and robot_arg."""
    from pmfsm.envs.robot_spec import load_robot

    if robot is not None:
        path = Path(load_robot(robot).source)  # a bad robot file fails here
    elif task is None:
        return {}
    else:
        from pmfsm.envs.task import parse_task

        path = parse_task(task.text, task.path).robot_path()
    from pmfsm.envs.mjcf import MjcfFileError, read_mjcf

    try:
        spec = load_robot(path)
        mjcf = spec.mjcf_path()
        model = read_mjcf(mjcf)  # one text, includes inlined, assets beside (checked, capped)
        return {"robot": SpecText(path.name, spec.text, str(path)),
                "robot_mjcf": SpecText(mjcf.name, model.text, str(mjcf)),
                "robot_assets": tuple(model.assets.items()),
                "robot_arg": None if robot is None else str(robot)}
    except (OSError, UnicodeDecodeError, MjcfFileError):
        return {}  # loading the env reports it


def resolve_demo_run(task: str | Path, gait: str | Path | None, reflexes,
                     robot: str | Path | None = None) -> RunSpec:
    """`pmfsm demo`'s run (no policy): pmfsm-reflex when reflexes are named (`[]`: the
    stock ones) or the gait includes some, which then run alone; else pmfsm."""
    if reflexes is not None:
        return resolve_run("pmfsm-reflex", task, gait, reflexes or None, robot=robot)
    try:
        return resolve_run("pmfsm", task, gait, (), robot=robot)
    except BlindInclude:
        return resolve_run("pmfsm-reflex", task, gait, (), robot=robot)


def _tg_text(path: Path) -> SpecText:
    from pmfsm.typed_yaml import read_limited

    return SpecText(path.name, read_limited(path, "trajectory generator spec"), str(path))


def _checked_fsm_run(agent, task_text, gait_path, reflex_paths, gait_arg,
                     reflexes_arg, robot) -> RunSpec:
    from pmfsm.dsl import compile_checked, loader

    checked = loader.check(gait_path, tuple(reflex_paths))
    compiled = compile_checked(checked, gait_path)  # SpecError if anything is wrong
    gait_file = loader.display(gait_path)
    if checked.spec.reflexes and not agent_spec(agent).reflexes:
        raise _blind_include(agent, checked.spec.reflexes[0], gait_file,
                             checked.sources[gait_file])
    includes = tuple((name, SpecText(Path(ref.key).name, checked.sources[ref.file], ref.key))
                     for name, ref in checked.included.items())
    # a reflex given twice, or included and given, is one reflex (`check` read it once):
    # stored once, so that a restored run needs no file identity to find that out
    seen = {ref.key for ref in checked.included.values()}
    extras = []
    for p in reflex_paths:
        if str(p.resolve()) not in seen:
            seen.add(str(p.resolve()))
            text = checked.sources.get(loader.display(p))
            extras.append(_read(p) if text is None else SpecText(p.name, text, str(p)))
    gait_text = SpecText(gait_path.name, checked.sources[gait_file], str(gait_path))
    return RunSpec(agent, task_text, gait_text, tuple(extras), includes, **robot,
                   gait_arg=gait_arg, reflexes_arg=reflexes_arg, _compiled=compiled)


class BlindInclude(UserError):
    """A gait that includes a reflex, given to an agent that observes none."""


def _blind_include(agent: str, name, file: str, text: str) -> BlindInclude:
    """A gait that includes a reflex, for an agent that does not observe one: located."""
    from pmfsm.dsl.diagnostics import _excerpt

    where = "\n".join(_excerpt(text.splitlines(), [name.span]))
    return BlindInclude(f"{file}:{name.span.line}:{name.span.column}: the gait includes the "
                        f"reflex '{name.value}', but agent {agent} does not observe a "
                        f"reflex state: the policy would be blind to a reflex that acts\n{where}",
                        hint="use --agent pmfsm-reflex, or remove the gait's `reflexes` line")


def _compile_texts(run: RunSpec):
    """Compile a RunSpec's gait and reflexes from their texts (no file is opened)."""
    from pmfsm.dsl import compile_checked, loader

    def ref(spec: SpecText, role: str):
        return loader.text_ref(spec.text, spec.name, spec.suffix, key=spec.path or None)

    includes = dict(run.includes)
    gait = ref(run.gait, "gait")
    checked = loader.check_refs(
        gait, [ref(r, "reflex") for r in run.reflexes],
        lambda name: ref(includes[name], "include") if name in includes else None,
        "the run's stored specs hold no reflex of that name (a checkpoint written before "
        "pmfsm stored a gait's includes holds none)")
    compiled = compile_checked(checked, run.gait.name)
    if checked.spec.reflexes and not agent_spec(run.agent).reflexes:
        raise _blind_include(run.agent, checked.spec.reflexes[0], run.gait.name, run.gait.text)
    return compiled
