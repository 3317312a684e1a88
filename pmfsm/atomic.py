"""Atomic file writes that honour the user's umask: every output of the tools goes here.

A file is written to a temporary name in the destination's folder, then renamed over the
destination (`os.replace`), so a reader sees the old file or the whole new one, never half
of it, and an interrupted write leaves nothing behind. The temporary file is created with
mode 0o666, which the kernel narrows by the umask, exactly like `open(path, "w")`; a file
that already exists keeps its mode. A destination that is a symlink is written through
(the link's target is replaced, the link stays).

* `write_text(path, text)` / `write_bytes(path, data)` / `copy_file(src, dst)`
* `replacing(path)`: a context manager yielding the temporary path, for writers that want
  a path (`torch.save`, imageio, matplotlib); it keeps the destination's suffix, which
  some writers pick their format by.

No heavy imports here.
"""
from __future__ import annotations

import os
import secrets
import shutil
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

NEW_FILE_MODE = 0o666  # narrowed by the umask, as open() does


def _destination(path: str | Path) -> Path:
    """The file to replace: a symlink's target (the link itself is kept)."""
    path = Path(path)
    return Path(os.path.realpath(path)) if path.is_symlink() else path


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextmanager
def replacing(path: str | Path, fsync: bool = False) -> Iterator[Path]:
    """Yield a fresh temporary path beside `path` (same suffix); on success it replaces
    `path`, on any exception it is removed. Missing parent folders are created."""
    dst = _destination(path)
    dst.parent.mkdir(parents=True, exist_ok=True)
    tmp = dst.with_name(f".{dst.stem}-{secrets.token_hex(4)}.tmp{dst.suffix}")
    # O_EXCL reserves the name; the writer then reopens (truncates) it, keeping the mode
    os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, NEW_FILE_MODE))
    try:
        if dst.exists():
            os.chmod(tmp, dst.stat().st_mode & 0o7777)
        yield tmp
        if fsync:
            _fsync(tmp)
        os.replace(tmp, dst)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_bytes(path: str | Path, data: bytes, fsync: bool = False) -> Path:
    with replacing(path, fsync=fsync) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def write_text(path: str | Path, text: str, encoding: str = "utf-8", fsync: bool = False) -> Path:
    with replacing(path, fsync=fsync) as tmp:
        tmp.write_text(text, encoding=encoding)
    return Path(path)


def copy_file(src: str | Path, dst: str | Path, fsync: bool = False) -> Path:
    """Copy the bytes of `src` over `dst` atomically (the mode follows `dst`, not `src`)."""
    with replacing(dst, fsync=fsync) as tmp:
        shutil.copyfile(src, tmp)
    return Path(dst)
