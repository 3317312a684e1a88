"""Shared checks of the env tests."""
from pathlib import Path

import pytest

from pmfsm.envs.task import TaskError, parse_task


def _assert_located(path: Path, key: str, message: str) -> None:
    """The task file at `path` is refused with its first problem at the line of `key`,
    rendered as path:line:col, and saying `message`."""
    with pytest.raises(TaskError) as info:
        parse_task(path.read_text(), str(path))
    (line, col, text), *_ = info.value.problems
    assert text and message in text
    assert f"{path}:{line}:{col}" in info.value.render()
    assert path.read_text().splitlines()[line - 1].lstrip().startswith(key)


@pytest.fixture
def assert_located():
    """assert_located(path, key, message): a bad task file is refused where `key` is."""
    return _assert_located
