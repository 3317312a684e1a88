"""Robots as data: robot files (typed, located errors), addressing by name, sizes from the
leg count, gait/robot binding errors in both files, and the Go1 and the hexapod walking
open-loop (docs/robots.md)."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import torch

from pmfsm.cli import main
from pmfsm.envs import make_env
from pmfsm.envs.robot_spec import RobotError, load_robot, parse_robot
from pmfsm.errors import UserError

REPO = Path(__file__).resolve().parents[2]
ROBOTS = REPO / "envs" / "robots"


def test_the_robot_file_is_typed_and_located():
    text = (ROBOTS / "a1.yaml").read_text().replace("    foot: FL_foot\n", "    feet: FL_foot\n")
    with pytest.raises(RobotError) as err:
        parse_robot(text, "bad.yaml")
    line = next(i for i, row in enumerate(text.splitlines(), 1) if "feet: FL_foot" in row)
    assert (line, 5, "unknown key 'feet'") in err.value.problems
    assert any("missing key 'foot'" in p[2] for p in err.value.problems)
    with pytest.raises(RobotError, match="at least one leg"):
        parse_robot(re.sub(r"(?s)legs:.*?(?=^# leg lengths)", "legs: {}\n",
                           (ROBOTS / "a1.yaml").read_text(), flags=re.M), "none.yaml")


def test_the_a1_file_is_todays_a1():
    a1 = load_robot("a1")
    assert a1.leg_names == ("FL", "FR", "RL", "RR") and a1.num_legs == 4
    assert a1.joint_names[:3] == ("FL_hip_joint", "FL_thigh_joint", "FL_calf_joint")
    env = make_env("vel", "pmfsm", num_envs=1)
    assert env.action_spec.shape[-1] == 11 and env.observation_spec["observation"].shape[-1] == 12
    assert env.robot.leg_names == a1.leg_names and env.sim.index.actuators_in_order
    assert (env.fall.min_height, env.fall.max_tilt_deg) == (0.12, 60)
    env.close()


def test_go1_actuators_are_addressed_by_name_not_order():
    """go1.xml declares its legs and servos FR FL RR RL; go1.yaml's order is FL FR RL RR.
    Each joint target must reach the servo of the joint named for it."""
    env = make_env("vel", "pmfsm", num_envs=2, robot="go1")
    sim, model = env.sim, env.sim.model
    assert env.robot.leg_names == ("FL", "FR", "RL", "RR") and not sim.index.actuators_in_order
    ctrl = np.tile(sim.index.home_qpos[sim.index.qpos_adr], (2, 1))
    ctrl[:, 1] += 0.1  # FL's hip only
    sim.step(ctrl)
    fl_thigh = model.actuator("FL_thigh").id
    assert sim.ctrl[0, fl_thigh] == pytest.approx(1.0)
    assert np.count_nonzero(np.abs(sim.ctrl[0] - 0.9) < 1e-9) == 3  # the other hips stay
    names = [model.joint(model.actuator_trnid[a, 0]).name for a in sim.index.actuator_ids]
    assert tuple(names) == env.robot.joint_names
    env.close()


@pytest.mark.parametrize("agent, obs, act", [
    ("pmfsm", 8 + 6, 15), ("pmtg", 10, 15), ("pmtg-contact", 16, 15)])
def test_sizes_follow_the_leg_count(agent, obs, act):
    gait = "hexapod_tripod" if agent == "pmfsm" else "tripod"
    env = make_env("vel", agent, num_envs=3, robot="hexapod", gait=gait)
    assert env.action_spec.shape[-1] == act == 2 * 6 + 3
    assert env.observation_spec["observation"].shape[-1] == obs
    td = env.reset()
    td["action"] = torch.zeros(3, act)
    td = env.step(td)["next"]
    assert td["observation"].shape == (3, obs) and torch.isfinite(td["observation"]).all()
    assert env.sim.foot_contact.shape == (3, 6) and env.sim.joint_pos.shape == (3, 18)
    env.close()


def _demo(capsys, *args) -> str:
    assert main(["demo", "--seconds", "10", *args]) == 0
    return capsys.readouterr().out


@pytest.mark.parametrize("args, min_speed", [
    (("--robot", "go1"), 0.2),
    (("--robot", "hexapod", "--gait", "hexapod_tripod"), 0.03),
])
def test_new_robots_walk_open_loop_on_flat_ground(capsys, args, min_speed):
    out = _demo(capsys, *args)
    speed = float(re.search(r"forward speed (-?[\d.]+) m/s, falls 0", out).group(1))
    assert speed > min_speed, out
    assert "physics blow-ups: 0" in out


def test_a_gait_robot_mismatch_is_located_in_both_files(capsys):
    assert main(["demo", "--robot", "hexapod", "--seconds", "1"]) == 1
    err = capsys.readouterr().err
    assert "the spec has 4 legs, robot 'hexapod' has 6" in err
    assert "robot 'hexapod' has no leg FL FR RL RR" in err
    assert "the spec leaves out the robot's leg L1 L2 L3 R1 R2 R3" in err
    lines = err.splitlines()
    gait_at = next(i for i, line in enumerate(lines) if "| legs FL FR RL RR" in line)
    robot_at = next(i for i, line in enumerate(lines) if re.search(r"\| legs:\s*$", line))
    assert "^^^^" in lines[gait_at + 1] and "^^^^" in lines[robot_at + 1]
    assert re.search(r"gaits/trot\.fsm:\d+:1: error\[E501 leg-binding\]", err)
    assert re.search(r"robots/hexapod\.yaml:\d+:1: error\[E501 leg-binding\]", err)
    assert "Traceback" not in err


def test_one_leg_missing_names_it(tmp_path):
    """A robot whose file lists one leg fewer than the gait: that leg is named."""
    text = (ROBOTS / "a1.yaml").read_text()
    text = re.sub(r"(?s)  RR:\n.*?(?=^# leg lengths)", "", text, flags=re.M)
    robot = tmp_path / "three.yaml"
    robot.write_text(text.replace("mjcf: a1.xml", f"mjcf: {ROBOTS / 'a1.xml'}"))
    with pytest.raises(UserError, match="robot 'a1' has no leg RR") as err:
        make_env("vel", "pmfsm", num_envs=1, robot=str(robot))
    assert "the spec has 4 legs, robot 'a1' has 3" in str(err.value)


def test_the_home_pose_is_settled_on_the_ground_and_said_once(tmp_path, capsys):
    """A home keyframe with the feet 0.131 m in the air: the trunk is lowered so that the
    lowest foot rests on the ground, and that is said once; feet above the trunk are
    refused (it cannot stand), located at `home:`."""
    from pmfsm.envs.robot import load_model
    from pmfsm.envs.robot_spec import load_robot

    xml = (ROBOTS / "a1.xml").read_text().replace('qpos="0 0 0.27 ', 'qpos="0 0 0.40 ')
    (tmp_path / "high.xml").write_text(xml)
    text = (ROBOTS / "a1.yaml").read_text().replace("mjcf: a1.xml", "mjcf: high.xml")
    (tmp_path / "high.yaml").write_text(text)
    robot = load_robot(tmp_path / "high.yaml")
    model = load_model(robot)
    load_model(robot)
    said = capsys.readouterr().err
    assert said.count("puts the lowest foot 0.131 m above the ground; the trunk is lowered") == 1
    stock = load_model("a1")
    assert model.key_qpos[0, 2] == pytest.approx(stock.key_qpos[0, 2], abs=0.031)
    (tmp_path / "flip.xml").write_text(xml.replace('qpos="0 0 0.40 1 0 0 0', 'qpos="0 0 0.40 0 1 0 0'))
    (tmp_path / "flip.yaml").write_text(text.replace("mjcf: high.xml", "mjcf: flip.xml"))
    with pytest.raises(UserError) as err:
        load_model(load_robot(tmp_path / "flip.yaml"))
    shown = err.value.render()
    assert "the feet are not below the trunk" in shown and "cannot stand" in shown
    assert re.search(r"flip\.yaml:\d+:1: error", shown) and "| home: home" in shown
