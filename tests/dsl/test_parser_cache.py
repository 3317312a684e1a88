"""The parser's table cache is unpickled, so only a folder this user alone can write may
hold it (issue 22): nothing planted in the shared temp folder, in a folder others can write,
or owned by someone else is ever loaded."""
from __future__ import annotations

import os
import pickle
import subprocess
import sys
from pathlib import Path

import pytest

from pmfsm.dsl import parse_fsm

REPO = Path(__file__).resolve().parents[2]


class _Boom:
    """Unpickling this creates the file `marker`: proof that the pickle ran."""

    def __init__(self, marker: str):
        self.marker = marker

    def __reduce__(self):
        return (open, (self.marker, "w"))


def _plant(path: Path, marker: Path) -> None:
    # lark's cache layout: a hash line, then pickles; a bad hash still unpickles the 2nd part
    path.write_bytes(b"0" * 64 + b"\n" + pickle.dumps(_Boom(str(marker))) * 2)


def _compile(env: dict) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pmfsm", "compile", "gaits/trot.fsm", "--check"],
                          cwd=REPO, env={**os.environ, "PYTHONPATH": str(REPO), **env},
                          capture_output=True, text=True, timeout=60)


def test_nothing_in_the_shared_temp_folder_is_unpickled(tmp_path):
    shared, home, marker = tmp_path / "tmp", tmp_path / "home", tmp_path / "ran"
    shared.mkdir()
    home.mkdir(mode=0o700)
    # lark's own default name for these tables (cache=True), made by lark itself, then replaced
    subprocess.run([sys.executable, "-c", (
        "import lark; from pmfsm.dsl.parse_fsm import GRAMMAR, _COMMENTS; lark.Lark("
        "GRAMMAR.read_text(), parser='lalr', start=['start', 'expr_start'], "
        "propagate_positions=True, maybe_placeholders=False, "
        "lexer_callbacks={'COMMENT': _COMMENTS.append}, cache=True)")],
        cwd=REPO, env={**os.environ, "PYTHONPATH": str(REPO), "TMPDIR": str(shared)},
        check=True, timeout=60)
    planted = list(shared.glob(".lark*"))
    assert planted
    for path in planted:
        _plant(path, marker)
    before = sorted(p.name for p in shared.iterdir())
    result = _compile({"TMPDIR": str(shared), "HOME": str(home), "XDG_CACHE_HOME": ""})
    assert result.returncode == 0, result.stderr
    assert not marker.exists()
    assert sorted(p.name for p in shared.iterdir()) == before  # nor written there
    cache = home / ".cache" / "pmfsm"
    assert cache.is_dir() and (cache.stat().st_mode & 0o777) == 0o700


@pytest.mark.parametrize("mode", [0o777, 0o770, 0o722])
def test_a_folder_others_can_write_is_not_used(tmp_path, monkeypatch, mode):
    folder = tmp_path / "pmfsm"
    folder.mkdir()
    folder.chmod(mode)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert parse_fsm.cache_file() is False
    marker = tmp_path / "ran"
    for name in ("x.cache",):
        _plant(folder / name, marker)
    result = _compile({"XDG_CACHE_HOME": str(tmp_path)})
    assert result.returncode == 0, result.stderr
    assert not marker.exists()


def test_a_cache_file_others_can_write_or_a_symlink_is_not_used(tmp_path, monkeypatch):
    tmp_path.chmod(0o700)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    name = parse_fsm.cache_file()
    assert name and Path(name).parent == tmp_path / "pmfsm"  # a private folder: used
    marker = tmp_path / "ran"
    _plant(Path(name), marker)
    Path(name).chmod(0o666)
    assert parse_fsm.cache_file() is False
    Path(name).unlink()
    other = tmp_path / "elsewhere"
    _plant(other, marker)
    Path(name).symlink_to(other)
    assert parse_fsm.cache_file() is False
    result = _compile({"XDG_CACHE_HOME": str(tmp_path)})
    assert result.returncode == 0, result.stderr
    assert not marker.exists()


@pytest.mark.skipif(not hasattr(os, "getuid") or os.getuid() != 0, reason="chown needs root")
def test_a_folder_owned_by_someone_else_is_not_used(tmp_path, monkeypatch):
    folder = tmp_path / "pmfsm"
    folder.mkdir(mode=0o700)
    os.chown(folder, 54321, 54321)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert parse_fsm.cache_file() is False
