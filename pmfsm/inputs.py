"""Opening the files a person hands pmfsm, in one place (issue 22).

Every file pmfsm reads as input (specs, tasks, configs, experiment files, a run's JSON) goes
through `read_capped`: only a regular file is read (a device such as /dev/zero, a fifo or
a socket would never end, or end in a MemoryError), and never more than a limit, so a
wrong path costs a message, not the machine. `read_json` adds JSON's own failures: bad
syntax, nesting deep enough to exhaust the stack, integers past Python's digit limit.
No heavy imports.
"""
from __future__ import annotations

import errno
import json
import os
import stat
from pathlib import Path
from typing import Any

from pmfsm.errors import UserError

MAX_JSON_BYTES = 16 << 20  # 16 MiB: an eval JSON of 10 episodes is ~6 kB, of 1000 ~0.6 MB


class NotRegularFile(OSError):
    """A path that is a device, a fifo or a socket: reading it might never end."""

    def __init__(self, path: str | Path):
        super().__init__(errno.EINVAL, "not a regular file", str(path))


def read_capped(path: str | Path, limit: int) -> bytes:
    """At most `limit` + 1 bytes of the regular file `path` (one more than allowed, so the
    caller can tell a file that is too large). OSError as `open` raises it (missing, a
    folder, permission denied), NotRegularFile for anything else that is not a file.
    Opened non-blocking: a fifo with no writer does not hang the open."""
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    try:
        mode = os.fstat(fd).st_mode
        if stat.S_ISDIR(mode):
            raise IsADirectoryError(errno.EISDIR, "is a directory", str(path))
        if not stat.S_ISREG(mode):
            raise NotRegularFile(path)
        chunks, left = [], limit + 1
        while left > 0:
            chunk = os.read(fd, min(left, 1 << 20))
            if not chunk:
                break
            chunks.append(chunk)
            left -= len(chunk)
        return b"".join(chunks)
    finally:
        os.close(fd)


def read_json(path: str | Path, what: str = "JSON file", hint: str | None = None,
              limit: int = MAX_JSON_BYTES) -> Any:
    """The JSON value in `path`; a UserError naming the file for every way it is not one."""
    path = Path(path)
    try:
        data = read_capped(path, limit)
    except FileNotFoundError:
        raise UserError(f"{what} {path} not found", hint=hint) from None
    except OSError as exc:
        raise UserError(f"cannot read {what} {path}: {exc.strerror}", hint=hint) from None
    if len(data) > limit:
        raise UserError(f"{what} {path} is larger than {limit >> 20} MiB", hint=hint)
    try:
        return json.loads(data.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise UserError(f"{what} {path} is not UTF-8 text (byte {exc.start})", hint=hint) from None
    except RecursionError:
        raise UserError(f"{what} {path} is nested too deeply to be read", hint=hint) from None
    except ValueError as exc:  # JSONDecodeError, and integers past the digit limit
        raise UserError(f"{what} {path} is not valid JSON ({str(exc)[:120]})", hint=hint) from None


def json_object(path: str | Path) -> dict | None:
    """The JSON object in `path`, or None if it is missing, damaged or not an object:
    for files whose absence means "not done yet" (a run's summary, an eval result)."""
    try:
        data = read_json(path)
    except UserError:
        return None
    return data if isinstance(data, dict) else None
