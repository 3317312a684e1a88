"""Legged robots on MuJoCo as TorchRL environments, with tasks declared in `envs/*.yaml`
and robots in `envs/robots/*.yaml`.

`make_env(task, agent, ...)` is the public factory; the simulation stack (torch, torchrl,
mujoco) is imported when it is called, so `import pmfsm.envs` stays light.
"""
from __future__ import annotations

from pathlib import Path

__all__ = ["make_env", "load_task", "AGENTS", "STOCK_TASKS"]

from pmfsm.envs.agents import AGENTS  # noqa: E402  (no torch)
from pmfsm.envs.task import STOCK_TASKS, load_task  # noqa: E402  (no torch)


def make_env(task: str | Path, agent: str, num_envs: int = 16, seed: int = 0,
             gait: str | Path | None = None, reflexes=None, device="cpu",
             nthread: int | None = None, backend: str = "mujoco", robot=None, run=None):
    """An `A1Env` (TorchRL EnvBase, batch size [num_envs]).

    task: a stock name (vel, per, str, train-flat, train-stairs) or a task YAML path.
    agent: pmtg, pmtg-contact, pmfsm or pmfsm-reflex.
    gait: a gait spec (FSM agents; default gaits/trot.fsm) or a TG spec (PMTG agents;
    default gaits/tg/trot.yaml). reflexes: reflex spec paths for pmfsm-reflex (None: the
    stock reflexes/upstairs.fsm and reflexes/downstairs.fsm; []: only the gait's
    includes). Resolved by `pmfsm.envs.run_spec.resolve_run`; or pass `run`, a RunSpec
    resolved (or restored from a checkpoint) already, instead of gait and reflexes.
    nthread: physics threads
    (default: the simulator's choice, every core). backend: "mujoco" (CPU MuJoCo, the
    default) or "warp" (MuJoCo Warp on `device`, e.g. "cuda:0" or "cpu"; the env's
    tensors live there too: pmfsm/envs/backends). robot: a robot file's stock name (a1,
    go1, hexapod) or path, in place of the task's `robot:` (docs/robots.md).
    """
    from pmfsm.envs.agents import agent_spec
    from pmfsm.envs.backends import check_backend
    from pmfsm.envs.run_spec import resolve_run

    check_backend(backend)
    if num_envs < 1:
        from pmfsm.errors import UserError

        raise UserError(f"num_envs must be at least 1, got {num_envs}")
    spec = agent_spec(agent)
    if run is None:
        run = resolve_run(agent, None, gait, reflexes)
    elif gait is not None or reflexes is not None:
        raise TypeError("make_env: pass either run or gait/reflexes")  # a bug in the caller
    from pmfsm.envs.env import A1Env

    return A1Env(load_task(task), spec, num_envs=num_envs, seed=seed, run=run, device=device,
                 nthread=nthread, robot=robot, backend=backend)
