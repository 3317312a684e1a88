"""--resume: the run a folder's checkpoint stored, to continue as it was trained.

`resume_checkpoint` loads `<out>/latest.pt` and returns the stored run (its config, seed,
spec texts and code, from the checkpoint only) with the frame budget --frames may raise,
and the checkpoint it continues from; the flags that ask for a different run (--seed,
--gait, --reflex, --robot, --envs, --config, a smaller --frames) are refused, naming the
flag (--agent / --task by `load_checkpoint`).
"""
from __future__ import annotations

import os
import sys
from dataclasses import replace
from pathlib import Path

from pmfsm.errors import UserError
from pmfsm.train.checkpoint import LATEST, Checkpoint, load_checkpoint
from pmfsm.train.config import PPOConfig
from pmfsm.train.resolved import ResolvedRun


def resume_checkpoint(out: Path, agent: str, task: str, *, seed: int | None = None,
                      gait=None, reflexes=None, robot=None, frames: int | None = None,
                      num_envs: int | None = None,
                      config: PPOConfig | None = None) -> tuple[ResolvedRun, Checkpoint]:
    """(the run to continue, the checkpoint in `out` it continues from). The flags as
    given (None: not given); config: the PPOConfig of a --config given with --resume."""
    from pmfsm.envs.run_spec import warn_if_task_changed

    out = Path(out)
    ckpt = load_checkpoint(out / LATEST, agent=agent, task=task)
    stored = no_stored_address(ckpt.run.config, ckpt.path)
    if num_envs is not None and num_envs != stored.num_envs:
        raise UserError(f"--resume: the run in {out} uses {stored.num_envs} envs, not "
                        f"{num_envs}", hint="drop --envs when resuming")
    check_resume_conflicts(ckpt, out, seed, gait, reflexes, frames, config)
    # the gait/reflex/robot texts the run started with, even if the files changed since
    spec = ckpt.run.spec
    spec.compiled() if spec.fsm else spec.tg_spec()  # a damaged spec: refused before set-up
    stored_robot = spec.robot_spec()  # the robot the run started on
    if robot is not None and (stored_robot is None
                              or robot not in (stored_robot.name, spec.robot_arg)):
        raise UserError(f"--resume: the run in {out} trains robot "
                        f"{getattr(stored_robot, 'name', 'a1')!r}, not {robot!r}",
                        hint="drop --robot when resuming")
    warn_if_task_changed(spec.task, task)
    run = replace(ckpt.run, config=stored).with_budget(frames or stored.frames)
    return run, ckpt


def no_stored_address(cfg: PPOConfig, path: Path) -> PPOConfig:
    """The stored config without a Ray cluster address: a checkpoint is untrusted input
    and never chooses a host to connect to (issue 22). The run resumes on a private local
    Ray, or on the cluster $RAY_ADDRESS names (the person's own choice). The address is
    no part of the run's id, so the run stays the same run."""
    ray = cfg.collector.ray
    if not ray.address or ray.address == "local":
        return cfg
    mine = os.environ.get("RAY_ADDRESS") or None
    print(f"note: {path} names the Ray cluster {ray.address[:80]!r}; a checkpoint does not "
          f"choose where to connect, so it is ignored: "
          + (f"joining $RAY_ADDRESS ({mine})" if mine else "starting a local Ray (set "
             "RAY_ADDRESS to join a cluster)"), file=sys.stderr)
    collector = cfg.collector.model_copy(update={"ray": ray.model_copy(update={"address": mine})})
    return cfg.model_copy(update={"collector": collector})


def _same_text(path: str, stored: str | None) -> bool:
    try:
        return Path(path).read_text(encoding="utf-8") == stored
    except (OSError, UnicodeDecodeError):
        return False


def check_resume_conflicts(stored: Checkpoint, out: Path, seed, gait, reflexes, frames,
                           config=None) -> None:
    """--resume continues the stored run: refuse flags that ask for a different one
    (--agent/--task are checked by load_checkpoint, --envs and --robot by
    resume_checkpoint). config: the PPOConfig of a --config given with --resume (None:
    none given); its frames and num_envs are the --frames / --envs flags' business."""
    def refuse(what: str, hint: str) -> None:
        raise UserError(f"--resume: {what}", hint=hint)

    run = stored.run
    keep = "drop it to continue the run as it was trained, or choose another --out"
    if seed is not None and seed != run.seed:
        refuse(f"the run in {out} was trained with seed {run.seed}, not --seed {seed}", keep)
    if gait is not None and not _same_text(gait, run.spec.gait.text):
        entry = stored.specs.get("gait")  # the name as stored, for the message only
        name = entry.get("name", "?") if isinstance(entry, dict) else "?"
        refuse(f"--gait {gait} is not the gait the run in {out} was trained with "
               f"({str(name)[:60]}, stored in the checkpoint)", keep)
    texts = [r.text for r in run.spec.reflexes]
    if reflexes and (len(reflexes) != len(texts)
                     or not all(_same_text(r, t) for r, t in zip(reflexes, texts))):
        refuse(f"--reflex {' '.join(map(str, reflexes))} are not the reflexes the run in {out} "
               f"was trained with ({len(texts)} stored in the checkpoint)", keep)
    if frames is not None and frames < stored.frames:
        refuse(f"--frames {frames} is below the {stored.frames} frames the run in {out} has "
               "already trained", "--frames on --resume sets a larger budget")
    budget = run.config.frames
    if frames is not None and frames < budget:
        refuse(f"--frames {frames} is below the run's budget of {budget} frames (stored in "
               f"the checkpoint in {out})", "--frames on --resume sets a larger budget; "
               "to stop earlier, interrupt the run (Ctrl-C checkpoints)")
    if config is not None:
        skip = {"frames", "num_envs"}
        mine = config.model_dump(mode="json", exclude=skip)
        theirs = run.config.model_dump(mode="json", exclude=skip)
        differ = sorted(k for k in mine if mine[k] != theirs.get(k))
        if differ:
            refuse(f"--config gives other hyper-parameters than the run in {out} was trained "
                   f"with ({', '.join(differ[:6])}{', ...' if len(differ) > 6 else ''}; the "
                   "checkpoint's are used on --resume)", keep)
