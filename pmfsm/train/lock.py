"""One writer per run folder: `pmfsm train --out DIR` holds an exclusive lock on
DIR/.train.lock (fcntl.flock, released by the kernel when the process ends, however it
ends) from before set-up to the end of training, so a second training into the same folder
is refused at once with a message naming the holder, instead of interleaving progress.csv
rows and checkpoints. The lock file records the holder (pid, host, start, command) as JSON.

The experiment engine locks DIR/.lock around the whole run (its train and eval children), a
different file: the training it starts takes this one. Linux/macOS only (fcntl); no heavy
imports.
"""
from __future__ import annotations

import json
import os
import socket
import sys
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from pmfsm.errors import UserError

LOCK_NAME = ".train.lock"
MAX_HOLDER_BYTES = 4096  # the holder's record read back for a message; a bigger file is damaged


def _holder(fd: int) -> str:
    """The holder's record, as one escaped line (its text is never echoed raw)."""
    try:
        raw = os.pread(fd, MAX_HOLDER_BYTES, 0)
        data = json.loads(raw.decode("utf-8"))
        fields = [f"pid {int(data['pid'])}", f"on {str(data['host'])[:64]}",
                  f"since {str(data['started'])[:32]}", f"running {str(data['command'])[:160]}"]
    except (OSError, ValueError, KeyError, TypeError, UnicodeDecodeError):
        return "a process whose record cannot be read"
    return ascii(", ".join(fields))[1:-1]  # escapes ESC, bidi and other controls


@contextmanager
def run_lock(out: Path) -> Iterator[None]:
    """Hold the lock on `out` (created if missing; removed again if the block leaves it
    holding nothing but the lock, so a failed set-up leaves no folder behind)."""
    import fcntl

    out = Path(out)
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    path = out / LOCK_NAME
    fd = os.open(path, os.O_CREAT | os.O_RDWR | getattr(os, "O_NOFOLLOW", 0), 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise UserError(f"--out {out}: another training is writing this run folder "
                            f"({_holder(fd)})",
                            hint="wait for it to finish (then --resume), or choose another "
                            "--out") from None
        record = {"pid": os.getpid(), "host": socket.gethostname(),
                  "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                  "command": " ".join(["pmfsm", *sys.argv[1:]])[:1000]}
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps(record).encode("utf-8"), 0)
        try:
            yield
        finally:
            _tidy(out, path, created)
    finally:
        os.close(fd)  # releases the lock


def _tidy(out: Path, path: Path, created: bool) -> None:
    """Remove the lock (and the folder this lock made) when nothing else was written."""
    try:
        if [p.name for p in out.iterdir()] == [LOCK_NAME]:
            path.unlink()
            if created:
                out.rmdir()
    except OSError:
        pass
