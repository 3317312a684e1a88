"""Progress on stderr for the commands that can take more than a couple of seconds (eval,
eval --bundle, robustness, demo, prior, export; training has its own bar with the same
rules, pmfsm.train.progress): a tqdm bar, off with `--no-progress` and whenever stderr is
not a terminal (logs, pipes, an experiment's runs), so it never lands in a file. A value
that is not a finite number yet (no episode has ended) is shown as `-`, never `nan`.
Light: tqdm is imported on use.
"""
from __future__ import annotations

import math
import sys
from contextlib import contextmanager
from typing import Iterator


def enabled(no_progress: bool = False) -> bool:
    """Whether to draw a bar: not asked off, and stderr is a terminal."""
    try:
        return not no_progress and sys.stderr.isatty()
    except (AttributeError, ValueError):  # stderr replaced or closed
        return False


def bar(total: int, desc: str, unit: str = "step", show: bool = True):
    """A tqdm bar on stderr (disabled unless `show` and stderr is a terminal)."""
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, dynamic_ncols=True,
                mininterval=0.5, leave=False, disable=not (show and enabled()))


def value(v, fmt: str = ".1f") -> str:
    """`v` formatted for a bar; `-` for None, NaN or an infinity (nothing measured yet)."""
    if v is None or not isinstance(v, (int, float)) or not math.isfinite(v):
        return "-"
    return format(v, fmt)


@contextmanager
def ticking(desc: str, show: bool = True, every_s: float = 0.5) -> Iterator[None]:
    """An elapsed-time bar on stderr for work that reports no steps of its own (export):
    a thread redraws it every `every_s` seconds until the block ends."""
    import threading

    if not (show and enabled()):
        yield
        return
    from tqdm import tqdm

    done = threading.Event()
    with tqdm(desc=desc, total=None, file=sys.stderr, leave=False, unit="s",
              bar_format="{desc}: {elapsed}") as t:
        def tick():
            while not done.wait(every_s):
                t.refresh()

        thread = threading.Thread(target=tick, daemon=True)
        thread.start()
        try:
            yield
        finally:
            done.set()
            thread.join()
