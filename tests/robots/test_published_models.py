"""Two published quadruped models pmfsm has never seen (tests/robots/data/README.md):
`pmfsm robot init` proposes robot files that load unedited; the stock trot walks the Go2
and steps the ANYmal C;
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


def test_the_stock_trot_steps_the_anymal_c_without_a_fall(robot_files, tmp_path):
    """ANYmal C's hind knees point forward: `robot init` binds those legs mirrored (hip and
    knee sign -1) so pmfsm's knee-behind kinematics fit them. Its 45 kg on kp 100 servos
    need a finer physics step than the task's 5 ms with the model's 1 solver iteration
    (both declared, as a user would); then the trot steps it for 10 s without a fall."""
    from pmfsm import make_env

    text = robot_files["anymal_c"].read_text()
    assert text.count("sign: {hip: -1, knee: -1}") == 2  # the rear legs, marked as guesses
    task = tmp_path / "vel_anymal.yaml"
    vel = (Path(__file__).parents[2] / "envs" / "vel.yaml").read_text()
    task.write_text(vel.replace("physics_dt: 0.005", "physics_dt: 0.0025\nphysics: {iterations: 20}"))
    env = make_env(str(task), "pmfsm", num_envs=2, robot=str(robot_files["anymal_c"]))
    switches, fell = _contact_switches(env, 10.0)
    env.close()
    assert not fell
    assert (switches >= 6).all(), switches  # every foot lifts off and touches down


@pytest.mark.parametrize("name", ["go2", "anymal_c"])
def test_the_stairs_task_runs(robot_files, name, capsys):
    """pmfsm's stairs boxes own their material: no name of the user's model is needed."""
    assert main(["demo", "--task", "str", "--seconds", "2", "--robot", str(robot_files[name])]) == 0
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
