"""Open-loop priors (`pmfsm prior`) and the action-usage telemetry, on a real env with
short episodes."""
from pathlib import Path

import pytest
import torch
import yaml

from pmfsm import make_env
from pmfsm.evaluate import openloop
from pmfsm.evaluate.metrics import ActionUsage
from pmfsm.train.progress import action_columns, action_stats

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def short_str(tmp_path_factory):
    task = yaml.safe_load((REPO / "envs" / "str.yaml").read_text())
    task.update(name="short-str", episode_seconds=1.0)
    path = tmp_path_factory.mktemp("task") / "short-str.yaml"
    path.write_text(yaml.safe_dump(task))
    return str(path)


def test_the_grid_spans_the_rho_box_and_refuses_silly_sizes():
    points = openloop.grid(3)
    assert len(points) == 27 and (0.0, 0.0, 0.0) in points
    assert {p[0] for p in points} == {-1.0, 0.0, 1.0}
    for bad in (1, openloop.MAX_LEVELS + 1):
        with pytest.raises(ValueError):
            openloop.grid(bad)


def test_a_point_applies_its_rho_and_no_feedback_on_the_same_scenarios(short_str):
    a = openloop.score_point(make_env, short_str, "pmfsm", (1.0, -1.0, 0.0), 3, (0,))
    b = openloop.score_point(make_env, short_str, "pmfsm", (0.0, 0.0, 0.0), 3, (0,))
    # stock trot: f in [2, 4] Hz, A in [0, 0.6] rad, h in [0.04, 0.12] m
    assert a["rho_applied"] == pytest.approx({"f_hz": 4.0, "A_rad": 0.0, "h_m": 0.08}, abs=1e-5)
    assert b["rho_applied"] == pytest.approx({"f_hz": 3.0, "A_rad": 0.3, "h_m": 0.08}, abs=1e-5)
    assert a["episodes"] == b["episodes"] == 3
    assert a["target_distance_mean"] == b["target_distance_mean"]  # the same scenarios
    assert a["value"] != b["value"]  # ... walked differently


def test_the_better_point_is_the_higher_distance_then_fewer_falls():
    hi, lo = {"value": 5.0, "falls": 9}, {"value": 4.0, "falls": 0}
    assert openloop.better(hi, lo, "distance") and not openloop.better(lo, hi, "distance")
    assert openloop.better(lo, hi, "velocity_error")
    assert openloop.better({"value": 5.0, "falls": 1}, hi, "distance")


def test_action_usage_counts_only_live_episodes():
    usage = ActionUsage(5)
    usage.update(torch.tensor([[0.5, -1.0, 0.0, 0.2, 2.0], [9.0, 9.0, 9.0, 9.0, 9.0]]),
                 torch.tensor([True, False]))
    usage.update(torch.tensor([[-0.5, -1.0, 0.0, 0.2, 0.0], [9.0] * 5]), torch.tensor([True, False]))
    s = usage.summary()
    assert s["steps"] == 2
    assert s["per_dim"]["f"] == {"mean": 0.0, "abs": 0.5, "std": 0.5}
    assert s["per_dim"]["A"]["mean"] == -1.0 and s["per_dim"]["fb1"]["abs"] == 0.5  # clipped 2 -> 1
    assert s["rho_abs_mean"] == pytest.approx((0.5 + 1.0 + 0.0) / 3, abs=1e-5)


def test_training_logs_the_deterministic_action_and_its_std():
    from tensordict import TensorDict

    loc = torch.zeros(2, 4, 11)
    loc[..., 0] = 1.0
    batch = TensorDict({"loc": loc, "scale": torch.full((2, 4, 11), 0.37)}, [2, 4])
    stats = action_stats(batch)
    assert set(stats) == set(action_columns(11))
    assert stats["action/f/mean"] == pytest.approx(torch.tanh(torch.tensor(1.0)).item())
    assert stats["action/fb7/abs"] == 0.0 and stats["action/h/std"] == pytest.approx(0.37)
    assert action_stats(TensorDict({}, [2])) == {}


def test_a_prior_json_records_the_spec_files_it_ran(short_str, tmp_path, monkeypatch):
    """`pmfsm prior --json` records its gait and reflex files (path and sha256) and its
    command quoted: which arm's prior a file is can be read from it."""
    import hashlib
    import json
    import sys

    from pmfsm.cli import main

    gait, out = tmp_path / "my gait.fsm", tmp_path / "p.json"  # a space: one quoted word
    gait.write_text((REPO / "gaits" / "trot_level.fsm").read_text())
    argv = ["prior", "--agent", "pmfsm-reflex", "--task", short_str, "--rho", "0,0,0",
            "--episodes", "1", "--gait", str(gait), "--reflex", "upstairs", "--json", str(out)]
    monkeypatch.setattr(sys, "argv", ["pmfsm", *argv])
    assert main(argv) == 0
    prior = json.loads(out.read_text())
    assert prior["gait"] == {"path": str(gait), "sha256": hashlib.sha256(gait.read_bytes()).hexdigest()}
    assert prior["reflexes"] == [{"path": "upstairs", "sha256": None}]  # a stock name
    assert f"--gait '{gait}'" in prior["command"]
