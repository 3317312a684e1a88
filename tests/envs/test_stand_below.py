"""velocity.stand_below: where the command the robot observed is at or below it, the prior's
amplitude A is held at the low end of its range whatever the policy asks; f and h stay the
policy's, the feedback too unless velocity.stand_holds names it, and the eval's action
telemetry reports the A applied."""
from pathlib import Path

import pytest
import torch

import pmfsm.envs
from pmfsm import make_env
from pmfsm.evaluate.episodes import run_episodes

TASKS = Path(pmfsm.envs.__file__).parents[2] / "envs"
SHORT = """velocity:
  stand_below: 0.0
  v_max: {min: 0.6, max: 0.6}
  ramp_up: {min: 0.5, max: 0.5}
  hold: {min: 0.5, max: 0.5}
  ramp_down: {min: 0.5, max: 0.5}
"""


def _task(tmp_path, block=SHORT, name="short-stand"):
    text = (TASKS / "train-flat.yaml").read_text()
    start, end = text.index("velocity:\n"), text.index("pushes:\n")
    path = tmp_path / f"{name}.yaml"
    path.write_text(text[:start] + block + text[end:])
    return path


def _recording(env):
    """Wrap the prior's step to record the ρ it is given, [N, 3] per step."""
    seen, step = [], env.prior.step

    def record(rho, *args, **kwargs):
        seen.append(rho.clone())
        return step(rho, *args, **kwargs)
    env.prior.step = record
    return seen


@pytest.mark.parametrize("agent", ["pmfsm", "pmtg"])
def test_a_stopped_command_holds_the_amplitude_low(tmp_path, agent):
    env = make_env(_task(tmp_path), agent, num_envs=3, seed=1)
    seen = _recording(env)
    td = env.reset()
    gen = torch.Generator().manual_seed(0)
    stood = walked = 0
    for _ in range(100):  # 2.5 s: the profile stops at 1.5 s
        command = td["info", "target_velocity"][:, 0].clone()  # what the robot observed
        td["action"] = torch.rand(3, env.action_spec.shape[-1], generator=gen) * 2 - 1
        asked, _ = env.action_map.split(td["action"])
        td = env.step(td)["next"]
        rho, stop = seen[-1], command <= 0.0
        low = env.action_map.low[1]
        assert torch.equal(rho[stop, 1], low.expand(int(stop.sum())))
        assert torch.equal(rho[~stop, 1], asked[~stop, 1])
        assert torch.equal(rho[:, [0, 2]], asked[:, [0, 2]])  # f and h: the policy's
        stood, walked = stood + int(stop.sum()), walked + int((~stop).sum())
    assert stood >= 3 * 30 and walked >= 3 * 50  # both cases were exercised


def _recording_feedback(env):
    """Wrap the action map's compose to record the feedback u_fb [N, L, 3] it is given."""
    seen, compose = [], env.action_map.compose

    def record(targets, u_fb):
        seen.append(u_fb.clone())
        return compose(targets, u_fb)
    env.action_map.compose = record
    return seen


@pytest.mark.parametrize("holds", [["amplitude", "feedback"], ["feedback"]])
def test_a_stand_mode_that_holds_the_feedback_zeroes_it_at_a_stopped_command(tmp_path, holds):
    block = SHORT.replace("  stand_below: 0.0\n", f"  stand_below: 0.0\n  stand_holds: {holds}\n")
    env = make_env(_task(tmp_path, block), "pmfsm-reflex", num_envs=3, seed=2)
    rhos, feedbacks = _recording(env), _recording_feedback(env)
    td = env.reset()
    gen = torch.Generator().manual_seed(1)
    stood = walked = 0
    for _ in range(100):  # the profile stops at 1.5 s
        command = td["info", "target_velocity"][:, 0].clone()
        td["action"] = torch.rand(3, env.action_spec.shape[-1], generator=gen) * 2 - 1
        asked_rho, asked_fb = env.action_map.split(td["action"])
        td = env.step(td)["next"]
        stop = command <= 0.0
        assert (feedbacks[-1][stop] == 0).all()  # asked for non-zero feedback, given none
        assert torch.equal(feedbacks[-1][~stop], asked_fb[~stop])
        held = "amplitude" in holds
        want_a = torch.where(stop & held, env.action_map.low[1], asked_rho[:, 1])
        assert torch.equal(rhos[-1][:, 1], want_a)
        stood, walked = stood + int(stop.sum()), walked + int((~stop).sum())
    assert stood >= 3 * 30 and walked >= 3 * 50


def test_off_the_policy_sets_the_amplitude(tmp_path):
    env = make_env(_task(tmp_path, SHORT.replace("  stand_below: 0.0\n", "")), "pmfsm",
                   num_envs=2, seed=1)
    assert env.task.velocity.stand_below is None
    seen = _recording(env)
    td = env.reset()
    for _ in range(80):
        td["action"] = torch.full((2, 11), 0.5)
        td = env.step(td)["next"]
    want = env.action_map.split(torch.full((2, 11), 0.5))[0]
    assert all(torch.equal(rho, want) for rho in seen)


def test_eval_reports_the_amplitude_applied(tmp_path):
    """The nominal policy (A in the middle of its range): the telemetry's mean A is the one
    applied, near the low end, as the profile walks only 1.5 s of the 25 s episode. (PMTG:
    its TG stands at A = 0; the stock FSM, stepping in place on train-flat's pushes, falls
    in some episodes, whose steps would not all count.)"""
    env = make_env(_task(tmp_path), "pmtg", num_envs=2, seed=1)
    action = torch.zeros(2, 11)  # raw 0: A in the middle of its range
    score = run_episodes(env, lambda td: td.set("action", action.clone()))
    assert not score.fell.any()  # every step of both episodes is counted
    low, span = float(env.action_map.low[1]), float(env.action_map.span[1])
    usage = score.action_usage.summary()
    applied = usage["rho_applied"]["A_rad"]
    # asked for low + span/2 at every step, given it in the 60 walking steps of 1001
    assert applied == pytest.approx(low + 0.5 * span * 60 / 1001, abs=0.005)


@pytest.mark.parametrize("value, message", [
    ("-11", "greater than or equal to -10"), ("fast", "valid number"), (".nan", "")])
def test_a_bad_stand_below_is_located(tmp_path, value, message, assert_located):
    assert_located(_task(tmp_path, SHORT.replace("stand_below: 0.0", f"stand_below: {value}")),
                   "stand_below", message)


@pytest.mark.parametrize("holds, message", [
    ("[]", "amplitude and/or feedback"), ("[feedback, feedback]", "each once"),
    ("[frequency]", "amplitude"), ("feedback", "valid tuple")])
def test_a_bad_stand_holds_is_located(tmp_path, holds, message, assert_located):
    block = SHORT.replace("  stand_below: 0.0\n", f"  stand_below: 0.0\n  stand_holds: {holds}\n")
    assert_located(_task(tmp_path, block), "stand_holds", message)


def test_stand_holds_without_stand_below_is_refused(tmp_path, assert_located):
    block = SHORT.replace("  stand_below: 0.0\n", "") + "  stand_holds: [feedback]\n"
    assert_located(_task(tmp_path, block), "stand_holds", "needs stand_below")
