"""Two published quadruped models pmfsm has never seen (tests/robots/data/README.md):
`pmfsm robot init` proposes robot files that load unedited; the stock trot walks the Go2
and the ANYmal C;
`--task str` runs both; a checkpoint's model is self-contained."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from pmfsm.cli import main

DATA = Path(__file__).parent / "data"
MODELS = {"go2": DATA / "unitree_go2" / "scene_mjx.xml",
          "anymal_c": DATA / "anybotics_anymal_c" / "scene_mjx.xml"}


@pytest.fixture(scope="module")
def robot_files(tmp_path_factory):
    out = tmp_path_factory.mktemp("robots")
    files = {}
    for name, model in MODELS.items():
        files[name] = out / f"{name}.yaml"
        assert main(["robot", "init", str(model), "--out", str(files[name])]) == 0
    return files


@pytest.mark.parametrize("name, foot", [("go2", "foot: FL"), ("anymal_c", "foot: {body: LF_SHANK}")])
def test_robot_init_gives_a_file_that_loads_unedited(robot_files, name, foot, capsys):
    from pmfsm.envs.robot import RobotIndex, load_model
    from pmfsm.envs.robot_spec import load_robot

    text = robot_files[name].read_text()
    assert "Guesses (check them)" in text and foot in text
    robot = load_robot(robot_files[name])
    assert robot.leg_names == ("FL", "FR", "RL", "RR")
    index = RobotIndex.from_model(load_model(robot), robot)
    assert index.contact_adr.shape[1] > 1  # contact from the foot geoms, no touch sensor
    assert main(["robot", "init", str(MODELS[name]), "--out", str(robot_files[name])]) == 1
    assert "exists" in capsys.readouterr().err


def test_the_stock_trot_walks_the_go2_with_contacts_that_switch(robot_files, capsys):
    from pmfsm import make_env

    assert main(["demo", "--seconds", "10", "--robot", str(robot_files["go2"])]) == 0
    out = capsys.readouterr()
    assert re.search(r"forward speed 0\.[1-9]\d* m/s, falls 0", out.out), out.out
    assert "physics of robot go2_scene" in out.err  # the lift was said once, at init
    env = make_env("vel", "pmfsm", num_envs=2, robot=str(robot_files["go2"]))
    switches, _ = _contact_switches(env, 4.0)
    assert (switches >= 6).all(), switches  # every foot lifts off and touches down
    env.close()


def _contact_switches(env, seconds: float) -> tuple[np.ndarray, bool]:
    """([N, k] contact flag changes over `seconds` of the stock trot at zero policy action,
    whether any robot fell)."""
    import torch

    td = env.reset()
    flags, fell = [], False
    for _ in range(round(seconds * env.task.control_hz)):
        td["action"] = torch.zeros(env.action_spec.shape)
        td = env.step(td)["next"]
        flags.append(env.sim.foot_contact.copy())
        fell |= bool(td["info", "fell"].any())
    flags = np.array(flags)  # [T, N, k]
    return (flags[1:] != flags[:-1]).sum(axis=0), fell


def _fine_physics(stock: str, folder: Path) -> Path:
    """The stock task `stock` with a 2.5 ms physics step and 20 solver iterations (the
    ANYmal C model's own 1 iteration is tuned for MJX at 2 ms), written into `folder`."""
    text = (Path(__file__).parents[2] / "envs" / f"{stock}.yaml").read_text()
    assert "\nphysics_dt: 0.005" in text
    path = folder / f"{stock}_fine.yaml"
    path.write_text(re.sub(r"\nphysics_dt: 0\.005.*", "\nphysics_dt: 0.0025\nphysics: {iterations: 20}",
                           text, count=1))
    return path


def test_the_stock_trot_walks_the_anymal_c_without_a_fall(robot_files, tmp_path):
    """ANYmal C's home hips are 0.52 rad, not the 0.9 the stock gaits' poses are written
    around, and its hind knees point forward: `robot init` binds the hips with offsets
    and the hind knees reversed (sign -1, offset), marked as guesses. Its 45 kg on kp 100
    servos need a finer physics step than the task's 5 ms with the model's one solver
    iteration (both declared, as a user would); then the trot walks it 10 s without a
    fall. (A margin this test does not have: with friction 1.0 instead of 0.8 it falls
    at 2.5 s; docs/robots.md.)"""
    from pmfsm import make_env

    text = robot_files["anymal_c"].read_text()
    assert text.count("offset: {hip: -0.376}") == 2  # front: the home hip reads as 0.9
    assert text.count("sign: {knee: -1}") == 2 and text.count("knee: -0.376}") == 2  # hind
    task = _fine_physics("vel", tmp_path)
    env = make_env(str(task), "pmfsm", num_envs=2, robot=str(robot_files["anymal_c"]))
    switches, fell = _contact_switches(env, 10.0)
    walked = env.sim.base_pos[:, 0]  # m from the spawn at x = 0
    env.close()
    assert not fell
    assert (switches >= 6).all(), switches  # every foot lifts off and touches down
    assert (walked > 0.5).all(), walked  # forward, open-loop (1.76 m measured)


@pytest.mark.parametrize("name", ["go2", "anymal_c"])
def test_the_stairs_task_runs(robot_files, name, capsys, tmp_path):
    """pmfsm's stairs boxes own their material: no name of the user's model is needed.
    (ANYmal C on the task's 5 ms step and its model's 1 solver iteration blows up.)"""
    task = "str" if name == "go2" else str(_fine_physics("str", tmp_path))
    assert main(["demo", "--task", task, "--seconds", "2", "--robot", str(robot_files[name])]) == 0
    assert "physics blow-ups: 0" in capsys.readouterr().out


def test_a_stored_model_compiles_in_any_folder_without_its_files(robot_files, tmp_path,
                                                                 monkeypatch):
    """The run stores the model as one text (the include inlined): restored in an empty
    folder it compiles to the same model, reading no file."""
    import mujoco

    from pmfsm.envs.robot import load_model
    from pmfsm.envs.run_spec import RunSpec, resolve_run

    run = resolve_run("pmfsm", "vel", robot=str(robot_files["go2"]))
    stored = run.stored()
    assert "<include" not in stored["robot_mjcf"]["text"]
    monkeypatch.chdir(tmp_path)
    restored = RunSpec.restore(stored, "pmfsm").robot_spec()
    here = load_model(restored)
    there = load_model(str(robot_files["go2"]))
    assert here.nbody == there.nbody and np.allclose(here.body_mass, there.body_mass)
    assert here.opt.timestep == there.opt.timestep == mujoco.MjModel.from_xml_path(
        str(MODELS["go2"])).opt.timestep
