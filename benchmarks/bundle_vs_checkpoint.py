"""A checkpoint and its exported bundle on the same scenarios (issue 23, docs/deploy.md).

The bundle's numpy/ONNX controller and the checkpoint's torch policy and prior agree to
~1e-7 per step, but on stairs such float32 differences grow in the chaotic contact
simulation until they decide falls, so episode-by-episode agreement is out of reach. The
nearest real check: run both on the same N scenario seeds (episode i of both is the same
robot, terrain and target profile) and ask whether their distributions of D (capped, m)
differ. Per agent: both lists of D, the paired differences (bundle - checkpoint), their
mean with a 95 % bootstrap interval, an exact two-sided sign-flip permutation p over the
pairs, and the unpaired one-sided Mann-Whitney permutation p of pmfsm.report.stats (both
directions; Monte Carlo beyond its exact limit, as it says).

    nice -n 5 python benchmarks/bundle_vs_checkpoint.py \
        --out results/deploy/str-bundle-vs-checkpoint      # .json and .txt
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
RUNS = "results/experiments/table1/runs"  # the fair-stairs sweep's runs, moved there
CHECKPOINTS = [f"{RUNS}/pmfsm-reflex/train-stairs/s0/latest.pt",
               f"{RUNS}/pmtg/train-stairs/s0/latest.pt"]


def compare(checkpoint: str, task: str, episodes: int, seed: int) -> dict:
    from pmfsm.evaluate.bundle_eval import evaluate_bundle
    from pmfsm.evaluate.episodes import evaluate
    from pmfsm.export.bundle import export
    from pmfsm.report import stats

    t0 = time.time()
    ck = evaluate(REPO / checkpoint, task, episodes=episodes, seed=seed)
    t1 = time.time()
    with tempfile.TemporaryDirectory(prefix="bundle-vs-ckpt-") as tmp:
        export(REPO / checkpoint, Path(tmp) / "bundle")
        bu = evaluate_bundle(Path(tmp) / "bundle", task, episodes=episodes, seed=seed)
    t2 = time.time()
    d_ck = [e["distance_capped"] for e in ck["episodes"]]
    d_bu = [e["distance_capped"] for e in bu["episodes"]]
    diffs = [b - c for b, c in zip(d_bu, d_ck)]
    return {
        "checkpoint": checkpoint, "agent": ck["agent"], "scenario_seed": ck["scenario_seed"],
        "episodes": episodes,
        "D_checkpoint": d_ck, "D_bundle": d_bu,
        "fell_checkpoint": [e["fell"] for e in ck["episodes"]],
        "fell_bundle": [e["fell"] for e in bu["episodes"]],
        "mean_checkpoint": sum(d_ck) / episodes, "mean_bundle": sum(d_bu) / episodes,
        "falls_checkpoint": ck["falls"], "falls_bundle": bu["falls"],
        "same_to_1mm": sum(abs(x) < 1e-3 for x in diffs),
        "difference": stats.mean_difference(diffs),  # bundle - checkpoint, m
        "paired_sign_flip": stats.paired_sign_flip_test(diffs),
        "mann_whitney_bundle_better": stats.permutation_test(d_bu, d_ck, False),
        "mann_whitney_checkpoint_better": stats.permutation_test(d_ck, d_bu, False),
        "seconds": {"checkpoint_eval": round(t1 - t0, 1), "bundle_export_eval": round(t2 - t1, 1)},
    }


def render(rows: list[dict], task: str, command: str) -> str:
    out = [f"$ {command}",
           f"# {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, load average "
           f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; D = capped distance (m) on "
           f"{task}, episode i of both on the same scenario"]
    for r in rows:
        d, sf = r["difference"], r["paired_sign_flip"]
        out += [f"\n{r['agent']}  ({r['checkpoint']}, scenario seed {r['scenario_seed']}, "
                f"{r['episodes']} episodes)",
                "  checkpoint D: " + " ".join(f"{x:.2f}" for x in r["D_checkpoint"]),
                "  bundle     D: " + " ".join(f"{x:.2f}" for x in r["D_bundle"]),
                f"  mean D checkpoint {r['mean_checkpoint']:.3f} m ({r['falls_checkpoint']} "
                f"falls), bundle {r['mean_bundle']:.3f} m ({r['falls_bundle']} falls); "
                f"{r['same_to_1mm']}/{r['episodes']} episodes within 1 mm",
                f"  bundle - checkpoint: {d['mean']:+.3f} m, 95 % bootstrap "
                f"[{d['ci_low']:+.3f}, {d['ci_high']:+.3f}]; exact sign-flip p "
                f"{sf['perm_p']:.4f} (two-sided, {sf['flips']} flips)",
                f"  Mann-Whitney permutation p (one-sided, "
                f"{'exact' if r['mann_whitney_bundle_better']['perm_exact'] else 'Monte Carlo'}):"
                f" bundle better {r['mann_whitney_bundle_better']['perm_p']:.4f}, "
                f"checkpoint better {r['mann_whitney_checkpoint_better']['perm_p']:.4f}"]
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--checkpoints", nargs="+", default=CHECKPOINTS)
    p.add_argument("--task", default="str")
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--seed", type=int, default=0, help="scenario seed 10000 + SEED")
    p.add_argument("--out", type=Path, required=True, help="writes OUT.json and OUT.txt")
    args = p.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    from pmfsm.provenance import provenance

    rows = [compare(c, args.task, args.episodes, args.seed) for c in args.checkpoints]
    command = "nice -n 5 python benchmarks/bundle_vs_checkpoint.py " + \
        " ".join(argv if argv is not None else sys.argv[1:])
    text = render(rows, args.task, command)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.with_suffix(".json").write_text(json.dumps(
        {"command": command, "task": args.task, "agents": rows,
         "provenance": provenance()}, indent=2))
    args.out.with_suffix(".txt").write_text(text)
    print(text, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
