"""The stairs generator stays within its declared bounds, and the boxes it writes are
the surfaces the robots stand on."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import hold_home
from pmfsm.envs.task import StairsSpec
from pmfsm.envs.terrain import box_geometry, num_boxes, sample_courses


def check_course_bounds(spec: StairsSpec, courses) -> None:
    n, b = courses.active.shape
    assert b == num_boxes(spec)
    for i in range(n):  # test code: per-course checks are fine here
        act = courses.active[i]
        x0, x1, h = courses.x0[i][act], courses.x1[i][act], courses.height[i][act]
        steps, final = slice(0, len(h) - 1), len(h) - 1
        assert act[-1], "the final flat is always present (last slot)"
        # contiguous, in order, starting where the run-up ends
        start = x0[0]
        assert start == pytest.approx(spec.flat_before)
        np.testing.assert_allclose(x0[1:], x1[:-1], atol=1e-9)
        treads = (x1 - x0)[steps]
        assert np.all(treads >= spec.min_tread - 1e-9) and np.all(treads <= spec.max_tread + 1e-9)
        assert x1[final - 1 if final else 0] <= spec.flat_before + spec.zone_length + 1e-9 or final == 0
        # final flat: to the course's end, at least flat_after long
        assert x1[final] == pytest.approx(spec.length)
        assert x1[final] - x0[final] >= spec.flat_after - 1e-9
        # heights: never below the floor; neighbours (floor first) differ by <= max_rise
        assert np.all(h >= 0)
        profile = np.concatenate([[0.0], h])
        assert np.all(np.abs(np.diff(profile)) <= spec.max_rise + 1e-12)
        assert h[final] == (h[final - 1] if final else 0.0)


def test_stock_course_bounds_for_many_seeds():
    spec = StairsSpec()
    for seed in range(200):
        check_course_bounds(spec, sample_courses(spec, 8, np.random.default_rng(seed)))


@settings(max_examples=60, deadline=None)
@given(
    flat_before=st.floats(0.01, 5.0),
    zone=st.floats(0.01, 12.0),
    max_rise=st.just(0.0) | st.floats(1e-4, 0.1),  # a task value fits a float32
    min_tread=st.floats(0.05, 1.0),
    extra=st.floats(0.0, 1.0),
    flat_after=st.floats(0.01, 5.0),
    seed=st.integers(0, 2**31),
)
def test_course_bounds_for_any_spec(flat_before, zone, max_rise, min_tread, extra, flat_after, seed):
    spec = StairsSpec(flat_before=flat_before, zone_length=zone, max_rise=max_rise, min_tread=min_tread,
                      max_tread=min_tread + extra, flat_after=flat_after, width=3.0)
    check_course_bounds(spec, sample_courses(spec, 4, np.random.default_rng(seed)))


def test_steps_go_both_up_and_down():
    c = sample_courses(StairsSpec(), 64, np.random.default_rng(0))
    d = np.diff(np.where(c.active, c.height, np.nan), axis=1)
    assert np.nanmax(d) > 0.02 and np.nanmin(d) < -0.02


def test_height_at_and_box_geometry_agree():
    spec = StairsSpec(flat_before=1.0, zone_length=2.0, min_tread=0.5, max_tread=0.5, flat_after=1.0,
                      width=4.0)
    c = sample_courses(spec, 1, np.random.default_rng(3))  # 4 steps of 0.5 m, then a 1 m flat
    h = c.height[0]
    x = np.array([[0.5, 1.25, 1.75, 2.25, 2.75, 3.5, 4.5]])
    expected = [0.0, h[0], h[1], h[2], h[3], h[3], 0.0]  # run-up, 4 steps, final flat, past the end
    np.testing.assert_allclose(c.height_at(x)[0], expected)
    centre, size = box_geometry(c, spec.width)
    top = centre[0, :, 2] + size[0, :, 2]
    np.testing.assert_allclose(top[c.active[0]], h[c.active[0]])
    np.testing.assert_allclose((centre - size)[0, c.active[0], 0], c.x0[0, c.active[0]])


def test_robots_stand_on_their_own_steps(stairs_sim):
    """Each robot, placed over a step of its own course, settles at that step's height plus
    its standing height; robots reset flat stand on the floor."""
    sim = stairs_sim
    rng = np.random.default_rng(5)
    sim.reset(np.array([True, True, True, False]), sample_courses(sim.terrain, 3, rng))
    sim.reset(np.array([False, False, False, True]))  # flat
    assert not sim.course.active[3].any()
    # middle of the highest step of robots 0-2 that the robot fits on (tread >= 0.6 m: the
    # feet are 0.37 m apart along x); the last robot: x = 6 m on flat ground
    wide = sim.course.active & (sim.course.x1 - sim.course.x0 >= 0.6)
    heights = np.where(wide, sim.course.height, -1.0)
    j = heights.argmax(axis=1)
    rows = np.arange(4)
    x = 0.5 * (sim.course.x0[rows, j] + sim.course.x1[rows, j])
    x[3] = 6.0
    ground = sim.course.height_at(x)
    assert np.all(ground[:3] > 0.04) and ground[3] == 0.0
    sim.qpos[:, 0] = x
    sim.qpos[:, 2] = ground + 0.28
    sim.forward()
    assert not hold_home(sim, 1.0).any()
    np.testing.assert_allclose(sim.base_pos[:, 2] - ground, 0.2587, atol=0.004)
    assert sim.foot_contact.all()
    np.testing.assert_allclose(sim.foot_pos[:, :, 2], np.repeat(ground[:, None], 4, 1) + 0.02, atol=0.003)
