"""The TorchRL environment end to end: specs, shapes, seeding, resets, pushes, reward."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import torch
from torchrl.envs.utils import check_env_specs

from pmfsm.envs import AGENTS, STOCK_TASKS, make_env
from pmfsm import assets
from pmfsm.envs.task import TaskError

OBS_DIM = {"pmtg": 10, "pmtg-contact": 14, "pmfsm": 12, "pmfsm-reflex": 13}


@pytest.mark.parametrize("task", STOCK_TASKS)
@pytest.mark.parametrize("agent", sorted(AGENTS))
def test_check_env_specs(task, agent):
    env = make_env(task, agent, num_envs=2, seed=1)
    check_env_specs(env, seed=3)
    assert env.observation_spec["observation"].shape == (2, OBS_DIM[agent])
    assert env.action_spec.shape == (2, 11)


def test_batched_rollout_shapes():
    env = make_env("per", "pmfsm-reflex", num_envs=4, seed=0)
    td = env.rollout(6, break_when_any_done=False)
    assert td.batch_size == (4, 6)
    assert td["next", "observation"].shape == (4, 6, 13)
    assert td["next", "reward"].shape == (4, 6, 1)
    for key in ("done", "terminated", "truncated"):
        assert td["next", key].shape == (4, 6, 1) and td["next", key].dtype == torch.bool
    for key in ("forward_velocity", "target_velocity", "distance", "fell", "blowups"):
        assert td["next", "info", key].shape == (4, 6, 1)
    assert torch.isfinite(td["next", "observation"]).all()
    # the target velocity observed (column 7) is the one reported in info
    assert torch.equal(td["next", "observation"][..., 7], td["next", "info", "target_velocity"][..., 0])


def _run(seed, steps=25, task="train-flat"):
    env = make_env(task, "pmfsm", num_envs=3, seed=seed)
    gen = torch.Generator().manual_seed(7)
    td = env.reset()
    observations = [td["observation"]]
    for _ in range(steps):
        td["action"] = torch.rand(3, 11, generator=gen) * 2 - 1
        td = env.step(td)["next"]
        observations.append(td["observation"])
    return torch.stack(observations), env


def test_same_seed_same_rollout():
    a, env_a = _run(seed=5)
    b, env_b = _run(seed=5)
    assert torch.equal(a, b)
    assert torch.equal(env_a.scenario.push_force, env_b.scenario.push_force)
    c, env_c = _run(seed=6)
    assert not torch.equal(env_a.scenario.t_hold, env_c.scenario.t_hold)
    assert not torch.equal(a, c)


def test_partial_reset_leaves_others_untouched():
    env = make_env("str", "pmfsm", num_envs=4, seed=2)
    td = env.reset()
    td["action"] = torch.zeros(4, 11)
    for _ in range(15):
        td = env.step(td)["next"]
        td["action"] = torch.zeros(4, 11)
    before_obs = td["observation"].clone()
    before_qpos = env.sim.qpos.copy()
    before_course = env.sim.course.height.copy()
    before_vmax = env.scenario.v_max.clone()
    mask = torch.tensor([True, False, True, False])
    out = env.reset(td.set("_reset", mask[:, None]))
    keep = ~mask
    assert torch.equal(out["observation"][keep], before_obs[keep])
    assert np.array_equal(env.sim.qpos[keep.numpy()], before_qpos[keep.numpy()])
    assert np.array_equal(env.sim.course.height[keep.numpy()], before_course[keep.numpy()])
    assert torch.equal(env.scenario.v_max[keep], before_vmax[keep])
    # the reset robots are back home, at distance 0, with a new course
    assert np.allclose(env.sim.qpos[mask.numpy(), :3], [0.0, 0.0, 0.27])
    assert torch.equal(out["info", "distance"][mask], torch.zeros(2, 1))
    assert not np.array_equal(env.sim.course.height[mask.numpy()], before_course[mask.numpy()])


def test_pushes_act_as_declared():
    """The force handed to the physics is the declared schedule, and it moves the trunk."""
    env = make_env("per", "pmfsm", num_envs=2, seed=0)
    td = env.reset()
    s = env.scenario  # robot 0: +y 30 N during [0.25, 0.75) s; robot 1: no push
    s.push_start = torch.full_like(s.push_start, math.inf)
    s.push_end = torch.full_like(s.push_end, math.inf)
    s.push_force = torch.zeros_like(s.push_force)
    s.push_start[0, 0], s.push_end[0, 0] = 0.25, 0.75
    s.push_force[0, 0] = torch.tensor([0.0, 30.0, 0.0])
    applied = []
    physics_step = env.sim.step

    def recording_step(ctrl, force=None):
        applied.append(np.array(force))
        return physics_step(ctrl, force)

    env.sim.step = recording_step
    for _ in range(40):  # 1 s at 40 Hz
        td["action"] = torch.zeros(2, 11)
        td = env.step(td)["next"]
    applied = np.stack(applied)  # [40, 2, 3]
    times = np.arange(40) * 0.025  # control step k applies the force at t = k * dt
    inside = (times >= 0.25) & (times < 0.75)
    assert np.array_equal(applied[inside, 0], np.tile([0.0, 30.0, 0.0], (inside.sum(), 1)))
    assert not applied[~inside, 0].any() and not applied[:, 1].any()
    dy = env.sim.base_pos[0, 1] - env.sim.base_pos[1, 1]
    assert dy > 0.005  # the twins started identical; only robot 0 was pushed, along +y


def test_reward_equals_the_formula_on_a_hand_set_state():
    env = make_env("vel", "pmfsm", num_envs=2, seed=0)
    env.reset()
    sim = env.sim
    home = sim.index.home_ctrl
    sim.ctrl[:] = home + 0.1  # every servo 0.1 rad off: 100 N*m/rad * 0.1 = 10 N*m each
    sim.qvel[:] = 0.0
    sim.qvel[0, 0] = 0.4  # robot 0 runs at 0.4 m/s along +x
    sim.qpos[1, 2] = 0.05  # robot 1's trunk 5 cm above the floor: fallen
    sim.forward()
    env.scenario.v_max = torch.tensor([0.8, 0.8])
    seen = env._observe(torch.tensor([0.6, 0.6]))
    c_tau = env.task.reward.c_tau  # 1e-4 in envs/vel.yaml
    torque_term = c_tau * 12 * 10.0**2
    r0 = 0.8 * math.exp(-((0.4 - 0.6) ** 2) / (2 * 0.8**2)) - torque_term
    r1 = 0.8 * math.exp(-((0.0 - 0.6) ** 2) / (2 * 0.8**2)) - torque_term - 0.5
    assert seen["reward"][:, 0].tolist() == pytest.approx([r0, r1], abs=1e-5)
    assert seen["fell"].tolist() == [False, True]


def test_fall_terminates_and_blowup_resets_one_robot(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo logs the blow-up warning to ./MUJOCO_LOG.TXT
    env = make_env("vel", "pmfsm", num_envs=3, seed=0)
    td = env.reset()
    env.sim.qvel[1, :] = np.nan  # robot 1 blows up
    env.sim.qpos[2, 3:7] = [0.0, 1.0, 0.0, 0.0]  # robot 2 upside down
    td["action"] = torch.zeros(3, 11)
    out = env.step(td)["next"]
    assert out["truncated"][:, 0].tolist() == [False, True, False]
    assert out["terminated"][:, 0].tolist() == [False, False, True]
    assert out["info", "fell"][:, 0].tolist() == [0.0, 0.0, 1.0]
    assert env.blowups == 1 and out["info", "blowups"][:, 0].tolist() == [0.0, 1.0, 0.0]
    assert torch.isfinite(out["observation"]).all()
    assert np.allclose(env.sim.qpos[1, :3], [0.0, 0.0, 0.27])  # reset alone


def test_bad_task_file_has_a_position(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text((assets.folder("task") / "vel.yaml").read_text().replace("c_tau: 0.0001", "c_tau: -1"))
    with pytest.raises(TaskError) as info:
        make_env(bad, "pmfsm", num_envs=1)
    lines = bad.read_text().splitlines()
    line = next(i for i, text in enumerate(lines, 1) if "c_tau" in text)
    assert f"{bad}:{line}:10: error" in info.value.render()  # column of the value -1


def _standing_slide(task_text, newtons=30.0, steps=40):
    """m the trunk moves along +y when a standing robot (servos at home) is pushed."""
    from pmfsm.envs.agents import agent_spec
    from pmfsm.envs.env import A1Env
    from pmfsm.envs.task import parse_task

    env = A1Env(parse_task(task_text), agent_spec("pmfsm"), num_envs=1)
    env.reset()
    home = env.sim.index.home_ctrl[None, :]
    for _ in range(steps):
        env.sim.step(home, np.array([[0.0, newtons, 0.0]]))
    return env.sim.base_pos[0, 1]


def test_task_friction_reaches_the_physics():
    """30 N sideways for 1 s on a standing robot: friction 0.2 (0.2 x 12.45 kg x 9.81 =
    24 N of grip, so about 0.45 m/s^2 of slide) slides, 0.8 (98 N of grip) holds."""
    text = (assets.folder("task") / "per.yaml").read_text()
    grip = _standing_slide(text)
    slide = _standing_slide(text.replace("friction: 0.8", "friction: 0.2"))
    assert abs(grip) < 0.03 and slide > 0.15


def test_open_loop_fsm_walks_forward_on_flat_ground():
    """The stock trot with action 0 (nominal rho, no feedback) walks and does not fall."""
    env = make_env("vel", "pmfsm", num_envs=1, seed=0)
    td = env.reset()
    for _ in range(400):  # 10 s
        td["action"] = torch.zeros(1, 11)
        td = env.step(td)["next"]
        assert not td["done"].any()
    assert td["info", "distance"].item() > 3.0  # m in 10 s


def _env_from_text(text, agent="pmfsm", num_envs=2, seed=0):
    from pmfsm.envs.agents import agent_spec
    from pmfsm.envs.env import A1Env
    from pmfsm.envs.task import parse_task

    return A1Env(parse_task(text), agent_spec(agent), num_envs=num_envs, seed=seed)


def test_20_hz_and_truncation_at_the_episode_end():
    text = (assets.folder("task") / "vel.yaml").read_text()
    text = text.replace("control_hz: 40", "control_hz: 20").replace(
        "episode_seconds: 25", "episode_seconds: 0.5")
    env = _env_from_text(text)
    assert env.sim.substeps == 10  # 0.05 s / 0.005 s
    td = env.reset()
    for k in range(1, 11):  # 0.5 s at 20 Hz = 10 steps
        td["action"] = torch.zeros(2, 11)
        td = env.step(td)["next"]
        assert td["truncated"].all() == (k == 10) and not td["terminated"].any()


def _repeated_targets(drop_probability):
    text = (assets.folder("task") / "vel.yaml").read_text() + (
        f"randomization:\n  drop_probability: {drop_probability}\n")
    env = _env_from_text(text, num_envs=8)
    sent = []
    physics_step = env.sim.step
    env.sim.step = lambda ctrl, force=None: (sent.append(ctrl.copy()), physics_step(ctrl, force))[1]
    td = env.reset()
    for _ in range(60):
        td["action"] = torch.zeros(8, 11)
        td = env.step(td)["next"]
    sent = np.stack(sent)  # [60, 8, 12]
    return (sent[1:] == sent[:-1]).all(-1).mean()  # share of steps that held the last targets


def test_dropped_control_steps_hold_the_previous_targets():
    assert _repeated_targets(0.0) < 0.1  # the FSM's targets move every step
    assert 0.35 < _repeated_targets(0.5) < 0.7


def test_centre_of_mass_offset_within_bounds():
    env = make_env("train-flat", "pmfsm", num_envs=16, seed=0)  # com_offset_max 0.02 m
    env.reset()
    offset = env.sim.com_offset
    assert np.abs(offset).max() <= 0.02 and np.abs(offset).max() > 0.01
    assert not np.allclose(offset[0], offset[1])


@pytest.mark.parametrize("agent, gait, reflexes", [
    ("pmfsm", "gaits/bound.fsm", None),
    ("pmfsm", "gaits/trot.yaml", None),
    ("pmfsm-reflex", "gaits/pace.fsm", ["reflexes/upstairs.yaml"]),
    ("pmtg", "gaits/tg/walk.yaml", None),
])
def test_any_spec_file_plugs_in(agent, gait, reflexes):
    root = assets.data_root()
    env = make_env("vel", agent, num_envs=2, gait=root / gait,
                   reflexes=None if reflexes is None else [root / r for r in reflexes])
    td = env.rollout(5)
    assert td["next", "observation"].shape == (2, 5, OBS_DIM[agent])
    if agent != "pmtg":
        assert env.prior.compiled.gait == Path(gait).stem
        reflex_ids = [r.id for r in env.prior.compiled.reflexes]
        assert reflex_ids == ([] if reflexes is None else ["UR"])
