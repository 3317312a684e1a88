"""An experiment's evaluations: every test of every trained run, and each arm's prior.

Evaluation runs from one commit per experiment (`eval_code` in `experiment.json` beside the
runs: the checkout's HEAD, clean, when the first evaluation starts), in a frozen worktree of
it, so that every eval JSON of an experiment comes from the same code, whichever session
wrote it. Each eval JSON records its commit and the scenario-drawing scheme; the report
refuses a claim whose evals mix them.

A run's eval JSONs are written one per command (`eval/<key>.json`), then packed into its
`evals.json` ({key: the eval JSON}), one file per run however many tests it has:

    <test>-s<S>              a plain test, scenario seed S (`pmfsm eval`)
    <test>-rise<cm>-s<S>     a riser ladder's rung (the rung's task under tasks/)
    <test>-s<S>              a push ladder (`pmfsm robustness`)

    priors/<arm>/<task>-choice.json    the grid search on the priors' own scenarios
    priors/<arm>/<test>[-rise<cm>].json  the chosen rho scored on the test's scenario seeds
    tasks/<test>-rise<cm>.yaml         a riser rung's task: the test's task, its max_rise set
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from pmfsm import assets
from pmfsm.atomic import write_text
from pmfsm.experiment import runs as R
from pmfsm.experiment.spec import Experiment, Test

EXPERIMENT_JSON = "experiment.json"
EVALS = "evals.json"


def stored_evals(folder: Path) -> dict[str, dict]:
    """key -> eval JSON of a run folder: its evals.json, and any eval/<key>.json not packed."""
    from pmfsm.report.aggregate import DAMAGED_EVAL, read_json

    packed = read_json(folder / EVALS, DAMAGED_EVAL) if (folder / EVALS).is_file() else {}
    loose = {p.stem: p for p in sorted((folder / "eval").glob("*.json"))}
    return {**packed, **{k: read_json(p, DAMAGED_EVAL) for k, p in loose.items()}}


def pack(folder: Path) -> None:
    """A trained run's files as the tree keeps them: the loose eval/<key>.json files moved
    into evals.json (one write; then removed), progress.csv cut to PROGRESS_COLUMNS."""
    if (folder / "progress.csv").is_file():
        R.thin_progress(folder / "progress.csv")
    loose = sorted((folder / "eval").glob("*.json"))
    if not loose:
        return
    write_text(folder / EVALS, json.dumps(stored_evals(folder), indent=1) + "\n")
    for p in loose:
        p.unlink()


def rung_name(rise: float) -> str:
    """0.08 -> 'rise8' (cm; fractions of a cm as '8.5')."""
    cm = round(rise * 100, 3)
    return f"rise{cm:g}"


def rungs(test: Test) -> list[str]:
    """A test's rungs by name: one per rise of a riser ladder, else [''] (the test itself)."""
    if test.ladder and test.ladder.kind == "riser":
        return [rung_name(r) for r in test.ladder.rises]
    return [""]


def key(*parts: str) -> str:
    """The name of an eval or prior file: its non-empty parts joined by '-'
    (`key('risers', 'rise8', 's60')` -> 'risers-rise8-s60', `key('str', '', 's50')` ->
    'str-s50')."""
    return "-".join(p for p in parts if p)


def rung_task_path(root: Path, test_name: str, rung: str) -> Path:
    return root / "tasks" / f"{key(test_name, rung)}.yaml"


def write_rung_tasks(exp: Experiment, root: Path) -> None:
    """Each riser rung's task under tasks/: the test's task with terrain.stairs.max_rise
    set (rewritten only when its text changes)."""
    import yaml

    for name, test in exp.tests.items():
        if not (test.ladder and test.ladder.kind == "riser"):
            continue
        base = assets.find(exp.path(test.task), "task")
        for rise in test.ladder.rises:
            data = yaml.safe_load(base.read_text(encoding="utf-8"))
            data["name"] = f"{data.get('name', base.stem)}-{rung_name(rise)}"
            data.setdefault("terrain", {}).setdefault("stairs", {})["max_rise"] = rise
            path = rung_task_path(root, name, rung_name(rise))
            text = (f"# {name}'s rung of rise {rise:g} m: {base.name} with its max_rise set "
                    f"(written by pmfsm experiment run; do not edit)\n") + yaml.safe_dump(data, sort_keys=False)
            if not path.is_file() or path.read_text(encoding="utf-8") != text:
                write_text(path, text)


def _tasks(exp: Experiment, root: Path, name: str, test: Test) -> list[tuple[str, str]]:
    """(rung, task file) for each rung of a test (rung '' for the test's own task)."""
    if test.ladder and test.ladder.kind == "riser":
        return [(r, str(rung_task_path(root, name, r).resolve())) for r in rungs(test)]
    return [("", _task_arg(exp, test))]


@dataclass(frozen=True)
class Eval:
    """One eval JSON to write, and the command (after `python`) that writes it."""

    test: str
    out: Path
    cmd: tuple[str, ...]


def _task_arg(exp: Experiment, test: Test) -> str:
    return str(assets.find(exp.path(test.task), "task").resolve())


def run_evals(exp: Experiment, root: Path, run: R.TrainRun) -> list[Eval]:
    """The eval JSONs one trained run needs (missing or not)."""
    folder = R.run_folder(root, run).resolve()
    ckpt = str(folder / "latest.pt")
    out = []
    for name, test in exp.tests.items():
        if Path(test.trained_on).stem != run.train_task:
            continue
        for s in test.scenario_seeds:
            if test.ladder and test.ladder.kind == "push":
                path = folder / "eval" / f"{key(name, f's{s}')}.json"
                out.append(Eval(name, path, ("-m", "pmfsm", "robustness", ckpt, "--episodes",
                                             str(test.ladder.reps), "--scenario-seed", str(s),
                                             "--json", str(path), "--no-progress")))
                continue
            for rung, task in _tasks(exp, root, name, test):
                path = folder / "eval" / f"{key(name, rung, f's{s}')}.json"
                out.append(Eval(name, path, ("-m", "pmfsm", "eval", ckpt, "--task", task,
                                             "--episodes", str(test.episodes), "--scenario-seed",
                                             str(s), "--json", str(path), "--no-progress")))
    return out


def prior_files(run: R.TrainRun, folder: Path) -> list[str]:
    """`pmfsm prior` flags for the arm's own spec files (the run's copies)."""
    flags = ["--agent", run.agent]
    if run.gait:
        flags += ["--gait", str(folder / R.INPUTS / run.gait.name)]
    for r in run.reflexes:
        flags += ["--reflex", str(folder / R.INPUTS / r.name)]
    return flags


def eval_code(exp: Experiment, root: Path) -> str:
    """The experiment's evaluation commit: recorded once, then always the same."""
    from pmfsm.experiment.driver import _git, changed, repository
    from pmfsm.errors import UserError

    path = root / EXPERIMENT_JSON
    try:
        data = json.loads(path.read_text()) if path.is_file() else {}
    except (OSError, ValueError):
        raise UserError(f"{path} is damaged", hint="it records the evaluation commit; "
                        "restore it from git") from None
    if data.get("eval_code"):
        return data["eval_code"]
    repo = repository(exp)
    if changed(repo):
        raise UserError("the checkout has uncommitted changes; the experiment's evaluations "
                        "run from one commit, recorded when the first one starts",
                        hint="commit them, then run again")
    commit = _git(repo, "rev-parse", "HEAD")
    write_text(path, json.dumps({**data, "eval_code": commit}, indent=2) + "\n")
    return commit


def _rho_text(choice: Path) -> str | None:
    """The chosen rho of a `pmfsm prior --json` search ('f,A,h', raw), None if not there."""
    try:
        best = json.loads(choice.read_text())["best"]["rho_raw"]
        return ",".join(f"{float(v):g}" for v in best)
    except (OSError, ValueError, KeyError, TypeError):
        return None


def prior_evals(exp: Experiment, root: Path, runs: list[R.TrainRun]) -> tuple[dict, dict]:
    """({arm: {log name: choice cmd}}, {arm: {log name: scoring cmd}}) still to run; a
    scoring waits for its choice. One run of the arm lends its input copies."""
    if exp.priors is None:
        return {}, {}
    p = exp.priors
    seeds = ",".join(map(str, p.scenario_seeds))
    choose, score = {}, {}
    for arm in exp.arms:
        mine = [r for r in runs if r.arm == arm]
        if not mine:
            continue
        run = mine[0]
        files = prior_files(run, R.run_folder(root, run).resolve())
        folder = (root / "priors" / arm).resolve()
        for name, test in exp.tests.items():
            if arm not in exp.arms_on(test.trained_on) or (test.ladder and test.ladder.kind == "push"):
                continue
            base = _task_arg(exp, test)
            choice = folder / f"{Path(base).stem}-choice.json"
            if not choice.is_file():
                choose.setdefault(arm, {})[choice.stem] = [
                    "-m", "pmfsm", "prior", *files, "--task", base, "--levels", str(p.levels),
                    "--episodes", str(p.episodes), "--scenario-seeds", seeds,
                    "--json", str(choice), "--no-progress"]
                continue
            rho = _rho_text(choice)
            for rung, task in _tasks(exp, root, name, test):
                out = folder / f"{key(name, rung)}.json"
                if rho is not None and not out.is_file():
                    score.setdefault(arm, {})[out.stem] = [
                        "-m", "pmfsm", "prior", *files, "--task", task, "--rho", rho,
                        "--episodes", str(test.episodes), "--scenario-seeds",
                        ",".join(map(str, test.scenario_seeds)), "--json", str(out),
                        "--no-progress"]
    return choose, score


def run_evaluations(exp: Experiment, address: str | None = None, only: str | None = None) -> int:
    """Evaluate every trained run and score each arm's prior; what exists is kept."""
    import sys

    from pmfsm.experiment.driver import code_commit, frozen_worktree, job, run_jobs
    from pmfsm.experiment.engine import stop_file

    root = R.results_root(exp)
    trained = [r for r in R.plan_runs(exp, code_commit(exp))
               if (only is None or r.arm == only) and R.state(root, r) == "trained"]
    commit = eval_code(exp, root)
    worktree = frozen_worktree(exp, commit)
    write_rung_tasks(exp, root)
    stop = stop_file(root)
    code = 0
    for stage in ("checkpoints", "prior choices", "prior scores"):
        specs = []
        if stage == "checkpoints":
            for run in trained:
                have = stored_evals(R.run_folder(root, run))
                todo = {e.out.stem: list(e.cmd) for e in run_evals(exp, root, run)
                        if e.out.stem not in have}
                if todo:
                    specs.append(job(f"{run.name} eval", R.run_folder(root, run), "eval", [],
                                     todo, worktree, stop))
        else:
            choose, score = prior_evals(exp, root, trained)
            for arm, todo in (choose if stage == "prior choices" else score).items():
                specs.append(job(f"{arm} prior", root / "priors" / arm, "eval", [], todo,
                                 worktree, stop))
        if not specs:
            continue
        print(f"{exp.name}: {stage}: {sum(len(s['eval_cmds']) for s in specs)} evaluation(s) "
              f"in {len(specs)} job(s), from {commit[:7]}", file=sys.stderr)
        code = run_jobs(specs, address, stop) or code
        if stage == "checkpoints":
            for run in trained:
                pack(R.run_folder(root, run))
        if code == 130:
            return code
    return code
