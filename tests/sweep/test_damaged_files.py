"""Damaged run files (issue 22): a sweep's JSON that is deep, huge, of the wrong shape or not
JSON at all reads as "not done yet" or is refused with a message; a sweep of too many runs
is refused and a large grid plans in seconds (its config read once)."""
from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

from pmfsm.cli import main
from pmfsm.errors import UserError
from pmfsm.inputs import json_object, read_json
from pmfsm.sweep.runs import _evals_done, trained
from pmfsm.sweep.spec import load_spec, parse_set_flags

DAMAGED = {
    "deep": "[" * 100_000 + "]" * 100_000,
    "huge int": "{\"frames\": " + "9" * 5000 + "}",
    "not json": "{frames: 1",
    "not utf-8": b"\xff\xfe{}",
    "list": "[1, 2]",
    "wrong types": "{\"frames\": \"many\", \"episodes\": {\"a\": 1}, \"summary\": [1]}",
    "empty": "",
}


def _write(path: Path, content) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    return path


@pytest.mark.parametrize("kind", DAMAGED)
def test_a_damaged_json_file_is_one_message(tmp_path, kind):
    path = _write(tmp_path / "x.json", DAMAGED[kind])
    if kind in ("list", "wrong types"):
        assert read_json(path) is not None  # JSON: the caller judges the shape
        assert json_object(path) is None or kind == "wrong types"
        return
    with pytest.raises(UserError) as err:
        read_json(path, "eval result")
    assert str(path) in err.value.message and "\n" not in err.value.message
    assert json_object(path) is None


@pytest.mark.parametrize("kind", DAMAGED)
def test_damaged_run_files_read_as_not_done(tmp_path, kind):
    folder = tmp_path / "run"
    _write(folder / "summary.json", DAMAGED[kind])
    _write(folder / "latest.pt", b"x")
    _write(folder / "eval" / "vel.json", DAMAGED[kind])
    assert trained(folder, 128) is False
    assert _evals_done(folder, ("vel",), 10) is False


@pytest.mark.parametrize("kind", DAMAGED)
def test_a_damaged_aggregate_is_refused_by_table(tmp_path, capsys, kind):
    _write(tmp_path / "aggregate.json", DAMAGED[kind])
    code = main(["table", "--sweep", str(tmp_path), "--aggregate"])
    err = capsys.readouterr().err
    assert code in (1, 2) and "internal error" not in err and "aggregate.json" in err


@pytest.mark.parametrize("cells", [[1, 2], [{}], [{"agent": "a", "test": 3}]])
def test_an_aggregate_with_cells_of_the_wrong_shape_is_refused(tmp_path, capsys, cells):
    _write(tmp_path / "aggregate.json", json.dumps({"cells": cells, "improvement": []}))
    code = main(["table", "--sweep", str(tmp_path), "--aggregate"])
    err = capsys.readouterr().err
    assert code == 2 and ("damaged" in err or "not a sweep aggregate" in err), err


def test_a_grid_of_too_many_runs_is_refused():
    flags = {"agents": ["pmfsm"], "tasks": ["train-flat"], "seeds": "0-999",
             "set": parse_set_flags(["learning_rate=" + ",".join(["1e-4", "2e-4"] * 6)])}
    from pmfsm.errors import UsageError
    from pmfsm.sweep.spec import grid

    with pytest.raises(UsageError, match="12000 runs .* at most 10000"):
        grid(load_spec(None, flags))


def test_a_large_grid_plans_in_seconds(tmp_path):
    from pmfsm.sweep.runs import plan
    from pmfsm.sweep.spec import grid

    rates = ",".join(f"{1e-4 * (i + 1):.1e}" for i in range(50))
    spec = load_spec(None, {"agents": ["pmfsm", "pmtg"], "tasks": ["train-flat"],
                            "seeds": "0-49", "set": parse_set_flags([f"learning_rate={rates}"])})
    runs = grid(spec)
    assert len(runs) == 5000
    t0 = time.perf_counter()
    planned = [plan(tmp_path, spec, r, ("vel",)) for r in runs]
    assert time.perf_counter() - t0 < 60  # ~1 ms a run; 8 ms when each re-read the YAML
    assert {p.todo for p in planned} == {"train"}
    assert planned[0].params["config"]["learning_rate"] == pytest.approx(1e-4)
