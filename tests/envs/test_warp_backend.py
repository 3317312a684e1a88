"""The warp backend (MuJoCo Warp on the CPU device) against CPU MuJoCo, and in the env,
TorchRL and `pmfsm train`. Marked `warp`: skipped without the `.[warp]` extra; the first
run compiles Warp's kernels (a minute or more), later runs load them from Warp's cache.

Agreement tolerances, over 60 control steps (1.5 s) of the open-loop FSM (zero action) on
8 robots: foot contacts agree on at least 95 % of robot-leg-steps and 85 % at every step,
trunk height within 5 mm, forward position within 2 cm (measured: contacts 99.6-100 %,
height 0.9 mm, position 5.5 mm on stairs; float32 Warp against float64 MuJoCo).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

pytest.importorskip("mujoco_warp")
pytestmark = pytest.mark.warp

from pmfsm import assets  # noqa: E402
from pmfsm.envs import load_task, make_env  # noqa: E402
from pmfsm.envs.backends.warp_sim import WarpSim  # noqa: E402
from pmfsm.envs.sim import BatchedSim  # noqa: E402
from pmfsm.envs.terrain import sample_courses  # noqa: E402

N, STEPS = 8, 60


def write_task(folder: Path, base: str, **edits) -> Path:
    """A stock task with `edits` ({"a.b": value}) applied, written to `folder`."""
    data = yaml.safe_load(assets.resolve(base, "task").read_text())
    data["robot"] = "a1"
    for dotted, value in edits.items():
        *parents, leaf = dotted.split(".")
        node = data
        for key in parents:
            node = node[key]
        node[leaf] = value
    path = folder / f"{base}-short.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope="module")
def scenarios(tmp_path_factory) -> dict[str, Path]:
    """Short versions of PER (two 30 N pushes within the first second) and STR (the steps
    start 0.2 m ahead), both reaching full speed in 0.5 s."""
    folder = tmp_path_factory.mktemp("tasks")
    fast = {"velocity.ramp_up": {"min": 0.5, "max": 0.5}}
    return {
        "flat-pushes": write_task(folder, "per", **fast, **{
            "pushes.count": [2, 2], "pushes.window": {"min": 0.2, "max": 1.0},
            "pushes.f_xy_max": 30.0, "pushes.f_z_max": 30.0}),
        "stairs": write_task(folder, "str", **fast, **{"terrain.stairs.flat_before": 0.2}),
    }


@pytest.mark.parametrize("scenario", ["flat-pushes", "stairs"])
def test_warp_agrees_with_mujoco(scenarios, scenario):
    envs = {b: make_env(scenarios[scenario], "pmfsm", num_envs=N, seed=5, backend=b, nthread=1)
            for b in ("mujoco", "warp")}
    tds = {b: env.reset() for b, env in envs.items()}
    cpu, warp = envs["mujoco"].sim, envs["warp"].sim
    assert np.array_equal(cpu.course.height, warp.course.height)  # same courses drawn
    contact_agreement = []
    for _ in range(STEPS):
        tds = {b: envs[b].step(tds[b].set("action", torch.zeros(N, 11)))["next"] for b in envs}
        contact_agreement.append((cpu.foot_contact == warp.foot_contact.numpy()).mean())
        np.testing.assert_allclose(warp.qpos[:, 2].numpy(), cpu.qpos[:, 2], atol=0.005)
        np.testing.assert_allclose(warp.qpos[:, 0].numpy(), cpu.qpos[:, 0], atol=0.02)
        assert torch.equal(tds["warp"]["done"], tds["mujoco"]["done"])
    assert np.mean(contact_agreement) >= 0.95 and min(contact_agreement) >= 0.85
    assert np.median(cpu.qpos[:, 0]) > 0.1  # the robots did walk (on stairs: onto the steps)
    if scenario == "stairs":
        assert cpu.course.height_at(cpu.qpos[:, 0]).max() > 0.01


def test_pushes_reach_the_warp_trunk():
    """A +x push (N) moves the pushed robot ahead of the unpushed one, by what MuJoCo gives."""
    kwargs = dict(num_envs=2, control_dt=0.025, physics_dt=0.005)
    warp, cpu = WarpSim(**kwargs), BatchedSim(nthread=1, **kwargs)
    ctrl = np.tile(cpu.index.home_ctrl, (2, 1))
    force = np.array([[40.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    for _ in range(12):
        cpu.step(ctrl, force)
        warp.step(torch.as_tensor(ctrl, dtype=torch.float32), torch.as_tensor(force, dtype=torch.float32))
    lead_cpu = cpu.qpos[0, 0] - cpu.qpos[1, 0]
    lead_warp = float(warp.qpos[0, 0] - warp.qpos[1, 0])
    assert lead_cpu > 0.01 and lead_warp == pytest.approx(lead_cpu, abs=0.005)


def test_every_robot_stands_on_its_own_stairs():
    """Robots dropped onto the tallest wide step (tread > 0.6 m) of their own course
    settle at the nominal height above it: the geometry is per robot, not robot 0's."""
    spec = load_task("str").terrain.stairs
    sim = WarpSim(num_envs=6, terrain=spec, leg_collisions=True)
    sim.reset(np.ones(6, dtype=bool), sample_courses(spec, 6, np.random.default_rng(3)))
    course, rows = sim.course, np.arange(6)
    wide = course.active & (course.x1 - course.x0 > 0.6)
    step = np.argmax(np.where(wide, course.height, -1.0), axis=1)
    x = 0.5 * (course.x0[rows, step] + course.x1[rows, step])
    h = course.height[rows, step]
    assert np.ptp(h) > 0.03  # the courses differ
    sim.qpos[:, 0] = torch.as_tensor(x, dtype=torch.float32)
    sim.qpos[:, 2] += torch.as_tensor(h, dtype=torch.float32)
    sim.forward()
    ctrl = torch.as_tensor(np.tile(sim.index.home_ctrl, (6, 1)), dtype=torch.float32)
    for _ in range(20):
        assert not sim.step(ctrl).any()
    above = sim.qpos[:, 2].numpy() - h
    assert np.all((above > 0.2) & (above < 0.32)), above
    torch.testing.assert_close(sim.ground_height(sim.qpos[:, 0]), torch.as_tensor(h, dtype=torch.float32))


def test_check_env_specs_with_the_warp_backend():
    from torchrl.envs.utils import check_env_specs

    env = make_env("train-stairs", "pmfsm-reflex", num_envs=3, seed=1, backend="warp")
    check_env_specs(env, seed=3)
    assert env.sim.qpos.device == env.device and env.sim.qpos.dtype == torch.float32


def test_pmfsm_train_with_the_warp_backend(tmp_path, capsys):
    from pmfsm.cli import main

    out = tmp_path / "run"
    code = main(["train", "--agent", "pmfsm", "--task", "train-flat", "--config", "smoke",
                 "--frames", "256", "--backend", "warp", "--out", str(out), "--no-progress"])
    assert code == 0, capsys.readouterr().err
    assert "256 frames" in capsys.readouterr().out
    rows = (out / "progress.csv").read_text().splitlines()
    assert len(rows) >= 3 and (out / "latest.pt").is_file()  # header + one row per batch
