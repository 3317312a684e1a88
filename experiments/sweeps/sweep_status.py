"""Where a sweep's runs stand, from their own files: frames, the last batch's action usage
(progress.csv), and each test's eval on scenario seed 10000 (eval/<test>.json: STR for
train-stairs runs, VEL and PER for train-flat ones) when the run has finished.

    python experiments/sweeps/sweep_status.py results/sweeps/fair-stairs > results/sweeps/fair-stairs/status.txt
"""
import csv
import json
import sys
from pathlib import Path

TESTS = ("vel", "per", "str")  # eval/<test>.json, in Table I's order


def main(sweep: str) -> int:
    root = Path(sweep)
    print(f"{root}: each run's progress.csv, eval/<test>.json")
    for folder in sorted(root.glob("*/*/s*")):
        if not (folder / "progress.csv").is_file():
            continue  # planned, not started
        rows = list(csv.DictReader((folder / "progress.csv").open()))
        if not rows:
            continue
        last = rows[-1]
        mean = lambda keys: sum(float(last[k]) for k in keys) / len(keys)  # noqa: E731
        fb = [k for k in last if k.startswith("action/fb") and k.endswith("/abs")]
        line = (f"{folder.parent.name:13s} {folder.name}: {int(last['frames'])} frames; last batch: "
                f"mean |deterministic action| rho {mean([f'action/{d}/abs' for d in 'fAh']):.3f}, "
                f"feedback {mean(fb):.3f}; std on rho {mean([f'action/{d}/std' for d in 'fAh']):.3f}; "
                f"falls {last['falls']}")
        evals = [p for test in TESTS if (p := folder / "eval" / f"{test}.json").is_file()]
        for path in evals:
            result = json.loads(path.read_text())
            s = result["summary"]  # its unit as written (JSONs before `unit`: VEL's m/s, else m)
            unit = s.get("unit") or ("m/s" if s.get("metric") == "E_v" or path.stem == "vel" else "m")
            line += (f"; {path.stem.upper()} ({len(result['episodes'])} episodes, scenario seed "
                     f"10000): {s.get('metric', 'D')} {s['value']:.{3 if unit == 'm/s' else 2}f} "
                     f"{unit}, falls {s['falls']}, success {s['success_rate']:.0%}")
        if not evals:
            line += "; not finished (resumes from latest.pt)"
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
