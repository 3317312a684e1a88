"""The learning curves of Table I's runs (results/curves.png): reward per step against
frames, median and interquartile band over seeds, per arm and training task."""
from __future__ import annotations

import csv
from pathlib import Path

from pmfsm.report import arms
from pmfsm.report.table import TESTS


def _rows(path: Path):
    """(frames, reward per step) of a run's progress.csv; a UserError naming it if it is
    missing or damaged."""
    from pmfsm.errors import UserError

    try:
        with path.open(newline="", encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
        return [int(r["frames"]) for r in rows], [float(r["reward_per_step"]) for r in rows]
    except (OSError, UnicodeDecodeError, csv.Error, KeyError, TypeError, ValueError) as exc:
        raise UserError(f"{path}: not a readable training log ({type(exc).__name__}: "
                        f"{str(exc)[:80]})", hint="the run folder is damaged: move it aside, "
                        "or rerun the sweep to redo that run") from None


def _running_mean(y, window: int):
    """Mean of the last `window` values (fewer at the start)."""
    import numpy as np

    c = np.cumsum(np.concatenate(([0.0], y)))
    j = np.arange(1, len(y) + 1)
    start = np.maximum(j - window, 0)
    return (c[j] - c[start]) / (j - start)


def plot_curves(runs, out: Path, window: int = 8) -> Path | None:
    """Reward per step against frames: per arm (pmfsm.report.arms) and training task, the
    median over seeds and the band between the 25th and 75th percentiles (running mean
    over `window` batches, one episode, which removes the velocity profile's phase)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from pmfsm import atomic

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True)
    for ax, task in zip(axes, TESTS):
        for i, arm in enumerate(arms.ordered(r["arm"] for r in runs)):
            curves = [_rows(r["folder"] / "progress.csv") for r in runs
                      if r["arm"] == arm and r["train_task"] == task]
            if not curves:
                continue
            n = min(len(y) for _, y in curves)
            x = np.array(curves[0][0][:n])
            ys = np.array([_running_mean(np.array(y[:n]), window) for _, y in curves])
            lo, mid, hi = np.percentile(ys, [25, 50, 75], axis=0)
            ax.plot(x, mid, color=f"C{i}", label=f"{arms.label(arm)} ({len(curves)} seeds)")
            ax.fill_between(x, lo, hi, color=f"C{i}", alpha=0.2)
        ax.set_title(task)
        ax.set_xlabel("frames")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("mean reward per step")
    for ax in axes:
        if ax.lines:
            ax.legend(fontsize=8)
    fig.tight_layout()
    with atomic.replacing(out) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)
    return out
