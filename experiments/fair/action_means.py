"""What each trained policy does with its actions when scored: per run of a sweep, the
applied rho (f Hz, A rad, h m) and the mean raw feedback per leg joint (units of [-1, 1];
x feedback_scale 0.2 rad = the offset added to the joint target), read from the eval
JSONs' `action_usage` (deterministic policy), with the test's headline value.

    python experiments/fair/action_means.py SWEEP TEST [--seed-file seed1]

`--seed-file` picks eval/<test>.<seed-file>.json (the fair protocol's scenario seed 10001,
written by the frozen evaluation commit ecc0d9b; seed 10000's eval/<test>.json from the
training commit has no action_usage). Feedback dims are per leg (hip, knee)
(pmfsm.runtime.ActionMap), legs in the A1's order FL FR RL RR.
"""
import argparse
import json
import sys
from pathlib import Path

from pmfsm.report.table import find_runs

LEGS = ("FL", "FR", "RL", "RR")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sweep", type=Path)
    ap.add_argument("test")
    ap.add_argument("--seed-file", default="seed1")
    args = ap.parse_args(argv)
    head = " | ".join(f"{leg} {j}" for j in ("hip", "knee") for leg in LEGS)
    print(f"| agent | seed | {args.test} value | f (Hz) | A (rad) | h (m) | {head} |")
    print("|---|---|---|---|---|---|" + "---|" * 8)
    for r in sorted(find_runs(args.sweep), key=lambda r: (r["agent"], r["seed"])):
        path = r["folder"] / "eval" / f"{args.test}.{args.seed_file}.json"
        if not path.is_file():
            continue
        data = json.loads(path.read_text())
        usage, value = data.get("action_usage") or {}, data["summary"]["value"]
        if not usage:
            continue
        rho, dims = usage["rho_applied"], usage["per_dim"]
        fb = [dims[f"fb{2 * i + j}"]["mean"] for j in (0, 1) for i in range(len(LEGS))]
        print(f"| {r['agent']} | s{r['seed']} | {value:.3f} | {rho['f_hz']:.2f} | "
              f"{rho['A_rad']:.2f} | {rho['h_m']:.3f} | " + " | ".join(f"{v:+.2f}" for v in fb) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
