"""`pmfsm sweep` and `pmfsm table` were removed (experiment files replaced them): each is a
one-line error naming what to run instead, exit 1, whatever flags follow; neither is listed
in `pmfsm --help`."""
from __future__ import annotations

import subprocess
import sys

import pytest

from pmfsm.cli import REMOVED, SUBCOMMANDS, build_parser, main


@pytest.mark.parametrize("argv, instead", [
    (["sweep"], "pmfsm experiment run FILE"),
    (["sweep", "--agents", "pmfsm", "--tasks", "train-flat", "--out", "x"], "pmfsm experiment run FILE"),
    (["sweep", "--help"], "pmfsm experiment run FILE"),
    (["table", "--sweep", "results/sweeps/table1"], "pmfsm experiment report FILE"),
])
def test_a_removed_command_is_one_line_naming_its_replacement(argv, instead, capsys, tmp_path,
                                                               monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 1
    out, err = capsys.readouterr()
    assert err == (f"error: `pmfsm {argv[0]}` was removed; declare the arms in an experiment "
                   f"file and run `{instead}` (docs/experiments.md)\n")
    assert out == "" and list(tmp_path.iterdir()) == []


def test_the_removed_commands_are_gone_from_the_parser():
    assert set(REMOVED) == {"sweep", "table"} and not set(REMOVED) & set(SUBCOMMANDS)
    assert "sweep" not in build_parser().format_help()


def test_the_installed_entry_point_says_so_too():
    done = subprocess.run([sys.executable, "-m", "pmfsm", "sweep", "--seeds", "0-4"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 1 and "Traceback" not in done.stderr
    assert done.stderr.count("\n") == 1 and "was removed" in done.stderr
