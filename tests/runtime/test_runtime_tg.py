"""The PMTG trajectory generator against its equations (../shared/reference/pmtg.md),
worked out by hand, and its spec files."""
from __future__ import annotations

import math
from pathlib import Path

import pytest
import torch

import runtime_fixtures as F
from pmfsm.errors import UserError
from pmfsm.runtime import TrajectoryGenerator, load_tg_spec, offsets_from_gait

REPO = Path(__file__).resolve().parents[2]
DT = 0.025
OFFSETS = {"FL": 0.0, "FR": 0.5, "RL": 0.5, "RR": 0.0}


def spec(**overrides):
    data = {
        "name": "test", "legs": list(F.QUAD), "offsets": dict(OFFSETS),
        "modulation": {"f": {"min": 1.0, "max": 3.0}, "A": {"min": 0.0, "max": 0.6},
                       "h": {"min": -0.2, "max": 0.2}},
        "feedback_scale": 0.2,
    }
    data.update(overrides)
    return data


def expected_targets(phi, A, h, offsets=OFFSETS, alpha=0.5, a_st=-0.02, a_sw=0.9):
    out = []
    for leg in F.QUAD:
        p = (phi + 2 * math.pi * offsets[leg]) % (2 * math.pi)
        s = A * (0.0 + alpha * math.cos(p))
        e = h + A * (a_st if p < math.pi else a_sw) * math.sin(p)
        out.append([0.0, F.HIP0 - s - 0.5 * e, F.KNEE0 + e])
    return out


def test_phase_advances_by_two_pi_f_dt_and_targets_follow_the_equations():
    tg = TrajectoryGenerator(spec(), 2, DT, F.kinematics())
    rho = torch.tensor([[2.0, 0.4, 0.1], [1.0, 0.2, -0.1]])
    for k in range(1, 31):
        out = tg.step(rho, None, None)
        for i, (f, A, h) in enumerate(rho.tolist()):
            phi = (2 * math.pi * f * DT * k) % (2 * math.pi)
            assert out.features["phase"][i].tolist() == pytest.approx([math.cos(phi), math.sin(phi)], abs=1e-4)
            assert torch.allclose(out.targets[i], torch.tensor(expected_targets(phi, A, h)), atol=1e-4)


def test_swing_stance_ratio_changes_the_phase_speed_per_half():
    tg = TrajectoryGenerator(spec(swing_stance_ratio=2.0), 1, DT, F.kinematics())
    f = 2.0
    # stance half: 2π f (r+1)/(2r) = 2π·2·0.75 rad/s; swing half: 2π f (r+1)/2 = 2π·2·1.5
    phi = 0.0
    for _ in range(12):
        out = tg.step(torch.tensor([[f, 0.0, 0.0]]))
        rate = 2 * math.pi * f * (0.75 if phi < math.pi else 1.5)
        phi = (phi + rate * DT) % (2 * math.pi)
        assert math.atan2(out.features["phase"][0, 1].item(), out.features["phase"][0, 0].item()) % (
            2 * math.pi) == pytest.approx(phi, abs=1e-4)


def test_reset_by_mask_and_initial_features():
    tg = TrajectoryGenerator(spec(), 2, DT, F.kinematics())
    assert tg.initial_features()["phase"].tolist() == [[1.0, 0.0], [1.0, 0.0]]
    for _ in range(5):
        tg.step(torch.tensor([[2.0, 0.4, 0.1]] * 2))
    before = tg.observe().features["phase"][1].clone()
    tg.reset(torch.tensor([True, False]))
    out = tg.observe()
    assert out.features["phase"][0].tolist() == [1.0, 0.0]
    assert torch.equal(out.features["phase"][1], before)
    assert torch.allclose(out.targets[0], torch.tensor(expected_targets(0.0, 0.0, 0.0)), atol=1e-6)


def test_stock_tg_specs_load_and_offsets_come_from_data():
    trot = load_tg_spec(REPO / "gaits" / "tg" / "trot.yaml")
    assert trot.offsets == OFFSETS
    walk = load_tg_spec(REPO / "gaits" / "tg" / "walk.yaml")
    assert walk.offsets == {"FL": 0.0, "FR": 0.5, "RL": 0.25, "RR": 0.75}
    assert (trot.modulation["f"].min, trot.modulation["f"].max) == (1.0, 3.0)


def test_offsets_from_a_gait_matrix():
    assert offsets_from_gait(F.trot()) == OFFSETS
    assert offsets_from_gait(F.crawl()) == {"FL": 0.0, "RR": 0.25, "FR": 0.5, "RL": 0.75}
    from_gait = load_tg_spec(REPO / "gaits" / "tg" / "from-gait.yaml")
    tg = TrajectoryGenerator(from_gait, 1, DT, F.kinematics(), gait=F.crawl())
    out = tg.step(torch.tensor([[2.0, 0.4, 0.1]]))
    phi = 2 * math.pi * 2.0 * DT
    crawl = {"FL": 0.0, "RR": 0.25, "FR": 0.5, "RL": 0.75}
    assert torch.allclose(out.targets[0], torch.tensor(expected_targets(phi, 0.4, 0.1, crawl)), atol=1e-4)
    with pytest.raises(UserError, match="offsets from a gait"):
        TrajectoryGenerator(from_gait, 1, DT, F.kinematics())


def test_bad_tg_specs_are_user_errors_with_a_location(tmp_path):
    bad = tmp_path / "bad.yaml"
    text = (REPO / "gaits" / "tg" / "trot.yaml").read_text().replace("alpha: 0.5", "alpah: 0.5")
    bad.write_text(text)
    with pytest.raises(UserError) as err:
        load_tg_spec(bad)
    line = next(i for i, l in enumerate(text.splitlines(), 1) if l.startswith("alpah"))
    assert f"bad.yaml:{line}:1" in err.value.render() and "alpah" in err.value.render()
    bad.write_text("name: [unclosed\n")
    with pytest.raises(UserError, match="invalid YAML"):
        load_tg_spec(bad)
    with pytest.raises(UserError, match="not found"):
        load_tg_spec(tmp_path / "missing.yaml")
    bad.write_text(text.replace("min: 1.0, max: 3.0", "min: 3.0, max: 1.0"))
    with pytest.raises(UserError, match="modulation.f"):
        load_tg_spec(bad)
