"""The curves of the short training runs on the new robots: results/robots/curves.png.

    python experiments/robots/plot.py [DIR]      # after experiments/robots/run.sh

Per run folder under DIR (default results/robots/; each written by `pmfsm train`, run.sh):
reward per step and mean episode length (s) against frames, a running mean over 8 batches;
written to DIR/curves.png.
"""
from __future__ import annotations

import csv
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))  # pmfsm from this checkout
RESULTS = REPO / "results" / "robots"


def rows(path: Path) -> dict[str, list[float]]:
    with path.open() as f:
        table = list(csv.DictReader(f))
    return {key: [float(r[key]) if r[key] not in ("", "nan") else float("nan") for r in table]
            for key in ("frames", "reward_per_step", "episode_length")}


def main() -> None:
    folder = Path(sys.argv[1]) if len(sys.argv) > 1 else RESULTS
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from pmfsm import atomic

    runs = sorted(p.parent for p in folder.glob("*/progress.csv"))
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    for i, run in enumerate(runs):
        data = rows(run / "progress.csv")
        x = np.array(data["frames"])
        for ax, key in zip(axes, ("reward_per_step", "episode_length")):
            y = np.array(data[key])
            k = min(8, len(y))
            smooth = np.convolve(np.nan_to_num(y), np.ones(k) / k, mode="valid")
            ax.plot(x[k - 1:], smooth, color=f"C{i}", label=run.name)
    axes[0].set_ylabel("reward per step")
    axes[1].set_ylabel("episode length (control steps)")
    for ax in axes:
        ax.set_xlabel("frames")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    out = folder / "curves.png"
    atomic.write_bytes(out, _png(fig))
    print(f"wrote {out} ({len(runs)} runs)")


def _png(fig) -> bytes:
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    return buf.getvalue()


if __name__ == "__main__":
    main()
