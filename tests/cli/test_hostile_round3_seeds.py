"""Hostile input, round 3 (issue 38): seeds and scenarios.

Seeds are refused above 2**32 - 1 (torch's CPU generator keeps 32 bits, so `--seed
4294967297` ran `--seed 1`); episode k's scenario is drawn from (scenario seed, k) alone
(scheme 2), recorded in the eval JSON, and no run pools two schemes.
"""
import json
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from pmfsm.cli import build_parser, main
from pmfsm.dsl.limits import SEED_MAX
from pmfsm.envs import make_env
from pmfsm.envs.keyed_draws import KeyedDraws
from pmfsm.errors import UserError
from pmfsm.evaluate.episodes import run_episodes
from pmfsm.report import aggregate

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "tests" / "train" / "fixtures" / "pmfsm-tiny.pt"


def run_main(argv) -> int:
    try:
        return main([str(a) for a in argv])
    except SystemExit as exit_:  # argparse exits by itself
        return exit_.code


def test_torch_really_aliases_seeds_beyond_32_bits():
    """The reason for the limit: if torch ever keeps 64 bits, SEED_MAX can grow."""
    a = torch.rand(3, generator=torch.Generator().manual_seed(1))
    b = torch.rand(3, generator=torch.Generator().manual_seed(2**32 + 1))
    assert torch.equal(a, b) and SEED_MAX == 2**32 - 1


@pytest.mark.parametrize("argv", [
    ["train", "--agent", "pmfsm", "--task", "train-flat", "--seed", "4294967297"],
    ["eval", "x.pt", "--task", "vel", "--scenario-seed", "4294967296"],
    ["demo", "--scenario-seed", "4294967297"],
    ["robustness", "x.pt", "--scenario-seed", "4294967296"],
    ["prior", "--agent", "pmfsm", "--task", "vel", "--scenario-seeds", "0,4294967297"],
], ids=lambda a: a[0])
def test_a_seed_beyond_32_bits_is_refused_not_aliased(argv, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert run_main(argv) == 2
    err = capsys.readouterr().err
    assert ("4294967295" in err or "2**32" in err) and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_the_largest_seed_is_accepted():
    args = build_parser("train").parse_args(
        ["train", "--agent", "pmfsm", "--task", "train-flat", "--seed", str(SEED_MAX)])
    assert args.seed == 2**32 - 1
    args = build_parser("eval").parse_args(["eval", "x.pt", "--task", "vel",
                                            "--scenario-seed", str(SEED_MAX)])
    assert args.scenario_seed == SEED_MAX


def test_seed_lists_take_ranges_and_commas_in_one_syntax():
    parse = lambda text: build_parser("prior").parse_args(  # noqa: E731
        ["prior", "--agent", "pmfsm", "--task", "vel", "--scenario-seeds", text]).scenario_seeds
    assert parse("0-4") == (0, 1, 2, 3, 4) and parse("0,1") == (0, 1)
    assert parse("0-2,7") == (0, 1, 2, 7)
    for bad in ("4-0", "0,0", "0-99", "a", "-1", ""):
        with pytest.raises(SystemExit):
            parse(bad)


def test_keyed_draws_of_a_robot_do_not_depend_on_the_batch():
    one, many = KeyedDraws(10_042, 1), KeyedDraws(10_042, 5)
    for draws in (one, many):
        draws.begin(np.ones(len(draws.robot), bool))
    a = one.reset_rows(1).uniform(0.0, 1.0, (1, 7))
    b = many.reset_rows(1).uniform(0.0, 1.0, (5, 7))
    assert np.array_equal(a[0], b[0]) and not np.array_equal(b[0], b[1])
    steps_one = [one.step_rows().rand(1, "cpu")[0] for _ in range(4)]
    steps_many = [many.step_rows().rand(5, "cpu")[0] for _ in range(4)]
    assert steps_one == steps_many and len(set(steps_one)) == 4
    u = many.reset_rows(2).uniform(0.0, 1.0, (5, 2000))
    assert 0.0 <= u.min() and u.max() < 1.0 and abs(u.mean() - 0.5) < 0.02
    other = KeyedDraws(10_043, 1)
    other.begin(np.ones(1, bool))
    assert not np.array_equal(other.reset_rows(1).uniform(0.0, 1.0, (1, 7)), a)


@pytest.fixture(scope="module")
def hostile_task(tmp_path_factory):
    """STR with pushes, dropped steps and CoM offsets: every random draw of a scenario."""
    task = yaml.safe_load((REPO / "envs" / "str.yaml").read_text())
    per = yaml.safe_load((REPO / "envs" / "per.yaml").read_text())
    task.update(name="short-random", episode_seconds=1.5, pushes=per["pushes"])
    task["pushes"]["window"] = {"min": 0.2, "max": 1.0}
    task.setdefault("randomization", {}).update(drop_probability=0.3, com_offset_max=0.02)
    path = tmp_path_factory.mktemp("task") / "short-random.yaml"
    path.write_text(yaml.safe_dump(task))
    return str(path)


def _first_episode(task, n, scheme):
    env = make_env(task, "pmfsm", num_envs=n, seed=10_000 + 4242)
    score = run_episodes(env, None, scenario_scheme=scheme)
    sc = env.scenario
    drawn = {k: getattr(sc, k)[0].tolist() for k in ("v_max", "t_up", "t_hold", "push_start",
                                                      "push_force")}
    return drawn, env.sim.course.height[0].tolist(), score.episodes()[0]


def test_episode_k_is_drawn_from_the_seed_and_k_alone(hostile_task):
    one, three = _first_episode(hostile_task, 1, 2), _first_episode(hostile_task, 3, 2)
    assert one[0] == three[0] and one[1] == three[1]  # schedule, pushes and course
    # open loop, so the whole episode (drops included) is the same; the target distance is
    # a batched float sum over the horizon (SIMD: its rounding depends on the batch)
    floats = lambda e: {k: v for k, v in e.items() if isinstance(v, float)}  # noqa: E731
    assert floats(one[2]) == pytest.approx(floats(three[2]), rel=1e-6)
    exact = lambda e: {k: v for k, v in e.items() if not isinstance(v, float)}  # noqa: E731
    assert exact(one[2]) == exact(three[2])  # steps, falls, outcome
    old_one, old_three = _first_episode(hostile_task, 1, 1), _first_episode(hostile_task, 3, 1)
    assert old_one[0] != old_three[0]  # scheme 1: the batch size changed episode 0


def test_eval_records_the_scheme_and_shares_its_first_episodes(tmp_path, capsys):
    task = yaml.safe_load((REPO / "envs" / "vel.yaml").read_text())
    task.update(name="short-vel", episode_seconds=1.0)
    (tmp_path / "short-vel.yaml").write_text(yaml.safe_dump(task))
    out = {}
    for n in (1, 2):
        path = tmp_path / f"e{n}.json"
        assert main(["eval", str(TINY), "--task", str(tmp_path / "short-vel.yaml"),
                     "--episodes", str(n), "--scenario-seed", "4242", "--json",
                     str(path)]) == 0
        out[n] = json.loads(path.read_text())
        assert out[n]["scenario_scheme"] == 2 and out[n]["scenario_seed"] == 14242
    assert out[1]["episodes"][0]["target_distance"] == pytest.approx(
        out[2]["episodes"][0]["target_distance"], rel=1e-6)


def _eval(scheme=None, value=1.0):
    data = {"summary": {"metric": "D", "value": value, "falls": 0, "success_rate": 1.0,
                        "distance_mean": 1.0, "velocity_error_mean": 0.1},
            "episodes": [{"fell": False}]}
    if scheme is not None:
        data["scenario_scheme"] = scheme
    return data


def test_no_run_pools_two_schemes():
    old = aggregate.pooled_summary_of([("a/eval/str.json", _eval())])
    new = aggregate.pooled_summary_of([("b/eval/str.json", _eval(2))])
    assert old["scenario_scheme"] == 1 and new["scenario_scheme"] == 2
    with pytest.raises(UserError, match="one run's evals mixes"):
        aggregate.pooled_summary_of([("a.json", _eval()), ("b.json", _eval(2))])
    with pytest.raises(UserError, match="scenario_scheme '7'"):
        aggregate.pooled_summary_of([("c.json", _eval(7))])
