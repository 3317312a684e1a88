"""Installing a handler for SIGINT and SIGTERM for the length of a `with` block (no torch or
mujoco here: the sweep driver and the trainer both use it)."""
from __future__ import annotations

import signal
from contextlib import contextmanager
from typing import Callable, Iterator

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextmanager
def handling(handler: Callable, signals=STOP_SIGNALS) -> Iterator[None]:
    """Route `signals` to `handler` inside the block; the previous handlers come back after."""
    old = {s: signal.signal(s, handler) for s in signals}
    try:
        yield
    finally:
        for s, previous in old.items():
            signal.signal(s, previous)
