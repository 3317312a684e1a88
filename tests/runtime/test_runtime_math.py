"""Interpolation gain, ideal cycle steps, pose expressions and leg kinematics against
values worked out by hand (math module, not the code under test)."""
from __future__ import annotations

import math

import pytest
import torch

import runtime_fixtures as F
from pmfsm.runtime.expr import ExprBank
from pmfsm.runtime.interpolation import gain, ideal_cycle_steps, inverse_steps


@pytest.mark.parametrize(
    "f, dt, T",
    [(2.0, 0.025, 20), (2.5, 0.025, 16), (1.5, 0.025, 27), (3.0, 0.025, 14), (1.0, 0.01, 100)],
)
def test_ideal_cycle_steps_is_the_ceiling_of_one_over_f_dt(f, dt, T):
    # 1/(2·0.025) = 20 exactly; 1/(1.5·0.025) = 26.67 -> 27; 1/(3·0.025) = 13.33 -> 14
    assert ideal_cycle_steps(torch.tensor([f]), dt).tolist() == [float(T)]


@pytest.mark.parametrize(
    "T, d, n",
    [(20, 0.34, 7), (20, 0.16, 3), (20, 0.5, 10), (16, 0.34, 5), (27, 0.16, 4), (2, 0.16, 1)],
)
def test_interpolation_steps_round_T_times_d(T, d, n):
    # n = max(1, floor(T·d + 0.5)): 6.8 -> 7, 3.2 -> 3, 5.44 -> 5, 4.32 -> 4, 0.32 -> 1
    inv_n = inverse_steps(torch.tensor([[float(T)]]), torch.tensor([d]))
    assert inv_n.item() == pytest.approx(1.0 / n)


@pytest.mark.parametrize(
    "distance, n, K",
    [
        (0.2, 7, 1 - 0.25 ** (1 / 7)),  # 0.17966
        (0.5, 7, 1 - 0.1 ** (1 / 7)),  # 0.28031
        (0.3, 3, 1 - (1 / 6) ** (1 / 3)),  # 0.44968
        (0.1, 1, 0.5),  # one step: K = 1 - δ/Δe
    ],
)
def test_gain_matches_the_paper_formula(distance, n, K):
    k = gain(torch.tensor([distance]), torch.tensor([1.0 / n]), 0.05)
    assert k.item() == pytest.approx(K, rel=1e-5)
    # after n steps of p <- p + K (e - p) from Δe away, the residual is exactly δ
    assert distance * (1 - k.item()) ** n == pytest.approx(0.05, rel=1e-4)


def test_gain_is_one_within_tolerance_and_for_no_motion():
    k = gain(torch.tensor([0.0, 0.03, 0.05, 0.0500001]), torch.full((4,), 1 / 7), 0.05)
    assert k[:3].tolist() == [1.0, 1.0, 1.0]
    assert 0.0 < k[3].item() < 1e-5  # just above δ: a tiny gain, never negative


def test_expression_bank_evaluates_affine_and_nonlinear_expressions():
    A, h, f = ["var", "A"], ["var", "h"], ["var", "f"]
    exprs = [
        ["sub", ["num", 0.9], ["mul", ["num", 1.5], A]],  # affine
        ["call", "max", [A, ["num", 0.25]]],
        ["pow", h, ["num", 2.0]],
        ["num", -0.02],
        ["call", "sin", [["mul", f, ["num", 0.5]]]],
        ["div", ["num", 1.0], f],  # not affine: division by a variable
        ["neg", ["add", h, ["num", 0.5]]],
        ["call", "clip", [A, ["num", 0.0], ["num", 0.3]]],
        ["sub", ["num", 0.9], ["mul", ["num", 0.5], A]],  # same skeleton as the first
        ["call", "sqrt", [["call", "abs", [["sub", h, A]]]]],
    ]
    rho = torch.tensor([[2.0, 0.2, 0.05], [1.0, 0.4, 0.09]])
    out = ExprBank(exprs)(rho)
    for row, (fv, Av, hv) in enumerate(rho.tolist()):
        expected = [
            0.9 - 1.5 * Av, max(Av, 0.25), hv**2, -0.02, math.sin(fv * 0.5), 1.0 / fv,
            -(hv + 0.5), min(max(Av, 0.0), 0.3), 0.9 - 0.5 * Av, math.sqrt(abs(hv - Av)),
        ]
        assert out[row].tolist() == pytest.approx(expected, rel=1e-6)


def test_expression_bank_rejects_unknown_nodes():
    with pytest.raises(ValueError, match="unknown variable"):
        ExprBank([["var", "g"]])
    with pytest.raises(ValueError, match="unknown function"):
        ExprBank([["call", "tan", [["num", 1.0]]]])
    with pytest.raises(ValueError, match="operator"):
        ExprBank([["mod", ["num", 1.0], ["num", 2.0]]])


def test_leg_kinematics_solves_the_knee_for_a_lift():
    kin = F.kinematics()
    depth = kin.nominal_depth()
    assert depth.tolist() == pytest.approx([0.4 * math.cos(0.9)] * 4, rel=1e-6)
    hip = torch.tensor([0.9, 0.7, 1.1])
    lift = torch.tensor([0.0, 0.05, 0.03])
    knee = kin.knee_for_lift(hip, lift, depth[:3])
    expected = [F.knee_for_lift(t, l) for t, l in zip(hip.tolist(), lift.tolist())]
    assert expected[0] == pytest.approx(-1.8, abs=1e-9)  # the home pose
    assert knee.tolist() == pytest.approx(expected, abs=1e-5)
    # and forward kinematics puts the foot at the lift asked for
    z = kin.foot_z(hip, knee)
    assert (z + depth[:3]).tolist() == pytest.approx(lift.tolist(), abs=1e-5)
