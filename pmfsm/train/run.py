"""Setting up a training session: the output folder, a new run or the one to resume, the
envs it trains on, and the collector that steps them.

The run itself (agent, task, specs, robot, config, seed, code) is resolved once, before:
a `ResolvedRun` (pmfsm.train.resolved; pmfsm.train.resume for the one a checkpoint
stored). Nothing is written here but `run.json`, once training starts; the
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
from pmfsm.train.checkpoint import LATEST, Checkpoint, latest_checkpoint
from pmfsm.train.config import PPOConfig
from pmfsm.train.progress import episode_transforms
from pmfsm.train.resolved import ResolvedRun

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
class Session:
    """One training session of a run: the run, its folder, and what set-up found."""

    run: ResolvedRun  # what is trained (pmfsm.train.resolved)
    out: Path
    specs: dict  # what each checkpoint stores as `specs`: RunSpec.stored() of a new run,
    # a resumed run's as its checkpoint stored them (kept as they were)
    make: EnvFactory
    resume_from: Checkpoint | None = None  # the checkpoint a resumed session continues
    obs_dim: int = 0  # the observation's width D (RunSpec.obs_dim)
    action_dim: int = 0  # the action's width 2k + 3 (RunSpec.action_dim)
    reward_terms: tuple[str, ...] = field(default=())  # the env's named reward terms
    device: str = "cpu"  # the envs' torch device: the learner is put there too

    @property
    def cfg(self) -> PPOConfig:
        return self.run.config

    @property
    def agent(self) -> str:
        return self.run.agent

    @property
    def task(self) -> str:
        return self.run.task

    @property
    def seed(self) -> int:
        return self.run.seed


def check_out(out: Path, resume: bool) -> Path | None:
    """Check --out: refuse one that holds another run (without --resume) or no checkpoint
    (with it); return the checkpoint to resume."""
    ckpt = latest_checkpoint(out)
    if resume:
        if ckpt is None:
            raise UserError(f"--resume: no checkpoint ({LATEST}) in {out}",
                            hint="drop --resume to start a new run there")
        return ckpt
    if ckpt is not None or any(out.glob("ckpt-*.pt")):
        other = _read_run_file(out / RUN_FILE)
        what = f" (agent {other.get('agent')}, task {other.get('task')})" if other else ""
        raise UserError(f"--out {out} already holds a run{what}",
                        hint="pass --resume to continue it, or choose another --out")
    return None


def prepare_out(out: Path, resume: bool) -> Path | None:
    """`check_out`, and a note when a new run starts where one stopped before its first
    checkpoint."""
    ckpt = check_out(out, resume)
    if not resume and (out / RUN_FILE).exists():  # nothing to keep there
        print(f"note: --out {out} holds no checkpoint (a run that stopped before its first "
              "one); starting afresh there", file=sys.stderr)
    return ckpt


def _read_run_file(path: Path) -> dict:
    """run.json's fields for a message ({} if it is missing or damaged)."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        return {}
    return {k: str(data.get(k))[:80] for k in ("agent", "task")} if isinstance(data, dict) else {}


def open_run(run: ResolvedRun, out, *, resume: Checkpoint | None = None, make_env=None,
             device: str = "cpu") -> Session:
    """The session of `run` in `out`: a new run (`out` may hold none), or, with `resume`
    (the checkpoint in `out`, pmfsm.train.resume.resume_checkpoint), its continuation;
    `run` is then that checkpoint's run, its budget raised or not."""
    if make_env is None:
        from pmfsm.envs import make_env
    out = Path(out)
    prepare_out(out, resume is not None)
    if resume is None:
        return _session(run, out, run.spec.stored(), make_env, device, run.robot)
    if run.with_budget(resume.run.config.frames) != resume.run:  # a bug in the caller
        raise ValueError(f"open_run: run {run.id} is not the run of {resume.path} "
                         f"({resume.run.id}): resume load_checkpoint(...).run")
    # the robot the run started on, from its stored texts (none stored: the task's)
    return _session(run, out, resume.specs, make_env, device, run.spec.robot_spec(),
                    (resume.obs_dim, resume.action_dim), resume_from=resume)


def _session(run: ResolvedRun, out, specs, make_env, device, robot, sizes=None,
             resume_from=None) -> Session:
    """The Session of a run. Its sizes (D, 2k + 3): a resumed run's from its checkpoint,
    a new one's from the agent and the robot's leg count (RunSpec.obs_dim, action_dim):
    no env is built to read them."""
    from pmfsm.envs.task import load_task

    spec = run.spec
    obs_dim, action_dim = sizes or (spec.obs_dim(), spec.action_dim())
    terms = load_task(run.task).reward.term_names()  # the terms the env will report (logged)
    return Session(run, out, specs, EnvFactory(make_env, run.task, spec, device, robot),
                   resume_from=resume_from, obs_dim=obs_dim, action_dim=action_dim,
                   reward_terms=terms, device=device)


def record_physics(specs: dict):
    from pmfsm.envs.physics import record_from_specs  # the model's settings vs the task's

    return record_from_specs(specs)


def write_run_file(session: Session) -> None:
    run = session.run
    (session.out / RUN_FILE).write_text(json.dumps(
        {"agent": run.agent, "task": run.task, "seed": run.seed, "id": run.id,
         "code": run.code, "config": run.config.model_dump(mode="json"),
         "command": " ".join(sys.argv), "physics": record_physics(session.specs),
         "provenance": provenance()}, indent=2))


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
