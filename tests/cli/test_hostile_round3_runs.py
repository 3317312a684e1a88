"""Hostile input, round 3 (issue 38): runs never mix, outputs never go through links,
signals always say what happened, and work that cannot fit is refused up front.

- `pmfsm train --out DIR` holds DIR/.train.lock: a second writer is refused naming the
  holder (a real second process);
- an output that is a symbolic link, a dangling one or a loop is a usage error before any
  work;
- SIGTERM and SIGINT at any stage print `error: interrupted by ...` (exit 143 / 130);
- the memory of --num-envs / --episodes and --max-configs, and the physics work of an
  evaluation, are refused with their numbers;
- progress goes to a terminal only, and never shows `nan`.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from pmfsm import budget, progress
from pmfsm.cli import main
from pmfsm.errors import UserError
from pmfsm.train.lock import LOCK_NAME, run_lock

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "tests" / "train" / "fixtures" / "pmfsm-tiny.pt"
TRAIN = ["train", "--agent", "pmfsm", "--task", "train-flat", "--config", "smoke",
         "--no-progress"]


def run_main(argv) -> int:
    try:
        return main([str(a) for a in argv])
    except SystemExit as exit_:  # argparse exits by itself
        return exit_.code


def pmfsm(*argv, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "pmfsm", *map(str, argv)], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


# ---- one writer per run folder --------------------------------------------------------------
def test_a_second_training_into_a_locked_folder_is_refused_naming_the_holder(tmp_path):
    out = tmp_path / "run"
    with run_lock(out):  # this process is the writer
        proc = pmfsm(*TRAIN, "--out", out)
        _, err = proc.communicate(timeout=300)
        assert sorted(p.name for p in out.iterdir()) == [LOCK_NAME]  # nothing else written
    assert proc.returncode == 1, err
    assert "another training is writing this run folder" in err
    assert f"pid {os.getpid()}" in err and "Traceback" not in err
    # the holder gone, the folder is free again (the lock file stays; it holds nothing)
    with run_lock(out):
        pass


def test_the_lock_leaves_no_folder_behind_when_nothing_was_written(tmp_path):
    with pytest.raises(RuntimeError):
        with run_lock(tmp_path / "new"):
            raise RuntimeError("set-up failed")
    assert not (tmp_path / "new").exists()


@pytest.mark.slow  # a second training process (torch import): ~10 s
def test_a_lock_record_with_escapes_is_shown_escaped(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    with run_lock(out):
        (out / LOCK_NAME).write_text(json.dumps({"pid": 1, "host": "h\x1b[2J", "started": "t",
                                                 "command": "pmfsm \u202e train"}))
        proc = pmfsm(*TRAIN, "--out", out)
        _, err = proc.communicate(timeout=300)
    assert proc.returncode == 1 and "\x1b" not in err and "\u202e" not in err
    assert "\\x1b[2J" in err


# ---- links -----------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["link", "dangling", "loop", "through-loop"])
@pytest.mark.parametrize("argv, flag", [
    (TRAIN + ["--out"], "--out"),
    (["eval", str(TINY), "--task", "vel", "--json"], "--json"),
    (["export", str(TINY), "--out"], "--out"),
], ids=["train", "eval", "export"])
def test_an_output_through_a_link_is_refused_up_front(kind, argv, flag, tmp_path, capsys):
    (tmp_path / "real").mkdir()
    target = {"link": tmp_path / "real", "dangling": tmp_path / "none"}.get(kind)
    link = tmp_path / "out.json"
    if kind in ("loop", "through-loop"):
        link.symlink_to(link)
    else:
        link.symlink_to(target)
    path = link / "x.json" if kind == "through-loop" else link
    assert run_main(argv + [path]) == 2
    err = capsys.readouterr().err
    assert flag in err and ("link" in err) and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json", "real"]
    assert list((tmp_path / "real").iterdir()) == []


# ---- signals ----------------------------------------------------------------------------------
@pytest.mark.parametrize("signum, code, argv, says", [
    (signal.SIGTERM, 143, TRAIN, "before training started, nothing written"),
    (signal.SIGINT, 130, ["eval", str(TINY), "--task", "vel"], "pmfsm eval"),
], ids=["train-SIGTERM", "eval-SIGINT"])
@pytest.mark.parametrize("after_s", [0.5, 2.0])
def test_a_signal_at_set_up_prints_the_documented_message(signum, code, argv, says, after_s,
                                                          tmp_path):
    out = tmp_path / "run"
    proc = pmfsm(*argv, *(["--out", out] if argv is TRAIN else ["--json", tmp_path / "e.json"]))
    time.sleep(after_s)  # somewhere in the imports or the set-up: every stage says it
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    assert f"error: interrupted by {signal.Signals(signum).name} ({says})" in err
    assert "Traceback" not in err and "panicked" not in err
    assert not out.exists() and list(tmp_path.iterdir()) == []


# ---- memory and work ---------------------------------------------------------------------------
@pytest.mark.parametrize("argv, flag", [
    (TRAIN + ["--num-envs", "4096"], "--num-envs 4096"),
    (["eval", str(TINY), "--task", "vel", "--episodes", "4096"], "--episodes 4096"),
    (["demo", "--num-envs", "4096"], "--num-envs 4096"),
    (["compile", "--check", "trot", "--max-configs", "1000000"], "--max-configs 1000000"),
], ids=["train", "eval", "demo", "compile"])
def test_what_cannot_fit_in_memory_is_refused_up_front(argv, flag, monkeypatch, tmp_path,
                                                       capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(budget, "available_bytes", lambda: 1 << 30)  # a 1 GiB machine
    assert run_main(argv) == 2
    err = capsys.readouterr().err
    assert flag in err and "GiB" in err and "1.0 GiB available" in err
    assert list(tmp_path.iterdir()) == []


def test_absurd_work_is_refused_with_its_number(tmp_path, capsys):
    task = yaml.safe_load((REPO / "envs" / "vel.yaml").read_text())
    task.update(name="hour", episode_seconds=3600, physics_dt=1e-4)
    (tmp_path / "hour.yaml").write_text(yaml.safe_dump(task))
    assert run_main(["eval", TINY, "--task", tmp_path / "hour.yaml", "--episodes", "5000",
                     "--json", tmp_path / "e.json"]) == 1
    err = capsys.readouterr().err
    assert "144001 control steps x 250 substeps x 5000 robots = 1.8e+11" in err
    assert not (tmp_path / "e.json").exists()


def test_long_work_is_announced_and_short_work_is_not(capsys):
    budget.check_work("pmfsm eval", 1001, 5, 10)  # 5e4 robot-steps: seconds
    assert capsys.readouterr().err == ""
    budget.check_work("pmfsm eval", 144001, 250, 10)
    err = capsys.readouterr().err
    assert "3.6e+08 physics steps" in err and "hours" in err
    with pytest.raises(UserError, match="at most 1e\\+11"):
        budget.check_work("pmfsm eval", 144001, 250, 10_000)


# ---- progress ----------------------------------------------------------------------------------
def test_progress_never_shows_nan(monkeypatch, capsys, tmp_path):
    assert progress.value(float("nan")) == "-" and progress.value(None) == "-"
    assert progress.value(float("inf")) == "-" and progress.value(2.345, ".1f") == "2.3"
    from pmfsm.train.config import load_config
    from pmfsm.train.progress import CSV_FIELDS, ProgressLog

    monkeypatch.setattr(progress, "enabled", lambda no_progress=False: True)  # a terminal
    log = ProgressLog(tmp_path, load_config("smoke"), "pmfsm/train-flat", 0)
    row = {k: 0.0 for k in CSV_FIELDS}
    row.update(frames=256, fps=100.0, reward_per_step=0.01, episode_return=float("nan"))
    log.write(row, 256)
    log.bar.refresh()
    log.close()
    err = capsys.readouterr().err
    assert "ret=-" in err and "nan" not in err


@pytest.mark.slow  # three evaluations in subprocesses, two on a pseudo-terminal: ~30 s
def test_eval_progress_goes_to_a_terminal_only(tmp_path):
    import fcntl
    import pty
    import struct
    import termios

    task = yaml.safe_load((REPO / "envs" / "vel.yaml").read_text())
    task.update(name="short-vel", episode_seconds=1.0)
    (tmp_path / "short-vel.yaml").write_text(yaml.safe_dump(task))
    argv = ["eval", TINY, "--task", tmp_path / "short-vel.yaml", "--episodes", "1"]
    piped = pmfsm(*argv)
    _, err = piped.communicate(timeout=300)
    assert piped.returncode == 0 and "eval short-vel" not in err  # stderr is a pipe: no bar
    shown = {}
    for extra in ([], ["--no-progress"]):
        leader, follower = pty.openpty()
        fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
        proc = subprocess.Popen([sys.executable, "-m", "pmfsm", *map(str, argv + extra)],
                                cwd=REPO, stdout=subprocess.DEVNULL, stderr=follower)
        os.close(follower)
        chunks = []
        while True:
            try:
                data = os.read(leader, 4096)
            except OSError:  # the child closed the terminal
                break
            if not data:
                break
            chunks.append(data)
        proc.wait(timeout=300)
        os.close(leader)
        shown[bool(extra)] = b"".join(chunks).decode("utf-8", "replace")
        assert proc.returncode == 0
    assert "eval short-vel" in shown[False] and "nan" not in shown[False]
    assert "eval short-vel" not in shown[True]
