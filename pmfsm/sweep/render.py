"""A sweep's aggregate (OUT/aggregate.json) as markdown.

Written beside it as OUT/aggregate.md; printed by `pmfsm table --sweep OUT --aggregate`."""
from __future__ import annotations

import json
from pathlib import Path

from pmfsm.errors import UsageError

UNIT = {"E_v": "m/s", "D": "m"}
REFERENCE = "pmfsm-reflex"  # the agent whose probability of improvement is shown


def load_aggregate(folder: Path) -> dict:
    from pmfsm.inputs import read_json

    path = Path(folder) / "aggregate.json"
    if not path.exists():
        raise UsageError(f"no sweep aggregate at {path}",
                         hint="give the --out folder of a `pmfsm sweep`")
    data = read_json(path, "sweep aggregate", hint="rerun the sweep to rewrite it")
    if not isinstance(data, dict) or not isinstance(data.get("cells"), list) or not all(
            isinstance(c, dict) for c in data["cells"]):
        raise UsageError(f"{path} is not a sweep aggregate (no list of cells)",
                         hint="rerun the sweep to rewrite it")
    return data


def _num(v, digits: int) -> str:
    return "—" if v is None else f"{v:.{digits}f}"


def _label(task: str, variant: str, cells: list[dict]) -> str:
    if not variant:
        return task
    overrides = next(c["overrides"] for c in cells if c["variant"] == variant)
    return f"{task}, {', '.join(f'{k}={v}' for k, v in overrides.items())} ({variant})"


def _cell_text(c: dict) -> str:
    d = 3 if c["metric"] == "E_v" else 2
    text = f"{_num(c['iqm'], d)} [{_num(c['ci_low'], d)}, {_num(c['ci_high'], d)}]"
    extra = f"n={c['n']}, falls {_num(c['mean_falls'], 1)}/{c['episodes']}"
    if c.get("success_rate") is not None:
        extra += f", success {100 * c['success_rate']:.0f} %"
    return f"{text} ({extra})"


def _improvement_lines(agg: dict, reference: str) -> list[str]:
    rows = [r for r in agg["improvement"] if r["x"] == reference]
    if not rows:
        return []
    lines = ["", f"## Probability of improvement of {reference} over each other agent", "",
             "P(X better than Y) over all pairs of seeds (ties count half); interval: "
             "bootstrap over X's seeds, Y's held fixed.", "",
             "| Training task | Test | over | P | interval | seeds X / Y |", "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['train_task']}{' ' + r['variant'] if r['variant'] else ''} | "
                     f"{r['test']} | {r['y']} | {r['p']:.2f} | [{r['ci_low']:.2f}, "
                     f"{r['ci_high']:.2f}] | {r['n_x']} / {r['n_y']} |")
    return lines


def render_markdown(agg: dict, reference: str = REFERENCE) -> str:
    cells = agg["cells"]
    runs = agg["runs"]
    done = sum(r["finished"] for r in runs)
    lines = ["# Sweep aggregate (written by `pmfsm sweep`; "
             "render: `pmfsm table --sweep OUT --aggregate`)", "",
             f"{done} of {len(runs)} runs finished ({agg['written']}). Per cell over seeds: "
             f"IQM [{100 * agg['confidence']:.0f} % percentile-bootstrap interval, "
             f"{agg['num_resamples']} resamples, torchrl.collectors.bootstrap_estimate] of each "
             "run's headline value (E_v in m/s for vel, lower is better; D in m for per and "
             "str, higher is better), n seeds, mean falls per run of `episodes` episodes.", ""]
    groups: dict = {}
    for c in cells:
        groups.setdefault((c["train_task"], c["variant"]), []).append(c)
    for (task, variant), group in groups.items():
        tests = list(dict.fromkeys(c["test"] for c in group))
        agents = list(dict.fromkeys(c["agent"] for c in group))
        lines += [f"## {_label(task, variant, cells)}", "",
                  "| Agent | " + " | ".join(
                      f"{t} {next(c['metric'] for c in group if c['test'] == t)} "
                      f"({UNIT.get(next(c['metric'] for c in group if c['test'] == t), '')})"
                      for t in tests) + " |",
                  "|---|" + "---|" * len(tests)]
        for agent in agents:
            by_test = {c["test"]: c for c in group if c["agent"] == agent}
            lines.append(f"| {agent} | " + " | ".join(
                _cell_text(by_test[t]) if t in by_test else "—" for t in tests) + " |")
        lines.append("")
    if not cells:
        lines += ["No run has finished yet.", ""]
    ref = reference if any(c["agent"] == reference for c in cells) else (
        cells[0]["agent"] if cells else reference)
    improvement = _improvement_lines(agg, ref)
    if improvement and ref != reference:  # say so, rather than switch silently
        improvement[3:3] = [f"({reference} has no finished run; shown for {ref}.)", ""]
    lines += improvement
    return "\n".join(lines) + "\n"
