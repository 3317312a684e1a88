"""Where a sweep's runs stand, from their own files: frames, the last batch's action usage
(progress.csv), the STR eval when the run has finished.

    python experiments/sweeps/sweep_status.py results/sweeps/fair-stairs > results/sweeps/fair-stairs/status.txt
"""
import csv
import json
import sys
from pathlib import Path


def main(sweep: str) -> int:
    root = Path(sweep)
    print(f"{root}: each run's progress.csv, eval/str.json")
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
        path = folder / "eval" / "str.json"
        if path.is_file():
            s = json.loads(path.read_text())["summary"]
            line += (f"; STR ({len(json.loads(path.read_text())['episodes'])} episodes, scenario "
                     f"seed 10000): D {s['value']:.2f} m, falls {s['falls']}, success {s['success_rate']:.0%}")
        else:
            line += "; not finished (resumes from latest.pt)"
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
