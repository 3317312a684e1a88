"""The physics backend seam, without MuJoCo Warp: the torch read-out (`DeviceBackend`, what
the warp backend runs) against the default numpy one (`HostBackend`) on the same CPU MuJoCo
physics, in the one env class, and the errors a user sees for a bad or missing backend."""
from __future__ import annotations

import sys

import numpy as np
import pytest
import torch

from pmfsm.envs import load_task, make_env
from pmfsm.envs.agents import agent_spec
from pmfsm.envs.env import A1Env
from pmfsm.errors import UserError


class SeededActions:
    """A policy of random bang-bang actions (each component -1 or 1) from its own generator
    (same seed, same actions); robots fall under them within a few seconds."""

    def __init__(self, seed: int):
        self.gen = torch.Generator().manual_seed(seed)

    def __call__(self, td):
        n = td.batch_size[0]
        return td.set("action", torch.sign(torch.rand(n, 11, generator=self.gen) - 0.5))


@pytest.mark.parametrize("task,agent", [("train-stairs", "pmfsm-reflex"), ("train-flat", "pmtg-contact")])
def test_torch_read_out_equals_numpy_read_out(task, agent):
    """Same physics, same seed, same actions: every key TorchRL sees agrees to float32
    rounding over 100 steps with pushes, dropped steps, CoM offsets, stairs and the partial
    resets of fallen robots."""
    spec, n = load_task(task), 6
    numpy_env = A1Env(spec, agent_spec(agent), num_envs=n, seed=11, nthread=1)
    torch_env = A1Env(spec, agent_spec(agent), num_envs=n, seed=11, nthread=1,
                      backend="mujoco-torch")
    a = numpy_env.rollout(100, SeededActions(0), break_when_any_done=False)
    b = torch_env.rollout(100, SeededActions(0), break_when_any_done=False)
    assert a["next", "done"].any(), "the scenario should include resets"
    assert set(a.keys(True, True)) == set(b.keys(True, True))
    for key in a.keys(True, True):
        if a[key].dtype == torch.bool:
            assert torch.equal(a[key], b[key]), key
        else:
            torch.testing.assert_close(b[key], a[key], rtol=1e-5, atol=1e-5, msg=str(key))
    assert np.array_equal(numpy_env.sim.course.height, torch_env.sim.course.height)


def test_device_env_keeps_tensors_on_the_physics_device():
    env = A1Env(load_task("str"), agent_spec("pmfsm"), num_envs=2, backend="mujoco-torch", nthread=1)
    td = env.rollout(3, break_when_any_done=False)
    assert td["next", "observation"].dtype == torch.float32
    assert env.sim.qpos.dtype == torch.float64  # zero-copy views of the float64 batch
    assert np.shares_memory(env.sim.qpos.numpy(), env.sim.sim.qpos)


def test_unknown_backend_is_a_user_error():
    with pytest.raises(UserError, match="unknown physics backend 'jax'") as err:
        make_env("vel", "pmfsm", num_envs=1, backend="jax")
    assert "mujoco, warp" in err.value.hint


def test_missing_mujoco_warp_is_a_user_error(monkeypatch):
    from pmfsm.envs.backends.warp_sim import import_warp

    monkeypatch.setitem(sys.modules, "warp", None)  # `import warp` raises ImportError
    with pytest.raises(UserError, match="needs MuJoCo Warp") as err:
        import_warp()
    assert "pmfsm[warp]" in err.value.hint


def test_train_cli_refuses_an_unknown_backend(capsys):
    from pmfsm.cli import main

    with pytest.raises(SystemExit) as exit_:
        main(["train", "--agent", "pmfsm", "--task", "train-flat", "--backend", "jax"])
    assert exit_.value.code == 2
    assert "invalid choice: 'jax'" in capsys.readouterr().err
