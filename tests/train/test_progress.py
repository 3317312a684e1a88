"""The per-batch statistics of progress.csv, read from TorchRL's RewardSum/StepCounter on
a real env whose episodes end inside the batch, against a step-by-step reference."""
from pathlib import Path

import torch
import yaml
from torchrl.collectors import Collector

from pmfsm import make_env
from pmfsm.envs.task import load_task
from pmfsm.train.progress import CSV_FIELDS, ProgressLog, batch_stats
from pmfsm.train.run import EnvFactory

REPO = Path(__file__).resolve().parents[2]


def reference_stats(batch, ep_return, ep_length):
    """Running return/length per robot, step by step; stats of the episodes that ended."""
    reward = batch["next", "reward"].squeeze(-1)  # [N, T]
    done = batch["next", "done"].squeeze(-1)
    returns, lengths = [], []
    for t in range(reward.shape[1]):
        ep_return += reward[:, t]
        ep_length += 1
        returns.append(ep_return[done[:, t]])
        lengths.append(ep_length[done[:, t]])
        ep_return[done[:, t]] = 0.0
        ep_length[done[:, t]] = 0
    returns, lengths = torch.cat(returns), torch.cat(lengths)
    return {"episodes": returns.numel(), "episode_return": float(returns.mean()),
            "episode_length": float(lengths.float().mean()),
            "falls": int(batch["next", "terminated"].sum())}


def test_episode_stats_match_a_step_by_step_count(tmp_path):
    task = yaml.safe_load((REPO / "envs" / "train-flat.yaml").read_text())
    task.update(name="short", episode_seconds=1.0, robot=str(REPO / "envs" / "robots" / "a1.xml"))
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump(task))
    from pmfsm.envs.run_spec import resolve_run

    make = EnvFactory(make_env, str(path), resolve_run("pmfsm", str(path)))
    policy = lambda td: td.set("action", torch.rand(td.shape + (11,)) * 2 - 1)  # noqa: E731
    terms = load_task(path).reward.term_names()  # speed, torque, fall
    collector = Collector(make(3, 0), policy, frames_per_batch=3 * 70, total_frames=3 * 140)
    ep_return, ep_length = torch.zeros(3), torch.zeros(3, dtype=torch.long)
    try:
        for batch in collector:  # 40-step episodes in 70-step batches: some span two
            stats = batch_stats(batch, terms)
            expected = reference_stats(batch, ep_return, ep_length)
            assert expected["episodes"] >= 3
            assert {k: stats[k] for k in expected} == expected
            for name in terms:
                assert stats[f"reward/{name}"] == float(batch["next", "reward_terms", name].mean())
    finally:
        collector.shutdown()


def test_csv_columns_are_the_fixed_ones_then_the_reward_terms():
    fields = ProgressLog.fields_for(("speed", "torque", "fall"))
    assert fields[:len(CSV_FIELDS)] == CSV_FIELDS
    assert fields[len(CSV_FIELDS):] == ("reward/speed", "reward/torque", "reward/fall")
    fields = ProgressLog.fields_for(("speed", "distance", "torque", "fall"))  # reward.distance
    assert fields[len(CSV_FIELDS):] == ("reward/speed", "reward/distance", "reward/torque",
                                        "reward/fall")
