"""`pmfsm train` / `pmfsm eval` end to end in subprocesses, on the real MuJoCo env, tiny budgets;
the refusals, which stop before any env is built, through `pmfsm.cli.main` in this process
(the same code path without a fresh interpreter's torch import each)."""
import csv
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from pmfsm.cli import main

REPO = Path(__file__).resolve().parents[2]
SMOKE = REPO / "configs" / "smoke.yaml"  # 4 robots x 32 steps per batch, 512 frames


def pmfsm(*args, timeout=240):
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.run([sys.executable, "-m", "pmfsm", *map(str, args)], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=timeout)


def train(out, *extra):
    return pmfsm("train", "--agent", "pmfsm", "--task", "train-flat", "--config", SMOKE,
                 "--out", out, "--no-progress", *extra)


def main_train(out, *extra) -> int:
    return main(["train", "--agent", "pmfsm", "--task", "train-flat", "--config", str(SMOKE),
                 "--out", str(out), "--no-progress", *map(str, extra)])


def short_vel(tmp_path, seconds: int = 6) -> Path:
    """The stock VEL task with shorter episodes (the eval contract does not need 25 s)."""
    text = (REPO / "envs" / "vel.yaml").read_text()
    assert "episode_seconds: 25" in text
    path = tmp_path / "vel.yaml"
    path.write_text(text.replace("episode_seconds: 25", f"episode_seconds: {seconds}"))
    return path


def rows(out):
    with (Path(out) / "progress.csv").open() as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "pmfsm"
    r = train(out)
    assert r.returncode == 0, r.stderr
    return out


def test_smoke_run_writes_finite_losses_and_a_checkpoint(run_dir):
    log = rows(run_dir)
    assert [int(r["frames"]) for r in log] == [128, 256, 384, 512]  # 4 x 32 frames per batch
    for r in log:
        for key in ("loss_objective", "loss_critic", "reward_per_step"):
            assert math.isfinite(float(r[key])), (key, r[key])
        terms = [float(r[f"reward/{name}"]) for name in ("speed", "torque", "fall")]
        assert sum(terms) == pytest.approx(float(r["reward_per_step"]), abs=1e-5)
    ckpt = torch.load(run_dir / "latest.pt", weights_only=True)
    assert ckpt["frames"] == 512 and ckpt["agent"] == "pmfsm" and ckpt["task"] == "train-flat"
    # the spec files travel with the checkpoint as text
    assert "name: train-flat" in ckpt["specs"]["task"]["text"]
    assert ckpt["specs"]["gait"]["text"] == (REPO / "gaits" / "trot.fsm").read_text()
    summary = json.loads((run_dir / "summary.json").read_text())
    assert set(summary["time_split_s"]) == {"sim_s", "policy_s", "update_s"}


def test_resume_continues_the_frame_counter(run_dir, tmp_path):
    resumed = tmp_path / "resumed"
    subprocess.run(["cp", "-r", str(run_dir), str(resumed)], check=True)
    r = train(resumed, "--resume", "--frames", "768")
    assert r.returncode == 0, r.stderr
    frames = [int(x["frames"]) for x in rows(resumed)]
    assert frames == [128, 256, 384, 512, 640, 768]
    assert torch.load(resumed / "latest.pt", weights_only=True)["frames"] == 768


def test_same_seed_same_run(run_dir, tmp_path):
    r = train(tmp_path / "again")
    assert r.returncode == 0, r.stderr
    cols = ("reward_per_step", "loss_objective", "loss_critic")
    assert [[x[c] for c in cols] for x in rows(tmp_path / "again")] == \
        [[x[c] for c in cols] for x in rows(run_dir)]


def test_eval_reads_the_checkpoint_and_writes_json(run_dir, tmp_path):
    out = tmp_path / "vel.json"
    r = pmfsm("eval", run_dir / "latest.pt", "--task", short_vel(tmp_path), "--episodes", "2",
              "--json", out)
    assert r.returncode == 0, r.stderr
    assert "E_v =" in r.stdout
    res = json.loads(out.read_text())
    s, episodes = res["summary"], res["episodes"]
    assert s["metric"] == "E_v" and res["scenario_seed"] == 10_000 and len(episodes) == 2
    # the eval --json contract (docs/training.md)
    keys = {"distance", "distance_capped", "target_distance", "fell", "reached_end",
            "velocity_error", "velocity_error_stride", "reflex_firings", "reflex_time_fraction"}
    assert all(keys <= set(e) for e in episodes)
    assert s["value"] == pytest.approx(sum(e["velocity_error_stride"] for e in episodes) / 2)
    assert all(e["velocity_error"] >= 0 and math.isfinite(e["velocity_error"]) for e in episodes)
    assert all(e["distance_capped"] <= e["target_distance"] + 1e-6 for e in episodes)
    assert all(1 <= e["steps"] <= 240 for e in episodes)  # 6 s at 40 Hz
    assert s["nonfinite"] == 0 and not any(e["nonfinite"] for e in episodes)  # a sound policy


def test_stochastic_eval_samples_the_policy_and_says_so(run_dir, tmp_path, capsys):
    """--stochastic samples actions (seeded by the scenario seed: the same run twice gives
    the same episodes), differs from the deterministic policy, and is written down; a
    bundle (a deterministic ONNX policy) refuses it. In-process: torch is imported once."""
    from pmfsm.evaluate.episodes import evaluate

    task, out = short_vel(tmp_path), tmp_path / "sampled.json"
    assert main(["eval", str(run_dir / "latest.pt"), "--task", str(task), "--episodes", "2",
                 "--json", str(out), "--stochastic"]) == 0
    assert "scenario seed 10000, stochastic policy:" in capsys.readouterr().out
    sampled = json.loads(out.read_text())
    again = evaluate(run_dir / "latest.pt", task, episodes=2, stochastic=True)
    mean = evaluate(run_dir / "latest.pt", task, episodes=2)
    assert sampled["policy"] == "stochastic" and mean["policy"] == "deterministic"
    assert again["episodes"] == sampled["episodes"]
    assert mean["action_usage"]["per_dim"] != sampled["action_usage"]["per_dim"]
    assert main(["eval", "--bundle", str(tmp_path), "--task", "vel", "--stochastic"]) == 2
    assert "--stochastic, --reflex and --no-reflexes score a checkpoint" in capsys.readouterr().err


def test_reflexes_swapped_at_eval_are_an_ablation_and_say_so(run_dir, tmp_path, capsys):
    """--reflex FILE runs those reflexes with the checkpoint's stored gait (a pmfsm policy
    is blind to them); --no-reflexes on a reflex-free run changes nothing; a bad reflex
    spec is its located error before any episode, and a bundle refuses the flags."""
    from pmfsm.evaluate.episodes import evaluate

    task, out = short_vel(tmp_path), tmp_path / "swapped.json"
    assert main(["eval", str(run_dir / "latest.pt"), "--task", str(task), "--episodes", "2",
                 "--json", str(out), "--reflex", "upstairs", "--reflex", "downstairs"]) == 0
    assert "reflexes swapped to upstairs.fsm, downstairs.fsm:" in capsys.readouterr().out
    swapped = json.loads(out.read_text())
    assert swapped["reflexes"] == ["upstairs.fsm", "downstairs.fsm"] and swapped["reflexes_swapped"]
    assert set(swapped["summary"]["reflex_firings_per_episode"]) == {"UR", "DR"}
    plain = evaluate(run_dir / "latest.pt", task, episodes=2)
    none = evaluate(run_dir / "latest.pt", task, episodes=2, reflexes=[])
    assert not plain["reflexes_swapped"] and plain["reflexes"] == [] and none["reflexes_swapped"]
    assert none["episodes"] == plain["episodes"]  # the run had no reflexes: the same episodes
    bad = tmp_path / "bad.fsm"
    bad.write_text("reflex UR\ncode 1\non contact during flying\nresume retry\n")
    assert main(["eval", str(run_dir / "latest.pt"), "--task", str(task), "--episodes", "2",
                 "--reflex", str(bad)]) == 1
    err = capsys.readouterr().err
    assert "bad.fsm:3:19: error[E302" in err and "nothing was compiled" in err
    assert "Traceback" not in err
    assert main(["eval", "--bundle", str(tmp_path), "--task", "vel", "--no-reflexes"]) == 2
    assert "--no-reflexes score a checkpoint" in capsys.readouterr().err


def test_corrupt_checkpoint_is_refused_without_traceback(run_dir, tmp_path, capsys):
    bad = tmp_path / "bad"
    subprocess.run(["cp", "-r", str(run_dir), str(bad)], check=True)
    data = (bad / "latest.pt").read_bytes()
    (bad / "latest.pt").write_bytes(data[: len(data) // 2])
    for argv in (["eval", str(bad / "latest.pt"), "--task", "per"], None):
        assert (main(argv) if argv else main_train(bad, "--resume")) == 1
        err = capsys.readouterr().err
        assert "not a readable checkpoint" in err
        assert "Traceback" not in err and "internal error" not in err


def test_out_with_another_run_and_foreign_resume_are_refused(run_dir, capsys):
    before = (run_dir / "latest.pt").read_bytes()
    assert main_train(run_dir) == 1  # no --resume: the folder holds a run
    assert "already holds a run" in capsys.readouterr().err
    assert main(["train", "--agent", "pmtg", "--task", "train-flat", "--out", str(run_dir),
                 "--resume"]) == 1
    err = capsys.readouterr().err
    assert "trained for agent 'pmfsm', not 'pmtg'" in err
    assert "Traceback" not in err and "internal error" not in err
    assert (run_dir / "latest.pt").read_bytes() == before  # the run is left as it was


def test_unknown_config_key_is_refused(tmp_path, capsys):
    cfg = tmp_path / "bad.yaml"
    cfg.write_text("frames: 64\nnum_env: 4\n")
    assert main(["train", "--agent", "pmfsm", "--task", "train-flat", "--config", str(cfg),
                 "--out", str(tmp_path / "x")]) == 1
    err = capsys.readouterr().err
    assert f"{cfg}:2:1: error[E003 unknown-key]: unknown key 'num_env'" in err
    assert "did you mean 'num_envs'?" in err and "Traceback" not in err
    assert not (tmp_path / "x").exists()  # nothing half-written


def test_sigint_writes_a_checkpoint_then_exits(tmp_path):
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "pmfsm", "train", "--agent", "pmfsm", "--task", "train-flat",
           "--config", str(SMOKE), "--frames", "1000000", "--out", str(out), "--no-progress"]
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    # run.json is written early in set-up, before the env and collector exist: the signal
    # handler must already be in place then
    while time.monotonic() < deadline and not (out / "run.json").exists():
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    ckpt = torch.load(out / "latest.pt", weights_only=True)
    assert 0 < ckpt["frames"] < 1_000_000
    assert ckpt["frames"] == int(rows(out)[-1]["frames"])  # the checkpoint is the last batch
    assert "Traceback" not in err

