"""What the layer reads from the model: indices, kinematics, timing; offscreen rendering."""
from __future__ import annotations

import math

import numpy as np
import pytest

from pmfsm.envs.robot import load_model
from pmfsm.envs.robot_spec import load_robot

LEG_NAMES = load_robot("a1").leg_names  # FL FR RL RR, from envs/robots/a1.yaml
from pmfsm.envs.sim import BatchedSim


def test_model_figures_match_the_published_a1():
    m = load_model()
    assert m.opt.timestep == 0.005
    assert m.body_subtreemass[m.body("trunk").id] == pytest.approx(12.453, abs=1e-6)
    for leg in LEG_NAMES:
        a = m.actuator(f"{leg}_calf")
        assert a.gainprm[0] == 100 and tuple(a.forcerange) == (-33.5, 33.5)
        assert tuple(a.ctrlrange) == tuple(m.joint(f"{leg}_calf_joint").range)
        j = m.joint(f"{leg}_thigh_joint")
        assert (j.damping[0], j.armature[0], j.frictionloss[0]) == (2, 0.01, 0.2)
        assert m.joint(f"{leg}_hip_joint").damping[0] == 1
        assert m.geom(f"{leg}_foot").friction[0] == 0.8
    assert m.geom("floor").friction[0] == 0.8
    # only the feet and the trunk collide (with the world)
    colliding = {m.geom(i).name for i in range(m.ngeom) if m.geom_contype[i]}
    assert colliding == {"trunk", *(f"{leg}_foot" for leg in LEG_NAMES)}


def test_kinematics_from_the_model(flat_sim):
    k = flat_sim.kinematics
    assert (k.thigh, k.calf) == (0.2, 0.2)
    np.testing.assert_allclose(k.nominal.numpy(), np.tile([0.0, 0.9, -1.8], (4, 1)), atol=1e-7)
    np.testing.assert_allclose(k.lower.numpy()[:, 2], -2.69653, atol=1e-6)
    np.testing.assert_allclose(k.upper.numpy()[:, 1], 4.18879, atol=1e-6)
    assert float(k.nominal_depth()[0]) == pytest.approx(0.4 * math.cos(0.9), abs=1e-6)


@pytest.mark.parametrize("control_dt, substeps", [(0.025, 5), (0.05, 10)])  # 40 Hz and 20 Hz
def test_control_rate_sets_the_substeps(control_dt, substeps):
    sim = BatchedSim(num_envs=2, control_dt=control_dt, nthread=1)
    assert sim.substeps == substeps
    sim.step(np.tile(sim.index.home_ctrl, (2, 1)))
    sim.step(np.tile(sim.index.home_ctrl, (2, 1)))
    np.testing.assert_allclose(sim.time, 2 * control_dt)


def test_control_dt_must_be_a_multiple_of_physics_dt():
    with pytest.raises(ValueError, match="whole multiple"):
        BatchedSim(num_envs=1, control_dt=0.012)


def test_same_result_at_any_thread_count():
    states = []
    for nthread in (1, 2):
        sim = BatchedSim(num_envs=6, nthread=nthread)
        for k in range(10):
            sim.step(sim.index.home_ctrl + 0.2 * np.sin(np.arange(6)[:, None] + 0.3 * k))
        states.append(sim.state.copy())
    np.testing.assert_array_equal(states[0], states[1])


def test_render_gives_an_image(stairs_sim):
    try:
        img = stairs_sim.render(1, width=64, height=48)
    except RuntimeError as exc:  # no OpenGL platform on this machine
        pytest.skip(str(exc))
    assert img.shape == (48, 64, 3) and img.dtype == np.uint8 and img.std() > 0
