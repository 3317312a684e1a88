"""Join per-agent push-ladder files (experiments/sweeps/ladder.sh, `pmfsm robustness
--json`) into one, as `pmfsm table` reads it (`--out DIR` reads DIR/robustness.json):
the runs concatenated, the per-agent pools side by side. Exact because each file holds
other agents; files with different reps or seeds, or one agent twice, are refused.

    python experiments/sweeps/merge_ladders.py results/fair/ladder/*.json --out results/robustness.json [--plot results/robustness.png]
"""
import argparse
import json
import sys
from pathlib import Path


def merge(parts: list[dict], sources: list[str], command: str) -> dict:
    out = {"reps": parts[0]["reps"], "seed": parts[0]["seed"], "runs": [], "agents": {},
           "command": command,
           "parts": [p.get("command") for p in parts]}
    for part, src in zip(parts, sources):
        if (part["reps"], part["seed"]) != (out["reps"], out["seed"]):
            raise SystemExit(f"{src}: reps {part['reps']}, seed {part['seed']}; the first "
                             f"file has reps {out['reps']}, seed {out['seed']}")
        for agent, pooled in part["agents"].items():
            if agent in out["agents"]:
                raise SystemExit(f"{src}: agent {agent} is in an earlier file too")
            out["agents"][agent] = pooled
        out["runs"] += part["runs"]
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
