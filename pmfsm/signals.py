"""Installing a handler for SIGINT and SIGTERM for the length of a `with` block (no torch or
mujoco here: the experiment driver and the trainer both use it).

`pmfsm.cli.main` installs `interrupt` for its whole length, so a signal at any stage (the
imports, reading the inputs, building envs) ends in the documented one-line message,
`error: interrupted by SIGTERM (<stage>)`, and exit 128 + the signal number, never a silent
exit; a command names its current stage with `stage(...)`, and installs its own handler
where a signal should do more (the trainer checkpoints, the experiment driver waits)."""
from __future__ import annotations

import signal
from contextlib import contextmanager
from typing import Callable, Iterator

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
_stage = [""]  # what the command is doing, for the message of `interrupt`


def stage(text: str) -> None:
    """Name the current stage of the command (shown if a signal stops it now)."""
    _stage[0] = text


def _importing(frame) -> bool:
    """Whether `frame` runs inside an import (importlib's frames are on its stack)."""
    while frame is not None:
        if frame.f_code.co_filename.startswith("<frozen importlib"):
            return True
        frame = frame.f_back
    return False


def interrupt(signum, frame) -> None:
    """A signal handler: stop with `Interrupted` (pmfsm.cli.main prints it), so `finally`
    blocks tidy up. Inside an import it prints the message and exits at once instead: an
    exception raised into a C extension's initialisation (pydantic_core, torch) turns into
    a panic and a traceback, and an import writes nothing that needs tidying."""
    import os
    import sys

    from pmfsm.errors import Interrupted

    error = Interrupted(signum, _stage[0])
    if _importing(frame):
        print(error.render(), file=sys.stderr, flush=True)
        os._exit(error.exit_code)
    raise error


@contextmanager
def handling(handler: Callable, signals=STOP_SIGNALS) -> Iterator[None]:
    """Route `signals` to `handler` inside the block; the previous handlers come back after.
    Outside the main thread (where Python allows no handler) the block runs unchanged."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.signal(s, handler) for s in signals}
    try:
        yield
    finally:
        for s, previous in old.items():
            signal.signal(s, previous)
