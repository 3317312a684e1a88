"""ActionMap: raw policy outputs to (f, A, h) and joint feedback, and the composition."""
from __future__ import annotations

import pytest
import torch

import runtime_fixtures as F
from pmfsm.dsl.compiled import Range
from pmfsm.runtime import ActionMap

MODULATION = {"f": Range(1.0, 3.0), "A": Range(0.0, 0.5), "h": Range(0.02, 0.10)}


def test_split_maps_raw_actions_onto_the_declared_ranges_and_feedback_scale():
    am = ActionMap(MODULATION, 0.2, F.kinematics())
    raw = torch.zeros(3, 11)
    raw[0, :3] = torch.tensor([-1.0, -1.0, -1.0])
    raw[1, :3] = torch.tensor([1.0, 1.0, 1.0])
    raw[2, :3] = torch.tensor([0.0, 0.5, 7.0])  # out of [-1, 1]: clamped
    raw[2, 3:] = torch.tensor([0.5, -0.5, 1.0, -1.0, 0.1, 0.2, 0.3, 2.0])
    rho, u_fb = am.split(raw)
    assert rho[0].tolist() == pytest.approx([1.0, 0.0, 0.02])
    assert rho[1].tolist() == pytest.approx([3.0, 0.5, 0.10])
    assert rho[2].tolist() == pytest.approx([2.0, 0.375, 0.10])
    # per leg (hip, knee), abduction feedback 0, scale 0.2 rad
    expected = [[0, 0.1, -0.1], [0, 0.2, -0.2], [0, 0.02, 0.04], [0, 0.06, 0.2]]
    assert torch.allclose(u_fb[2], torch.tensor(expected), atol=1e-6)


def test_compose_adds_feedback_and_clips_to_the_joint_limits():
    am = ActionMap({"f": (1, 3), "A": (0, 0.5), "h": (0.0, 0.1)}, 0.2, F.kinematics())
    prior = F.kinematics().nominal.unsqueeze(0).clone()
    prior[0, 0, 2] = -2.6  # near the knee's lower limit -2.69653
    u_fb = torch.zeros(1, 4, 3)
    u_fb[0, 0, 2] = -0.2
    u_fb[0, 1, 1] = 0.15
    u = am.compose(prior, u_fb)
    assert u[0, 0, 2].item() == pytest.approx(-2.69653)
    assert u[0, 1, 1].item() == pytest.approx(1.05)
    assert u[0, 2].tolist() == pytest.approx([0.0, 0.9, -1.8])


def test_wrong_action_width_is_refused():
    am = ActionMap(MODULATION, 0.2, F.kinematics())
    with pytest.raises(ValueError, match="11"):
        am.split(torch.zeros(2, 9))
