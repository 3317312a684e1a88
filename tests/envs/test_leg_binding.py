"""Gait legs bind to the robot's legs by name (or a task's leg_map), never by column; task
files find their robot when copied elsewhere; a bad robot file is one clear error."""
from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest
import torch

from pmfsm.envs import load_task, make_env
from pmfsm.errors import UserError

REPO = Path(__file__).resolve().parents[2]
TROT = (REPO / "gaits" / "trot.fsm").read_text()
PACE = (REPO / "gaits" / "pace.fsm").read_text()


def _permuted(text: str, legs: str, rows: list[str], tmp_path: Path, name: str) -> Path:
    """The gait `text` with another `legs` line and matrix rows (the columns permuted)."""
    head, rest = text.split("matrix {", 1)
    body, tail = rest.split("}", 1)
    old_legs = next(line for line in head.splitlines() if line.startswith("legs "))
    head = head.replace(old_legs, f"legs {legs}")
    path = tmp_path / name
    path.write_text(head + "matrix {\n" + "".join(f"    {r}\n" for r in rows) + "}" + tail)
    return path


def _trajectory(gait, task="vel", steps=30, agent="pmfsm") -> torch.Tensor:
    env = make_env(task, agent, num_envs=2, seed=5, gait=gait)
    td = env.reset()
    out = []
    for k in range(steps):
        td["action"] = torch.full((2, 11), 0.3 * ((k % 3) - 1))  # some modulation and feedback
        td = env.step(td)["next"]
        out.append(torch.cat([td["observation"], torch.as_tensor(env.sim.qpos)], -1))
    env.close()
    return torch.stack(out)


def test_permuted_legs_and_columns_walk_exactly_alike(tmp_path):
    same = _permuted(TROT, "RR FL RL FR", ["T T S S", "S S T T"], tmp_path, "trot_perm.fsm")
    assert torch.equal(_trajectory(same), _trajectory(REPO / "gaits" / "trot.fsm"))


def test_a_pace_by_names_is_a_pace_not_a_bound(tmp_path):
    # the pace's lateral pairs (FL+RL, FR+RR) written in the order FL RL FR RR
    by_names = _permuted(PACE, "FL RL FR RR", ["T T S S", "S S T T"], tmp_path, "pace2.fsm")
    pace = _trajectory(REPO / "gaits" / "pace.fsm")
    assert torch.equal(_trajectory(by_names), pace)


def test_legs_the_robot_does_not_have_are_refused(tmp_path):
    foreign = _permuted(TROT, "LF RF LH RH", ["T S S T", "S T T S"], tmp_path, "trot_lf.fsm")
    with pytest.raises(UserError, match="the gait's legs LF RF LH RH are not the robot's legs "
                                        "FL FR RL RR") as err:
        make_env("vel", "pmfsm", num_envs=1, gait=foreign)
    assert "leg_map" in err.value.hint


def _task_copy(tmp_path: Path, extra: str = "", robot: str | None = None, stock="vel") -> Path:
    text = (REPO / "envs" / f"{stock}.yaml").read_text()
    if robot is not None:
        text = re.sub(r"(?m)^robot: .*$", f"robot: {robot}", text)
    path = tmp_path / "elsewhere" / f"{stock}.yaml"
    path.parent.mkdir(exist_ok=True)
    path.write_text(text + extra)
    return path


def test_a_task_leg_map_binds_foreign_leg_names(tmp_path):
    foreign = _permuted(TROT, "LF RF LH RH", ["T S S T", "S T T S"], tmp_path, "trot_lf.fsm")
    task = _task_copy(tmp_path, "leg_map: {LF: FL, RF: FR, LH: RL, RH: RR}\n")
    assert torch.equal(_trajectory(foreign, task=str(task)),
                       _trajectory(REPO / "gaits" / "trot.fsm", task=str(task)))
    bad = _task_copy(tmp_path, "leg_map: {LF: FL, RF: FL, LH: RL, RH: RR}\n")
    with pytest.raises(UserError, match="leg_map must map each leg onto a different robot leg"):
        load_task(bad)


def test_the_tg_agents_bind_by_name_too(tmp_path):
    text = (REPO / "gaits" / "tg" / "trot.yaml").read_text()
    swapped = tmp_path / "tg.yaml"
    swapped.write_text(text.replace("legs: [FL, FR, RL, RR]", "legs: [RR, RL, FR, FL]"))
    assert torch.equal(_trajectory(swapped, agent="pmtg"),
                       _trajectory(REPO / "gaits" / "tg" / "trot.yaml", agent="pmtg"))


A1_FILE = (REPO / "envs" / "robots" / "a1.yaml").resolve()


@pytest.mark.parametrize("stock", ["train-flat", "str"])
def test_a_task_copied_elsewhere_finds_the_stock_robot(tmp_path, stock):
    copy = _task_copy(tmp_path, stock=stock)
    assert load_task(copy).robot_path() == A1_FILE
    make_env(str(copy), "pmfsm", num_envs=1).close()
    # the MJCF path tasks named before robot files stands for the robot file beside it
    old_style = _task_copy(tmp_path, robot="robots/a1.xml", stock=stock)
    assert load_task(old_style).robot_path() == A1_FILE


def test_a_robot_beside_the_task_wins(tmp_path):
    copy = _task_copy(tmp_path, robot="robots/a1.yaml")
    (copy.parent / "robots").mkdir()
    for name in ("a1.yaml", "a1.xml"):
        shutil.copy(REPO / "envs" / "robots" / name, copy.parent / "robots" / name)
    assert load_task(copy).robot_path() == (copy.parent / "robots" / "a1.yaml").resolve()


def test_a_missing_robot_names_every_path_tried(tmp_path):
    copy = _task_copy(tmp_path, robot="robots/b2.yaml")
    with pytest.raises(UserError) as err:
        load_task(copy).robot_path()
    assert str(copy.parent / "robots" / "b2.yaml") in err.value.message
    assert str(REPO / "envs" / "robots" / "b2.yaml") in err.value.message
    with pytest.raises(UserError, match="unknown robot model 'b2'"):
        load_task(_task_copy(tmp_path, robot="b2")).robot_path()


@pytest.mark.parametrize("content, message", [
    (None, "a folder"),
    ("<mujoco><worldbody>", "not an XML file .* not an MJCF model"),
    ("not xml at all", "not an XML file .* not an MJCF model"),
    ("<mujoco><worldbody><geom name='floor' type='plane' size='1 1 1'/><body name='box'>"
     "<freejoint/><geom size='.1'/></body></worldbody></mujoco>",
     "has no joint 'FL_hip_joint'"),
])
def test_a_bad_robot_model_is_a_located_error(tmp_path, content, message):
    """The robot file names an MJCF that is no model, or not this robot: the error points
    at the robot file's line that names the missing part."""
    robot = tmp_path / "elsewhere" / "robot.xml"
    robot.parent.mkdir(exist_ok=True)
    if content is None:
        robot.mkdir()
    else:
        robot.write_text(content)
    robot_yaml = robot.with_suffix(".yaml")
    robot_yaml.write_text(A1_FILE.read_text().replace("mjcf: a1.xml", "mjcf: robot.xml"))
    task = _task_copy(tmp_path, robot=str(robot_yaml))
    with pytest.raises(UserError, match=message) as err:
        make_env(str(task), "pmfsm", num_envs=1)
    shown = err.value.render()
    assert f"{robot_yaml}:" in shown and "^" in shown
    if "joint" in message:  # every missing part at its line: the trunk, FL's joints, ...
        lines = shown.splitlines()
        at = next(i for i, line in enumerate(lines) if "| " in line and "FL_hip_joint" in line)
        assert "^" in lines[at + 1] and "has no body 'trunk'" in shown
    else:  # the mjcf line
        assert str(robot) in shown and "mjcf: robot.xml" in shown.splitlines()[1]
