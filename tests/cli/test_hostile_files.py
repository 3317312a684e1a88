"""Hostile input files, second round (issue 22): every class of input below ends in exit 1
or 2 with a located message, never "internal error" (exit 70), a traceback or a hang.

Classes: integers past Python's 4300-digit limit, devices and fifos where a file belongs,
YAML 1.1's base-60 and octal numbers, a byte-order mark, sizes that would allocate without
bound, damaged run JSON, an output that is its own input, MuJoCo's log file."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from pmfsm.cli import main

REPO = Path(__file__).resolve().parents[2]
HUGE = "9" * 5000  # past Python's int() limit of 4300 digits


def run(argv, capsys) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert code not in (70,) and "internal error" not in err and "Traceback" not in err, err
    return code, out, err


def replaced(tmp_path: Path, stock: str, key: str, value: str, name: str | None = None) -> Path:
    """A copy of a stock file with the line `key ...` (or `key: ...`) given `value`."""
    lines = (REPO / stock).read_text().splitlines()
    (i,) = [i for i, line in enumerate(lines) if line.split(":")[0].split(" ")[0] == key]
    sep = ": " if stock.endswith((".yaml", ".yml")) else " "
    lines[i] = f"{key}{sep}{value}"
    path = tmp_path / (name or Path(stock).name)
    path.write_text("\n".join(lines) + "\n")
    return path


TRAIN = ["train", "--agent", "pmfsm", "--task", "train-flat", "--no-progress"]


def _commands(path: Path, kind: str, tmp_path: Path) -> list:
    out = tmp_path / "out"
    return {"config": TRAIN + ["--config", path, "--out", out],
            "task": ["train", "--agent", "pmfsm", "--task", path, "--out", out],
            "gait": ["compile", path, "--check"],
            "experiment": ["experiment", "status", path],
            }[kind]


# ---- integers past the 4300-digit limit: E012, short, located; JSON stays JSON ---------
@pytest.mark.parametrize("stock, key, kind", [
    ("configs/smoke.yaml", "frames", "config"), ("configs/smoke.yaml", "learning_rate", "config"),
    ("envs/train-flat.yaml", "episode_seconds", "task"),
    ("gaits/trot.yaml", "timeout", "gait"), ("gaits/trot.fsm", "timeout", "gait"),
])
@pytest.mark.parametrize("sign", ["", "-"])
def test_huge_integers_are_a_located_number_range_error(tmp_path, capsys, stock, key, kind,
                                                         sign):
    path = replaced(tmp_path, stock, key, sign + HUGE)
    code, _, err = run(_commands(path, kind, tmp_path), capsys)
    assert code == 1 and "E012" in err and f"{path}:" in err
    assert max(len(line) for line in err.splitlines()) < 300  # not 5000 digits
    assert not (tmp_path / "out").exists()


def test_huge_integers_in_an_experiment_file_and_in_expressions(tmp_path, capsys):
    exp = tmp_path / "e.yaml"
    exp.write_text(f"name: x\ntrain:\n  frames: {HUGE}\n")
    code, _, err = run(["experiment", "status", exp], capsys)
    assert code == 1 and f"{exp}:3:11" in err and "E012" in err
    gait = replaced(tmp_path, "gaits/trot.fsm", "const", f"hip_nom = {HUGE}")
    code, out, err = run(["compile", gait, "--check", "--format", "json"], capsys)
    found = json.loads(out)  # still JSON
    assert code == 1 and [d["code"] for d in found] == ["E012"]
    assert len(found[0]["message"]) < 200


# ---- devices, fifos, folders where a file belongs ----------------------------------------
def _fifo(tmp_path, name):
    path = tmp_path / name
    os.mkfifo(path)
    return path


@pytest.fixture
def deadline():
    """Fail (not hang) a test whose command has not returned in 120 s."""
    import signal

    def expired(signum, frame):
        raise TimeoutError("the command did not return within 120 s")

    old = signal.signal(signal.SIGALRM, expired)
    signal.alarm(120)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


@pytest.mark.parametrize("flag", ["--config", "--task", "--gait", "--reflex", "experiment"])
@pytest.mark.parametrize("target", ["/dev/zero", "fifo"])
def test_a_device_or_fifo_is_refused_without_reading_it(tmp_path, capsys, deadline, flag,
                                                         target):
    path = _fifo(tmp_path, "f.yaml" if flag != "--reflex" else "f.fsm") if target == "fifo" \
        else Path(target)
    argv = {"experiment": ["experiment", "status", path],
            "--reflex": ["train", "--agent", "pmfsm-reflex", "--task", "train-flat",
                         "--reflex", path, "--out", tmp_path / "o"],
            "--task": ["train", "--agent", "pmfsm", "--task", path, "--out", tmp_path / "o"],
            }.get(flag, TRAIN + [flag, path, "--out", tmp_path / "o"])
    code, _, err = run(argv, capsys)  # a read of /dev/zero or a fifo would not end
    assert code in (1, 2), err
    assert "regular file" in err or "not a spec file" in err or "not found" in err
    assert not (tmp_path / "o").exists()


def test_compile_refuses_a_device_among_its_reflexes(tmp_path, capsys):
    fifo = _fifo(tmp_path, "r.fsm")
    code, _, err = run(["compile", "trot", "--reflex", fifo, "--check"], capsys)
    assert code == 2 and "is not a regular file" in err


# ---- YAML 1.1 surprises: base 60 and octal are refused where they are written -----------
@pytest.mark.parametrize("value, reads", [("1:30", "90"), ("8:32", "512"), ("1:30.5", "90.5"),
                                          ("-1:00", "-60"), ("010", "8"), ("0_17", "15")])
@pytest.mark.parametrize("stock, key, kind", [
    ("configs/smoke.yaml", "frames", "config"), ("envs/train-flat.yaml", "episode_seconds", "task"),
    ("gaits/trot.yaml", "timeout", "gait")])
def test_yaml_1_1_numbers_are_refused_with_their_reading(tmp_path, capsys, value, reads, stock,
                                                          key, kind):
    path = replaced(tmp_path, stock, key, value)
    code, _, err = run(_commands(path, kind, tmp_path), capsys)
    line = next(i for i, t in enumerate(path.read_text().splitlines(), 1) if t.startswith(key))
    assert code == 1 and f"{path}:{line}:{len(key) + 3}" in err
    assert f"would read as {reads}" in err and ("base-60" in err or "octal" in err)


def test_quoted_or_plain_decimal_numbers_are_read_as_written(tmp_path, capsys):
    task = replaced(tmp_path, "envs/train-flat.yaml", "description", "'1:30'")
    from pmfsm.envs.task import load_task

    assert load_task(task).description == "1:30"
    from pmfsm.train.config import load_config

    for value, expected in (("0", 0), ("-0", 0), ("10", 10), ("0x10", 16), ("1_000", 1000)):
        cfg = tmp_path / "c.yaml"
        cfg.write_text(f"entropy_coeff: {value}\n")
        assert load_config(cfg).entropy_coeff == expected


# ---- a byte-order mark: the same in .fsm and YAML ----------------------------------------
@pytest.mark.parametrize("stock", ["gaits/trot.fsm", "gaits/trot.yaml", "reflexes/upstairs.fsm"])
def test_a_byte_order_mark_is_accepted_in_every_spec_syntax(tmp_path, capsys, stock):
    path = tmp_path / Path(stock).name
    path.write_bytes(b"\xef\xbb\xbf" + (REPO / stock).read_bytes())
    code, _, err = run(["compile", path, "--check"], capsys)
    assert code == 0, err


def test_a_byte_order_mark_keeps_line_one_columns(tmp_path, capsys):
    fsm, yml = tmp_path / "a.fsm", tmp_path / "a.yaml"
    fsm.write_bytes(b"\xef\xbb\xbfgaitt trot\n")
    yml.write_bytes(b"\xef\xbb\xbfgaitt: trot\n")
    _, _, err = run(["compile", fsm, yml, "--check"], capsys)
    assert f"{fsm}:1:1:" in err and f"{yml}:1:1:" in err


# ---- sizes that allocate: bounded where they enter -----------------------------------------
@pytest.mark.parametrize("key, value, words", [
    ("num_envs", "100000000", "less than or equal to 65536"),
    ("actor_hidden", "[100000000]", "less than or equal to 8192"),
    ("critic_hidden", "[0]", "greater than or equal to 1"),
    ("actor_hidden", "[-64, 64]", "greater than or equal to 1"),
    ("actor_hidden", "[" + ", ".join(["8"] * 40) + "]", "at most 16"),
    ("torch_threads", "100000", "less than or equal to 1024"),
    ("minibatch_size", "100000", "larger than a batch"),
    ("steps_per_env", "10000000", "frames per batch"),
])
def test_implausible_config_sizes_are_refused(tmp_path, capsys, key, value, words):
    cfg = tmp_path / "c.yaml"
    cfg.write_text((REPO / "configs/smoke.yaml").read_text() + f"{key}: {value}\n"
                   if key not in (REPO / "configs/smoke.yaml").read_text() else
                   replaced(tmp_path, "configs/smoke.yaml", key, value).read_text())
    code, _, err = run(TRAIN + ["--config", cfg, "--out", tmp_path / "o"], capsys)
    assert code == 1 and words in err and f"{cfg}:" in err, err


@pytest.mark.parametrize("argv", [
    ["train", "--agent", "pmfsm", "--task", "train-flat", "--num-envs", "100000000"],
    ["eval", "x.pt", "--task", "vel", "--episodes", "100000000"],
    ["demo", "--num-envs", "100000000"],
    ["robustness", "x.pt", "--episodes", "100000000"],
])
def test_implausible_robot_counts_from_flags_are_usage_errors(capsys, argv):
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 2 and "at most 65536 robots" in capsys.readouterr().err


@pytest.mark.parametrize("path, value, words", [
    (("physics_dt",), "1.0e-20", "greater than or equal to 0.0001"),
    (("episode_seconds",), "1.0e+30", "longer than 3600"),
    (("episode_seconds",), "0.001", "shorter than one control step"),
    (("pushes",), "{count: [0, 200000000]}", "at most 1000 pushes"),
    (("velocity",), "{v_max: {min: 1.0e-30, max: 1.0}, ramp_up: {min: 1, max: 2}, hold: "
     "{min: 1, max: 2}, ramp_down: {min: 1, max: 2}}", "at least 0.01 m/s"),
])
def test_implausible_task_values_are_refused(tmp_path, capsys, path, value, words):
    text = (REPO / "envs/train-flat.yaml").read_text()
    # drop the block the key opens (its indented lines) and write the hostile value
    out, skip = [], False
    for line in text.splitlines():
        if line.startswith(path[0] + ":"):
            skip = True
            continue
        if skip and line.startswith((" ", "\t")):
            continue
        skip = False
        out.append(line)
    task = tmp_path / "t.yaml"
    task.write_text("\n".join(out) + f"\n{path[0]}: {value}\n")
    code, _, err = run(["train", "--agent", "pmfsm", "--task", task, "--out", tmp_path / "o"],
                       capsys)
    assert code == 1 and words in err and f"{task}:" in err, err


def test_stairs_needing_too_many_boxes_are_refused_naming_the_key(tmp_path, capsys):
    task = tmp_path / "s.yaml"
    text = (REPO / "envs/str.yaml").read_text()
    import re

    task.write_text(re.sub(r"(?m)^(\s+min_tread:)\s*[0-9.]+", r"\1 0.000001", text))
    code, _, err = run(["train", "--agent", "pmfsm", "--task", task, "--out", tmp_path / "o"],
                       capsys)
    assert code == 1 and "min_tread" in err and "at most 2000" in err, err


def test_a_checkpoint_with_implausible_sizes_is_refused(tmp_path, capsys):
    import torch

    state = torch.load(REPO / "tests/train/fixtures/pmfsm-tiny.pt", weights_only=True)
    for key, value in (("num_envs", 10**8), ("actor_hidden", [10**8]), ("critic_hidden", [0])):
        bad = dict(state, config={**state["config"], key: value})
        torch.save(bad, tmp_path / "x.pt")
        code, _, err = run(["eval", tmp_path / "x.pt", "--task", "vel"], capsys)
        assert code == 1 and "damaged checkpoint" in err and key in err or "config" in err


# ---- an output that is its own input -------------------------------------------------------
@pytest.mark.parametrize("command", ["compile", "graph"])
def test_an_output_that_is_the_input_is_refused(tmp_path, capsys, command, monkeypatch):
    source = tmp_path / "a.fsm"
    source.write_text((REPO / "gaits/trot.fsm").read_text())
    link = tmp_path / "link.json"
    link.symlink_to(source)
    monkeypatch.chdir(tmp_path)
    for output in ("a.fsm", str(source), "./a.fsm", "link.json"):
        code, _, err = run([command, "a.fsm", "-o", output], capsys)
        assert code == 2 and "is the input file" in err
    assert source.read_text() == (REPO / "gaits/trot.fsm").read_text()
    code, _, _ = run([command, "a.fsm", "-o", "b.out"], capsys)
    assert code == 0 and (tmp_path / "b.out").exists()


# ---- MuJoCo's log file -------------------------------------------------------------------
def test_mujoco_warnings_write_no_log_file_in_the_working_folder(tmp_path):
    code = ("import numpy as np, mujoco, pmfsm.envs.sim\n"
            "m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><body><freejoint/>"
            "<geom size=\".1\"/></body></worldbody></mujoco>')\n"
            "d = mujoco.MjData(m); d.qvel[:] = np.nan; mujoco.mj_step(m, d)\n"
            "assert sum(w.number for w in d.warning) > 0  # a warning did happen\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                       text=True, env={**os.environ, "PYTHONPATH": str(REPO)}, timeout=120)
    assert r.returncode == 0, r.stderr
    assert list(tmp_path.iterdir()) == []


# ---- the wrong kind of spec for an agent --------------------------------------------------
def test_a_pmtg_agent_given_an_fsm_gait_is_told_what_it_takes(tmp_path, capsys):
    code, _, err = run(["train", "--agent", "pmtg", "--task", "train-flat", "--gait",
                        REPO / "gaits/trot.fsm", "--out", tmp_path / "o"], capsys)
    assert code == 1 and "PMTG agents take a trajectory generator (TG) spec" in err
    assert "invalid YAML" not in err and not (tmp_path / "o").exists()


@pytest.mark.parametrize("argv", [
    ["train", "--agent", "pmfsm", "--task", "train-flat", "--frames", HUGE],
    ["compile", "trot", "--max-configs", HUGE],
    ["eval", "x.pt", "--task", "vel", "--scenario-seed", HUGE],
])
def test_huge_integers_in_flags_are_short_usage_errors(capsys, argv):
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and len(err) < 600, err[:300]


def test_a_task_file_that_is_not_utf8_is_a_message(tmp_path, capsys):
    task = tmp_path / "t.yaml"
    task.write_bytes((REPO / "envs/train-flat.yaml").read_bytes() + b"# caf\xe9\n")
    code, _, err = run(["train", "--agent", "pmfsm", "--task", task, "--out", tmp_path / "o"],
                       capsys)
    assert code == 1 and "is not UTF-8 text" in err and "line" in err


def test_a_short_episode_is_refused_with_the_default_metric_too(tmp_path, capsys):
    text = (REPO / "envs/train-flat.yaml").read_text()
    import re

    text = re.sub(r"(?ms)^metric:.*?(?=^\S|\Z)", "", text)  # the default metric block
    task = tmp_path / "t.yaml"
    task.write_text(re.sub(r"(?m)^episode_seconds:.*$", "episode_seconds: 0.1", text))
    code, _, err = run(["train", "--agent", "pmfsm", "--task", task, "--out", tmp_path / "o"],
                       capsys)
    assert code == 1 and "stride_seconds 0.5 s must lie between" in err


@pytest.mark.parametrize("command", ["compile", "graph"])
def test_help_names_the_stock_gaits(capsys, command):
    from pmfsm import assets

    with pytest.raises(SystemExit):
        main([command, "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert all(name in out for name in assets.stock_names("gait"))
