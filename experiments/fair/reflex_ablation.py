"""The reflex ablation's table (experiments/fair/reflex_ablation.sh): each trained FSM
checkpoint on STR with other reflexes than it trained with, against its own committed
eval/str.json (the same 20 scenarios of seed 10000, deterministic policy).

    python experiments/fair/reflex_ablation.py [--ablation results/fair/ablation]
        [--sweep results/sweeps/fair-stairs/train-stairs] [--json F]

Per checkpoint: D (m, capped), falls / stalls of 20, and the mean per-episode change in D
with its exact two-sided sign-flip p over the 20 paired episodes (same scenario, same
policy, other reflexes). Over the 5 training seeds: the mean change and the sign-flip p of
the 5 per-seed means (2/32 = 0.0625 is the smallest two-sided p that 5 pairs can give).
"""
import argparse
import json
import sys
from pathlib import Path

from pmfsm.evaluate.metrics import outcome_counts
from pmfsm.report.stats import paired_sign_flip_test

VARIANTS = {  # variant -> (trained agent, what it runs)
    "as-trained": ("pmfsm-reflex", "its own UR + DR, this checkout's code"),
    "none": ("pmfsm-reflex", "no reflexes"),
    "no-raise": ("pmfsm-reflex", "UR without its carried lift and rear bend, + DR"),
    "stock": ("pmfsm", "the stock UR + DR (the policy is blind to them)"),
}


def episodes(path: Path) -> list[dict]:
    return json.loads(path.read_text())["episodes"]


def row(base: list[dict], other: list[dict]) -> dict:
    diffs = [o["distance_capped"] - b["distance_capped"] for b, o in zip(base, other)]
    falls = lambda eps: sum(bool(e["fell"]) for e in eps)  # noqa: E731
    stalls = lambda eps: outcome_counts(eps)["stalls"]  # noqa: E731 (older JSONs list none)
    mean = lambda eps: sum(e["distance_capped"] for e in eps) / len(eps)  # noqa: E731
    return {"D_trained": round(mean(base), 3), "D_swapped": round(mean(other), 3),
            "falls": [falls(base), falls(other)], "stalls": [stalls(base), stalls(other)],
            "dD_mean": round(sum(diffs) / len(diffs), 3),
            "dD_p": paired_sign_flip_test(diffs)["perm_p"],
            "identical": all(abs(d) < 1e-9 for d in diffs)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ablation", type=Path, default=Path("results/fair/ablation"))
    ap.add_argument("--sweep", type=Path, default=Path("results/sweeps/fair-stairs/train-stairs"))
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    out = {}
    print("| variant | trained agent | seed | D as trained (m) | D swapped (m) | falls | stalls "
          "| mean ΔD (m) | paired p (20 ep.) |\n|---|---|---|---|---|---|---|---|---|")
    for variant, (agent, what) in VARIANTS.items():
        rows = {}
        for f in sorted(args.ablation.glob(f"{agent}-s*-{variant}.json")):
            seed = int(f.name[len(agent) + 2:].split("-")[0])
            base = args.sweep / agent / f"s{seed}" / "eval" / "str.json"
            rows[seed] = row(episodes(base), episodes(f))
        for seed, r in rows.items():
            p_text = "identical" if r["identical"] else f"{r['dD_p']:.3f}"
            print(f"| {variant} ({what}) | {agent} | s{seed} | {r['D_trained']:.2f} | "
                  f"{r['D_swapped']:.2f} | {r['falls'][0]} → {r['falls'][1]} | "
                  f"{r['stalls'][0]} → {r['stalls'][1]} | {r['dD_mean']:+.2f} | "
                  f"{p_text} |")
        if len(rows) > 1:
            means = [r["dD_mean"] for r in rows.values()]
            p = paired_sign_flip_test(means)["perm_p"]
            up = sum(m > 0 for m in means)
            print(f"| {variant}: over seeds | {agent} | {len(rows)} seeds | | | | | "
                  f"{sum(means) / len(means):+.2f} ({up}/{len(rows)} up) | {p:.3f} (seeds) |")
        out[variant] = {"agent": agent, "what": what, "seeds": rows}
    if args.json:
        args.json.write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
