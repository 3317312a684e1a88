"""Damaged run files (issue 22): a JSON file that is deep, huge, of the wrong shape or not
JSON at all reads as "not done yet" or is refused with one message naming it."""
from __future__ import annotations

from pathlib import Path

import pytest

from pmfsm.errors import UserError
from pmfsm.inputs import json_object, read_json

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


@pytest.mark.parametrize("kind", [k for k in DAMAGED if k != "wrong types"])
def test_a_damaged_evals_json_is_one_message_naming_it(tmp_path, kind):
    """A run's evals.json that is not a JSON object: `experiment status` and `report` stop
    with the file's name and what to do, not a traceback."""
    from pmfsm.experiment.evals import EVALS, stored_evals

    path = _write(tmp_path / EVALS, DAMAGED[kind])
    with pytest.raises(UserError) as err:
        stored_evals(tmp_path)
    assert str(path) in err.value.message and "\n" not in err.value.message
