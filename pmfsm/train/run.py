"""Setting up a training run: the output folder, a new run or the one to resume, the
envs it trains on, and the collector that steps them.

Nothing is written here but `run.json`, once training starts (after the collector is
built); the folder is created only once an env could be built (`probe`), so a bad task,
gait or flag leaves nothing behind, and a folder without a checkpoint may be reused.
"""
from __future__ import annotations

import atexit
import json
import shutil
import sys
import tempfile
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Callable

from pmfsm.errors import UserError
from pmfsm.provenance import provenance
from pmfsm.train.checkpoint import (LATEST, check_resume_conflicts, latest_checkpoint,
                                    load_checkpoint)
from pmfsm.train.config import PPOConfig
from pmfsm.train.progress import REWARD_TERMS_KEY, episode_transforms
from pmfsm.train.specs import collect_specs, materialize, restore_robot, warn_if_task_changed

RUN_FILE = "run.json"


@dataclass(frozen=True)
class EnvFactory:
    """`make(num_envs, seed)`: one batched env of the run, with the episode statistics
    transforms (a plain picklable object: collector processes and Ray workers call it)."""

    make_env: Callable  # pmfsm.make_env, or a test's stand-in with its signature
    task: str
    agent: str
    gait: str | None
    reflexes: list[str] | None
    robot: object = None  # a RobotSpec or a robot file's name/path; None: the task's

    def bare(self, num_envs: int, seed: int):
        extra = {} if self.robot is None else {"robot": self.robot}
        return self.make_env(self.task, self.agent, num_envs=num_envs, seed=seed,
                             gait=self.gait, reflexes=self.reflexes, **extra)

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
    specs: dict  # the spec files' texts (pmfsm.train.specs), stored in every checkpoint
    make: EnvFactory
    resume_from: dict | None = None  # the loaded checkpoint of a resumed run
    obs_dim: int = 0  # from `probe`
    action_dim: int = 0
    reward_terms: tuple[str, ...] = field(default=())  # the env's named reward terms
    device: str = "cpu"  # the env's torch device (`probe`): the learner is put there too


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
             resume_envs=None, resume_config=None, robot=None) -> Run:
    """A new run, or the stored one to resume (its config, seed and spec texts; flags that
    ask for a different run are refused, see `train`)."""
    if make_env is None:
        from pmfsm.envs import make_env
    out = Path(out)
    ckpt_path = prepare_out(out, resume)
    if ckpt_path is None:
        seed = 0 if seed is None else seed
        specs = collect_specs(task, agent, gait, reflexes, robot)
        return Run(agent, task, cfg, out, seed, specs,
                   EnvFactory(make_env, task, agent, gait, reflexes, robot))
    state = load_checkpoint(ckpt_path, agent=agent, task=task)
    stored = no_stored_address(PPOConfig.model_validate(state["config"]), ckpt_path)
    if resume_envs is not None and resume_envs != stored.num_envs:
        raise UserError(f"--resume: the run in {out} uses {stored.num_envs} envs, not "
                        f"{resume_envs}", hint="drop --envs when resuming")
    check_resume_conflicts(state, out, seed, gait, reflexes, resume_frames, resume_config)
    stored_robot = restore_robot(state["specs"])  # the robot the run started on
    if robot is not None and (stored_robot is None or robot not in (
            stored_robot.name, state["specs"].get("robot_arg"))):
        raise UserError(f"--resume: the run in {out} trains robot "
                        f"{getattr(stored_robot, 'name', 'a1')!r}, not {robot!r}",
                        hint="drop --robot when resuming")
    cfg = stored.model_copy(update={"frames": resume_frames or stored.frames})
    # the gait/reflex texts the run started with, even if the files changed since; in a
    # private folder (a checkpoint is untrusted input: nothing of it becomes a path)
    spec_dir = tempfile.mkdtemp(prefix="pmfsm-specs-")
    atexit.register(shutil.rmtree, spec_dir, True)
    gait, reflexes = materialize(state["specs"], Path(spec_dir))
    warn_if_task_changed(state["specs"], task)
    return Run(agent, task, cfg, out, state["seed"], state["specs"],
               EnvFactory(make_env, task, agent, gait, reflexes, stored_robot), resume_from=state)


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


def probe(run: Run) -> None:
    """Build one robot's env for its specs: observation and action widths, reward terms."""
    env = run.make.bare(1, run.seed)
    run.obs_dim = env.observation_spec["observation"].shape[-1]
    run.action_dim = env.action_spec.shape[-1]
    run.device = str(env.device)
    spec = env.observation_spec
    run.reward_terms = tuple(spec[REWARD_TERMS_KEY].keys()) if REWARD_TERMS_KEY in spec.keys() else ()


def write_run_file(run: Run) -> None:
    (run.out / RUN_FILE).write_text(json.dumps(
        {"agent": run.agent, "task": run.task, "seed": run.seed,
         "config": run.cfg.model_dump(mode="json"), "command": " ".join(sys.argv),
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
