"""`pmfsm train`: PPO for one agent on one training task (pmfsm/train/ppo.py)."""
from __future__ import annotations

import argparse
from pathlib import Path

from pmfsm.cli.argtypes import positive_int, renamed, robots, seed
from pmfsm.envs.backends import BACKENDS  # light: no numpy
from pmfsm.train.config import AGENTS  # light: pydantic only

HELP = "train an agent with PPO (TorchRL); checkpoints, CSV and TensorBoard logs in --out"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--agent", required=True, choices=AGENTS)
    parser.add_argument("--task", required=True, help="train-flat, train-stairs or a task YAML")
    parser.add_argument("--frames", type=positive_int, help="budget in env steps (default: the "
                        "config's, 2 M = the paper's 2000 rollouts x 25 s x 40 Hz)")
    parser.add_argument("--num-envs", type=robots, metavar="N",
                        help="robots simulated side by side (config num_envs)")
    renamed(parser, "--num-envs", "--envs")
    parser.add_argument("--seed", type=seed, default=None,
                        help="training seed (default 0; on --resume the run's own)")
    parser.add_argument("--out", type=Path, help="run folder (default runs/<task>/<agent>-s<seed>)")
    parser.add_argument("--resume", action="store_true",
                        help="continue from the latest checkpoint in --out")
    parser.add_argument("--config", help="hyper-parameters: a YAML path or a stock config "
                        "(ppo, the default: configs/ppo.yaml; smoke)")
    parser.add_argument("--gait", help="gait spec file (default: the env's, gaits/trot.fsm)")
    parser.add_argument("--reflex", action="append", dest="reflexes", metavar="FILE",
                        help="reflex spec file (repeat; default for pmfsm-reflex: upstairs + downstairs)")
    parser.add_argument("--robot", metavar="NAME|PATH",
                        help="robot file in place of the task's (stock: a1, go1, hexapod; "
                        "docs/robots.md)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--backend", choices=BACKENDS, default="mujoco",
                        help="physics: mujoco (CPU MuJoCo, the default) or warp (MuJoCo Warp "
                        "on --device; needs the .[warp] extra, docs/scaling.md)")
    parser.add_argument("--device", default="cpu",
                        help="torch device of the envs' tensors, the policy and the update "
                        "(default cpu; e.g. cuda:0 with --backend warp, so a step never leaves "
                        "the GPU). One collector process only")


def run(args: argparse.Namespace) -> int:
    import signal

    from pmfsm.cli.paths import check_output_dir
    from pmfsm.envs.run_spec import check_reflexes_allowed, check_task_name
    from pmfsm.train.config import load_config

    check_reflexes_allowed(args.agent, args.reflexes)  # before the config is read
    check_task_name(args.task)
    cfg = load_config(args.config, frames=args.frames, num_envs=args.num_envs)
    task_name = Path(args.task).stem
    out = args.out or Path("runs") / task_name / f"{args.agent}-s{args.seed or 0}"
    check_output_dir(out, "--out")
    _check_budget(args, cfg)
    # heavy (torch, torchrl), imported before the lock: a signal inside an import exits at
    # once (pmfsm.signals), which would leave the lock's new folder behind
    import pmfsm.train.ppo  # noqa: F401
    from pmfsm.train.lock import run_lock

    with run_lock(out):  # one writer per run folder, from set-up to the last checkpoint
        summary = _train(args, cfg, out)
    split = summary["time_split_pct"]
    fps = summary["fps_this_session"]
    print(f"{args.agent} on {args.task}: {summary['frames']} frames"
          + (f", {summary['frames_this_session']} this session in "
             f"{summary['wall_s_this_session']:.1f} s = {fps:.0f} frames/s" if fps else ""))
    print(f"time split: simulation {split['sim_s']}%, policy {split['policy_s']}%, "
          f"updates {split['update_s']}%  ({summary['time_split_s']})"
          + ("  [worker processes: policy time is inside simulation]"
             if summary.get("processes", 1) > 1 else ""))
    print(f"checkpoint: {out / 'latest.pt'}   logs: {out / 'progress.csv'}, {out / 'tb'}")
    if "interrupted" in summary:
        return 128 + signal.Signals[summary["interrupted"]].value
    return 0


BYTES_PER_FRAME = 2048  # a batch frame: observation, next observation, action, log-prob,
# values, advantages and their copies in the update (about 250 float32 in all), rounded up


def _check_budget(args: argparse.Namespace, cfg) -> None:
    """--num-envs (and the batch it fills) that cannot fit in memory, and an absurd
    budget of physics steps, refused before anything is built."""
    from pmfsm.budget import check_memory, check_work, substeps_of
    from pmfsm.envs.task import load_task

    check_memory("--num-envs", cfg.num_envs, cfg.frames_per_batch * BYTES_PER_FRAME,
                 f"for a batch of {cfg.frames_per_batch} frames")
    if not args.resume:  # a resumed run's task and budget are checked against its own
        check_work("pmfsm train", cfg.frames, substeps_of(load_task(args.task)), 1,
                   show=False)


def _train(args: argparse.Namespace, cfg, out: Path) -> dict:
    device = _device(args.device, cfg)
    make_env = None  # the trainer's default, pmfsm.make_env on CPU MuJoCo
    if args.backend != "mujoco":
        from functools import partial

        from pmfsm.envs import make_env as make_any_env
        from pmfsm.envs.backends.warp_sim import import_warp

        import_warp()  # not installed: a UserError before anything is written
        make_env = partial(make_any_env, backend=args.backend)  # picklable for workers

    from pmfsm.train.ppo import train  # heavy: torch, torchrl

    run, resume = _resolve(args, cfg, out)
    return train(run, out, progress=not args.no_progress, resume=resume, make_env=make_env,
                 device=device)


def _resolve(args: argparse.Namespace, cfg, out: Path):
    """(the run the flags name, the checkpoint it continues or None): resolved once. A
    folder that holds another run, or no checkpoint to --resume, is refused first; on
    --resume the stored run, with the flags that ask for another refused."""
    from pmfsm.train.run import check_out

    if check_out(out, args.resume) is None:
        from pmfsm.train.resolved import ResolvedRun

        seed = 0 if args.seed is None else args.seed
        return ResolvedRun.resolve(args.agent, args.task, cfg, seed=seed, gait=args.gait,
                                   reflexes=args.reflexes, robot=args.robot), None
    from pmfsm.train.resume import resume_checkpoint

    return resume_checkpoint(out, args.agent, args.task, seed=args.seed, gait=args.gait,
                             reflexes=args.reflexes, robot=args.robot, frames=args.frames,
                             num_envs=args.num_envs,
                             config=cfg if args.config is not None else None)


def _device(name: str, cfg) -> str:
    """--device checked before anything is built: a torch device this machine has, and a
    single local collector process (workers and Ray actors would each need the device)."""
    import torch

    from pmfsm.errors import UsageError

    try:
        device = torch.device(name)
    except (RuntimeError, ValueError):
        raise UsageError(f"--device {name!r} is not a torch device",
                         hint="e.g. cpu, cuda, cuda:0") from None
    if device.type == "cpu":
        return "cpu"
    if device.type != "cuda":
        raise UsageError(f"--device {name}: only cpu and cuda devices are supported")
    if not torch.cuda.is_available():
        raise UsageError(f"--device {name}: this machine has no CUDA device "
                         "(torch.cuda.is_available() is False)", hint="train with --device cpu")
    if device.index is not None and device.index >= torch.cuda.device_count():
        raise UsageError(f"--device {name}: this machine has {torch.cuda.device_count()} "
                         "CUDA device(s)", hint="cuda:0 is the first")
    if cfg.collector.backend != "local" or cfg.collector.processes != 1:
        raise UsageError(f"--device {name} needs one local collector process (the config "
                         f"has backend {cfg.collector.backend}, processes "
                         f"{cfg.collector.processes})", hint="set collector.processes: 1")
    return str(device)
