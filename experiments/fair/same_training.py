"""Does another commit (or thread count) train a committed run the same way? Trains the
run's agent, task, seed, budget and config.yaml from a frozen worktree for a few batches and
compares its progress.csv with the run's first rows, every column but the timings.

    python experiments/fair/same_training.py --frozen ../frozen-ea7b4a2 RUN_DIR [--batches 3] [--threads N]

Used for the levelling arms, which train from ea7b4a2 while the stock agents trained from
806441b: the same paper-trot run (fair-stairs pmfsm-reflex s0) trained by ea7b4a2 must
equal 806441b's rows. The budget is the run's own (`--frames`), since the learning rate
anneals over it. Exit 0 when the shared columns are equal to the last digit, 1 when not;
columns only one side logs are listed, not compared.

Training is not bit-reproducible across hosts (another CPU rounds differently), so on a new
machine compare two commits with each other here rather than with the committed rows:

    python experiments/fair/same_training.py --frozen ../frozen-08ee8d6 --against ../frozen-ea7b4a2 RUN_DIR
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TIMINGS = {"wall_s", "fps", "sim_s", "policy_s", "update_s"}  # differ run to run


def rows(path: Path) -> list[dict]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def train_batches(frozen: Path, run: Path, batches: int, threads: int | None, out: Path,
                  timeout_s: float = 900) -> list[dict]:
    """The first `batches` rows of progress.csv of the run retrained from `frozen`."""
    meta = json.loads((run / "run.json").read_text())
    frames = meta["config"]["frames"]
    cmd = [sys.executable, "-m", "pmfsm", "train", "--agent", meta["agent"], "--task",
           meta["task"], "--seed", str(meta["seed"]), "--frames", str(frames), "--out", str(out),
           "--config", str(run / "config.yaml"), "--no-progress"]
    env = {**os.environ, "PYTHONPATH": str(frozen)}
    if threads:
        env["PMFSM_SIM_THREADS"] = str(threads)
    proc = subprocess.Popen(cmd, cwd=frozen, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    progress, start = out / "progress.csv", time.monotonic()
    try:
        while True:
            if progress.is_file() and len(rows(progress)) >= batches:
                return rows(progress)[:batches]
            if proc.poll() is not None:
                sys.exit(f"the retraining ended early (exit {proc.returncode}):\n"
                         f"{proc.stderr.read()[-2000:]}")
            if time.monotonic() - start > timeout_s:
                sys.exit(f"no {batches} batches within {timeout_s:.0f} s")
            time.sleep(2)
    finally:
        proc.kill()
        proc.wait()


def short_commit(worktree: Path) -> str:
    return subprocess.run(["git", "-C", str(worktree), "rev-parse", "--short", "HEAD"],
                          capture_output=True, text=True).stdout.strip() or "?"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="a finished run folder (run.json, config.yaml, progress.csv)")
    ap.add_argument("--frozen", type=Path, required=True, help="the worktree of the commit to check")
    ap.add_argument("--batches", type=int, default=3)
    ap.add_argument("--threads", type=int, help="PMFSM_SIM_THREADS for the retraining")
    ap.add_argument("--against", type=Path, help="retrain from this worktree too, on this "
                    "machine, and compare with that instead of the run's own progress.csv")
    args = ap.parse_args(argv)
    args.run = args.run.resolve()  # the retraining runs in the frozen worktree
    commit = short_commit(args.frozen)
    theirs = rows(args.run / "progress.csv")[:args.batches]
    with tempfile.TemporaryDirectory() as tmp:
        ours = train_batches(args.frozen, args.run, args.batches, args.threads, Path(tmp) / "run")
        if args.against:
            theirs = train_batches(args.against, args.run, args.batches, args.threads,
                                   Path(tmp) / "against")
    shared = [k for k in theirs[0] if k in ours[0] and k not in TIMINGS]
    only = sorted(set(theirs[0]) ^ set(ours[0]))
    differ = [(i + 1, k, a[k], b[k]) for i, (a, b) in enumerate(zip(theirs, ours))
              for k in shared if a[k] != b[k]]
    if args.against:
        print(f"compared with the same run retrained here from {args.against} "
              f"(commit {short_commit(args.against)}),"
              " not with its committed progress.csv")
    print(f"{args.run} retrained from {args.frozen} (commit {commit}"
          f"{f', {args.threads} MuJoCo threads' if args.threads else ''}), first {args.batches} "
          f"batches: {len(shared)} shared columns compared (timings {sorted(TIMINGS)} left out)")
    if only:
        print(f"  logged by one side only, not compared: {', '.join(only)}")
    for batch, key, a, b in differ[:10]:
        print(f"  batch {batch} {key}: run {a}, retrained {b}")
    print("identical to the last digit" if not differ else f"{len(differ)} values differ")
    return 0 if not differ else 1


if __name__ == "__main__":
    sys.exit(main())
