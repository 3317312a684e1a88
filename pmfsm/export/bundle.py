"""`pmfsm export`: a checkpoint -> a deployable bundle folder (read by `pmfsm.deploy`).

The bundle holds everything a robot's control computer needs and nothing of the training
stack:

    manifest.json   what the files are and how to feed them (docs/deploy.md): agent, robot
                    (legs, joints in order, leg lengths, home pose, limits, PD gains),
                    observation and action layouts with units, control rate, feedback
                    scale, versions, the source checkpoint's sha256, each file's sha256
    policy.onnx     observation [B, D] float32 -> action [B, 3 + 2L] in (-1, 1): the
                    observation normaliser and the actor's deterministic action tanh(mean)
    policy.pt       the same function as TorchScript
    fsm.json        the compiled gait + reflexes table, legs bound to the robot's (FSM
                    agents), or tg.json, the trajectory generator's spec (PMTG agents)

The specs are restored from the texts the checkpoint stores (as `pmfsm eval` does), never
from the files on disk now. A checkpoint it cannot vouch for (damaged, weights that do not
fit its config, non-finite weights, a policy whose export does not reproduce it) is
refused with a message naming the file and the field; the bundle is written into a
temporary folder beside `out` and renamed into place only when complete.
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import torch
from torch import nn

from pmfsm.errors import UserError
from pmfsm.export.manifest import ONNX_OPSET, manifest

CHECK_BATCH = 64  # random observations the exported policies are checked on
CHECK_ATOL = 1e-5  # action units: ONNX Runtime against torch on those observations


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


def sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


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


def _policy(path: Path, ckpt: dict):
    """(PolicyMean, the TorchRL actor) from the checkpoint's weights, refused with the
    checkpoint's name when they do not fit its own config."""
    from pmfsm.train.config import PPOConfig
    from pmfsm.train.networks import GaussianHead, ModelBundle, build_modules

    cfg = PPOConfig.model_validate(ckpt["config"])
    normalizer, actor, critic = build_modules(cfg, ckpt["obs_dim"], ckpt["action_dim"])
    try:
        ModelBundle(normalizer, actor, critic).load_state_dict(ckpt["model"])
    except RuntimeError as exc:
        first = next((line.strip() for line in str(exc).splitlines()[1:] if line.strip()),
                     str(exc))
        raise UserError(f"{path}: the weights do not fit the checkpoint's own config "
                        f"(obs_dim {ckpt['obs_dim']}, action_dim {ckpt['action_dim']}, actor "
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


def _write_onnx(policy: PolicyMean, obs: torch.Tensor, dest: Path) -> None:
    import warnings

    import onnx

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the TorchScript-based exporter's deprecation notice
        torch.onnx.export(policy, (obs[:1],), str(dest), dynamo=False, opset_version=ONNX_OPSET,
                          input_names=["observation"], output_names=["action"],
                          dynamic_axes={"observation": {0: "batch"}, "action": {0: "batch"}})
    onnx.checker.check_model(onnx.load(str(dest)), full_check=True)


def _check_onnx(path: Path, dest: Path, policy: PolicyMean, obs: torch.Tensor) -> None:
    import onnxruntime as ort

    session = ort.InferenceSession(str(dest), providers=["CPUExecutionProvider"])
    got = session.run(["action"], {"observation": obs.numpy()})[0]
    with torch.no_grad():
        want = policy(obs).numpy()
    diff = float(np.abs(got - want).max())
    if not np.isfinite(got).all() or diff > CHECK_ATOL:
        raise UserError(f"{path}: the ONNX policy disagrees with torch by {diff:.3g} "
                        f"(more than {CHECK_ATOL})")


def _write_torchscript(policy: PolicyMean, obs: torch.Tensor, dest: Path) -> None:
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        traced = torch.jit.trace(policy, (obs[:1],))
        torch.jit.save(traced, str(dest))


def _build_env(ckpt: dict):
    """A one-robot env of the run's task with the stored specs (as `pmfsm eval` builds it)."""
    from pmfsm.envs import make_env
    from pmfsm.envs.run_spec import RunSpec, warn_if_task_changed

    run = RunSpec.restore(ckpt["specs"], ckpt["agent"])  # the stored texts, never files
    warn_if_task_changed(ckpt["specs"])
    return make_env(ckpt["task"], ckpt["agent"], num_envs=1, seed=0, run=run,
                    robot=run.robot_spec())  # the run's robot


def export(checkpoint: str | Path, out: str | Path) -> dict:
    """Write the bundle of `checkpoint` into the folder `out` (a new or empty folder);
    return its manifest."""
    from pmfsm.train.checkpoint import load_checkpoint

    path, out = Path(checkpoint), Path(out)
    ckpt = load_checkpoint(path)
    _check_weights(path, ckpt["model"])
    policy, actor = _policy(path, ckpt)
    obs = _check_policy(path, policy, actor, ckpt["obs_dim"])
    out.parent.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=out.parent))
    try:
        env = _build_env(ckpt)
        if env.observation_spec["observation"].shape[-1] != ckpt["obs_dim"]:
            raise UserError(f"{path}: the policy reads {ckpt['obs_dim']} observations, the "
                            f"'{env.task.name}' env of agent {ckpt['agent']} gives "
                            f"{env.observation_spec['observation'].shape[-1]}")
        if env.action_map.action_dim != ckpt["action_dim"]:
            raise UserError(f"{path}: the policy writes {ckpt['action_dim']} actions, the "
                            f"prior takes {env.action_map.action_dim}")
        _write_onnx(policy, obs, work / "policy.onnx")
        _check_onnx(path, work / "policy.onnx", policy, obs)
        _write_torchscript(policy, obs, work / "policy.pt")
        prior_file = "fsm.json" if env.agent.prior == "fsm" else "tg.json"
        prior = env.prior.compiled.to_dict() if env.agent.prior == "fsm" else \
            env.prior.spec.model_dump(mode="json")
        (work / prior_file).write_text(json.dumps(prior, indent=1), encoding="utf-8")
        env.close()
        files = {name: sha256_file(work / name)
                 for name in ("policy.onnx", "policy.pt", prior_file)}
        data = manifest(ckpt, env, sha256_file(path), path.name, prior_file, files)
        (work / "manifest.json").write_text(json.dumps(data, indent=2), encoding="utf-8")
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
