"""Typed PPO config: the stock files validate, unknown keys and bad values are refused."""
from pathlib import Path

import pytest

from pmfsm.errors import UserError
from pmfsm.train.config import PPOConfig, load_config


def test_stock_configs_validate():
    cfg = load_config()  # the stock configs/ppo.yaml
    assert cfg.frames == 2_000_000  # the paper's 2000 rollouts x 25 s x 40 Hz
    assert cfg.actor_hidden == (128, 64) and cfg.critic_hidden == (128, 64)
    assert cfg.frames_per_batch == cfg.num_envs * cfg.steps_per_env
    smoke = load_config("smoke")  # a stock name, like configs/smoke.yaml
    assert smoke == load_config(Path(__file__).parents[2] / "configs" / "smoke.yaml")
    assert smoke.frames < 10_000


def test_overrides_apply_and_none_is_ignored():
    cfg = load_config(frames=1234, num_envs=None)
    assert cfg.frames == 1234 and cfg.num_envs == load_config().num_envs


def test_unknown_key_is_refused_with_line_and_caret(tmp_path: Path):
    f = tmp_path / "bad.yaml"
    f.write_text("frames: 100\nlearning_rate: 1.0e-3\nlerning_rate: 3\n")
    with pytest.raises(UserError) as exc:
        load_config(f)
    text = exc.value.render()
    assert f"{f}:3:1: error[E003 unknown-key]" in text and "unknown key 'lerning_rate'" in text
    assert exc.value.problems == [(3, 1, "unknown key 'lerning_rate'")]


def test_nested_unknown_key_and_bad_value(tmp_path: Path):
    f = tmp_path / "bad.yaml"
    f.write_text("collector:\n  backend: local\n  procs: 2\nepochs: -1\n")
    with pytest.raises(UserError) as exc:
        load_config(f)
    text = exc.value.render()
    lines = [(line, col) for line, col, _ in exc.value.problems]
    assert lines == [(3, 3), (4, 9)], exc.value.problems  # the key, then the bad value
    assert "unknown key 'procs'" in text and "epochs:" in text


def test_envs_must_split_over_processes():
    with pytest.raises(ValueError):
        PPOConfig(num_envs=6, collector={"processes": 4})


def test_missing_and_malformed_files(tmp_path: Path):
    with pytest.raises(UserError, match="config file not found"):
        load_config(tmp_path / "nope.yaml")
    f = tmp_path / "broken.yaml"
    f.write_text("frames: [1, 2\n")
    with pytest.raises(UserError, match="invalid YAML"):
        load_config(f)
