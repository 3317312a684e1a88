"""Training-curve figures the notes quote: per training task and agent, over the finished
runs of the sweep, the mean reward per step over the first 10 batches, the 10 around the
middle of the run (1 M of 2 M frames), the 10 before the last 10 and the last 10 (mean over
seeds; "still rising at the end?" is the last two), and falls per batch over the first and
last 10.

    python experiments/sweeps/curve_stats.py [SWEEP] [--per-seed]   # SWEEP: results/sweeps/table1
        [--tests TRAIN_TASK=TEST]   # also the runs of a training task variant (the sharp pilot)

The reward is the training task's own: a variant with another reward (train-stairs-sharp's
narrower speed term) is not on the same scale as train-stairs.
"""
import argparse
import csv
from pathlib import Path

from pmfsm.report.table import find_runs, tests_with


def mean(values):
    values = [v for v in values if v == v]  # drop nan
    return sum(values) / max(len(values), 1)


def figures(rows: list[dict]) -> tuple[float, ...]:
    """reward per step over batches 1-10, the 10 around the middle, the 10 before the last
    10, the last 10; falls per batch over the first 10 and the last 10."""
    col = lambda k, part: mean([float(x[k]) for x in part])  # noqa: E731
    mid = len(rows) // 2
    first, middle, before, last = rows[:10], rows[max(mid - 5, 0):mid + 5], rows[-20:-10], rows[-10:]
    return tuple(col("reward_per_step", part) for part in (first, middle, before, last)) + (
        col("falls", first), col("falls", last))


def line(task: str, agent: str, seeds: str, m) -> str:
    return (f"{task:18s} {agent:13s} {seeds:>5s}  {m[0]:.3f} -> {m[1]:.3f} -> {m[2]:.3f} -> "
            f"{m[3]:.3f}    {m[4]:5.1f} -> {m[5]:5.1f}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sweep", type=Path, nargs="?", default=Path("results/sweeps/table1"))
    ap.add_argument("--per-seed", action="store_true", help="a line per run as well")
    ap.add_argument("--tests", action="append", default=[], metavar="TASK=TEST[,TEST]")
    args = ap.parse_args(argv)
    cells = {}
    for r in find_runs(args.sweep, tests_with(args.tests)):
        rows = list(csv.DictReader((r["folder"] / "progress.csv").open()))
        cells.setdefault((r["train_task"], r["agent"]), []).append((r["seed"], figures(rows)))
    print("task               agent         seeds  reward first10 -> mid10 -> before-last10 -> "
          "last10   falls/batch first10 -> last10")
    for (task, agent), runs in sorted(cells.items()):
        print(line(task, agent, str(len(runs)), [mean([f[i] for _, f in runs]) for i in range(6)]))
        if args.per_seed:
            for seed, f in sorted(runs):
                print(line("", "", f"s{seed}", f))


if __name__ == "__main__":
    main()
