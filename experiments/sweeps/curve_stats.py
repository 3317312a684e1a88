"""Training-curve figures the notes quote: per training task and agent, over the finished
runs of the sweep, the mean reward per step and falls per batch over the first and the last
10 batches of each run (mean over seeds).

    python experiments/sweeps/curve_stats.py [results/sweeps/table1]
"""
import csv
import sys
from pathlib import Path

from pmfsm.report.table import find_runs


def mean(values):
    values = [v for v in values if v == v]  # drop nan
    return sum(values) / max(len(values), 1)


def main() -> None:
    sweep = Path(sys.argv[1] if len(sys.argv) > 1 else "results/sweeps/table1")
    cells = {}
    for r in find_runs(sweep):
        rows = list(csv.DictReader((r["folder"] / "progress.csv").open()))
        col = lambda k, part: mean([float(x[k]) for x in part])  # noqa: E731
        first, last = rows[:10], rows[-10:]
        cells.setdefault((r["train_task"], r["agent"]), []).append(
            (col("reward_per_step", first), col("reward_per_step", last),
             col("falls", first), col("falls", last)))
    print("task          agent          seeds  reward first10 -> last10   falls/batch first10 -> last10")
    for (task, agent), runs in sorted(cells.items()):
        m = [mean([run[i] for run in runs]) for i in range(4)]
        print(f"{task:13s} {agent:13s} {len(runs):5d}  {m[0]:.3f} -> {m[1]:.3f}"
              f"             {m[2]:5.1f} -> {m[3]:5.1f}")


if __name__ == "__main__":
    main()
