"""`pmfsm train --robot` runs a few PPO iterations on the Go1 and the hexapod, stores the
robot file's text in the checkpoint, and `pmfsm eval` runs the checkpoint on its robot."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch

REPO = Path(__file__).resolve().parents[2]
SMOKE = REPO / "configs" / "smoke.yaml"  # 4 robots x 32 steps per batch, 512 frames


def pmfsm(*args, timeout=300):
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.run([sys.executable, "-m", "pmfsm", *map(str, args)], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=timeout)


# Each robot trains for real and evaluates through the CLI: ~50 s apiece on the 2-core CI machine,
# so `-m slow`; tests/envs/test_robots.py (open-loop walks on each robot) stays in the default run.
@pytest.mark.slow
@pytest.mark.parametrize("robot, gait, act", [("go1", None, 11), ("hexapod", "hexapod_tripod", 15)])
def test_train_and_eval_on_another_robot(tmp_path, robot, gait, act):
    out = tmp_path / robot
    extra = ("--gait", gait) if gait else ()
    r = pmfsm("train", "--agent", "pmfsm", "--task", "train-flat", "--robot", robot, *extra,
              "--config", SMOKE, "--out", out, "--no-progress")
    assert r.returncode == 0, r.stderr
    ckpt = torch.load(out / "latest.pt", weights_only=True)
    assert ckpt["frames"] == 512 and ckpt["action_dim"] == act
    stored = ckpt["specs"]["robot"]
    assert stored["text"] == (REPO / "envs" / "robots" / f"{robot}.yaml").read_text()
    # eval rebuilds the env on the checkpoint's robot (no --robot needed); a 2 s episode
    short = tmp_path / "short.yaml"
    short.write_text((REPO / "envs" / "vel.yaml").read_text().replace(
        "episode_seconds: 25", "episode_seconds: 2"))
    r = pmfsm("eval", out / "latest.pt", "--task", short, "--episodes", "1",
              "--json", tmp_path / "e.json")
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "e.json").read_text())["robot"] == robot
