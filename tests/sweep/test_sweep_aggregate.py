"""A sweep's aggregate (pmfsm/sweep/aggregate.py over pmfsm.report): cells from the runs'
eval JSONs, markdown through `pmfsm table --sweep DIR --aggregate` (the stats and the
eval JSON layouts: tests/report/test_aggregate.py)."""
import json
import subprocess
import sys

import pytest

from pmfsm.sweep import aggregate
from pmfsm.report.render import render_markdown
from pmfsm.sweep.runs import eval_json, plan
from pmfsm.sweep.spec import grid, load_spec


def _fake_sweep(tmp_path):
    """Eval JSONs written by hand into the folders of a 2 agents x 3 seeds sweep."""
    spec = load_spec(None, {"agents": ["pmfsm-reflex", "pmtg"], "tasks": ["train-flat"],
                            "seeds": "0-2", "frames": 1024, "tests": {"train-flat": ["per"]}})
    planned = [plan(tmp_path, spec, r, ("per",)) for r in grid(spec)]
    for p in planned[:-1]:  # the last run has not finished
        d = 10.0 + p.run.seed if p.run.agent == "pmfsm-reflex" else 5.0 + p.run.seed
        eval_json(p.folder, "per").parent.mkdir(parents=True)
        eval_json(p.folder, "per").write_text(json.dumps(
            {"task": "per", "episodes": [{"distance": d}] * 4,
             "summary": {"metric": "D", "value": d, "falls": 1, "success_rate": 0.25}}))
    return spec, planned


def test_aggregate_cells_and_markdown(tmp_path):
    spec, planned = _fake_sweep(tmp_path)
    agg = aggregate.write(tmp_path, planned, spec)
    cells = {c["agent"]: c for c in agg["cells"]}
    assert cells["pmfsm-reflex"]["n"] == 3 and cells["pmfsm-reflex"]["iqm"] == pytest.approx(11.0)
    assert cells["pmtg"]["n"] == 2 and cells["pmtg"]["values"] == [5.0, 6.0]
    assert cells["pmtg"]["mean_falls"] == 1 and cells["pmtg"]["success_rate"] == 0.25
    assert sum(r["finished"] for r in agg["runs"]) == 5
    (imp,) = [r for r in agg["improvement"] if r["x"] == "pmfsm-reflex"]
    assert imp["y"] == "pmtg" and imp["p"] == 1.0 and (imp["n_x"], imp["n_y"]) == (3, 2)
    assert json.loads((tmp_path / "aggregate.json").read_text())["cells"] == agg["cells"]
    md = (tmp_path / "aggregate.md").read_text()
    assert "5 of 6 runs finished" in md
    assert "| pmfsm-reflex | 11.00 [" in md and "(n=3, falls 1.0/4, success 25 %)" in md
    assert "| train-flat | per | pmtg | 1.00 |" in md
    # rendered again by `pmfsm table --sweep DIR --aggregate`
    r = subprocess.run([sys.executable, "-m", "pmfsm", "table", "--sweep", str(tmp_path),
                        "--aggregate"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout == md
    assert "no finished run" not in md
    md = render_markdown(agg, reference="pmfsm")  # not in this sweep: the first agent's, said so
    assert "(pmfsm has no finished run; shown for pmfsm-reflex.)" in md
    assert not list(tmp_path.glob(".*tmp*"))  # atomic writes leave no temporary file


def _finish(p, value: float, frames: int = 1024) -> None:
    """What a finished run leaves: params.json, latest.pt, summary.json, its eval JSON."""
    p.folder.mkdir(parents=True, exist_ok=True)
    (p.folder / "params.json").write_text(json.dumps(p.params))
    (p.folder / "latest.pt").write_bytes(b"checkpoint")
    (p.folder / "summary.json").write_text(json.dumps({"frames": frames}))
    eval_json(p.folder, "per").parent.mkdir(parents=True, exist_ok=True)
    eval_json(p.folder, "per").write_text(json.dumps(
        {"task": "per", "episodes": [{"distance": value}] * 4,
         "summary": {"metric": "D", "value": value, "falls": 0, "success_rate": 0.5}}))


def test_aggregate_covers_earlier_sweeps_into_the_same_folder(tmp_path):
    """Seeds 0-1 by one sweep, seeds 2-3 by a second into the same OUT: the second's
    aggregate holds all four; a run trained with other parameters, one unfinished and one
    with a damaged params.json are left out and counted."""
    base = {"agents": ["pmtg"], "tasks": ["train-flat"], "frames": 1024, "episodes": 4,
            "tests": {"train-flat": ["per"]}}
    first = load_spec(None, {**base, "seeds": "0-1"})
    for p in [plan(tmp_path, first, r, ("per",)) for r in grid(first)]:
        _finish(p, 5.0 + p.run.seed)
    other = load_spec(None, {**base, "seeds": "7", "frames": 2048})  # another budget
    (p7,) = [plan(tmp_path, other, r, ("per",)) for r in grid(other)]
    _finish(p7, 100.0, frames=2048)
    unfinished = load_spec(None, {**base, "seeds": "8"})
    (p8,) = [plan(tmp_path, unfinished, r, ("per",)) for r in grid(unfinished)]
    p8.folder.mkdir(parents=True)
    (p8.folder / "params.json").write_text(json.dumps(p8.params))
    damaged = tmp_path / "train-flat" / "pmtg" / "s9"
    damaged.mkdir()
    (damaged / "params.json").write_text('{"agent": ["pmtg"], "seed": "x"')
    second = load_spec(None, {**base, "seeds": "2-3"})
    planned = [plan(tmp_path, second, r, ("per",)) for r in grid(second)]
    for p in planned:
        _finish(p, 5.0 + p.run.seed)
    agg = aggregate.write(tmp_path, planned, second)
    (cell,) = agg["cells"]
    assert cell["n"] == 4 and sorted(cell["values"]) == [5.0, 6.0, 7.0, 8.0]
    assert sorted((r["seed"], r["planned"]) for r in agg["runs"]) == [
        (0, False), (1, False), (2, True), (3, True)]
    assert agg["earlier_left_out"] == 3
    md = (tmp_path / "aggregate.md").read_text()
    assert "4 of 4 runs finished (2 from earlier sweeps into this folder); 3 other run " \
           "folders left out" in md


@pytest.mark.parametrize("params", [
    '{"agent": "nosuch", "task": "train-flat", "seed": 1}',
    '{"agent": "pmtg", "task": "train-flat", "seed": 1e400}',  # inf
    '{"agent": "pmtg", "task": "train-flat", "seed": 1000000000000000000000000000000}',
    '{"agent": "pmtg", "task": "train-flat", "seed": true}',
    '{"agent": "pmtg", "task": "../../x", "seed": 5}',  # a name pointing elsewhere
    '{"agent": "pmtg\\u0000", "task": "train-flat", "seed": 8}',
    '{"agent": "pmtg", "task": "train-flat", "seed": 4, "overrides": [1, 2]}',
    '{"agent": "pmtg", "task": "train-flat", "seed": 3, "overrides": {"gait.file": "/nonexist.fsm"}}',
    '{"agent": "pmtg", "task": "train-flat", "seed": 9, "overrides": {"gait.file": "/dev/zero"}}',
    '{"agent": "pmtg", "task": "train-flat", "seed": 7, "overrides": {"no.such.key": 1}}',
    '[1, 2]', '\xff\xfe', ''])
def test_aggregate_leaves_out_hostile_earlier_folders(tmp_path, params):
    """A params.json no sweep of these parameters wrote is left out and counted, never a crash."""
    spec = load_spec(None, {"agents": ["pmtg"], "tasks": ["train-flat"], "frames": 1024,
                            "episodes": 4, "seeds": "0", "tests": {"train-flat": ["per"]}})
    folder = tmp_path / "train-flat" / "pmtg" / "s10"
    (folder / "eval").mkdir(parents=True)
    (folder / "params.json").write_text(params, encoding="utf-8", errors="surrogateescape")
    (folder / "eval" / "per.json").write_text("{}")
    planned = [plan(tmp_path, spec, r, ("per",)) for r in grid(spec)]
    agg = aggregate.write(tmp_path, planned, spec)
    assert agg["earlier_left_out"] == 1 and len(agg["runs"]) == 1 and agg["cells"] == []
