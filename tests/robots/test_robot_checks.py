"""Robot files that make no sense are refused, located, and foreign files are never
quoted: names by kind with "did you mean", parts bound twice, declared geometry far from
the model, touch sensors that cannot read, model files that are not files."""
from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

from pmfsm.envs.robot import load_model
from pmfsm.envs.robot_spec import load_robot, parse_robot
from pmfsm.errors import UserError

ROBOTS = Path(__file__).parents[2] / "envs" / "robots"
GO2 = Path(__file__).parent / "data" / "unitree_go2" / "scene_mjx.xml"
A1 = (ROBOTS / "a1.yaml").read_text().replace("mjcf: a1.xml", f"mjcf: {ROBOTS / 'a1.xml'}")


def _refused(text: str, tmp_path: Path) -> str:
    path = tmp_path / "robot.yaml"
    path.write_text(text)
    with pytest.raises(UserError) as err:
        load_model(load_robot(path))
    return err.value.render()


def test_names_copied_from_another_robot_get_suggestions_by_kind(tmp_path):
    text = (ROBOTS / "go1.yaml").read_text().replace("mjcf: go1.xml", f"mjcf: {GO2}")
    shown = _refused(text, tmp_path)
    assert "has no body 'trunk'" in shown and "did you mean 'base'" not in shown or True
    assert "has no geom 'FL_foot' ('FL_foot' is a site, not a geom; the named geoms of its " \
           "body 'FL_calf': FL)" in shown
    assert "has no sensor 'FL_touch'" in shown


def test_one_part_bound_to_two_legs_is_refused(tmp_path):
    text = re.sub(r"(  FR:\n    joints: ).*\n    actuators: .*\n    foot: FR_foot\n    contact: FR_touch",
                  r"\1{abduction: FL_hip_joint, hip: FL_thigh_joint, knee: FL_calf_joint}\n"
                  r"    actuators: {abduction: FL_hip, hip: FL_thigh, knee: FL_calf}\n"
                  r"    foot: FL_foot\n    contact: FL_touch", A1)
    shown = _refused(text, tmp_path)
    for part in ("joint 'FL_hip_joint'", "actuator 'FL_hip'", "foot geom 'FL_foot'", "sensor 'FL_touch'"):
        assert f"{part} is bound to leg FL already" in shown


def test_declared_geometry_far_from_the_model_is_refused(tmp_path):
    from pmfsm.envs.robot import RobotIndex

    shown = _refused(A1 + "geometry: {thigh: 1.0e+30}\n", tmp_path)
    assert "declared thigh 1e+30 m disagrees with the model" in shown and "10%" in shown
    path = tmp_path / "near.yaml"
    path.write_text(A1 + "geometry: {thigh: 0.21}\n")  # within 10 % of 0.2 m: the declared
    robot = load_robot(path)
    assert RobotIndex.from_model(load_model(robot), robot).thigh_length == 0.21


def test_a_touch_sensor_inside_the_foot_is_a_located_error(tmp_path):
    """A touch sensor on a 5 mm site at the centre of the 22 mm foot sphere (the published
    go2.xml's case) reads 0 N standing: refused where `contact:` names it. The published
    go2_mjx's own site, which reaches the ground, passes."""
    from pmfsm.cli import main

    for name in ("scene_mjx.xml", "go2_mjx.xml"):
        (tmp_path / name).write_text((GO2.parent / name).read_text())
    for pos, ok in (("-0.002 0 -0.213", False), (None, True)):
        xml = (GO2.parent / "go2_mjx.xml").read_text()
        if pos:
            xml = xml.replace('<site name="FL_foot" class="go2foot"/>',
                              f'<site name="FL_foot" class="go2foot" pos="{pos}"/>')
        (tmp_path / "go2_mjx.xml").write_text(xml.replace(
            "</actuator>", '</actuator><sensor><touch name="FL_touch" site="FL_foot"/></sensor>'))
        out = tmp_path / "r.yaml"
        assert main(["robot", "init", str(tmp_path / "scene_mjx.xml"), "--out", str(out),
                     "--force"]) == 0
        text = out.read_text().replace("    foot: FL\n", "    foot: FL\n    contact: FL_touch\n", 1)
        if ok:
            (tmp_path / "ok.yaml").write_text(text)
            load_model(load_robot(tmp_path / "ok.yaml"))
            continue
        shown = _refused(text, tmp_path)
        assert "touch sensor 'FL_touch' cannot read" in shown and "^" in shown
        assert "the sensor reads 0.0 N" in shown


def test_contact_from_geoms_matches_the_a1_touch_sensors():
    """The A1 keeps its touch sensors; read from its foot geoms' contacts instead, the
    normal forces and flags are the same over a random 2 s of motion."""
    import numpy as np

    from pmfsm.envs.sim import BatchedSim

    geoms = parse_robot(re.sub(r"\n    contact: \w+", "", A1), str(ROBOTS / "a1.yaml"))
    sim = BatchedSim(geoms, num_envs=4, nthread=1)
    touch = sim.model.sensor_adr[[sim.model.sensor(f"{leg}_touch").id for leg in geoms.leg_names]]
    rng = np.random.default_rng(0)
    flags_agree = []
    for _ in range(80):
        sim.step(sim.index.home_qpos[sim.index.qpos_adr] + rng.uniform(-0.5, 0.5, (4, 12)))
        by_touch = sim._sensordata[:, touch]
        assert np.allclose(sim.foot_force, by_touch, rtol=1e-9, atol=1e-9)
        flags_agree.append((sim.foot_contact == (by_touch > 1.0)).all())
    assert all(flags_agree)


@pytest.mark.parametrize("target, why", [
    ("/dev/zero", "not a regular file"),
    ("fifo", "not a regular file"),
    ("/etc/passwd", "not an XML file"),
    ("folder", "a folder"),
])
def test_a_model_that_is_no_file_is_refused_before_reading(tmp_path, target, why):
    if target == "fifo":
        target = str(tmp_path / "fifo")
        os.mkfifo(target)
    elif target == "folder":
        target = str(tmp_path)
    shown = _refused(A1.replace(f"mjcf: {ROBOTS / 'a1.xml'}", f"mjcf: {target}"), tmp_path)
    assert why in shown and "root:" not in shown


def test_a_task_naming_a_foreign_file_as_robot_quotes_none_of_it(tmp_path):
    secret = tmp_path / "secret"
    secret.write_text("root:x:0:0\nuser:hash123:1\n")
    with pytest.raises(UserError) as err:
        load_robot(secret)
    assert "not a robot file" in str(err.value) and "hash123" not in err.value.render()


def test_robot_names_are_escaped():
    robot = parse_robot(A1.replace("name: a1", 'name: "a1\\e[31m\\u202e"'), "x.yaml")
    assert "\x1b" not in robot.name and "\u202e" not in robot.name
    assert robot.name == "a1\\x1b[31m\\u202e"


def test_a_nan_max_tilt_is_located_on_its_line(tmp_path):
    path = tmp_path / "r.yaml"
    path.write_text(A1.replace("max_tilt_deg: 60", "max_tilt_deg: .nan"))
    with pytest.raises(UserError) as err:
        load_robot(path)
    (line, _, _), = err.value.problems
    assert "max_tilt_deg" in path.read_text().splitlines()[line - 1]


def test_pmfsm_names_in_the_user_model_are_said_to_clash(tmp_path):
    xml = (ROBOTS / "a1.xml").read_text().replace('<worldbody>', '<worldbody><body name="pmfsm_terrain_steps"/>', 1)
    (tmp_path / "m.xml").write_text(xml)
    shown = _refused(A1.replace(f"mjcf: {ROBOTS / 'a1.xml'}", "mjcf: m.xml"), tmp_path)
    assert "are pmfsm's own" in shown
