"""pmfsm's own bytecode, cached where Python would not cache it, and the private cache
folder that this cache and the parser's LALR tables share.

Where Python writes no bytecode (PYTHONDONTWRITEBYTECODE, a read-only checkout), every run
compiles each pmfsm module from source again: about 35 ms of `pmfsm compile --check` on
an idle core, a quarter of it (issue 40; benchmarks/bench_compile.py). `install` puts
a finder first on `sys.meta_path` that loads `pmfsm.*` modules through a loader keeping
their bytecode in the private folder instead: checked against the source's mtime and size
as Python checks its own .pyc files, written atomically, and never read from a folder
another user could write (the bytecode is executed). Other packages are untouched
(their .pyc files come with their install). PMFSM_NO_CACHE=1 turns both caches off.
"""
from __future__ import annotations

import marshal
import os
import stat
import sys
from importlib.machinery import PathFinder, SourceFileLoader
from importlib.util import MAGIC_NUMBER
from pathlib import Path


def _private(path: Path) -> bool:
    """`path` is a real folder (no symlink) owned by this user that nobody else can write."""
    try:
        info = os.lstat(path)
    except OSError:
        return False
    return (stat.S_ISDIR(info.st_mode) and info.st_uid == os.getuid()
            and not info.st_mode & (stat.S_IWGRP | stat.S_IWOTH))


def private_folder() -> Path | None:
    """$XDG_CACHE_HOME/pmfsm or ~/.cache/pmfsm (made 0700), if it and its parent are this
    user's and writable by nobody else; None where there are no user ids (Windows), with
    PMFSM_NO_CACHE set, or if it is not safe."""
    if not hasattr(os, "getuid") or os.environ.get("PMFSM_NO_CACHE"):
        return None
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    folder = Path(base) / "pmfsm"
    try:
        folder.mkdir(mode=0o700, parents=True, exist_ok=True)
    except OSError:
        return None
    return folder if _private(folder) and _private(folder.parent) else None


def private_file(path: Path) -> bool:
    """`path` is absent, or a regular file of this user's that nobody else can write."""
    try:
        info = os.lstat(path)
    except FileNotFoundError:
        return True
    except OSError:
        return False
    return stat.S_ISREG(info.st_mode) and info.st_uid == os.getuid() and not (
        info.st_mode & (stat.S_IWGRP | stat.S_IWOTH))


class CachedLoader(SourceFileLoader):
    """A pmfsm module's loader that keeps its bytecode in the private folder."""

    folder: Path  # set by `install`

    def get_code(self, fullname: str):
        source = self.get_filename(fullname)
        info = os.stat(source)
        header = MAGIC_NUMBER + b"\0\0\0\0" + (int(info.st_mtime) & 0xFFFFFFFF).to_bytes(4, "little") \
            + (info.st_size & 0xFFFFFFFF).to_bytes(4, "little")
        cached = self.folder / (source.replace(os.sep, "%") + f".{sys.implementation.cache_tag}.pyc")
        try:
            if private_file(cached):
                data = cached.read_bytes()
                if data[:16] == header:
                    return marshal.loads(memoryview(data)[16:])
        except (OSError, ValueError, EOFError, TypeError):
            pass  # unreadable or corrupt: compiled again and rewritten
        code = super().get_code(fullname)  # from source: Python writes nothing here
        try:
            temporary = cached.with_name(f".{cached.name}.{os.getpid()}")
            with open(os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600), "wb") as f:
                f.write(header + marshal.dumps(code))
            os.replace(temporary, cached)
        except OSError:
            pass  # a full disk costs the next run the compile, nothing else
        return code


class _Finder:
    """Finds `pmfsm.*` source modules as PathFinder does, loaded by CachedLoader."""

    @staticmethod
    def find_spec(fullname: str, path=None, target=None):
        if not fullname.startswith("pmfsm.") or path is None:
            return None
        spec = PathFinder.find_spec(fullname, path, target)
        if spec is not None and type(spec.loader) is SourceFileLoader:
            spec.loader = CachedLoader(spec.loader.name, spec.loader.path)
        return spec


def install() -> bool:
    """Cache pmfsm's bytecode privately if Python will not write its own. True if on."""
    if not sys.dont_write_bytecode or any(isinstance(f, _Finder) for f in sys.meta_path):
        return False
    folder = private_folder()
    if folder is None:
        return False
    folder = folder / "bytecode"
    try:
        folder.mkdir(mode=0o700, exist_ok=True)
    except OSError:
        return False
    if not _private(folder):
        return False
    CachedLoader.folder = folder
    sys.meta_path.insert(0, _Finder())
    return True
