"""Falls, stalls and overshoots per run for two agents of a `pmfsm table` JSON, each with a
one-sided exact permutation p: is the STR ordering decided by falling, by ending short of
the target (a stall) or by walking past it (an overshoot)?

    python experiments/fair/falls_stalls.py results/fair/table1.json str pmfsm-reflex pmtg
"""
import json
import sys

from pmfsm.report.stats import permutation_test


def main(path: str, test: str, x: str, y: str) -> None:
    cells = json.load(open(path))["cells"]
    cx, cy = cells[f"{test}/{x}"], cells[f"{test}/{y}"]
    for what in ("falls_per_run", "stalls_per_run", "overshoots_per_run"):
        a, b = cx.get(what), cy.get(what)
        if not a or not b or None in a + b:
            print(f"{test} {what}: not in {path} (made before pmfsm table counted it)")
            continue
        fewer = permutation_test(a, b, lower_is_better=True)["perm_p"]
        more = permutation_test(b, a, lower_is_better=True)["perm_p"]
        print(f"{test} {what} (of {cx['episodes_per_run'][0]} episodes): {x} {a}, {y} {b}; "
              f"p({x} fewer) = {fewer:.4f}, p({x} more) = {more:.4f}")


if __name__ == "__main__":
    main(*sys.argv[1:5])
