"""What decides Table I's success rate: per arm and test task, every scored episode (both
scenario seeds, all training seeds) split by how it ended against its target distance.

    python experiments/fair/success_margin.py SWEEP... [--scenario-seeds 0,1] [--out F.md]
        [--tests TRAIN_TASK=TEST]   # a training task variant's runs (the sharp pilot)

Success (`pmfsm eval`, docs/training.md) is "alive at 25 s and within 0.5 m of the distance
the target profile integrates to" (about 10.5 m): two-sided, so over a 25 s episode it asks
for the mean forward speed within 0.5 / 25 = 0.02 m/s of the mean target speed. Each alive
episode is put in one bin by its end error e = distance - target distance (m):
  far short  e < -2        (by more than 2 m: stopped at a riser, or far too slow)
  short      -2 <= e < -0.5  (a little too slow to reach the target)
  hit        |e| <= 0.5    (the table's success)
  past       e > 0.5       (walked past the target: too fast;
                            experiments/fair/overshoot.py says in which phase)
and the success rate is shown again at tolerances of 1 and 2 m, beside the share "alive and
not short" (hit + past), and the mean and standard deviation of e over the alive episodes
(m): success asks for both a small bias and a small spread (a normal e with mean 0 and
sd 0.74 m lies within 0.5 m half the time). Per-seed success rates give the seed spread
(min-max over runs).
Reads the runs' eval JSONs only (`pmfsm table`'s, from the same folders); runs nothing.
"""
import argparse
import json
from collections import defaultdict
from pathlib import Path

from pmfsm.report import arms
from pmfsm.errors import UserError
from pmfsm.report.table import eval_path, find_runs_in, tests_with

BINS = ("fell", "far short", "short", "hit", "past")
EPISODE_S = 25.0  # s: the test tasks' horizon (1000 control steps at 40 Hz)


def bin_of(ep: dict) -> str:
    if ep["fell"] or ep.get("nonfinite"):
        return "fell"
    e = ep["distance"] - ep["target_distance"]
    return "far short" if e < -2 else "short" if e < -0.5 else "hit" if e <= 0.5 else "past"


def hits(eps: list[dict], tol: float) -> int:
    return sum(not (ep["fell"] or ep.get("nonfinite"))
               and abs(ep["distance"] - ep["target_distance"]) <= tol for ep in eps)


def scored_episodes(runs: list[dict], seeds: list[int]) -> tuple[dict, dict]:
    """(test, arm) -> every scored episode of the runs on those scenario seeds, and
    (test, arm) -> each run's success rate at 0.5 m (the push ladder left out)."""
    episodes, per_run = defaultdict(list), defaultdict(list)
    for r in runs:
        for test in r["tests"]:
            if test == "per-ladder":
                continue
            eps = []
            for s in seeds:
                path = eval_path(r["folder"], test, s)
                if path.is_file():
                    eps += json.loads(path.read_text())["episodes"]
            if eps:
                episodes[(test, r["arm"])] += eps
                per_run[(test, r["arm"])].append(hits(eps, 0.5) / len(eps))
    return episodes, per_run


def sweeps_from_args(doc: str) -> tuple[argparse.Namespace, list[dict]]:
    """The command line SWEEP... [--scenario-seeds] [--out] [--tests] of this script and
    falls_where.py, and the runs it names (a bad sweep folder: its message, exit 1)."""
    ap = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    ap.add_argument("sweeps", nargs="+", type=Path)
    ap.add_argument("--scenario-seeds", default="0,1")
    ap.add_argument("--out", type=Path)
    ap.add_argument("--tests", action="append", default=[], metavar="TASK=TEST[,TEST]")
    a = ap.parse_args()
    try:
        return a, find_runs_in(a.sweeps, tests_with(a.tests))
    except UserError as exc:
        raise SystemExit(exc.render()) from None


def command_line(script: str, a: argparse.Namespace) -> str:
    """The markdown line that says which command wrote the file."""
    return (f"Command: `python experiments/fair/{script} " + " ".join(map(str, a.sweeps))
            + f" --scenario-seeds {a.scenario_seeds}" + "".join(f" --tests {t}" for t in a.tests)
            + (f" --out {a.out}`" if a.out else "`"))


def main() -> None:
    a, runs = sweeps_from_args(__doc__)
    episodes, per_run = scored_episodes(runs, [int(s) for s in a.scenario_seeds.split(",")])
    lines = ["# Success against the target distance, per arm (generated; do not edit)", "",
             command_line("success_margin.py", a), "",
             "Shares of every scored episode (n). Bins by the end error e = distance - target "
             "distance of an alive episode: far short e < -2 m, short -2 <= e < -0.5, hit "
             "|e| <= 0.5 (the table's success), past e > 0.5. Success at 1 m and 2 m widens "
             f"the two-sided tolerance; 0.5 m over {EPISODE_S:.0f} s is a mean-speed error of "
             f"{0.5 / EPISODE_S:.2f} m/s. Seed range: min-max of the runs' success at 0.5 m.", "",
             "| test | arm | n | fell | far short | short | hit (success) | past | alive, not short "
             "| success at 1 m | at 2 m | alive: mean e (sd), m | seed range |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    tests = {t: i for i, t in enumerate(("vel", "per", "str"))}
    arm_order = {arm: i for i, arm in enumerate(arms.ordered({arm for _, arm in episodes}))}
    for (test, arm) in sorted(episodes, key=lambda k: (tests.get(k[0], 9), arm_order[k[1]])):
        eps = episodes[(test, arm)]
        n = len(eps)
        count = {b: 0 for b in BINS}
        for ep in eps:
            count[bin_of(ep)] += 1
        pct = {b: 100 * count[b] / n for b in BINS}
        runs = per_run[(test, arm)]
        e = [ep["distance"] - ep["target_distance"] for ep in eps
             if not (ep["fell"] or ep.get("nonfinite"))]
        mean = sum(e) / len(e) if e else float("nan")
        sd = (sum((v - mean) ** 2 for v in e) / len(e)) ** 0.5 if e else float("nan")
        lines.append(
            f"| {test} | {arms.label(arm)} | {n} | "
            + " | ".join(f"{pct[b]:.0f} %" for b in BINS)
            + f" | {pct['hit'] + pct['past']:.0f} % | {100 * hits(eps, 1.0) / n:.0f} % "
            f"| {100 * hits(eps, 2.0) / n:.0f} % | {mean:+.2f} ({sd:.2f}) "
            f"| {100 * min(runs):.0f}-{100 * max(runs):.0f} % "
            f"({len(runs)} runs) |")
    text = "\n".join(lines) + "\n"
    if a.out:
        a.out.write_text(text)
    print(text, end="")


if __name__ == "__main__":
    main()
