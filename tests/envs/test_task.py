"""Task files: the stock tasks load, and bad files get file:line:col diagnostics."""
from __future__ import annotations

import pytest

from pmfsm.envs.task import STOCK_TASKS, TaskError, load_task, parse_task
from pmfsm.errors import UserError

GOOD = """\
name: t
velocity:
  v_max: {min: 0.5, max: 0.9}
  ramp_up: {min: 1, max: 2}
  hold: {min: 5, max: 6}
  ramp_down: {min: 1, max: 2}
reward:
  c_tau: 0.001
"""


@pytest.mark.parametrize("name", STOCK_TASKS)
def test_stock_tasks_load(name):
    task = load_task(name)
    assert task.name == name
    assert task.max_steps == 1000  # 25 s at 40 Hz
    assert task.terrain.friction == 0.8
    assert task.robot_path().is_file()


def test_paper_bounds_in_stock_tasks():
    per, train = load_task("per"), load_task("train-flat")
    assert (per.pushes.f_xy_max, per.pushes.f_z_max) == (10.0, 20.0)
    assert (train.pushes.f_xy_max, train.pushes.f_z_max) == (10.0, 30.0)
    stairs = load_task("str").terrain.stairs
    assert stairs.max_rise == 0.05 and stairs.max_tread == 1.0
    vel = load_task("vel").velocity.v_max
    assert (vel.min, vel.max) == (0.5, 0.9)


def test_defaults_and_derived():
    task = parse_task(GOOD.replace("name: t", "name: t\ncontrol_hz: 20"))
    assert task.control_dt == 0.05 and task.max_steps == 500
    assert task.terrain.kind == "flat" and task.pushes.count == (0, 0)


def _problems(text):
    with pytest.raises(TaskError) as info:
        parse_task(text, "bad.yaml")
    return info.value.problems, info.value.render()


def test_unknown_key_points_at_the_key():
    text = GOOD.replace("  c_tau: 0.001", "  c_tau: 0.001\n  c_tua: 2")
    problems, rendered = _problems(text)
    assert problems == [(9, 3, "unknown key 'c_tua'")]
    assert "bad.yaml:9:3: error[E003 unknown-key]: unknown key 'c_tua'" in rendered
    assert " 9 |   c_tua: 2\n   |   ^" in rendered  # the line, then a caret under column 3


def test_bad_value_points_at_the_value():
    problems, rendered = _problems(GOOD.replace("max: 0.9", "max: 0.3"))
    assert problems[0][:2] == (3, 10)  # the {min.., max..} mapping of v_max
    assert "must not exceed max" in problems[0][2]
    problems, _ = _problems(GOOD + "control_hz: 33\n")
    assert problems[0][:2] == (9, 13)


def test_missing_key_points_at_its_parent():
    text = GOOD.replace("  hold: {min: 5, max: 6}\n", "")
    problems, _ = _problems(text)
    assert problems == [(3, 3, "missing key 'hold'")]  # the velocity mapping's first key


def test_yaml_syntax_and_duplicates():
    problems, _ = _problems("name: x\nvelocity: [1,\n")
    assert problems[0][0] == 3 and "invalid YAML" in problems[0][2]
    problems, _ = _problems(GOOD + "name: again\n")
    assert problems == [(9, 1, "duplicate key 'name'")]


def test_unknown_stock_name_and_missing_file(tmp_path):
    with pytest.raises(UserError, match="unknown task 'stairz'"):
        load_task("stairz")
    with pytest.raises(UserError, match="not found"):
        load_task(tmp_path / "none.yaml")


def test_push_floor_above_its_max_points_at_the_floor():
    text = GOOD + "pushes:\n  f_xy_max: 10\n  f_z_max: 20\n  f_xy_min: 12\n  f_z_min: 20\n"
    problems, rendered = _problems(text)
    assert problems == [(12, 13, "pushes.f_xy_min: f_xy_min 12 N exceeds f_xy_max 10 N")]
    assert parse_task(text.replace("f_xy_min: 12", "f_xy_min: 10")).pushes.f_z_min == 20


@pytest.mark.parametrize("seconds", ["0.001", "26"])  # under one 40 Hz step, over the episode
def test_stride_window_must_fit_a_control_step_and_the_episode(seconds):
    problems, _ = _problems(GOOD + f"metric: {{kind: velocity_error, stride_seconds: {seconds}}}\n")
    assert problems[0][:2] == (9, 9) and "between one control step (0.025 s)" in problems[0][2]
    assert parse_task(GOOD + "metric: {stride_seconds: 25}\n").metric.stride_seconds == 25
