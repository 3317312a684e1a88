"""Episode draws (pmfsm.envs.randomization): velocity profiles and pushes stay within what the
task declares; the physics draws come from the numpy stream in the order the committed
evaluations used."""
from __future__ import annotations

import math

import torch

from pmfsm.envs.randomization import Scenario
from pmfsm.envs.task import load_task


def _drawn(name="train-flat", n=512, seed=3):
    task = load_task(name)
    scenario = Scenario(task, n)
    gen = torch.Generator().manual_seed(seed)
    scenario.sample(torch.ones(n, dtype=torch.bool), gen)
    return task, scenario


def test_velocity_profile_hand_computed():
    task, s = _drawn(n=3)
    s.v_max = torch.tensor([0.6, 0.8, 0.5])
    s.t_up = torch.tensor([2.0, 1.0, 4.0])
    s.t_hold = torch.tensor([10.0, 12.0, 14.0])
    s.t_down = torch.tensor([2.0, 4.0, 1.0])
    t = torch.tensor([1.0, 14.0, 19.5])
    # 0.6 * 1/2 on the ramp up; 0.8 * (17 - 14)/4 on the ramp down; 0 after 19 s
    assert torch.allclose(s.target_velocity(t), torch.tensor([0.3, 0.6, 0.0]))
    assert torch.allclose(s.target_velocity(torch.tensor([5.0, 5.0, 5.0])),
                          torch.tensor([0.6, 0.8, 0.5]))


def test_profiles_within_declared_ranges():
    task, s = _drawn()
    v = task.velocity
    assert v.v_max.min <= s.v_max.min() and s.v_max.max() <= v.v_max.max
    assert v.ramp_up.min <= s.t_up.min() and s.t_up.max() <= v.ramp_up.max
    times = torch.linspace(0, 25, 101)
    targets = torch.stack([s.target_velocity(t.expand(512)) for t in times])
    assert (targets >= 0).all() and (targets <= s.v_max + 1e-6).all()


def test_pushes_within_declared_bounds():
    task, s = _drawn()
    p = task.pushes
    used = torch.isfinite(s.push_start)
    counts = used.sum(1)
    assert counts.min() >= p.count[0] and counts.max() <= p.count[1]
    assert counts.min() < counts.max()  # the count really varies
    start, end = s.push_start[used], s.push_end[used]
    assert (start >= p.window.min).all() and (start <= p.window.max).all()
    dur = end - start
    assert (dur >= p.duration.min - 1e-6).all() and (dur <= p.duration.max + 1e-6).all()
    f = s.push_force[used]
    assert (f[:, :2].norm(dim=1) <= p.f_xy_max + 1e-5).all()
    assert (f[:, 2].abs() <= p.f_z_max + 1e-5).all()
    assert (f[:, 2] > 0).any() and (f[:, 2] < 0).any()  # up and down
    assert (s.push_force[~used] == 0).all()


def test_force_only_inside_push_windows():
    task, s = _drawn(n=2)
    s.push_start = torch.tensor([[1.0, 2.0, math.inf, math.inf, math.inf], [5.0] + [math.inf] * 4])
    s.push_end = s.push_start + torch.tensor([[0.5, 0.5, 0, 0, 0], [0.25, 0, 0, 0, 0]])
    s.push_force = torch.zeros(2, 5, 3)
    s.push_force[0, 0] = torch.tensor([3.0, 4.0, 0.0])
    s.push_force[0, 1] = torch.tensor([0.0, 0.0, -20.0])
    s.push_force[1, 0] = torch.tensor([-1.0, 0.0, 2.0])
    f = lambda a, b: s.force(torch.tensor([a, b]))  # noqa: E731
    assert torch.equal(f(0.99, 4.99), torch.zeros(2, 3))
    assert torch.equal(f(1.0, 5.0), torch.tensor([[3.0, 4.0, 0.0], [-1.0, 0.0, 2.0]]))
    assert torch.equal(f(1.5, 5.25), torch.zeros(2, 3))  # end is exclusive
    assert torch.equal(f(2.2, 5.2)[0], torch.tensor([0.0, 0.0, -20.0]))


def test_partial_sample_and_determinism():
    task = load_task("per")
    a, b = Scenario(task, 8), Scenario(task, 8)
    ga, gb = torch.Generator().manual_seed(1), torch.Generator().manual_seed(1)
    a.sample(torch.ones(8, dtype=torch.bool), ga)
    b.sample(torch.ones(8, dtype=torch.bool), gb)
    assert torch.equal(a.push_force, b.push_force) and torch.equal(a.v_max, b.v_max)
    before = a.t_hold.clone()  # (v_max is fixed at 0.6 m/s in per; the hold time is drawn)
    mask = torch.tensor([True, False] * 4)
    a.sample(mask, ga)
    assert torch.equal(a.t_hold[~mask], before[~mask])
    assert not torch.equal(a.t_hold[mask], before[mask])


def test_dropped_steps_rate():
    task = load_task("train-flat")  # drop_probability 0.05
    s = Scenario(task, 4000)
    rate = s.dropped(torch.Generator().manual_seed(0)).float().mean()
    assert 0.04 < rate < 0.06
    assert not Scenario(load_task("vel"), 100).dropped(torch.Generator()).any()


def test_physics_draws_follow_the_stream_order_of_the_committed_evals():
    """Courses first, then CoM offsets, from the numpy stream seeded off the torch one:
    the order every committed evaluation drew its episodes in. A partial reset with an
    empty mask draws nothing."""
    import numpy as np

    from pmfsm.envs import make_env
    from pmfsm.envs.terrain import sample_courses

    env = make_env("train-stairs", "pmfsm", num_envs=3, seed=4, nthread=1)
    env.reset()
    gen = torch.Generator().manual_seed(4)
    rng = np.random.default_rng(int(torch.randint(0, 2**62, (1,), generator=gen)))
    courses = sample_courses(env.task.terrain.stairs, 3, rng)
    c = env.task.randomization.com_offset_max
    assert c > 0
    np.testing.assert_array_equal(env.sim.course.height, courses.height)
    np.testing.assert_array_equal(env.sim.com_offset, rng.uniform(-c, c, (3, 3)))
    state = env.randomization.rng.bit_generator.state
    env.randomization.reset(torch.zeros(3, dtype=torch.bool))
    assert env.randomization.rng.bit_generator.state == state
