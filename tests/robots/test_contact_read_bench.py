"""`pmfsm bench --contact-read`: the A1 with its touch sensors against the same A1 reading
foot contact from its foot geoms' contacts, both measured, one table row per terrain and N."""
from __future__ import annotations

import re

from pmfsm.cli import main


def test_the_geom_variant_reads_geom_contacts_and_the_touch_one_its_sensors():
    from pmfsm.cli.bench import _geom_contact_robot
    from pmfsm.envs.robot import RobotIndex, load_model
    from pmfsm.envs.robot_spec import load_robot

    touch = load_robot("a1")
    geoms = _geom_contact_robot(touch)
    assert RobotIndex.from_model(load_model(touch), touch).touch_only
    assert not RobotIndex.from_model(load_model(geoms), geoms).touch_only


def test_contact_read_bench_prints_both_rates_and_read_costs(capsys):
    assert main(["bench", "--contact-read", "--num-envs", "2", "--terrains", "flat",
                 "--steps", "2", "--agent", "pmfsm"]) == 0
    out = capsys.readouterr().out
    row = re.search(r"^flat\s+2\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)$", out, re.M)
    assert row, out
    touch, geoms, ratio, read_touch, read_geoms = map(float, row.groups())
    assert touch > 0 and geoms > 0 and read_touch > 0 and read_geoms > 0
    assert abs(ratio - geoms / touch) < 0.01
