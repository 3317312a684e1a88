"""Join per-agent push-ladder files (experiments/sweeps/ladder.sh, `pmfsm robustness
--json`) into one, as `pmfsm table` reads it (`--out DIR` reads DIR/robustness.json):
the runs concatenated, each agent pooled over its runs in every file (seeds 0-4 in one
file and 5-9 in another join into one agent of 10 runs). The pool is recomputed from the
runs' rungs, and that is exact: a rung's robots differ only in fell or not, and the 50 %
impulse's logistic fit reads nothing else. The fit is this checkout's: a 50 % impulse past
the ladder's largest push is None ("beyond the ladder"), where ecc0d9b's files still hold
the extrapolated number (PM-FSM's vertical 435 N·s in its 5-seed pool; `pmfsm table` shows
both as beyond the ladder). Files with different reps or seeds, or one checkpoint measured
twice, are refused.

    python experiments/sweeps/merge_ladders.py results/fair/ladder/*.json --out results/robustness.json [--plot results/robustness.png]
"""
import argparse
import json
import sys
from pathlib import Path


def pool(runs: list[dict]) -> dict:
    """An agent's ladder pooled over its runs (each a `pmfsm robustness` run entry), as
    `pmfsm robustness` pools the checkpoints it measures: every robot of every rung, the
    ones that fell before the push left out (a cell's n already leaves them out)."""
    import torch

    from pmfsm.evaluate.robustness import summarize_ladder

    rungs, fell = [], []
    for run in runs:
        for cell in run["cells"]:
            rungs += [cell] * cell["n"]
            fell += [True] * cell["falls"] + [False] * (cell["n"] - cell["falls"])
    pooled = summarize_ladder(rungs, torch.zeros(len(rungs), dtype=torch.bool),
                              torch.tensor(fell, dtype=torch.bool))
    pooled["fell_before_push"] = sum(run["fell_before_push"] for run in runs)
    return {**pooled, "runs": len(runs)}


def merge(parts: list[dict], sources: list[str], command: str) -> dict:
    out = {"reps": parts[0]["reps"], "seed": parts[0]["seed"], "runs": [], "agents": {},
           "command": command,
           "parts": [p.get("command") for p in parts]}
    measured = {}  # checkpoint -> the file that measured it
    for part, src in zip(parts, sources):
        if (part["reps"], part["seed"]) != (out["reps"], out["seed"]):
            raise SystemExit(f"{src}: reps {part['reps']}, seed {part['seed']}; the first "
                             f"file has reps {out['reps']}, seed {out['seed']}")
        for run in part["runs"]:
            if run["source"] in measured:
                raise SystemExit(f"{src}: checkpoint {run['source']} is measured in "
                                 f"{measured[run['source']]} too")
            measured[run["source"]] = src
        out["runs"] += part["runs"]
    for agent in dict.fromkeys(run["agent"] for run in out["runs"]):  # first-seen order
        out["agents"][agent] = pool([run for run in out["runs"] if run["agent"] == agent])
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("parts", nargs="+", type=Path)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--plot", type=Path, help="the fall-rate curves (pmfsm robustness --plot)")
    args = ap.parse_args(argv)
    command = "python experiments/sweeps/merge_ladders.py " + " ".join(argv or sys.argv[1:])
    result = merge([json.loads(p.read_text()) for p in args.parts], [str(p) for p in args.parts],
                   command)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    if args.plot:
        from pmfsm.evaluate.robustness_report import plot

        plot(result, args.plot)
    print(f"{len(result['runs'])} runs of {len(result['agents'])} agents -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
