"""Where and when the falls happen, per arm and test task: every scored episode that fell
(both scenario seeds, all training seeds), by the time of the fall (s), by the distance
walked when it fell (m, 2 m bins; STR's stairs zone is 0.5-10.5 m) and how many fell within
1 m of their target distance or past it (at the stop, rather than on the way).

    python experiments/fair/falls_where.py SWEEP... [--scenario-seeds 0,1] [--out F.md]
        [--tests TRAIN_TASK=TEST[,TEST]]

Reads the runs' eval JSONs only, as success_margin.py does; runs nothing.
"""
from collections import Counter

from success_margin import command_line, scored_episodes, sweeps_from_args

from pmfsm.report import arms

CONTROL_DT = 0.025  # s: the test tasks' control step (40 Hz)
TIME_BINS = (0, 5, 10, 15, 20, 25)  # s
DISTANCE_BIN = 2.0  # m


def main() -> None:
    a, runs = sweeps_from_args(__doc__)
    episodes, _ = scored_episodes(runs, [int(s) for s in a.scenario_seeds.split(",")])
    spans = list(zip(TIME_BINS, TIME_BINS[1:]))
    lines = ["# Where and when the episodes fall, per arm (generated; do not edit)", "",
             command_line("falls_where.py", a), "",
             "Falls of every scored episode (n), by the time of the fall, by the distance "
             "walked when it fell (2 m bins), and those within 1 m of the target distance "
             "or past it.", "",
             "| test | arm | n | falls | " + " | ".join(f"{lo}-{hi} s" for lo, hi in spans)
             + " | by distance walked (m: falls) | within 1 m of the target or past |",
             "|---|---|---|---|" + "---|" * len(spans) + "---|---|"]
    arm_order = {arm: i for i, arm in enumerate(arms.ordered({arm for _, arm in episodes}))}
    for (test, arm) in sorted(episodes, key=lambda k: (k[0], arm_order[k[1]])):
        eps = episodes[(test, arm)]
        fell = [ep for ep in eps if ep["fell"] or ep.get("nonfinite")]
        at = Counter(min(int(ep["steps"] * CONTROL_DT // 5), len(spans) - 1) for ep in fell)
        where = Counter(int(ep["distance"] // DISTANCE_BIN) for ep in fell)
        near = sum(ep["target_distance"] - ep["distance"] < 1.0 for ep in fell)
        lines.append(f"| {test} | {arms.label(arm)} | {len(eps)} | {len(fell)} | "
                     + " | ".join(str(at[i]) for i in range(len(spans)))
                     + " | " + ", ".join(f"{DISTANCE_BIN * b:g}-{DISTANCE_BIN * (b + 1):g}: "
                                         f"{where[b]}" for b in sorted(where))
                     + f" | {near} |")
    text = "\n".join(lines) + "\n"
    if a.out:
        a.out.write_text(text)
    print(text, end="")


if __name__ == "__main__":
    main()
