"""FSMExecutor on hand-written gaits: transitions, timeouts, interpolation, resets and
batches, checked against values computed by hand (runtime_fixtures)."""
from __future__ import annotations

import pytest
import torch

import runtime_fixtures as F
from pmfsm.errors import UserError
from pmfsm.runtime import FSMExecutor

DT = 0.025  # 40 Hz; f = 2 Hz -> T = 20; n = 7 (s1), 3 (s2), 10 (s3)
A, H = 0.2, 0.05
NOM = (F.HIP0, F.KNEE0)


def make(compiled=None, n=1):
    return FSMExecutor(compiled or F.trot(), n, DT, F.kinematics(len((compiled or F.trot()).legs)))


def state_names(ex, out):
    return [ex.state_names[i] for i in out.features["state"].tolist()]


def test_trot_walks_through_its_four_states_when_fed_what_it_expects():
    ex = make()
    ext, ret = F.ext_target(A, H), F.ret_target(A)
    air_fl_rr, air_fr_rl = F.contacts(False, True, True, False), F.contacts(True, False, False, True)
    standing = F.contacts(True, True, True, True)
    out = ex.step(F.rho(), standing, F.joints([NOM] * 4))  # nothing reached yet after a reset
    assert state_names(ex, out) == ["0.extension"]
    assert out.features["leg_states"].tolist() == [[0, 2, 2, 0]]
    out = ex.step(F.rho(), air_fl_rr, F.joints([ext, None, None, ext]))  # FL, RR at s1 targets
    assert state_names(ex, out) == ["0.retraction"]
    assert out.features["leg_states"].tolist() == [[1, 2, 2, 1]]
    out = ex.step(F.rho(), standing, F.joints([ret, None, None, ret]))  # FL, RR touch down
    assert state_names(ex, out) == ["1.extension"]
    assert out.features["leg_states"].tolist() == [[2, 0, 0, 2]]
    out = ex.step(F.rho(), air_fr_rl, F.joints([None, ext, ext, None]))
    assert state_names(ex, out) == ["1.retraction"]
    assert out.features["leg_states"].tolist() == [[2, 1, 1, 2]]
    out = ex.step(F.rho(), standing, F.joints([None, ret, ret, None]))
    assert state_names(ex, out) == ["0.extension"]
    assert out.features["reflex"].tolist() == [[0.0]]


def test_trot_stays_put_when_targets_are_not_reached_or_legs_do_not_touch_down():
    ex = make()
    ext = F.ext_target(A, H)
    for _ in range(10):  # joints held at home: the s1 hip target 0.7 is 0.2 rad away
        out = ex.step(F.rho(), F.contacts(False, True, True, False), F.joints([NOM] * 4))
        assert state_names(ex, out) == ["0.extension"]
    # one swing leg at its targets is not enough: both must be
    out = ex.step(F.rho(), F.contacts(False, True, True, False), F.joints([ext, None, None, NOM]))
    assert state_names(ex, out) == ["0.extension"]
    out = ex.step(F.rho(), F.contacts(False, True, True, False), F.joints([ext, None, None, ext]))
    assert state_names(ex, out) == ["0.retraction"]
    for _ in range(5):  # only one swing leg in contact: the retraction goes on
        out = ex.step(F.rho(), F.contacts(True, True, True, False), F.joints([NOM] * 4))
        assert state_names(ex, out) == ["0.retraction"]


def test_timeout_advances_after_timeout_times_T_times_d_steps():
    ex = make()  # timeout 2: extension 2·20·0.34 = 13.6 steps, retraction 2·20·0.16 = 6.4
    blocked = (F.rho(), F.contacts(False, True, True, False), F.joints([NOM] * 4))
    names = [state_names(ex, ex.step(*blocked))[0] for _ in range(15)]
    assert names == ["0.extension"] * 14 + ["0.retraction"]  # 14 steps >= 13.6: the 15th leaves
    names = [state_names(ex, ex.step(*blocked))[0] for _ in range(7)]
    assert names == ["0.retraction"] * 6 + ["1.extension"]  # 7 steps >= 6.4
    # a lower f means a longer T and a later timeout: f = 1 Hz -> T = 40, 27.2 steps
    ex = make()
    slow = (F.rho(f=1.0), F.contacts(False, True, True, False), F.joints([NOM] * 4))
    names = [state_names(ex, ex.step(*slow))[0] for _ in range(29)]
    assert names == ["0.extension"] * 28 + ["0.retraction"]


def test_interpolation_moves_each_joint_by_K_towards_its_target():
    ex = make()
    blocked = (F.contacts(False, True, True, False), F.joints([NOM] * 4))
    e_hip, e_knee = F.ext_target(A, H)  # FL, RR in s1: n = 7
    s_hip, s_knee = F.sup_target(A)  # FR, RL in s3: n = 10, knee target = home: K = 1
    p = {"hip": F.HIP0, "knee": F.KNEE0, "s_hip": F.HIP0}
    for k in range(1, 8):
        out = ex.step(F.rho(), *blocked)
        p["hip"] = F.interpolate(p["hip"], e_hip, F.HIP0, 7)
        p["knee"] = F.interpolate(p["knee"], e_knee, F.KNEE0, 7)
        p["s_hip"] = F.interpolate(p["s_hip"], s_hip, F.HIP0, 10)
        t = out.targets[0]
        assert t[0, 1].item() == pytest.approx(p["hip"], abs=1e-6)
        assert t[0, 2].item() == pytest.approx(p["knee"], abs=1e-6)
        assert t[3, 1:].tolist() == pytest.approx(t[0, 1:].tolist(), abs=1e-7)  # RR like FL
        assert t[1, 1].item() == pytest.approx(p["s_hip"], abs=1e-6)
        assert t[1, 2].item() == pytest.approx(s_knee, abs=1e-6)
        assert t[:, 0].tolist() == [0.0] * 4  # abduction held nominal
    # after n = 7 steps the open-loop residual is exactly δ
    assert abs(out.targets[0, 0, 1].item() - e_hip) == pytest.approx(F.TOL, abs=1e-6)
    assert abs(out.targets[0, 0, 2].item() - e_knee) == pytest.approx(F.TOL, abs=1e-6)


def test_targets_follow_the_modulation_every_step():
    ex = make()
    blocked = (F.contacts(False, True, True, False), F.joints([NOM] * 4))
    p1 = ex.step(F.rho(A=0.2), *blocked).targets[0, 0, 1].item()
    assert p1 == pytest.approx(F.interpolate(F.HIP0, 0.7, F.HIP0, 7), abs=1e-6)
    # A changes: target 0.6, gain from |0.6 - 0.9| = 0.3; f = 2.5 Hz: T = 16, n = 5
    p2 = ex.step(F.rho(f=2.5, A=0.3), *blocked).targets[0, 0, 1].item()
    assert p2 == pytest.approx(p1 + (1 - (0.05 / 0.3) ** (1 / 5)) * (0.6 - p1), abs=1e-6)


def test_support_legs_are_not_reentered_across_states():
    ex = make()
    ext = F.ext_target(A, H)
    s_hip = F.sup_hip(A)
    ex.step(F.rho(), F.contacts(False, True, True, False), F.joints([NOM] * 4))
    out = ex.step(F.rho(), F.contacts(False, True, True, False), F.joints([ext, None, None, ext]))
    assert state_names(ex, out) == ["0.retraction"]
    # FR stayed in s3 from the reset: its gain still comes from |1.0 - 0.9| (entry = home)
    p = F.interpolate(F.interpolate(F.HIP0, s_hip, F.HIP0, 10), s_hip, F.HIP0, 10)
    assert out.targets[0, 1, 1].item() == pytest.approx(p, abs=1e-6)
    # FL entered s2 (n = 3) with the target it had after one step of s1: the gain comes
    # from |e2 - p_entry| = |0.8 - 0.864| (not from the s1 target or the home pose)
    p_entry = F.interpolate(F.HIP0, 0.7, F.HIP0, 7)
    expected = F.interpolate(p_entry, F.ret_hip(A), p_entry, 3)
    assert expected != pytest.approx(F.ret_hip(A), abs=1e-3)
    assert out.targets[0, 0, 1].item() == pytest.approx(expected, abs=1e-6)


def test_targets_are_clamped_to_the_joint_limits():
    data = F.gait_dict("trot", F.QUAD, F.TROT_ROWS, timeout=100.0)
    for leg in F.QUAD:
        data["poses"][leg]["extension"] = {"hip": ["num", 9.0], "knee": ["num", -9.0]}
    from pmfsm.dsl.compiled import CompiledFSM

    ex = make(CompiledFSM.from_dict(data))
    for _ in range(60):
        out = ex.step(F.rho(), F.contacts(False, True, True, False), F.joints([NOM] * 4))
    assert out.targets[0, 0, 1].item() == pytest.approx(4.18879, abs=1e-5)
    assert out.targets[0, 0, 2].item() == pytest.approx(-2.69653, abs=1e-5)


def test_partial_reset_leaves_the_other_robots_untouched():
    ex, twin = make(n=3), make(n=3)
    gen = torch.Generator().manual_seed(1)
    inputs = []
    for _ in range(40):
        c = torch.rand(3, 4, generator=gen) < 0.5
        q = ex.kinematics.nominal + 0.2 * torch.randn(3, 4, 3, generator=gen)
        inputs.append((F.rho(n=3), c, q))
    for i in range(20):
        ex.step(*inputs[i])
        twin.step(*inputs[i])
    ex.reset(torch.tensor([True, False, False]))
    fresh = make(n=1)
    out = ex.observe()
    assert out.targets[0].tolist() == fresh.observe().targets[0].tolist()
    assert out.features["state"][0].item() == 0
    for i in range(20, 40):
        a, b = ex.step(*inputs[i]), twin.step(*inputs[i])
        c = fresh.step(inputs[i][0][:1], inputs[i][1][:1], inputs[i][2][:1])
        assert torch.equal(a.targets[1:], b.targets[1:])
        assert torch.equal(a.features["state"][1:], b.features["state"][1:])
        assert torch.allclose(a.targets[:1], c.targets, atol=1e-6)
        assert torch.equal(a.features["state"][:1], c.features["state"])


def test_a_batch_of_robots_fed_different_inputs_each_follow_their_own_path():
    ex = make(n=3)
    ext = F.ext_target(A, H)
    q = torch.cat([F.joints([ext, None, None, ext]), F.joints([NOM] * 4), F.joints([ext, None, None, ext])])
    c = torch.cat([F.contacts(False, True, True, False)] * 3)
    r = torch.tensor([[2.0, A, H], [2.0, A, H], [2.0, 0.4, H]])  # robot 2: other A, other target
    ex.step(r, c, q)
    out = ex.step(r, c, q)
    # robot 0 reached; robot 1 is at home; robot 2's s1 hip target is 0.5, not 0.7
    assert state_names(ex, out) == ["0.retraction", "0.extension", "0.extension"]
    singles = [make(n=1) for _ in range(3)]
    for i, single in enumerate(singles):
        single.step(r[i : i + 1], c[i : i + 1], q[i : i + 1])
        o = single.step(r[i : i + 1], c[i : i + 1], q[i : i + 1])
        assert torch.allclose(o.targets[0], out.targets[i], atol=1e-6)


def run_cycle(ex, rows, A=A, H=H):
    """Feed a gait exactly what it expects: per row, swing legs at their s1 targets and in
    the air, then at their s2 targets and touching down. Returns the visited state names."""
    legs = ex.legs
    L = len(legs)
    seen = []
    ex.step(F.rho(A=A, h=H), torch.ones(1, L, dtype=torch.bool), F.joints([NOM] * L, L))
    for row in rows:
        swing = [c == "T" for c in row]
        air = torch.tensor([[not s for s in swing]])
        ext = F.joints([F.ext_target(A, H) if s else None for s in swing], L)
        ret = F.joints([F.ret_target(A) if s else None for s in swing], L)
        out = ex.step(F.rho(A=A, h=H), air, ext)
        seen += state_names(ex, out)
        out = ex.step(F.rho(A=A, h=H), torch.ones(1, L, dtype=torch.bool), ret)
        seen += state_names(ex, out)
    return seen


def test_the_crawl_runs_its_eight_states_in_order():
    ex = make(F.crawl())
    seen = run_cycle(ex, F.CRAWL_ROWS)
    assert seen == ["0.retraction", "1.extension", "1.retraction", "2.extension",
                    "2.retraction", "3.extension", "3.retraction", "0.extension"]


def test_the_hexapod_tripod_runs_on_six_legs():
    ex = FSMExecutor(F.tripod(), 2, DT, F.kinematics(6))
    assert ex.observe().targets.shape == (2, 6, 3)
    single = FSMExecutor(F.tripod(), 1, DT, F.kinematics(6))
    assert run_cycle(single, F.TRIPOD_ROWS) == ["0.retraction", "1.extension", "1.retraction", "0.extension"]
    assert single.observe().features["leg_states"].tolist() == [[0, 2, 2, 0, 0, 2]]


def test_a_gait_for_other_legs_is_a_user_error():
    with pytest.raises(UserError, match="6 legs"):
        FSMExecutor(F.tripod(), 1, DT, F.kinematics(4))


def test_steps_are_deterministic():
    gen = torch.Generator().manual_seed(3)
    seq = [(F.rho(n=4), torch.rand(4, 4, generator=gen) < 0.5,
            torch.randn(4, 4, 3, generator=gen) * 0.3) for _ in range(50)]
    a, b = make(F.trot([F.UPSTAIRS, F.DOWNSTAIRS]), 4), make(F.trot([F.UPSTAIRS, F.DOWNSTAIRS]), 4)
    for inputs in seq:
        oa, ob = a.step(*inputs), b.step(*inputs)
        assert torch.equal(oa.targets, ob.targets)
        assert torch.equal(oa.features["reflex"], ob.features["reflex"])


def test_nonlinear_pose_expressions_run_in_the_executor():
    from pmfsm.dsl.compiled import CompiledFSM

    data = F.gait_dict("trot", F.QUAD, F.TROT_ROWS)
    for leg in F.QUAD:  # lift = max(h, 0.03); hip = 0.9 - A^2 / f
        data["poses"][leg]["extension"] = {
            "hip": ["sub", ["num", 0.9], ["div", ["pow", ["var", "A"], ["num", 2.0]], ["var", "f"]]],
            "lift": ["call", "max", [["var", "h"], ["num", 0.03]]],
        }
    ex = make(CompiledFSM.from_dict(data))
    ex.step(F.rho(f=2.0, A=0.4, h=0.01), F.contacts(False, True, True, False), F.joints([NOM] * 4))
    hip = 0.9 - 0.4**2 / 2.0
    assert ex.last_target[0, 0].tolist() == pytest.approx([hip, F.knee_for_lift(hip, 0.03)], abs=1e-6)


def test_random_inputs_keep_targets_finite_within_limits_and_states_consistent():
    compiled = F.trot([F.UPSTAIRS, F.DOWNSTAIRS])
    ex = make(compiled, n=32)
    kin = F.kinematics()
    gen = torch.Generator().manual_seed(11)
    low, high = torch.tensor([1.0, 0.0, 0.0]), torch.tensor([3.0, 0.4, 0.1])
    phases = torch.tensor([[{"extension": 0, "retraction": 1, "support": 2}[s.phases[leg]]
                            for leg in compiled.legs] for s in compiled.states])
    seen_states, seen_reflexes = set(), set()
    for step in range(300):
        rho = low + (high - low) * torch.rand(32, 3, generator=gen)
        if step % 50 == 0:
            rho[:4] = torch.stack([low, high, torch.tensor([1.0, 0.4, 0.0]), torch.tensor([3.0, 0.0, 0.1])])
        c = torch.rand(32, 4, generator=gen) < 0.5
        q = ex.observe().targets + 0.08 * torch.randn(32, 4, 3, generator=gen)
        out = ex.step(rho, c, q)
        t = out.targets
        assert torch.isfinite(t).all()
        assert (t >= kin.lower - 1e-6).all() and (t <= kin.upper + 1e-6).all()
        assert torch.equal(out.features["leg_states"].long(), phases[out.features["state"]])
        assert set(out.features["reflex"].flatten().tolist()) <= {0.0, 1.0, 2.0}
        seen_states |= set(out.features["state"].tolist())
        seen_reflexes |= set(out.features["reflex"].flatten().tolist())
        if step % 97 == 0:
            ex.reset(torch.rand(32, generator=gen) < 0.3)
    assert seen_states == {0, 1, 2, 3} and seen_reflexes == {0.0, 1.0, 2.0}


def test_initial_features_and_observe_before_any_step():
    ex = make(F.trot([F.UPSTAIRS]), n=2)
    feats = ex.initial_features()
    assert feats["leg_states"].tolist() == [[0, 2, 2, 0]] * 2
    assert feats["reflex"].tolist() == [[0.0]] * 2 and feats["state"].tolist() == [0, 0]
    out = ex.observe()  # the reset pose: nominal everywhere
    assert torch.allclose(out.targets, torch.tensor([[[0.0, F.HIP0, F.KNEE0]] * 4] * 2))


def test_inconsistent_compiled_fsms_are_refused_with_the_spec_named():
    data = F.gait_dict("trot", F.QUAD, F.TROT_ROWS)
    data["states"][1]["next"] = "7.extension"
    from pmfsm.dsl.compiled import CompiledFSM

    with pytest.raises(UserError, match=r"trot.test: state '7.extension'"):
        make(CompiledFSM.from_dict(data))
    data = F.gait_dict("trot", F.QUAD, F.TROT_ROWS)
    del data["poses"]["RL"]["support"]
    with pytest.raises(UserError, match="leg RL has no support pose"):
        make(CompiledFSM.from_dict(data))
    data = F.gait_dict("trot", F.QUAD, F.TROT_ROWS)
    data["tolerance"] = 0.0
    with pytest.raises(UserError, match="tolerance"):
        make(CompiledFSM.from_dict(data))
