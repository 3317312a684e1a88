"""The aggregates as markdown: Table I (`render_table`, results/table1.md, from
pmfsm.report.table.aggregate) and a sweep's aggregate (`render_markdown`, OUT/aggregate.md,
from pmfsm/sweep/aggregate.py; printed again by `pmfsm table --sweep OUT --aggregate`)."""
from __future__ import annotations

from pathlib import Path

from pmfsm.errors import UsageError
from pmfsm.report import arms
from pmfsm.report.arms import LABEL
from pmfsm.report.table import PAPER
from pmfsm.train.config import AGENTS

HEAD = {"vel": "VEL E_v (m/s) ↓", "per": "PER D (m) ↑", "str": "STR D (m) ↑"}


def digits(metric: str) -> int:
    """Decimals a value is shown with: E_v (m/s) 3, D (m) 2."""
    return 3 if metric == "E_v" else 2


def _cell(c: dict | None, test: str) -> str:
    if c is None:
        return "—"
    d = digits(c["metric"])
    f = lambda v: f"{v:.{d}f}"  # noqa: E731
    n = max(len(c["falls_per_run"]), 1)
    falls = sum(c["falls_per_run"]) / n
    stalls = [v for v in c.get("stalls_per_run", []) if v is not None]
    eps = [v for v in c.get("episodes_per_run", []) if v]
    per = f"/{eps[0]}" if eps and len(set(eps)) == 1 else ""
    stall_text = f", stalls {sum(stalls) / len(stalls):.1f}{per}" if stalls else ""
    over = [v for v in c.get("overshoots_per_run", []) if v is not None]
    if over and sum(over):
        stall_text += f", overshoots {sum(over) / len(over):.1f}{per}"
    return (f"{f(c['iqm'])} [{f(c['ci_low'])}, {f(c['ci_high'])}] (n={c['n']}, "
            f"falls {falls:.1f}{per}{stall_text}, success {c['success_rate']:.0%})")


def _prior_cell(prior: dict | None, test: str) -> str:
    """An open-loop prior's best point (`pmfsm prior`): value, falls, stalls, success."""
    if prior is None:
        return "—"
    b = prior["best"]
    n = b.get("episodes", "?")
    rho = ", ".join(f"{v:+.1f}" for v in b["rho_raw"])
    # prior JSONs written before the stall/overshoot split count both as stalls
    stalls = (f"stalls {b['stalls']}, overshoots {b['overshoots']}" if "overshoots" in b
              else f"stalls or overshoots {b['stalls']}")
    return (f"{b['value']:.{digits(b['metric'])}f} (falls {b['falls']}/{n}, {stalls}, "
            f"success {b['success_rate']:.0%}; raw rho {rho})")


# the paper's ordering claims: (test, X, Y) with "X is better than Y"
# FSM over TG, and the reflexes help, on each test and on the push ladder ("per-ladder":
# the mean fall rate over its rungs, lower is better; PER's own D sits at its ceiling)
CLAIMS = [(t, x, y) for t in ("vel", "per", "per-ladder", "str")
          for x, y in (("pmfsm", "pmtg"), ("pmfsm", "pmtg-contact"), ("pmfsm-reflex", "pmtg"),
                       ("pmfsm-reflex", "pmtg-contact"), ("pmfsm-reflex", "pmfsm"))]
ALPHA = 0.05


def arm_claims(agg: dict) -> list[tuple[str, str, str]]:
    """The claims of an arm trained with other specs (pmfsm.report.arms), by one rule: it
    beats each of the four stock agents, and on its own specs an arm with reflexes beats
    the reflex-free FSM arm (the reflexes help)."""
    from pmfsm.envs.agents import agent_spec

    def reflex_free_twin(x: str, y: str) -> bool:  # y: x's prior kind and gait, no reflexes
        (ax, gx, _), (ay, gy, _) = arms.parts(x), arms.parts(y)
        sx, sy = agent_spec(ax), agent_spec(ay)
        return gx == gy and sx.reflexes and not sy.reflexes and sx.prior == sy.prior

    present = {(c["test"], c["agent"]) for c in agg["cells"].values()}
    out = []
    for t in ("vel", "per", "str"):
        here = arms.ordered(a for test, a in present if test == t)
        for x in (a for a in here if a not in AGENTS):
            out += [(t, x, y) for y in AGENTS if y in here]
            out += [(t, x, y) for y in here if y not in AGENTS and reflex_free_twin(x, y)]
    return out


def table_arms(cells: dict) -> list[str]:
    """The four agents and every arm with a cell, in Table I's order."""
    return arms.ordered([*AGENTS, *(c["agent"] for c in cells.values())])


def verdict(forward: dict | None, backward: dict | None) -> str:
    """The ordering a one-sided exact permutation test supports at ALPHA, either way."""
    if forward is None or forward.get("perm_p") is None:
        return "—"
    if forward["perm_p"] < ALPHA:
        return "holds"
    if backward is not None and backward.get("perm_p") is not None and backward["perm_p"] < ALPHA:
        return "reversed"
    return "no ordering"


def p_text(p: float) -> str:
    """A p-value for the tables: 3 decimals, or 2 significant digits below 0.001 (an exact
    permutation p is never 0: 5 vs 9 seeds can reach 1/2002 = 0.0005)."""
    return f"{p:.3f}" if p >= 0.001 else f"{p:.2g}"


def claims_table(agg: dict, claims: list[tuple[str, str, str]], head: str = "claim (paper)"
                 ) -> list[str]:
    pairs = {(p["test"], p["x"], p["y"]): p for p in agg["improvement"]}
    lines = [f"| test | {head} | P(X better) | 95 % interval | one-sided perm p, X better "
             "| perm p, Y better | seeds | verdict at p < 0.05 |", "|---|---|---|---|---|---|---|---|"]
    for test, x, y in claims:
        fwd, bwd = pairs.get((test, x, y)), pairs.get((test, y, x))
        if fwd is None:
            continue
        exact = "" if fwd.get("perm_exact", True) else " (MC)"
        lines.append(f"| {test} | {arms.label(x)} > {arms.label(y)} | {fwd['p']:.2f} | "
                     f"[{fwd['ci_low']:.2f}, {fwd['ci_high']:.2f}] | "
                     f"{p_text(fwd['perm_p'])}{exact} | {p_text(bwd['perm_p'])} | "
                     f"{fwd['n_x']} vs {fwd['n_y']} | {verdict(fwd, bwd)} |")
    return lines


def prior_comparison(agg: dict, priors: dict) -> list[str]:
    """Each trained agent against its own best open-loop prior: seeds that beat it and the
    one-sided sign-test p (pmfsm.report.stats.sign_test)."""
    from pmfsm.report.stats import sign_test

    lines = ["| test | agent | prior's best | trained IQM | seeds better than the prior | "
             "sign-test p |", "|---|---|---|---|---|---|"]
    for test in ("vel", "per", "str"):
        for a in table_arms(agg["cells"]):
            c, pr = agg["cells"].get(f"{test}/{a}"), priors.get((a, test))
            if c is None or pr is None:
                continue
            ref = pr["best"]["value"]
            t = sign_test(c["values"], ref, c["metric"] == "E_v")
            lines.append(f"| {test} | {arms.label(a)} | {ref:.3f} | {c['iqm']:.3f} | "
                         f"{t['better']}/{t['n']} | {p_text(t['sign_p'])} |")
    return lines


def render_table(agg: dict, episodes: int, sweep: str, command: str, ladder: dict | None,
           priors: dict | None = None, scenario_seeds=(0,), out: str = "results") -> str:
    """`episodes`: per scenario seed, as asked for; the cells' own counts win where the
    reused eval JSONs hold another number (a cell shows its total, falls n/total)."""
    cells, priors = agg["cells"], priors or {}
    seeds = ", ".join(str(10_000 + s) for s in scenario_seeds)
    totals = {n for c in cells.values() for n in c.get("episodes_per_run", []) if isinstance(n, int)}
    if len(totals) == 1 and next(iter(totals)) % len(scenario_seeds) == 0:
        episodes = next(iter(totals)) // len(scenario_seeds)
    lines = [
        "# Table I, measured (generated by `pmfsm table`; do not edit by hand)", "",
        f"Command: `{command}` (reads the runs of `{sweep}`, made by `pmfsm sweep`).", "",
        "Per cell: the IQM over training seeds of each run's headline value, a 95 % "
        "bootstrap interval (`torchrl.collectors.bootstrap_estimate`, 2000 resamples of the "
        f"seeds), n seeds, mean falls and stalls per run of {episodes} episodes per scenario "
        f"seed (scenario seeds {seeds}) and the success rate "
        "(alive at 25 s and within 0.5 m of the target distance; a stall is alive at the end "
        "but short of it, an overshoot past it; overshoots are shown where there are any). VEL: E_v on the "
        "stride-averaged velocity; PER, STR: D capped at the distance the target profile "
        "integrates to (about 10.5 m on average at v_max = 0.6 m/s). The paper's value in "
        "the last column of each test.", "",
        "| Agent | " + " | ".join(f"{HEAD[t]} | paper" for t in ("vel", "per", "str")) + " |",
        "|---|" + "---|---|" * 3,
    ]
    every = table_arms(cells)
    for a in every:  # an arm trained with other specs has no paper value (—)
        row = [f"{_cell(cells.get(f'{t}/{a}'), t)} | {PAPER.get(a, {}).get(t, '—')}"
               for t in ("vel", "per", "str")]
        lines.append(f"| {arms.label(a)} | " + " | ".join(row) + " |")
    for a in every:  # the priors of arms in this table
        own = {t: priors.get((a, t)) for t in ("vel", "per", "str")}
        own = {t: p for t, p in own.items() if p is not None and "shared_from" not in p}
        if own:
            sharing = sorted({arms.label(b) for (b, t), p in priors.items()
                              if p.get("shared_from") == a and b in every})
            also = f" (also {', '.join(sharing)}'s: the same prior)" if sharing else ""
            row = [f"{_prior_cell(own.get(t), t)} | " for t in ("vel", "per", "str")]
            lines.append(f"| {arms.label(a)}'s best open-loop prior{also} | " + " | ".join(row)
                         + " |")
    lines += ["", "## The paper's ordering claims", "",
              "P(X better than Y) over seeds (all seed pairs, ties half) with the bootstrap "
              "interval of resampling X's seeds, and one-sided exact permutation p-values "
              "(Mann–Whitney U over every relabelling of the runs) for each direction. "
              "\"holds\": X better at p < 0.05; \"reversed\": Y better at p < 0.05. "
              "`per-ladder`: the push ladder's mean fall rate per train-flat run (lower is "
              "better).", ""]
    lines += claims_table(agg, CLAIMS)
    of_arms = arm_claims(agg)
    if of_arms:
        lines += ["", "## The arms trained with other gait or reflex specs", "",
                  "By one rule: each arm against each of the four stock agents, and on its "
                  "own specs the arm with reflexes against the reflex-free one (the "
                  "reflexes help). Same statistics as above.", ""]
        lines += claims_table(agg, of_arms, "claim")
    if priors:
        lines += ["", "## Each trained agent against its own open-loop prior", ""]
        lines += prior_comparison(agg, priors)
    if ladder:
        lines += ["", f"## Push robustness (`{out}/robustness.png`, `{out}/robustness.json`)",
                  "", "Impulse (N·s) at which a logistic fit of the fall rate crosses 50 %, "
                  "train-flat checkpoints pooled per agent:", "",
                  "| Agent | horizontal | vertical | runs |", "|---|---|---|---|"]
        for a, s in ladder["agents"].items():
            h = s["half_impulse"]
            # a crossing past the largest push is an extrapolation (files written before
            # fit_half_impulse said so themselves hold the number)
            top = max((c["impulse"] for c in s.get("cells", [])), default=float("inf"))
            fmt = lambda v: ("beyond the ladder" if v is None or v > top  # noqa: E731
                             else f"{v:.1f}")
            lines.append(f"| {LABEL.get(a, a)} | {fmt(h['horizontal'])} | {fmt(h['vertical'])} | "
                         f"{s['runs']} |")
    lines += ["", "Learning curves (median and interquartile band over seeds): "
              f"`{out}/curves.png`.", ""]
    return "\n".join(lines)


DAMAGED_PRIOR = "write it again with `pmfsm prior ... --json FILE`, or move it out of --priors"
PRIOR_KEYS = ("metric", "value", "falls", "stalls", "success_rate", "rho_raw")  # what a row shows
NAMES = {f"{a}-{t}.json": (a, t) for a in AGENTS for t in ("vel", "per", "str")}


def read_prior(path: Path, agent: str, test: str | None = None) -> tuple[str, dict]:
    """(its arm, the prior) of one `pmfsm prior --json` file; a UsageError naming the file
    if it is damaged (not JSON, another agent or test than its name says, a command that
    is not one, no best point to show, a value that is not a finite number). test None:
    a prior on any task (a variant's, say `envs/variants/str-tracking.yaml`)."""
    from pmfsm.report.aggregate import finite_number, read_json

    prior = read_json(path, DAMAGED_PRIOR)
    prior.pop("shared_from", None)  # this module's own mark of a shared entry, never a file's
    try:
        if test is not None and prior.get("task", test) != test:
            raise ValueError(f"it holds a prior on {prior.get('task')!r}, not {test}")
        arm = arms.of_prior(agent, prior)
    except ValueError as exc:
        raise UsageError(f"{path}: {exc}", hint=DAMAGED_PRIOR) from None
    best = prior.get("best")
    missing = [k for k in PRIOR_KEYS if not isinstance(best, dict) or k not in best]
    if missing:
        raise UsageError(f"{path}: a prior JSON without best.{', best.'.join(missing)}",
                         hint=DAMAGED_PRIOR)
    rho = best["rho_raw"]
    bad = [k for k in ("value", "falls", "stalls", "success_rate") if not finite_number(best[k])]
    if bad or best["metric"] not in ("D", "E_v") or not (
            isinstance(rho, list) and len(rho) == 3 and all(map(finite_number, rho))):
        what = ", ".join(f"best.{k} = {best[k]!r}" for k in bad) or \
            f"best.metric = {best['metric']!r}, best.rho_raw = {str(rho)[:40]}"
        raise UsageError(f"{path}: {what} (expected finite numbers, metric D or E_v, three "
                         "raw rho)", hint=DAMAGED_PRIOR)
    return arm, prior


def load_priors(folder: Path) -> dict:
    """(arm, test) -> a `pmfsm prior --json` file named `<agent>-<test>.json` in folder or
    one folder below (say `trot_level/` for the priors of a gait's arms); its arm is what
    it ran (its recorded spec files, else its command: pmfsm.report.arms.of_prior),
    wherever the file lies. Two
    files of one arm and test are an error. An arm without a file of its own shares the
    file of the arm whose agent runs the same prior (the same kind and reflexes,
    `pmfsm.envs.agents`) on the same specs: open-loop, no policy reads the observations
    that tell them apart (PMTG-contact's contacts), so it is the same prior. A shared
    entry says whose file it is (`"shared_from"`)."""
    from pmfsm.envs.agents import agent_spec

    if not Path(folder).is_dir():
        raise UsageError(f"--priors {folder}: no such folder",
                         hint="the folder of `pmfsm prior --json` files, e.g. results/priors")
    out, where = {}, {}
    for path in sorted([*Path(folder).glob("*.json"), *Path(folder).glob("*/*.json")]):
        if path.name not in NAMES:  # grids, candidates, other files
            continue
        agent, test = NAMES[path.name]
        arm, prior = read_prior(path, agent, test)
        if (arm, test) in where:
            raise UsageError(f"{where[arm, test]} and {path} are both the {test} prior of "
                             f"{arms.label(arm)}", hint="keep one of them")
        out[arm, test], where[arm, test] = prior, path
    same = lambda a: (agent_spec(a).prior, agent_spec(a).reflexes)  # noqa: E731
    for (arm, t), prior in list(out.items()):
        a = arms.parts(arm)[0]
        for b in AGENTS:
            other = arms.with_agent(arm, b)
            if b != a and same(b) == same(a) and (other, t) not in out:
                out[(other, t)] = {**prior, "shared_from": arm}
    return out


# --- a sweep's aggregate (pmfsm/sweep/aggregate.py) ---

UNIT = {"E_v": "m/s", "D": "m"}
REFERENCE = "pmfsm-reflex"  # the agent whose probability of improvement is shown


def load_aggregate(folder: Path) -> dict:
    """OUT/aggregate.json of a sweep, checked to hold a list of cells (else a UsageError)."""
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


def _num(v, d: int) -> str:
    return "—" if v is None else f"{v:.{d}f}"


def _label(task: str, variant: str, cells: list[dict]) -> str:
    if not variant:
        return task
    overrides = next(c["overrides"] for c in cells if c["variant"] == variant)
    return f"{task}, {', '.join(f'{k}={v}' for k, v in overrides.items())} ({variant})"


def _cell_text(c: dict) -> str:
    d = digits(c["metric"])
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
    earlier = sum(not r.get("planned", True) for r in runs)
    origin = (f" ({earlier} from earlier sweeps into this folder)" if earlier else "") + (
        f"; {agg['earlier_left_out']} other run folders left out (other parameters, or "
        "not finished)" if agg.get("earlier_left_out") else "")
    lines = ["# Sweep aggregate (written by `pmfsm sweep`; "
             "render: `pmfsm table --sweep OUT --aggregate`)", "",
             f"{done} of {len(runs)} runs finished{origin} ({agg['written']}). "
             "Per cell over seeds: "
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
