"""Setting up a training run: the output folder, a new run or the one to resume, the
envs it trains on, and the collector that steps them.

The run itself (agent, task, specs, robot, config) is resolved once, by
pmfsm.envs.run_spec. Nothing is written here but `run.json`, once training starts; the
folder is created only once the collector's envs could be built (pmfsm.train.ppo: the envs
are built once per run), so a bad task, gait or flag leaves nothing behind, and a folder
without a checkpoint may be reused.
"""
from __future__ import annotations

import json
import sys
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Callable

from pmfsm.errors import UserError
from pmfsm.provenance import provenance
from pmfsm.train.checkpoint import (LATEST, check_resume_conflicts, latest_checkpoint,
                                    load_checkpoint)
from pmfsm.train.config import PPOConfig
from pmfsm.train.progress import episode_transforms

RUN_FILE = "run.json"


@dataclass(frozen=True)
class EnvFactory:
    """`make(num_envs, seed)`: one batched env of the run, with the episode statistics
    transforms (a plain picklable object: collector processes and Ray workers call it)."""

    make_env: Callable  # pmfsm.make_env, or a test's stand-in with its signature
    task: str
    run: object  # the RunSpec (pmfsm.envs.run_spec): the prior's specs, as texts
    device: str = "cpu"  # the envs' torch device
    robot: object = None  # a RobotSpec or a robot file's name/path; None: the task's

    def bare(self, num_envs: int, seed: int):
        extra = {} if self.robot is None else {"robot": self.robot}
        return self.make_env(self.task, self.run.agent, num_envs=num_envs, seed=seed,
                             run=self.run, device=self.device, **extra)

    def __call__(self, num_envs: int, seed: int):
        from torchrl.envs import TransformedEnv

        return TransformedEnv(self.bare(num_envs, seed), episode_transforms())


@dataclass
class Run:
    """What a training session is about, fixed once it is set up."""

    agent: str
    task: str
    cfg: PPOConfig
    out: Path
    seed: int
    specs: dict  # RunSpec.stored(): every spec text the run read, stored in each checkpoint
    make: EnvFactory
    resume_from: dict | None = None  # the loaded checkpoint of a resumed run
    obs_dim: int = 0  # the observation's width D (RunSpec.obs_dim)
    action_dim: int = 0  # the action's width 2k + 3 (RunSpec.action_dim)
    reward_terms: tuple[str, ...] = field(default=())  # the env's named reward terms
    device: str = "cpu"  # the envs' torch device: the learner is put there too


def prepare_out(out: Path, resume: bool) -> Path | None:
    """Check --out: refuse one that holds another run; return the checkpoint to resume."""
    ckpt = latest_checkpoint(out)
    run_file = out / RUN_FILE
    if resume:
        if ckpt is None:
            raise UserError(f"--resume: no checkpoint ({LATEST}) in {out}",
                            hint="drop --resume to start a new run there")
        return ckpt
    if ckpt is not None or any(out.glob("ckpt-*.pt")):
        other = _read_run_file(run_file)
        what = f" (agent {other.get('agent')}, task {other.get('task')})" if other else ""
        raise UserError(f"--out {out} already holds a run{what}",
                        hint="pass --resume to continue it, or choose another --out")
    if run_file.exists():  # a run that stopped before its first checkpoint: nothing to keep
        print(f"note: --out {out} holds no checkpoint (a run that stopped before its first "
              "one); starting afresh there", file=sys.stderr)
    return None


def _read_run_file(path: Path) -> dict:
    """run.json's fields for a message ({} if it is missing or damaged)."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        return {}
    return {k: str(data.get(k))[:80] for k in ("agent", "task")} if isinstance(data, dict) else {}


def open_run(agent: str, task: str, cfg: PPOConfig, out, *, seed=None, resume=False,
             gait=None, reflexes=None, make_env=None, resume_frames=None,
             resume_envs=None, resume_config=None, robot=None, device: str = "cpu") -> Run:
    """A new run, or the stored one to resume (its config, seed and spec texts; flags that
    ask for a different run are refused, see `train`)."""
    from pmfsm.envs.run_spec import RunSpec, resolve_run, warn_if_task_changed

    if make_env is None:
        from pmfsm.envs import make_env
    out = Path(out)
    ckpt_path = prepare_out(out, resume)
    if ckpt_path is None:
        seed = 0 if seed is None else seed
        spec = resolve_run(agent, task, gait, reflexes, config=cfg, robot=robot)
        return _run(spec, task, cfg, out, seed, spec.stored(), make_env, device, robot)
    state = load_checkpoint(ckpt_path, agent=agent, task=task)
    stored = no_stored_address(PPOConfig.model_validate(state["config"]), ckpt_path)
    if resume_envs is not None and resume_envs != stored.num_envs:
        raise UserError(f"--resume: the run in {out} uses {stored.num_envs} envs, not "
                        f"{resume_envs}", hint="drop --envs when resuming")
    check_resume_conflicts(state, out, seed, gait, reflexes, resume_frames, resume_config)
    # the gait/reflex/robot texts the run started with, even if the files changed since;
    # from the checkpoint only (untrusted input: nothing of it becomes a path)
    spec = RunSpec.restore(state["specs"], agent)
    spec.compiled() if spec.fsm else spec.tg_spec()  # a damaged spec: refused before set-up
    stored_robot = spec.robot_spec()  # the robot the run started on
    if robot is not None and (stored_robot is None or robot not in (
            stored_robot.name, state["specs"].get("robot_arg"))):
        raise UserError(f"--resume: the run in {out} trains robot "
                        f"{getattr(stored_robot, 'name', 'a1')!r}, not {robot!r}",
                        hint="drop --robot when resuming")
    cfg = stored.model_copy(update={"frames": resume_frames or stored.frames})
    warn_if_task_changed(state["specs"], task)
    return _run(spec, task, cfg, out, state["seed"], state["specs"], make_env, device,
                stored_robot, (state["obs_dim"], state["action_dim"]), resume_from=state)


def _run(spec, task, cfg, out, seed, specs, make_env, device, robot, sizes=None,
         resume_from=None) -> Run:
    """The Run of a resolved RunSpec. Its sizes (D, 2k + 3): a resumed run's from its
    checkpoint, a new one's from the agent and the robot's leg count (RunSpec.obs_dim,
    action_dim): no env is built to read them."""
    from pmfsm.envs.task import load_task

    obs_dim, action_dim = sizes or (spec.obs_dim(), spec.action_dim())
    terms = load_task(task).reward.term_names()  # the terms the env will report (logged)
    return Run(spec.agent, task, cfg, out, seed, specs,
               EnvFactory(make_env, task, spec, device, robot), resume_from=resume_from,
               obs_dim=obs_dim, action_dim=action_dim, reward_terms=terms, device=device)


def no_stored_address(cfg: PPOConfig, path: Path) -> PPOConfig:
    """The stored config without a Ray cluster address: a checkpoint is untrusted input
    and never chooses a host to connect to (issue 22). The run resumes on a private local
    Ray, or on the cluster $RAY_ADDRESS names (the person's own choice)."""
    import os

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


def record_physics(specs: dict):
    from pmfsm.envs.physics import record_from_specs  # the model's settings vs the task's

    return record_from_specs(specs)


def write_run_file(run: Run) -> None:
    (run.out / RUN_FILE).write_text(json.dumps(
        {"agent": run.agent, "task": run.task, "seed": run.seed,
         "config": run.cfg.model_dump(mode="json"), "command": " ".join(sys.argv),
         "physics": record_physics(run.specs), "provenance": provenance()}, indent=2))


def build_collector(cfg: PPOConfig, make, policy, total_frames: int, seed: int):
    """The configured TorchRL collector; `make(num_envs, seed)` builds one batched env."""
    from torchrl.collectors import Collector, MultiSyncCollector

    fpb = cfg.frames_per_batch
    c = cfg.collector
    if c.backend == "ray":
        from pmfsm.train.distributed import build_ray_collector

        return build_ray_collector(cfg, make, policy, total_frames, seed)
    if c.processes == 1:
        collector = Collector(make(cfg.num_envs, seed), policy, frames_per_batch=fpb,
                              total_frames=total_frames, auto_register_policy_transforms=False)
    else:
        from torchrl.envs import EnvCreator
        from torchrl.weight_update import SharedMemWeightSyncScheme

        per = cfg.num_envs // c.processes
        fns = [EnvCreator(partial(make, per, seed + 1000 * i)) for i in range(c.processes)]
        # atomic: workers see new weights only at update_policy_weights_(), never mid-update
        collector = MultiSyncCollector(
            fns, policy, frames_per_batch=fpb, total_frames=total_frames, cat_results="stack",
            weight_sync_schemes={"policy": SharedMemWeightSyncScheme(atomic=True)})
    collector.set_seed(seed)
    return collector
