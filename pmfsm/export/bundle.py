"""`pmfsm export`: a checkpoint -> a deployable bundle folder (read by `pmfsm.deploy`).

The bundle holds everything a robot's control computer needs and nothing of the training
stack:

    manifest.json    what the graph is and how to feed it (docs/deploy.md): agent, robot
                     (legs, joints in order, leg lengths, home pose, limits, PD gains),
                     the graph's inputs and outputs, observation and action layouts with
                     units, the control rate baked into the graph, the source
                     checkpoint's sha256, each file's sha256 and the manifest's own digest
    controller.onnx  one control step of the whole controller for a batch of robots
                     (pmfsm.export.graph): observation, normaliser, policy, action map,
                     the FSM executor (its compiled table as constants) or the TG

The specs are restored from the texts the checkpoint stores (as `pmfsm eval` does), never
from the files on disk now. A checkpoint it cannot vouch for (damaged, weights that do not
fit its config, non-finite weights, a policy or graph that does not reproduce it) is
refused with a message naming the file and the field; the bundle is written into a
temporary folder beside `out` and renamed into place only when complete.
"""
from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import torch
from torch import nn

from pmfsm.deploy.bundle import MANIFEST, MAX_CONTROL_HZ, sha256_file
from pmfsm.errors import UserError
from pmfsm.export.graph import write_onnx
from pmfsm.export.manifest import ONNX_OPSET, manifest

CHECK_BATCH = 64  # random observations (and robots) the exported graph is checked on
CHECK_STEPS = 40  # control steps of random sensors the graph is checked over
CHECK_ATOL = 1e-5  # rad: ONNX Runtime's joint targets against torch's
GRAPH = "controller.onnx"


class PolicyMean(nn.Module):
    """observation [B, D] -> tanh(actor mean) [B, A]: the normaliser with its statistics
    frozen as float32 constants (the same arithmetic as RunningNormalizer.forward), then
    the actor's MLP. What `pmfsm eval` runs (InteractionType.DETERMINISTIC)."""

    def __init__(self, normalizer, mlp: nn.Module):
        super().__init__()
        self.normalize = bool(normalizer.enabled and float(normalizer.count) > 0)
        std = normalizer.var.clamp_min(1e-8).sqrt()
        self.register_buffer("mean", normalizer.mean.to(torch.float32).clone())
        self.register_buffer("std", std.to(torch.float32).clone())
        self.clip = float(normalizer.clip)
        self.mlp = mlp

    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        x = observation
        if self.normalize:
            x = ((x - self.mean) / self.std).clamp(-self.clip, self.clip)
        return torch.tanh(self.mlp(x))


def _check_weights(path: Path, model: dict) -> None:
    """Every stored tensor finite, and the normaliser's variance non-negative."""
    for key, value in model.items():
        if value.is_floating_point() and not bool(torch.isfinite(value).all()):
            bad = int((~torch.isfinite(value)).sum())
            raise UserError(f"{path}: model.{key} holds {bad} non-finite value(s) (NaN or inf); "
                            "refusing to export a policy that cannot be vouched for",
                            hint="export an earlier checkpoint of the run (ckpt-*.pt)")
        if key.endswith("normalizer.var") and bool((value < 0).any()):
            raise UserError(f"{path}: model.{key} has negative variances (a damaged normaliser)")


def _policy(path: Path, ckpt):
    """(PolicyMean, the TorchRL actor) from a loaded Checkpoint's weights, refused with the
    checkpoint's name when they do not fit its own config."""
    from pmfsm.train.networks import GaussianHead, ModelBundle, build_modules

    cfg = ckpt.run.config
    normalizer, actor, critic = build_modules(cfg, ckpt.obs_dim, ckpt.action_dim)
    try:
        ModelBundle(normalizer, actor, critic).load_state_dict(ckpt.model)
    except RuntimeError as exc:
        first = next((line.strip() for line in str(exc).splitlines()[1:] if line.strip()),
                     str(exc))
        raise UserError(f"{path}: the weights do not fit the checkpoint's own config "
                        f"(obs_dim {ckpt.obs_dim}, action_dim {ckpt.action_dim}, actor "
                        f"{list(cfg.actor_hidden)}): {first[:200]}") from None
    head = next(m for m in actor.modules() if isinstance(m, GaussianHead))
    return PolicyMean(normalizer, head.mlp).eval(), actor.eval()


def _check_policy(path: Path, policy: PolicyMean, actor, obs_dim: int) -> torch.Tensor:
    """The frozen policy must give the TorchRL actor's deterministic action exactly."""
    from tensordict import TensorDict
    from tensordict.nn import InteractionType, set_interaction_type

    gen = torch.Generator().manual_seed(0)
    obs = torch.randn(CHECK_BATCH, obs_dim, generator=gen) * 2.0
    with torch.no_grad(), set_interaction_type(InteractionType.DETERMINISTIC):
        want = actor(TensorDict({"observation": obs}, [CHECK_BATCH]))["action"]
        got = policy(obs)
    if not torch.equal(got, want):
        raise UserError(f"{path}: the exported policy does not reproduce the actor "
                        f"(max difference {float((got - want).abs().max()):.3g})")
    return obs


def _controller_step(env, policy: PolicyMean, control_hz: float):
    """The graph's module: the run's prior rebuilt at `control_hz` (its step counts, guards
    and phase increments derived from 1/control_hz, as the env derives them from its rate)."""
    from pmfsm.envs.agents import build_prior
    from pmfsm.export.graph import ControllerStep

    prior, _ = build_prior(env.agent, 1, 1.0 / control_hz, env.kinematics, "cpu", env.run,
                           env.robot, env.task.leg_map)
    return ControllerStep(env, prior, policy)


def _random_inputs(step, gen: torch.Generator, batch: int, first: bool) -> tuple:
    """Sensors near a standing robot's (tilted, moving, contacts at random) and the reset flag."""
    L = step.num_legs
    quat = torch.cat((torch.ones(batch, 1), 0.1 * torch.randn(batch, 3, generator=gen)), 1)
    quat = (quat / quat.norm(dim=1, keepdim=True)).to(torch.float64)
    nominal = step.prior.kinematics.nominal.reshape(1, 3 * L).to(torch.float64)
    return (quat, torch.randn(batch, 3, generator=gen, dtype=torch.float64),
            0.5 * torch.randn(batch, 1, generator=gen, dtype=torch.float64),
            torch.rand(batch, 1, generator=gen, dtype=torch.float64),
            torch.rand(batch, L, generator=gen) < 0.6,
            nominal + 0.2 * torch.randn(batch, 3 * L, generator=gen, dtype=torch.float64),
            torch.full((batch,), first))


def _check_graph(path: Path, dest: Path, step) -> None:
    """ONNX Runtime runs the written graph as torch runs the module: CHECK_STEPS steps of
    random sensors for CHECK_BATCH robots, the same state fed to both each step; every
    output within CHECK_ATOL (the joint targets in rad; flags and indices equal), so that
    neither the tracer nor pmfsm.export.simplify changed what the controller computes."""
    import onnxruntime as ort

    session = ort.InferenceSession(str(dest), providers=["CPUExecutionProvider"])
    declared = {i.name for i in session.get_inputs()}
    inputs, outputs = step.names()
    gen = torch.Generator().manual_seed(0)
    state = [v.expand(CHECK_BATCH, -1).clone() for v in step.packed_fresh.values()]
    for t in range(CHECK_STEPS):
        args = _random_inputs(step, gen, CHECK_BATCH, t == 0) + tuple(state)
        with torch.no_grad():
            want = step(*args)
        got = session.run(None, {n: a.numpy() for n, a in zip(inputs, args) if n in declared})
        diff = float(np.abs(got[0] - want[0].numpy()).max())
        if not np.isfinite(got[0]).all() or diff > CHECK_ATOL:
            raise UserError(f"{path}: the exported controller graph disagrees with torch by "
                            f"{diff:.3g} rad at step {t} (more than {CHECK_ATOL})")
        for name, mine, theirs in zip(outputs, got, want):
            if not np.allclose(mine, theirs.numpy(), rtol=0.0, atol=CHECK_ATOL, equal_nan=True):
                raise UserError(f"{path}: the exported controller graph's output {name} "
                                f"disagrees with torch's at step {t}")
        state = list(want[len(outputs) - len(state):])


def _build_env(run):
    """A one-robot env of a ResolvedRun's task with its stored specs (as `pmfsm eval`
    builds it)."""
    from pmfsm.envs import make_env
    from pmfsm.envs.run_spec import warn_if_task_changed

    warn_if_task_changed(run.spec.task)
    return make_env(run.task, run.agent, num_envs=1, seed=0, run=run.spec,  # stored texts
                    robot=run.spec.robot_spec())  # the run's robot


def export(checkpoint, out: str | Path, control_hz: float | None = None) -> dict:
    """Write the bundle of `checkpoint` (a path, or a `Checkpoint` loaded already) into the
    folder `out` (a new or empty folder); return its manifest. control_hz: the rate the
    controller will be stepped at (default: the trained rate), baked into the graph."""
    from pmfsm.train.checkpoint import Checkpoint, load_checkpoint

    ckpt = checkpoint if isinstance(checkpoint, Checkpoint) else load_checkpoint(checkpoint)
    path, out = ckpt.path, Path(out)
    _check_weights(path, ckpt.model)
    policy, actor = _policy(path, ckpt)
    _check_policy(path, policy, actor, ckpt.obs_dim)
    out.parent.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=out.parent))
    try:
        env = _build_env(ckpt.run)
        if env.observation_spec["observation"].shape[-1] != ckpt.obs_dim:
            raise UserError(f"{path}: the policy reads {ckpt.obs_dim} observations, the "
                            f"'{env.task.name}' env of agent {ckpt.run.agent} gives "
                            f"{env.observation_spec['observation'].shape[-1]}")
        if env.action_map.action_dim != ckpt.action_dim:
            raise UserError(f"{path}: the policy writes {ckpt.action_dim} actions, the "
                            f"prior takes {env.action_map.action_dim}")
        hz = float(env.task.control_hz if control_hz is None else control_hz)
        if not 0 < hz <= MAX_CONTROL_HZ:
            raise UserError(f"--control-hz {control_hz}: must be a rate in (0, {MAX_CONTROL_HZ}] Hz")
        step = _controller_step(env, policy, hz)
        write_onnx(step, work / GRAPH, ONNX_OPSET)
        _check_graph(path, work / GRAPH, step)
        env.close()
        data = manifest(ckpt, env, step, hz, sha256_file(path), path.name, work / GRAPH)
        (work / MANIFEST).write_text(json.dumps(data, indent=2), encoding="utf-8")
        os.chmod(work, 0o777 & ~_umask())
        _move_into_place(work, out)
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise
    return data


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _move_into_place(work: Path, out: Path) -> None:
    """Rename the finished folder to `out` (an empty folder there is replaced)."""
    if out.is_dir() and not any(out.iterdir()):
        out.rmdir()
    elif out.exists():
        raise UserError(f"--out {out}: exists and is not an empty folder",
                        hint="pass a new folder; an existing bundle is never overwritten")
    os.rename(work, out)
