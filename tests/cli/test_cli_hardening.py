"""Every CLI path ends in a message and an exit code: bad flags and output paths are
refused before any work, signals stop set-up at once, closed pipes and internal errors
print one line, never a traceback."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pmfsm import cli
from pmfsm.cli import main

REPO = Path(__file__).resolve().parents[2]
SMOKE = REPO / "configs" / "smoke.yaml"


def run_main(argv) -> int:
    try:
        return main([str(a) for a in argv])
    except SystemExit as exit_:  # argparse exits by itself
        return exit_.code


@pytest.fixture
def any_file(tmp_path):
    p = tmp_path / "some.pt"
    p.write_bytes(b"not looked at: flags and outputs are checked first")
    return p


BAD_FLAGS = [
    ["train", "--agent", "pmfsm", "--task", "train-flat", "--seed", str(2**64)],
    ["train", "--agent", "pmfsm", "--task", "train-flat", "--seed", "-1"],
    ["train", "--agent", "pmfsm", "--task", "train-flat", "--frames", "0"],
    ["train", "--agent", "pmfsm", "--task", "train-flat", "--num-envs", "-3"],
    ["demo", "--seconds", "nan"], ["demo", "--seconds", "inf"], ["demo", "--seconds", "-1"],
    ["demo", "--seconds", "1e400"], ["demo", "--seconds", "0"], ["demo", "--num-envs", "0"],
    ["demo", "--scenario-seed", "99999999999999999999999"],
    ["bench", "--nthread", "0"], ["bench", "--nthread", "-1"], ["bench", "--steps", "0"],
    ["bench", "--num-envs", "16", "0"],
    ["eval", "CKPT", "--task", "vel", "--episodes", "0"],
    ["eval", "CKPT", "--task", "vel", "--scenario-seed", str(2**70)],
    ["robustness", "CKPT", "--untrained", "nosuch"], ["robustness", "CKPT", "--episodes", "0"],
]


@pytest.mark.parametrize("argv", BAD_FLAGS, ids=lambda a: " ".join(a)[:60])
def test_bad_flag_values_are_usage_errors_before_any_work(argv, any_file, tmp_path, capsys,
                                                          monkeypatch):
    monkeypatch.chdir(tmp_path)
    code = run_main([any_file if a == "CKPT" else a for a in argv])
    err = capsys.readouterr().err
    assert code == 2 and "error: argument" in err and "Traceback" not in err
    assert [p.name for p in tmp_path.iterdir()] == ["some.pt"]  # nothing written


@pytest.mark.parametrize("flag, name, message", [
    ("--json", "DIR", "is a folder"), ("--json", "out.txt", "expected .json"),
    ("--json", "FILE/x.json", "is a file, not a folder"),
    ("--video", "DIR", "is a folder"), ("--video", "clip.gif", "expected .mp4"),
    ("--video", "clip", "no extension"),
    ("--plot-feet", "feet.xyz", "expected .png"), ("--plot-feet", "DIR", "is a folder"),
])
def test_eval_outputs_are_checked_before_the_evaluation(flag, name, message, any_file,
                                                        tmp_path, capsys):
    (tmp_path / "dir").mkdir()
    (tmp_path / "file").write_text("x")
    target = {"DIR": tmp_path / "dir"}.get(name, tmp_path / name.replace("FILE", "file"))
    code = run_main(["eval", any_file, "--task", "vel", flag, target])
    err = capsys.readouterr().err
    assert code == 2 and message in err and flag in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_robustness_pools_a_checkpoint_given_twice_once(any_file, tmp_path, monkeypatch, capsys):
    from pmfsm.evaluate import robustness_report

    seen = []
    monkeypatch.setattr(robustness_report, "measure", lambda ckpts, *a, **kw: seen.extend(ckpts) or {})
    monkeypatch.setattr(robustness_report, "print_report", lambda result: None)
    other = tmp_path / "other.pt"
    other.write_bytes(b"x")
    monkeypatch.chdir(tmp_path)
    assert run_main(["robustness", any_file, "other.pt", "./some.pt", other]) == 0
    assert seen == [any_file, Path("other.pt")]
    assert "given twice is used once" in capsys.readouterr().err


def test_train_out_must_be_a_folder(tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("x")
    assert run_main(["train", "--agent", "pmfsm", "--task", "train-flat", "--out", afile]) == 2
    assert "--out" in capsys.readouterr().err and afile.read_text() == "x"


def test_output_path_checker_for_other_commands(tmp_path):
    from pmfsm.cli.paths import check_output_dir, check_output_file
    from pmfsm.errors import UsageError

    assert check_output_file(tmp_path / "new" / "deeper" / "x.json", "-o") is not None
    for bad in (tmp_path, tmp_path / "f" / "x.json"):
        (tmp_path / "f").write_text("x") if not (tmp_path / "f").exists() else None
        with pytest.raises(UsageError):
            check_output_file(bad, "-o")
    with pytest.raises(UsageError, match="is not a folder"):
        check_output_dir(tmp_path / "f", "--out")


# ---- main: whatever the exception, a message and an exit code ----------------------
@pytest.mark.parametrize("exc, code, text", [
    (OSError(28, "No space left on device", "/data/out.json"), 1,
     "error: No space left on device: /data/out.json"),
    (PermissionError(13, "Permission denied", "/root/x"), 1, "Permission denied: /root/x"),
    (RuntimeError("boom\nsecond line"), 70, "internal error: RuntimeError: boom second line"),
    (RecursionError("maximum recursion depth exceeded"), 70, "internal error: RecursionError"),
    (KeyError("metric"), 70, "internal error: KeyError"),
    (KeyboardInterrupt(), 130, "interrupted"),
])
def test_any_exception_is_one_message_and_an_exit_code(exc, code, text, monkeypatch, capsys):
    import pmfsm.cli.schema as schema

    def explode(args):
        raise exc

    monkeypatch.setattr(schema, "run", explode)
    monkeypatch.delenv("PMFSM_DEBUG", raising=False)
    assert run_main(["schema"]) == code
    err = capsys.readouterr().err
    assert text in err and "Traceback" not in err
    if code == 70:
        assert "PMFSM_DEBUG=1" in err
        monkeypatch.setenv("PMFSM_DEBUG", "1")
        with pytest.raises(type(exc)):
            main(["schema"])


def test_a_subcommand_that_fails_to_import_is_not_hidden(monkeypatch, capsys):
    monkeypatch.setitem(cli.SUBCOMMANDS, "ghost", "ghost_cmd_not_there")
    monkeypatch.delenv("PMFSM_DEBUG", raising=False)
    assert run_main(["ghost"]) == 70
    assert "No module named 'pmfsm.cli.ghost_cmd_not_there'" in capsys.readouterr().err
    assert run_main(["--help"]) == 70  # the full parser imports every subcommand


def test_a_closed_stdout_is_a_quiet_exit(tmp_path):
    proc = subprocess.Popen([sys.executable, "-m", "pmfsm", "demo", "--seconds", "0.1"],
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()  # like `| head -0`: every write hits a closed pipe
    _, err = proc.communicate(timeout=120)
    # stderr holds at most the start-up line naming the physics settings (issue 42), no error
    said = [line for line in err.decode().splitlines() if not line.startswith("physics of robot ")]
    assert proc.returncode == 141 and said == []


def test_a_pipe_closed_mid_output(monkeypatch, capsys):
    import io

    class ClosedPipe(io.StringIO):
        def write(self, text):
            raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(sys, "stdout", ClosedPipe())
    assert main(["schema"]) == 141
    assert capsys.readouterr().err == ""


def test_physics_blowing_up_on_every_robot_fails_the_demo(monkeypatch, capsys):
    from pmfsm.envs.sim import BatchedSim

    real_step = BatchedSim.step

    def runaway(self, ctrl, force=None):
        self._qvel[:] = 1e9  # every robot's velocities diverge: MuJoCo's state is garbage
        return real_step(self, ctrl, force)

    monkeypatch.setattr(BatchedSim, "step", runaway)
    assert main(["demo", "--seconds", "0.1", "--num-envs", "2"]) == 1
    assert "the physics blew up on every robot (2 of 2)" in capsys.readouterr().err


# ---- signals: set-up stops at once, nothing written ----------------------------------
SLOW_SETUP = """
import pathlib, sys, time
import pmfsm.envs
def slow_make_env(*args, **kwargs):  # stands for a slow load: a huge task file, a big model
    pathlib.Path(sys.argv[1]).touch()
    time.sleep(60)
pmfsm.envs.make_env = slow_make_env
from pmfsm.cli import main
sys.exit(main(["train", "--agent", "pmfsm", "--task", "train-flat", "--config", sys.argv[3],
               "--out", sys.argv[2], "--no-progress"]))
"""


@pytest.mark.parametrize("signum, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_during_set_up_exits_at_once_with_nothing_written(tmp_path, signum, code):
    marker, out = tmp_path / "loading", tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-c", SLOW_SETUP, marker, out, SMOKE], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not marker.exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert marker.exists(), proc.communicate()[1]
    proc.send_signal(signum)
    try:
        _, err = proc.communicate(timeout=20)  # the sleep has 60 s left: "at once"
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail("the signal did not stop the process during set-up")
    name = signal.Signals(signum).name
    assert proc.returncode == code, err
    assert f"interrupted by {name} (before training started, nothing written)" in err
    assert "Traceback" not in err and not out.exists()


def test_the_stop_flag_checkpoints_only_once_armed():
    from pmfsm.errors import Interrupted
    from pmfsm.train.ppo import StopFlag

    stop = StopFlag()
    with pytest.raises(Interrupted) as err:
        stop(signal.SIGTERM, None)
    assert err.value.exit_code == 143 and stop.signum is None
    stop.arm()
    stop(signal.SIGINT, None)  # training: set the flag, checkpoint after the batch
    assert stop.signum == signal.SIGINT
    with pytest.raises(Interrupted):  # a second signal: stop now
        stop(signal.SIGINT, None)


def test_top_level_help_lists_every_subcommand(capsys):
    assert run_main(["--help"]) == 0  # argparse %-formats each help line ("50 % impulse")
    out = capsys.readouterr().out
    assert all(f"\n    {name}" in out for name in cli.SUBCOMMANDS), out
    assert "50 % impulse" in out  # a literal % survives the formatting
    assert not any(f"\n    {name}" in out for name in cli.REMOVED), out  # removed: not listed
