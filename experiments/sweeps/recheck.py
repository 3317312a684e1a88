"""Re-evaluate committed sweep runs with the current code and compare with their committed
eval JSONs, episode by episode: a change to the env, runtime or physics path that moves
a learning result shows up here as a differing episode.

    python experiments/sweeps/recheck.py RUN_DIR... [--tasks str vel per] [--json OUT]
    python experiments/sweeps/recheck.py RUN_DIR... --train     # the training path instead

--train retrains the first two batches of each run (its config and seed, budget cut to two
batches, in a temporary folder) and compares with its committed progress.csv: the first
row whole (collection statistics and the first update's losses, both at the first
batch's learning rate), the second row's collection statistics (they depend on the
first update's weights; its losses do not compare, the cut budget anneals the rate
differently).

Each RUN_DIR holds latest.pt and eval/<task>.json (pmfsm sweep's layout). The evaluation is
that of the JSON (its episodes, seed), with `pmfsm.evaluate.episodes.evaluate`. Per task the
largest absolute difference of any episode's distance, capped distance and velocity errors
is printed; fall flags and step counts must match exactly. Exit 1 if anything differs by
more than --tolerance (default 1e-6: float32 arithmetic, same inputs).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

FIELDS = ("distance", "distance_capped", "velocity_error", "velocity_error_stride")
EXACT = ("fell", "steps", "reached_end", "reflex_firings")
COLLECTION = ("reward_per_step", "episode_return", "episode_length", "episodes", "falls")
UPDATE = ("loss_objective", "loss_critic", "kl_approx", "clip_fraction", "explained_variance")


def retrain_rows(run: Path) -> list[dict]:
    """The first two progress rows of `run` retrained from scratch with its config."""
    import csv
    import tempfile

    from pmfsm.train.config import PPOConfig
    from pmfsm.train.ppo import train

    stored = json.loads((run / "run.json").read_text())
    cfg = PPOConfig.model_validate(stored["config"])
    cfg = cfg.model_copy(update={"frames": 2 * cfg.frames_per_batch})
    with tempfile.TemporaryDirectory(prefix="pmfsm-recheck-") as tmp:
        train(stored["agent"], stored["task"], cfg, Path(tmp) / "run", seed=stored["seed"],
              progress=False)
        with open(Path(tmp) / "run" / "progress.csv") as f:
            return list(csv.DictReader(f))[:2]


def compare_training(run: Path) -> tuple[float, list[str]]:
    """(largest |difference| of the compared progress fields, the rows that are missing)."""
    import csv

    with open(run / "progress.csv") as f:
        committed = list(csv.DictReader(f))[:2]
    fresh = retrain_rows(run)
    if len(fresh) < 2 or len(committed) < 2:
        return float("inf"), ["fewer than two progress rows"]
    pairs = [(k, 0) for k in COLLECTION + UPDATE] + [(k, 1) for k in COLLECTION]
    worst = max(abs(float(committed[row][k]) - float(fresh[row][k])) for k, row in pairs)
    return worst, []


def compare(committed: dict, fresh: dict) -> tuple[float, list[str]]:
    """(largest |difference| over the episodes' FIELDS, the EXACT fields that differ)."""
    worst, exact = 0.0, []
    for i, (old, new) in enumerate(zip(committed["episodes"], fresh["episodes"], strict=True)):
        for key in FIELDS:
            if key in old:
                worst = max(worst, abs(float(old[key]) - float(new[key])))
        exact += [f"episode {i} {key}: {old[key]} -> {new[key]}"
                  for key in EXACT if key in old and old[key] != new[key]]
    return worst, exact


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--tasks", nargs="+", default=["str", "vel", "per"])
    parser.add_argument("--tolerance", type=float, default=1e-6)
    parser.add_argument("--json", type=Path, help="also write the comparison here")
    parser.add_argument("--train", action="store_true",
                        help="retrain two batches and compare progress.csv instead")
    args = parser.parse_args(argv)
    from pmfsm.evaluate.episodes import evaluate

    rows, failed = [], False
    for run in args.runs:
        if args.train:
            worst, missing = compare_training(run)
            ok = worst <= args.tolerance and not missing
            failed |= not ok
            rows.append({"run": str(run), "training_rows": 2, "max_abs_diff": worst, "ok": ok})
            print(f"{str(run):<48} train  first two batches  max |diff| {worst:.2e}  "
                  f"{'same' if ok else 'DIFFERENT ' + ' '.join(missing)}", flush=True)
            continue
        for task in args.tasks:
            stored = run / "eval" / f"{task}.json"
            if not stored.is_file():
                continue
            committed = json.loads(stored.read_text())
            fresh = evaluate(run / "latest.pt", task, episodes=committed["num_episodes"],
                             seed=committed["seed"])
            worst, exact = compare(committed, fresh)
            ok = worst <= args.tolerance and not exact
            failed |= not ok
            rows.append({"run": str(run.relative_to(REPO) if run.is_absolute() else run),
                         "task": task, "episodes": committed["num_episodes"],
                         "max_abs_diff": worst, "exact_mismatches": exact, "ok": ok,
                         "committed_mean": committed["mean"], "fresh_mean": fresh["mean"]})
            r = rows[-1]
            print(f"{r['run']:<48} {task:<4} mean {r['committed_mean']:.4f} -> "
                  f"{r['fresh_mean']:.4f}  max |diff| {worst:.2e}  "
                  f"{'same' if ok else 'DIFFERENT: ' + '; '.join(exact[:3])}", flush=True)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2) + "\n")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
