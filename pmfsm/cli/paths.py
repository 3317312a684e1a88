"""Output paths checked before any work: a one-line usage error (exit 2) instead of a
traceback after a whole evaluation or training run.

`check_output_file` for a file a command will write (`-o`, `--json`, `--video`, ...),
`check_output_dir` for a folder it will fill (`--out`, `--results`). Missing parent folders
are fine (the writers in `pmfsm.atomic` create them) as long as the nearest existing one is
a writable folder. An output that is a symbolic link (a dangling one, or a loop) is refused:
a run folder or result is written where it is named, never through a link into another
place, and a loop would only fail after the work. Nothing is created here. No heavy imports.
"""
from __future__ import annotations

import errno
import os
from pathlib import Path

from pmfsm.errors import UsageError


def _refuse_links(path: Path, flag: str) -> None:
    """A UsageError if `path` is a symbolic link, or a folder on its way is a broken one."""
    if path.is_symlink():
        try:
            target = f"to {os.readlink(path)}"
        except OSError:
            target = "unreadable"
        try:
            path.stat()
            what = f"is a symbolic link ({target})"
        except OSError as exc:  # ELOOP, ENOENT
            what = ("is a symbolic link loop" if exc.errno == errno.ELOOP else
                    f"is a broken symbolic link ({target})")
        raise UsageError(f"{flag} {path}: {what}; outputs are not written through links",
                         hint="give the real path (e.g. the link's target)")
    for parent in path.parents:
        if parent.is_symlink():
            try:
                parent.stat()
            except OSError:
                raise UsageError(f"{flag} {path}: {parent} is a broken symbolic link or a "
                                 "link loop", hint="give a path through real folders") from None


def _nearest_existing(path: Path) -> Path:
    for parent in path.parents:
        if parent.exists():
            return parent
    return Path(".")


def _check_parent(path: Path, flag: str) -> None:
    parent = _nearest_existing(path)
    if not parent.is_dir():
        raise UsageError(f"{flag} {path}: {parent} is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise UsageError(f"{flag} {path}: cannot write in {parent} (permission denied)")


def check_output_file(path: str | Path, flag: str, suffixes: tuple[str, ...] = ()) -> Path:
    """`path` can be written as a file; `suffixes` (e.g. (".mp4",)): the allowed ones."""
    path = Path(path)
    _refuse_links(path, flag)
    if path.is_dir():
        raise UsageError(f"{flag} {path}: is a folder; give a file name"
                         + (f" ending in {'/'.join(suffixes)}" if suffixes else ""))
    if suffixes and path.suffix.lower() not in suffixes:
        got = f"'{path.suffix}'" if path.suffix else "no extension"
        raise UsageError(f"{flag} {path}: {got}; expected {' or '.join(suffixes)}")
    if path.exists() and not path.is_file():
        raise UsageError(f"{flag} {path}: exists and is not a regular file")
    if path.is_file() and not os.access(path, os.W_OK):
        raise UsageError(f"{flag} {path}: the file is not writable (permission denied)")
    _check_parent(path, flag)
    return path


def check_output_dir(path: str | Path, flag: str) -> Path:
    """`path` is a folder, or can be created as one."""
    path = Path(path)
    _refuse_links(path, flag)
    if path.exists() and not path.is_dir():
        raise UsageError(f"{flag} {path}: exists and is not a folder")
    if path.is_dir() and not os.access(path, os.W_OK | os.X_OK):
        raise UsageError(f"{flag} {path}: cannot write in it (permission denied)")
    if not path.exists():
        _check_parent(path, flag)
    return path


def check_not_an_input(path: str | Path, inputs, flag: str) -> None:
    """`path` (an output) is none of the files the command reads: `compile a.fsm -o a.fsm`
    would replace the spec by its own compiled table. Stock names that are no file here
    are left alone."""
    out = Path(path)
    for given in inputs:
        source = Path(given)
        if not source.is_file():
            continue
        same = (os.path.samefile(out, source) if out.exists()
                else out.resolve() == source.resolve())
        if same:
            raise UsageError(f"{flag} {path}: is the input file {given}; it would be "
                             "overwritten", hint="write the output to another file")
