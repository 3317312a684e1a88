"""Episode scores: counted to the first done, D capped at the target, success, both E_v."""
import pytest
import torch
from tensordict import TensorDict

from pmfsm.evaluate.metrics import EpisodeScore, summarize


def _step(score, v, vt, dist, fell, done, firings=None):
    n = len(v)
    info = TensorDict({k: torch.tensor(x, dtype=torch.float32).view(n, 1) for k, x in
                       {"forward_velocity": v, "target_velocity": vt, "distance": dist,
                        "fell": fell}.items()}, batch_size=[n])
    if firings is not None:
        info["reflex_firings"] = TensorDict(
            {"UR": torch.tensor(firings, dtype=torch.float32).view(n, 1)}, batch_size=[n])
        info["reflex_steps"] = TensorDict(
            {"UR": torch.tensor(firings, dtype=torch.float32).view(n, 1)}, batch_size=[n])
    score.update(info, torch.tensor(done).view(n, 1))


def test_counting_stops_at_the_first_done():
    score = EpisodeScore(2, dt=0.025, stride_seconds=0.025)
    _step(score, [0.5, 0.2], [0.6, 0.6], [0.1, 0.05], [0, 0], [False, False])
    _step(score, [0.7, 0.0], [0.6, 0.6], [0.2, 0.06], [0, 1], [False, True])  # 1 falls
    _step(score, [0.6, 9.0], [0.6, 0.6], [0.3, 5.00], [0, 0], [True, False])  # 0 ends
    assert score.velocity_error().tolist() == pytest.approx([(0.1 + 0.1 + 0.0) / 3, 0.5])
    assert score.distance.tolist() == pytest.approx([0.3, 0.06])
    assert score.fell.tolist() == [False, True]
    assert not score.alive.any()


def test_distance_is_capped_at_the_target_and_success_needs_the_end_alive():
    score = EpisodeScore(3, dt=0.025, success_margin=0.5)
    score.set_target_distance(torch.tensor([10.0, 10.0, 10.0]))
    _step(score, [0.6] * 3, [0.6] * 3, [12.0, 9.7, 9.9], [0, 0, 1], [True, True, True])
    ep = score.episodes()
    assert [e["distance_capped"] for e in ep] == pytest.approx([10.0, 9.7, 9.9])
    assert [e["overshoot"] for e in ep] == pytest.approx([2.0, 0.0, 0.0])
    # overshooting by 2 m is no success; 0.3 m short and alive is; a fall never is
    assert [e["reached_end"] for e in ep] == [False, True, False]
    s = summarize(ep, "distance")
    assert s["value"] == pytest.approx((10.0 + 9.7 + 9.9) / 3) and s["falls"] == 1
    assert s["success_rate"] == pytest.approx(1 / 3)


def test_an_episode_alive_at_the_end_is_a_stall_short_of_the_target_an_overshoot_past_it():
    score = EpisodeScore(4, dt=0.025, success_margin=0.5)
    score.set_target_distance(torch.tensor([10.0, 10.0, 10.0, 10.0]))
    _step(score, [0.6] * 4, [0.6] * 4, [12.0, 4.0, 9.8, 3.0], [0, 0, 0, 1], [True] * 4)
    ep = score.episodes()
    assert [e["stalled"] for e in ep] == [False, True, False, False]
    assert [e["overshot"] for e in ep] == [True, False, False, False]
    s = summarize(ep, "distance")
    assert (s["falls"], s["stalls"], s["overshoots"]) == (1, 1, 1)


def test_stride_averaged_error_removes_an_oscillation_around_the_target():
    # v_R alternates 0.4 / 0.8 around v_T = 0.6: instantaneous E_v 0.2, stride-averaged 0
    score = EpisodeScore(1, dt=0.25, stride_seconds=0.5)  # window of 2 steps
    for k in range(8):
        _step(score, [0.4 if k % 2 else 0.8], [0.6], [k * 0.1], [0], [k == 7])
    assert score.velocity_error().item() == pytest.approx(0.2)
    assert score.velocity_error_stride().item() == pytest.approx(0.0, abs=1e-6)
    s = summarize(score.episodes(), "velocity_error")
    assert s["metric"] == "E_v" and s["value"] == pytest.approx(0.0, abs=1e-6)


def test_reflex_firings_are_read_at_the_episode_end():
    score = EpisodeScore(2, dt=0.025, reflex_ids=("UR",))
    _step(score, [0.6, 0.6], [0.6, 0.6], [0.1, 0.1], [0, 0], [False, True], firings=[1, 2])
    _step(score, [0.6, 0.6], [0.6, 0.6], [0.2, 0.2], [0, 0], [True, False], firings=[3, 9])
    ep = score.episodes()
    assert [e["reflex_firings"]["UR"] for e in ep] == [3, 2]  # robot 1 stopped counting
    assert ep[0]["reflex_time_fraction"] == pytest.approx(3 / 2)  # steps in reflex / steps
    assert summarize(ep, "distance", ("UR",))["reflex_firings_per_episode"]["UR"] == 2.5


def test_an_episode_that_ends_early_is_scored_to_the_horizon_standing_still():
    # issue 22: falling after one step must not buy a small E_v
    score = EpisodeScore(2, dt=0.25, stride_seconds=0.5)  # window of 2 steps
    score.set_target_profile(torch.full((4, 2), 0.6))  # [T=4, E=2] m/s
    _step(score, [0.6, 0.6], [0.6, 0.6], [0.1, 0.1], [0, 1], [False, True])  # 1 falls
    _step(score, [0.5, 9.0], [0.6, 0.6], [0.2, 5.0], [0, 0], [False, False])
    _step(score, [0.6, 9.0], [0.6, 0.6], [0.3, 5.0], [0, 0], [False, False])
    _step(score, [0.6, 9.0], [0.6, 0.6], [0.4, 5.0], [0, 0], [True, False])
    score.finish()  # nothing left: the horizon is over
    # robot 0 lives: its own errors (0, 0.1, 0, 0); robot 1: 0, then 0.6 standing still x 3
    assert score.velocity_error().tolist() == pytest.approx([0.1 / 4, 1.8 / 4])
    # stride windows ending at steps 2-4: robot 0 (0.05, 0.05, 0); robot 1 (0.3, 0.6, 0.6)
    assert score.velocity_error_stride().tolist() == pytest.approx([0.1 / 3, 1.5 / 3])
    ep = score.episodes()
    assert [e["steps"] for e in ep] == [4, 1] and [e["standing_steps"] for e in ep] == [0, 3]
    assert ep[1]["distance"] == pytest.approx(0.1)  # D still stops at the fall
    s = summarize(ep, "velocity_error")
    assert s["velocity_error_after_end"] == "standing" and s["standing_steps_mean"] == 1.5


def test_finish_scores_the_rest_of_the_horizon_against_the_target_profile():
    score = EpisodeScore(1, dt=0.25, stride_seconds=0.25)
    score.set_target_profile(torch.tensor([[0.2], [0.4], [0.6], [0.0]]))
    _step(score, [0.2], [0.2], [0.05], [1], [True])  # tracks perfectly, then falls
    score.finish()
    assert score.velocity_error().item() == pytest.approx((0.4 + 0.6 + 0.0) / 4)
    assert score.episodes()[0]["standing_steps"] == 3
    # without a profile (older callers) E_v covers the counted steps only, as before
    old = EpisodeScore(1, dt=0.25, stride_seconds=0.25)
    _step(old, [0.2], [0.2], [0.05], [1], [True])
    old.finish()
    assert old.velocity_error().item() == 0.0 and old.episodes()[0]["standing_steps"] == 0


def test_a_policy_that_falls_is_charged_for_the_rest_of_the_horizon():
    from pmfsm import make_env
    from pmfsm.evaluate.episodes import run_episodes
    from pmfsm.evaluate.metrics import target_profile

    env = make_env("vel", "pmfsm", num_envs=2, seed=10_000)
    a = env.action_spec.shape[-1]
    extreme = torch.tensor([[1.0] * a, [-1.0] * a])  # every command at a limit: it falls

    def policy(td):
        td["action"] = extreme.clone()
        return td

    score = run_episodes(env, policy)
    profile = target_profile(env.scenario, env.task.max_steps, env.task.control_dt)  # [T, 2]
    T = env.task.max_steps
    for i, e in enumerate(score.episodes()):
        assert e["fell"] and e["steps"] < T / 4 and e["steps"] + e["standing_steps"] == T
        # at least the target speed of every step it did not walk, averaged over T
        charged = float(profile[e["steps"]:, i].abs().sum()) / T
        assert e["velocity_error"] >= charged > 0.2
