"""Two sweeps may write into one OUT folder (more seeds, another arm, side by side): a stop
request of one must reach its own runs only. With one `OUT/.stop` for every sweep a Ctrl-C of
one interrupted the other's running trainings, and the first driver to exit deleted the
file while the other's queued runs were still to start."""
import sys
from pathlib import Path

from pmfsm.sweep import engine
from pmfsm.sweep.driver import stop_file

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


def test_another_sweeps_stop_request_does_not_stop_this_run(tmp_path):
    out = tmp_path / "out"
    mine, theirs = stop_file(out), stop_file(out)
    out.mkdir()
    theirs.write_text("1")  # the other sweep was asked to stop
    board = Events()
    result = engine._execute(_job(tmp_path, mine), board)
    assert result["status"] == "done", result
    assert board.seen == [("train-flat/pmfsm/s0", "evaluating")]
    mine.write_text("1")  # this sweep was asked to stop: its queued run does not start
    assert engine._execute(_job(tmp_path, mine), Events()) == {"status": "stopped"}
