"""Move the runs of `pmfsm sweep` folders into an experiment's layout (run once per study).

    python experiments/migrate/sweeps_to_experiment.py EXPERIMENT.yaml SWEEP [SWEEP ...]
    python experiments/migrate/sweeps_to_experiment.py EXPERIMENT.yaml --priors DIR

Each finished run `SWEEP/<task>/<agent>/s<seed>[-<hash>]/` whose arm (its agent and the
stems of its gait and reflex files, pmfsm.report.arms) is one of the experiment's arms
moves to `results/experiments/<name>/runs/<arm>/<task>/s<seed>/`:
run.yaml (from params.json, with the commit run.json recorded, where the run came from,
and the trainer's run.json and summary.json folded in), latest.pt with its optimizer state dropped (the run is
finished: it evaluates the same and cannot be resumed; run.yaml says so), progress.csv
cut to the columns the curves read, and eval/<test>.json -> eval/<test>-s0.json,
eval/<test>.seed<S>.json -> <test>-s<S>, packed into evals.json. Logs are dropped. Nothing is
evaluated or trained. The sweep folder is left for `git rm`.
"""
from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import torch
import yaml

from pmfsm.experiment.evals import pack
from pmfsm.experiment.runs import results_root, thin_progress
from pmfsm.experiment.spec import load
from pmfsm.report import arms as A



def arm_of(exp, params: dict) -> str | None:
    """The experiment arm a sweep run belongs to (agent, gait stem, reflex stems)."""
    agent, gait, reflexes = A.parts(A.of_params(params))
    for name, arm in exp.arms.items():
        mine_gait = Path(arm.gait).stem if arm.gait else None
        mine_refl = [Path(r).stem for r in arm.reflexes or []]
        if arm.agent == agent and mine_gait == gait and mine_refl == reflexes:
            return name
    return None


def move(exp, run: Path, root: Path) -> str | None:
    params = json.loads((run / "params.json").read_text())
    arm = arm_of(exp, params)
    if arm is None or not (run / "summary.json").is_file():
        return None
    dst = root / "runs" / arm / params["train_task"] / f"s{params['seed']}"
    if dst.exists():
        raise SystemExit(f"{dst} exists already")
    (dst / "eval").mkdir(parents=True)
    provenance = json.loads((run / "run.json").read_text()).get("provenance", {})
    record = {
        "id": None, "arm": arm, "agent": params["agent"],
        "task": {"name": f"{params['train_task']}.yaml", "sha256": None},
        "gait": ({"name": Path(params["gait"]["path"]).name, "sha256": params["gait"]["sha256"]}
                 if params.get("gait") else None),
        "reflexes": [{"name": Path(r["path"]).name, "sha256": r["sha256"]}
                     for r in params.get("reflexes") or []],
        "robot": None, "config": params["config"], "seed": params["seed"],
        "code": provenance.get("commit"),
        "migrated_from": str(run.relative_to(root.parents[2])),
        "checkpoint": "policy only: its optimizer state was dropped when the finished run "
                      "moved here; it evaluates the same and cannot be resumed",
    }
    # the trainer's run.json and summary.json, folded in: one file per run fewer twice
    record["trainer"] = json.loads((run / "run.json").read_text())
    record["summary"] = json.loads((run / "summary.json").read_text())
    (dst / "run.yaml").write_text(yaml.safe_dump(record, sort_keys=False))
    ckpt = torch.load(run / "latest.pt", map_location="cpu", weights_only=False)
    ckpt["optimizer"] = {}
    torch.save(ckpt, dst / "latest.pt")
    (dst / "progress.csv").write_bytes((run / "progress.csv").read_bytes())
    thin_progress(dst / "progress.csv")
    for ev in sorted((run / "eval").glob("*.json")):
        m = re.fullmatch(r"(\w+)(?:\.seed(\d+))?\.json", ev.name)
        if m:
            (dst / "eval" / f"{m[1]}-s{m[2] or 0}.json").write_bytes(ev.read_bytes())
    pack(dst)
    (dst / "eval").rmdir()
    return f"{arm}/{params['train_task']}/s{params['seed']}"


def main(argv: list[str]) -> int:
    exp = load(argv[0])
    root = results_root(exp)
    if argv[1] == "--priors":
        move_priors(exp, Path(argv[2]))
        return 0
    if argv[1] == "--pushes":  # TEST LADDER.json: a pooled push ladder split per run
        split_ladder(exp, argv[2], Path(argv[3]))
        return 0
    for sweep in map(Path, argv[1:]):
        for params in sorted(sweep.glob("*/*/s*/params.json")):
            moved = move(exp, params.parent.resolve(), root)
            print(f"{params.parent} -> {moved or 'not an arm of the experiment, left'}")
    return 0




def move_priors(exp, folder: Path) -> None:
    """`pmfsm prior --json` files named <agent>-<test>.json in folder (or one below) ->
    priors/<arm>/<test>.json of the experiment, for the arms they ran (their recorded spec
    files); an arm whose agent runs the same open-loop prior shares the file (copied)."""
    from pmfsm.report.render import NAMES, load_priors, read_prior

    root = results_root(exp)
    by_id = {}
    for name, arm in exp.arms.items():
        gait = Path(arm.gait).stem if arm.gait else None
        by_id[A.arm_id(arm.agent, gait, [Path(r).stem for r in arm.reflexes or []])] = name
    files = {}
    for path in sorted([*folder.glob("*.json"), *folder.glob("*/*.json")]):
        if path.name in NAMES:
            arm_id, _ = read_prior(path, *NAMES[path.name])
            files[arm_id, NAMES[path.name][1]] = path
    for (arm_id, test), prior in load_priors(folder).items():
        source = files.get((prior.get("shared_from", arm_id), test))
        if arm_id in by_id and source is not None:
            dst = root / "priors" / by_id[arm_id] / f"{test}.json"
            dst.parent.mkdir(parents=True, exist_ok=True)
            dst.write_bytes(source.read_bytes())
            print(f"{source} -> {dst}")


def split_ladder(exp, test: str, ladder: Path) -> None:
    """A `pmfsm robustness --json` file over many checkpoints -> each run's `<test>-s<seed>`
    entry of its evals.json (the run found by where its checkpoint moved: run.yaml's
    migrated_from)."""
    root = results_root(exp)
    data = json.loads(ladder.read_text())
    moved = {}
    for run_yaml in root.glob("runs/*/*/s*/run.yaml"):
        src = yaml.safe_load(run_yaml.read_text()).get("migrated_from")
        if src:
            moved[src] = run_yaml.parent
    for run in data["runs"]:
        source = Path(run["source"]).parent
        key = next((k for k in moved if source.as_posix().endswith(k)), None)
        if key is None:
            print(f"{source}: not a run of the experiment, left")
            continue
        dst = moved[key]
        entry = {k: v for k, v in data.items() if k not in ("runs", "agents", "parts")}
        (dst / "eval").mkdir(exist_ok=True)
        out = dst / "eval" / f"{test}-s{data['seed']}.json"
        out.write_text(json.dumps({**entry, "runs": [run], "split_from": str(ladder)}, indent=1))
        pack(dst)
        (dst / "eval").rmdir()
        print(f"{source} -> {out.parent.parent / 'evals.json'}[{out.stem}]")


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
