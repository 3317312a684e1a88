"""Two drivers may run in one results folder (another arm, another stage, side by side): a
stop request of one must reach its own runs only. With one `OUT/.stop` for every driver a
Ctrl-C of one interrupted the other's running trainings, and the first driver to exit
deleted the file while the other's queued runs were still to start."""
import sys
from pathlib import Path

from pmfsm.experiment import engine
from pmfsm.experiment.engine import stop_file

REPO = Path(__file__).resolve().parents[2]


class Events:
    """Stands in for the driver's Ray Board actor: records the task's state reports."""

    def __init__(self):
        self.seen = []
        self.report = self

    def remote(self, name, state):
        self.seen.append((name, state))


def _job(tmp_path: Path, stop: Path) -> dict:
    run = tmp_path / "out" / "train-flat" / "pmfsm" / "s0"
    check = ["-m", "pmfsm", "compile", str(REPO / "gaits" / "trot.fsm"), "--check"]
    return {"name": "train-flat/pmfsm/s0", "folder": str(run), "todo": "eval",
            "train_cmd": [], "eval_cmds": {"check": check}, "env": None, "cwd": str(REPO),
            "python": sys.executable, "stop_file": str(stop)}


def test_each_driver_has_its_own_stop_file(tmp_path):
    out = tmp_path / "out"
    first, second = stop_file(out), stop_file(out)
    assert first != second and first.parent == second.parent == out
    assert first.name.startswith(".stop-") and second.name.startswith(".stop-")


def test_another_drivers_stop_request_does_not_stop_this_run(tmp_path):
    out = tmp_path / "out"
    mine, theirs = stop_file(out), stop_file(out)
    out.mkdir()
    theirs.write_text("1")  # the other driver was asked to stop
    board = Events()
    result = engine._execute(_job(tmp_path, mine), board)
    assert result["status"] == "done", result
    assert board.seen == [("train-flat/pmfsm/s0", "evaluating")]
    mine.write_text("1")  # this driver was asked to stop: its queued run does not start
    assert engine._execute(_job(tmp_path, mine), Events()) == {"status": "stopped"}
