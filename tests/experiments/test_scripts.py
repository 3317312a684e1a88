"""The experiment scripts (experiments/: they write under results/, which holds outputs only)
still run against this checkout's pmfsm: each on a tiny hand-made input, or where a real run
takes minutes (training, 25 s episodes) its command line through pmfsm's own parser or its
argparse --help; the episode-running ones once on one short episode under `-m slow`."""
from __future__ import annotations

import csv
import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
EXP = REPO / "experiments"
ENV = {**os.environ, "PYTHONPATH": str(REPO)}


def _py(script: str, *args, cwd=REPO, timeout=120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(EXP / script), *map(str, args)], cwd=cwd,
                          env=ENV, capture_output=True, text=True, timeout=timeout)


def _main(script: str, *args, monkeypatch) -> int:
    """The script's main(argv) in this process (torch and torchrl, which its statistics
    import, are loaded once per test process, not once per script run), argv as given."""
    import importlib.util

    argv = [str(a) for a in args]
    monkeypatch.setattr(sys, "argv", [str(EXP / script), *argv])
    spec = importlib.util.spec_from_file_location(f"exp_{Path(script).stem}", EXP / script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.main(argv)


def _sweep(root: Path, values: dict[str, list[float]], test="str", task="train-stairs",
           first_seed=0) -> Path:
    """A sweep folder as `pmfsm table` reads it: finished runs with one eval JSON each and a
    progress.csv (reward rising, falls dropping)."""
    for agent, ds in values.items():
        for seed, d in enumerate(ds, start=first_seed):
            f = root / task / agent / f"s{seed}"
            (f / "eval").mkdir(parents=True)
            (f / "params.json").write_text(json.dumps(
                {"agent": agent, "train_task": task, "seed": seed, "frames": 100}))
            (f / "summary.json").write_text(json.dumps({"frames": 100}))
            (f / "latest.pt").write_bytes(b"")
            (f / "eval" / f"{test}.json").write_text(json.dumps({
                "episodes": [{}] * 4, "summary": {
                    "metric": "D", "value": d, "falls": 1, "success_rate": 0.5,
                    "distance_mean": d, "velocity_error_mean": 0.1}}))
            with (f / "progress.csv").open("w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(["frames", "reward_per_step", "falls", "episode_length"])
                for i in range(20):
                    w.writerow([100 * (i + 1), 0.1 * i, 20 - i, 10 + i])
    return root


def test_compare_two_sweeps(tmp_path, monkeypatch, capsys):
    a = _sweep(tmp_path / "a", {"pmfsm": [1.0, 2.0, 1.5]})
    b = _sweep(tmp_path / "b", {"pmfsm": [4.0, 5.0, 6.0]})
    code = _main("sweeps/compare.py", a, b, "--test", "str", "--json", tmp_path / "c.json",
                 monkeypatch=monkeypatch)
    assert code == 0
    out = json.loads((tmp_path / "c.json").read_text())
    p = out["agents"]["pmfsm"]["p_b_better"]
    assert p["p"] == 1.0 and (p["n_x"], p["n_y"]) == (3, 3)  # every B seed beats every A seed
    assert out["agents"]["pmfsm"]["b"]["values"] == [4.0, 5.0, 6.0]
    assert out["command"].startswith("python experiments/sweeps/compare.py ")
    assert "P(B > A) 1.00" in capsys.readouterr().out


def test_compare_crosses_an_arm_with_every_agent(tmp_path, monkeypatch):
    a = _sweep(tmp_path / "a", {"pmfsm": [1.0, 2.0, 1.5], "pmtg": [3.0, 3.5, 2.5]})
    b = _sweep(tmp_path / "b", {"pmtg": [4.0, 5.0, 6.0]})
    code = _main("sweeps/compare.py", a, b, "--test", "str", "--cross", "--json",
                 tmp_path / "c.json", monkeypatch=monkeypatch)
    assert code == 0
    rows = {(x["b"], x["a"]): x for x in json.loads((tmp_path / "c.json").read_text())["cross"]}
    assert set(rows) == {("pmtg", "pmfsm"), ("pmtg", "pmtg")}
    # B's 3 seeds all above A's 3: the one-sided exact p is 1 / C(6, 3)
    assert rows["pmtg", "pmfsm"]["perm_p_b_better"] == pytest.approx(1 / 20)
    assert rows["pmtg", "pmfsm"]["perm_p_a_better"] == 1.0


def test_compare_reads_a_training_task_variant_only_where_named(tmp_path, monkeypatch, capsys):
    """A run of a task variant (train-stairs-sharp) is not Table I's: compare.py leaves it
    out unless --tests names the variant's tests, and then scores it on them."""
    a = _sweep(tmp_path / "a", {"pmtg": [1.0, 2.0, 1.5]})
    b = _sweep(tmp_path / "b", {"pmtg": [4.0, 5.0]}, task="train-stairs-sharp")
    with pytest.raises(SystemExit):  # no run in B without --tests
        _main("sweeps/compare.py", a, b, "--test", "str", monkeypatch=monkeypatch)
    code = _main("sweeps/compare.py", a, b, "--test", "str", "--tests", "train-stairs-sharp=str",
                 "--cross", "--json", tmp_path / "c.json", monkeypatch=monkeypatch)
    assert code == 0
    out = json.loads((tmp_path / "c.json").read_text())
    assert out["agents"]["pmtg"]["b"]["values"] == [4.0, 5.0]
    assert out["cross"][0]["perm_p_b_better"] == pytest.approx(1 / 10)  # 1 / C(5, 2)
    with pytest.raises(SystemExit, match="TRAIN_TASK=TEST"):
        _main("sweeps/compare.py", a, b, "--tests", "train-stairs-sharp", monkeypatch=monkeypatch)


def test_compare_scores_b_on_its_own_test_variant(tmp_path, monkeypatch):
    """--test-b: B's runs (the distance-feedback arms) are read on their variant test
    (str-tracking) and A's on the paper's (str); without it B has no such cell."""
    a = _sweep(tmp_path / "a", {"pmtg": [1.0, 2.0, 1.5]})
    b = _sweep(tmp_path / "b", {"pmtg": [4.0, 5.0]}, test="str-tracking",
               task="train-stairs-tracking")
    tests = ("--tests", "train-stairs-tracking=str-tracking")
    code = _main("sweeps/compare.py", a, b, "--test", "str", *tests, "--cross", "--json",
                 tmp_path / "c.json", monkeypatch=monkeypatch)
    assert code == 0 and json.loads((tmp_path / "c.json").read_text())["agents"] == {}
    code = _main("sweeps/compare.py", a, b, "--test", "str", "--test-b", "str-tracking", *tests,
                 "--cross", "--json", tmp_path / "c.json", monkeypatch=monkeypatch)
    out = json.loads((tmp_path / "c.json").read_text())
    assert code == 0 and out["test_b"] == "str-tracking"
    assert out["agents"]["pmtg"]["b"]["values"] == [4.0, 5.0]
    assert out["agents"]["pmtg"]["a"]["values"] == [1.0, 2.0, 1.5]
    assert out["cross"][0]["perm_p_b_better"] == pytest.approx(1 / 10)


def test_compare_sets_b_beside_its_open_loop_prior(tmp_path, monkeypatch):
    """--prior AGENT=FILE: each of B's seeds against the prior's best point, sign-test p."""
    a = _sweep(tmp_path / "a", {"pmtg": [1.0, 2.0, 1.5]})
    b = _sweep(tmp_path / "b", {"pmtg": [4.0, 5.0, 2.0]})
    best = {"metric": "D", "value": 3.0, "falls": 2, "stalls": 5, "success_rate": 0.1,
            "rho_raw": [1.0, 1.0, -1.0]}  # a `pmfsm prior --json` file's best point
    prior = tmp_path / "prior.json"
    prior.write_text(json.dumps({"task": "envs/variants/str-tracking.yaml", "agent": "pmtg",
                                 "gait": None, "reflexes": [], "best": best}))
    other_arm = tmp_path / "other-arm.json"  # the range-parity TG's prior: not B's arm
    other_arm.write_text(json.dumps({"task": "str", "agent": "pmtg", "reflexes": [],
                                     "gait": "results/priors/variants/tg-trot-a0.3.yaml",
                                     "best": best}))
    code = _main("sweeps/compare.py", a, b, "--test", "str", "--prior", f"pmtg={prior}",
                 "--json", tmp_path / "c.json", monkeypatch=monkeypatch)
    got = json.loads((tmp_path / "c.json").read_text())["priors"]["pmtg"]
    assert code == 0 and (got["better"], got["n"]) == (2, 3)
    assert got["sign_p"] == pytest.approx(4 / 8)  # P(X >= 2), X ~ Bin(3, 1/2)
    for bad in (f"pmfsm={prior}", "pmtg", f"pmtg={tmp_path / 'missing.json'}",
                f"pmtg={other_arm}"):
        with pytest.raises(SystemExit):
            _main("sweeps/compare.py", a, b, "--prior", bad, monkeypatch=monkeypatch)


def test_compare_pools_comma_joined_folders_and_refuses_a_run_twice(tmp_path, monkeypatch):
    a = _sweep(tmp_path / "a", {"pmfsm": [1.0, 2.0, 1.5]})
    more = _sweep(tmp_path / "more", {"pmfsm": [2.5, 0.5]}, first_seed=3)
    b = _sweep(tmp_path / "b", {"pmfsm": [4.0, 5.0]})
    code = _main("sweeps/compare.py", f"{a},{more}", b, "--test", "str", "--cross", "--json",
                 tmp_path / "c.json", monkeypatch=monkeypatch)
    assert code == 0
    out = json.loads((tmp_path / "c.json").read_text())
    assert out["a"] == f"{a},{more}" and out["agents"]["pmfsm"]["a"]["n"] == 5
    (row,) = out["cross"]
    assert row["n"] == [2, 5] and row["perm_p_b_better"] == pytest.approx(1 / 21)  # C(7, 2)
    again = _sweep(tmp_path / "again", {"pmfsm": [9.0]})  # s0 again: the same run twice
    with pytest.raises(SystemExit, match="is in both"):
        _main("sweeps/compare.py", f"{a},{again}", b, "--test", "str", monkeypatch=monkeypatch)


def test_compare_per_ladder_reads_fall_rates_lower_is_better(tmp_path, monkeypatch):
    def ladder(path, falls_per_run):  # one pmfsm run per entry, k falls on its ladder
        runs = [_ladder_run(f"{path.stem}/s{i}/latest.pt", "pmfsm", [10.0, 20.0, 30.0][:k])[0]
                for i, k in enumerate(falls_per_run)]
        path.write_text(json.dumps({"reps": 4, "seed": 0, "runs": runs, "agents": {}}))
        return path
    a = ladder(tmp_path / "stock.json", [3, 3, 2])
    b = ladder(tmp_path / "level.json", [0, 1, 0])  # falls less on every run: B is better
    code = _main("sweeps/compare.py", a, b, "--test", "per-ladder", "--cross", "--json",
                 tmp_path / "c.json", monkeypatch=monkeypatch)
    assert code == 0
    out = json.loads((tmp_path / "c.json").read_text())
    # a run's value: its falls over its 32 robots (both directions, 4 rungs of 4 robots)
    assert out["agents"]["pmfsm"]["b"]["values"] == [0.0, 2 / 32, 0.0]
    assert out["agents"]["pmfsm"]["p_b_better"]["p"] == 1.0
    (row,) = out["cross"]
    assert row["perm_p_b_better"] == pytest.approx(1 / 20) and row["perm_p_a_better"] == 1.0
    (tmp_path / "bad.json").write_text('{"runs": [{"agent": "pmfsm"}]}')  # no rungs
    with pytest.raises(SystemExit, match="bad.json: not a readable ladder file"):
        _main("sweeps/compare.py", a, tmp_path / "bad.json", "--test", "per-ladder",
              monkeypatch=monkeypatch)


def test_curve_stats_and_sweep_status(tmp_path):
    sweep = _sweep(tmp_path / "s", {"pmtg": [1.0, 2.0]})
    r = _py("sweeps/curve_stats.py", sweep)
    assert r.returncode == 0, r.stderr
    # first 10 batches: reward 0.0..0.9 (mean 0.45), the middle 10: 0.5..1.4 (0.95), last 10:
    # 1.0..1.9 (1.45), the 10 before them are the first 10 again (20 batches); falls 15.5 -> 5.5
    (line,) = [x for x in r.stdout.splitlines() if x.startswith("train-stairs")]
    assert line.split()[:3] == ["train-stairs", "pmtg", "2"] and "0.450 -> 0.950 -> 0.450 -> 1.450" in line
    assert "15.5 ->   5.5" in line
    per_seed = _py("sweeps/curve_stats.py", sweep, "--per-seed").stdout.splitlines()
    assert sum(x.split()[:1] in (["s0"], ["s1"]) for x in per_seed) == 2


def test_sweep_status_reads_each_run(tmp_path):
    sweep = tmp_path / "s"
    f = sweep / "train-stairs" / "pmtg" / "s0"
    (f / "eval").mkdir(parents=True)
    cols = [f"action/{d}/{s}" for d in ("f", "A", "h", "fb0") for s in ("abs", "std")]
    (f / "progress.csv").write_text("frames,falls," + ",".join(cols) + "\n"
                                    "2048,3," + ",".join(["0.5"] * len(cols)) + "\n")
    (f / "eval" / "str.json").write_text(json.dumps({"episodes": [{}] * 20, "summary": {
        "value": 6.06, "falls": 5, "success_rate": 0.15}}))
    r = _py("sweeps/sweep_status.py", sweep)
    assert r.returncode == 0, r.stderr
    assert "s0: 2048 frames" in r.stdout and "STR (20 episodes" in r.stdout
    assert "D 6.06 m, falls 5, success 15%" in r.stdout
    f = sweep / "train-flat" / "pmtg" / "s0"  # a flat run: VEL and PER
    (f / "eval").mkdir(parents=True)
    stairs_csv = sweep / "train-stairs" / "pmtg" / "s0" / "progress.csv"
    (f / "progress.csv").write_text(stairs_csv.read_text())
    (f / "eval" / "vel.json").write_text(json.dumps({"episodes": [{}] * 20, "summary": {
        "metric": "E_v", "unit": "m/s", "value": 0.0421, "falls": 0, "success_rate": 1.0}}))
    (f / "eval" / "per.json").write_text(json.dumps({"episodes": [{}] * 20, "summary": {
        "metric": "D", "unit": "m", "value": 10.44, "falls": 1, "success_rate": 0.95}}))
    flat = next(x for x in _py("sweeps/sweep_status.py", sweep).stdout.splitlines()
                if "train-flat" not in x and "VEL" in x)
    assert "VEL (20 episodes, scenario seed 10000): E_v 0.042 m/s, falls 0" in flat
    assert "; PER (20 episodes, scenario seed 10000): D 10.44 m, falls 1, success 95%" in flat


def test_robots_plot_writes_the_curves(tmp_path):
    _sweep(tmp_path / "runs", {"pmfsm": [1.0]})
    run = tmp_path / "runs" / "train-stairs" / "pmfsm" / "s0"
    (tmp_path / "robots" / "go1-pmfsm").mkdir(parents=True)
    (tmp_path / "robots" / "go1-pmfsm" / "progress.csv").write_text((run / "progress.csv").read_text())
    r = _py("robots/plot.py", tmp_path / "robots")
    assert r.returncode == 0, r.stderr
    png = tmp_path / "robots" / "curves.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and "(1 runs)" in r.stdout


def test_priors_summary_regenerates_the_committed_one():
    r = _py("priors/summarize.py")
    assert r.returncode == 0, r.stderr
    assert r.stdout == (REPO / "results" / "priors" / "summary.md").read_text()


EPISODE_SCRIPTS = {"reflexes/untrained.py": "--out-dir", "reflexes/stairs_falls.py": "--json",
                   "reflexes/fall_causes.py": "checkpoints", "sweeps/recheck.py": "--train",
                   "fair/stalls.py": "--tail", "fair/reflex_ablation.py": "--ablation",
                   "fair/overshoot.py": "--again", "fair/same_training.py": "--frozen",
                   "fair/stand_at_stop.py": "--prior", "fair/same_rollout.py": "--compare"}


@pytest.mark.parametrize("name", EPISODE_SCRIPTS)
def test_episode_scripts_parse_their_options(name, monkeypatch, capsys):
    """These import pmfsm's evaluation at the top: `SCRIPT --help`, run in this process
    (torch is imported once per test process, not once per script), fails on a moved import
    with the ImportError itself (no SystemExit)."""
    import runpy

    monkeypatch.setattr(sys, "argv", [str(EXP / name), "--help"])
    with pytest.raises(SystemExit) as exit_:
        runpy.run_path(str(EXP / name), run_name="__main__")
    text = capsys.readouterr().out
    assert (exit_.value.code or 0) == 0 and EPISODE_SCRIPTS[name] in text and "usage:" in text


def test_old_runtime_firings_says_how_to_run_it():
    r = _py("reflexes/old_runtime_firings.py")
    assert r.returncode == 1 and "usage: old_runtime_firings.py TASK[,TASK] OUT.json" in r.stderr
    assert "git worktree add /tmp/old a71e55d" in r.stderr


def _fake_pmfsm(tmp_path: Path) -> Path:
    """A `pmfsm` for PATH that checks its command line with the real parser (exit 2 on a
    bad one, as `pmfsm` does) and logs it, without running anything."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    fake = bin_dir / "pmfsm"
    fake.write_text(f"#!{sys.executable}\n"
                    "import sys\nfrom pmfsm.cli import build_parser\n"
                    "build_parser().parse_args(sys.argv[1:])\n"
                    f"open({str(tmp_path / 'calls.txt')!r}, 'a').write(' '.join(sys.argv[1:]) + '\\n')\n")
    fake.chmod(fake.stat().st_mode | stat.S_IEXEC)
    # `nice -n 10 pmfsm ...` as the command itself: a niced check starves on a busy machine
    nice = bin_dir / "nice"
    nice.write_text('#!/usr/bin/env bash\n[ "$1" = -n ] && shift 2\nexec "$@"\n')
    nice.chmod(nice.stat().st_mode | stat.S_IEXEC)
    return bin_dir


def _bash(script: str, tmp_path: Path, **env) -> tuple[subprocess.CompletedProcess, list[str]]:
    bin_dir = _fake_pmfsm(tmp_path)
    r = subprocess.run(["bash", str(EXP / script)], cwd=REPO, capture_output=True, text=True,
                       timeout=120, env={**ENV, "PATH": f"{bin_dir}:{os.environ['PATH']}", **env})
    calls = tmp_path / "calls.txt"
    return r, calls.read_text().splitlines() if calls.is_file() else []


def test_run_table1_runs_three_valid_sweep_waves(tmp_path):
    r, calls = _bash("sweeps/run_table1.sh", tmp_path, OUT=str(tmp_path / "sweep"))
    assert r.returncode == 0, r.stderr
    assert len(calls) == 3 and all(c.startswith("sweep --agents pmtg,pmtg-contact,pmfsm,pmfsm-reflex")
                                   for c in calls)
    assert "--tasks train-stairs --seeds 0-2" in calls[0] and f"--out {tmp_path / 'sweep'}" in calls[2]


def test_robots_run_trains_with_valid_commands_then_plots(tmp_path):
    out = tmp_path / "robots"
    r, calls = _bash("robots/run.sh", tmp_path, OUT=str(out))
    assert r.returncode == 0, r.stderr
    assert [c.split()[:7] for c in calls] == [
        ["train", "--agent", "pmfsm", "--task", "train-flat", "--robot", "go1"],
        ["train", "--agent", "pmfsm", "--task", "train-flat", "--robot", "hexapod"]]
    assert (out / "curves.png").is_file() and "(0 runs)" in r.stdout  # nothing trained: empty plot


def test_collector_bench_config_is_a_valid_ppo_config():
    from pmfsm.train.config import load_config

    text = (EXP / "bench" / "collector.sh").read_text()
    assert "experiments/bench/collector-ray.yaml" in text
    cfg = load_config(EXP / "bench" / "collector-ray.yaml")
    assert cfg.collector.backend == "ray"


@pytest.mark.parametrize("script", sorted(str(p.relative_to(EXP)) for p in EXP.rglob("*.sh")))
def test_every_shell_script_parses(script):
    r = subprocess.run(["bash", "-n", str(EXP / script)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


@pytest.mark.slow
def test_untrained_runs_one_episode(tmp_path):
    r = _py("reflexes/untrained.py", "--tasks", "vel", "--agents", "pmfsm", "--episodes", "1",
            "--tag", "smoke", "--out-dir", tmp_path, timeout=600)
    assert r.returncode == 0, r.stderr
    out = json.loads((tmp_path / "untrained-smoke.json").read_text())
    assert out["episodes"] == 1 and out["vel/pmfsm"]["metric"] == "E_v"


@pytest.mark.slow
def test_stalls_reads_a_committed_checkpoint(tmp_path):
    ckpt = REPO / "results/sweeps/fair-stairs/train-stairs/pmfsm-reflex/s0/latest.pt"
    r = _py("fair/stalls.py", ckpt, "--episodes", "2", "--json", tmp_path / "s.json", timeout=900)
    assert r.returncode == 0, r.stderr
    out = json.loads((tmp_path / "s.json").read_text())[0]
    assert out["agent"] == "pmfsm-reflex" and out["stalled"] + out["fell"] <= 2
    walking = out["walking"]
    assert walking["robot_steps"] > 0 and 2.0 <= walking["rho_mean"][0] <= 4.0  # f in its range
    assert set(walking["timeout_share"]) == {"extension", "retraction"}


def _ladder_run(source: str, agent: str, falls_at: list[float], fell_before: int = 0):
    """A `pmfsm robustness` run entry: 4 robots a rung at impulses 0, 10, 20, 30 N·s per
    direction, `fell_before` robots of each direction's first rung fallen before the push,
    and one fall at each impulse listed in falls_at (both directions); returned with its
    rungs and before/after tensors, for pooling by hand."""
    import torch

    from pmfsm.evaluate.robustness import summarize_ladder

    rungs, before, after = [], [], []
    for d in ("horizontal", "vertical"):
        for force in (0.0, 10.0, 20.0, 30.0):
            for i in range(4):
                rungs.append({"direction": d, "force": force, "duration": 1.0, "impulse": force})
                gone = force == 0.0 and i < fell_before
                before.append(gone)
                after.append(not gone and i == 0 and force in falls_at)
    before, after = torch.tensor(before), torch.tensor(after)
    entry = {"source": source, "agent": agent, **summarize_ladder(rungs, before, after)}
    return entry, rungs, before, after


def test_merge_ladders_pools_an_agent_over_files_and_refuses_a_checkpoint_twice(tmp_path):
    import torch

    from pmfsm.evaluate.robustness import summarize_ladder

    a0, *raw0 = _ladder_run("pmtg/s0/latest.pt", "pmtg", [20.0, 30.0], fell_before=1)
    a1, *raw1 = _ladder_run("pmtg/s5/latest.pt", "pmtg", [10.0, 20.0, 30.0])
    b0, *_ = _ladder_run("pmfsm/s0/latest.pt", "pmfsm", [30.0])

    def part(runs, reps=4):
        return {"reps": reps, "seed": 0, "command": f"pmfsm robustness {runs[0]['source']}",
                "runs": runs, "agents": {}}
    files = {"a": part([a0, b0]), "b": part([a1]), "c": part([a1]), "d": part([b0], reps=6)}
    for name, data in files.items():
        (tmp_path / f"{name}.json").write_text(json.dumps(data))
    out = tmp_path / "robustness.json"
    r = _py("sweeps/merge_ladders.py", tmp_path / "a.json", tmp_path / "b.json", "--out", out)
    assert r.returncode == 0, r.stderr
    merged = json.loads(out.read_text())
    assert list(merged["agents"]) == ["pmtg", "pmfsm"] and len(merged["runs"]) == 3
    # pmtg pooled over both files equals the ladder summarized over both runs' robots at once
    rungs, before, after = (raw0[0] + raw1[0], torch.cat((raw0[1], raw1[1])),
                            torch.cat((raw0[2], raw1[2])))
    want = {**summarize_ladder(rungs, before, after), "runs": 2}
    got = merged["agents"]["pmtg"]
    assert got["cells"] == want["cells"] and got["fell_before_push"] == want["fell_before_push"] == 2
    assert got["runs"] == 2 and got["half_impulse"] == pytest.approx(want["half_impulse"])
    assert merged["agents"]["pmfsm"]["runs"] == 1
    assert merged["reps"] == 4 and len(merged["parts"]) == 2
    assert merged["command"] == (f"python experiments/sweeps/merge_ladders.py {tmp_path / 'a.json'} "
                                 f"{tmp_path / 'b.json'} --out {out}")  # the whole command
    twice = _py("sweeps/merge_ladders.py", tmp_path / "b.json", tmp_path / "c.json", "--out", out)
    assert twice.returncode != 0 and "pmtg/s5/latest.pt is measured in" in twice.stderr
    reps = _py("sweeps/merge_ladders.py", tmp_path / "a.json", tmp_path / "d.json", "--out", out)
    assert reps.returncode != 0 and "reps 6" in reps.stderr


def test_action_means_reads_the_applied_rho_and_feedback_per_joint(tmp_path):
    sweep = _sweep(tmp_path / "s", {"pmfsm": [5.0]})
    dims = {f"fb{i}": {"mean": i / 10 - 0.35} for i in range(8)}
    (sweep / "train-stairs" / "pmfsm" / "s0" / "eval" / "str.seed1.json").write_text(json.dumps({
        "summary": {"value": 5.5}, "action_usage": {
            "rho_applied": {"f_hz": 3.1, "A_rad": 0.25, "h_m": 0.08}, "per_dim": dims}}))
    r = _py("fair/action_means.py", sweep, "str")
    assert r.returncode == 0, r.stderr
    (row,) = [x for x in r.stdout.splitlines() if x.startswith("| pmfsm |")]
    # hips are fb0, fb2, fb4, fb6 (FL FR RL RR), knees fb1, fb3, fb5, fb7
    assert row == ("| pmfsm | s0 | 5.500 | 3.10 | 0.25 | 0.080 | -0.35 | -0.15 | +0.05 | +0.25 "
                   "| -0.25 | -0.05 | +0.15 | +0.35 |")


def _episodes(folder: Path, test: str, seed: int, ends: list[tuple]):
    """eval/<test>[.seed<S>].json with episodes of (fell, distance, target distance[, steps])."""
    name = f"{test}.json" if seed == 0 else f"{test}.seed{seed}.json"
    keys = ("fell", "distance", "target_distance", "steps")
    eps = [{"nonfinite": False, **dict(zip(keys, end))} for end in ends]
    (folder / "eval" / name).write_text(json.dumps({"episodes": eps, "summary": {}}))


def _str_row(script: str, sweep: Path, tmp_path: Path) -> str:
    """Run a sweep-reading report script with --out; its one STR row, as written."""
    out = tmp_path / "report.md"
    r = _py(script, sweep, "--out", out)
    assert r.returncode == 0, r.stderr
    (row,) = [x for x in out.read_text().splitlines() if x.startswith("| str |")]
    return row


def test_success_margin_bins_each_episode_by_its_end_error(tmp_path):
    sweep = _sweep(tmp_path / "s", {"pmfsm": [5.0, 5.0]})
    runs = sweep / "train-stairs" / "pmfsm"
    # e = distance - target: fell; -3 (far short); -1 (short); +0.4 (hit); +0.7 (past)
    _episodes(runs / "s0", "str", 0, [(True, 2, 10), (False, 7, 10), (False, 9, 10),
                                      (False, 10.4, 10)])
    _episodes(runs / "s0", "str", 1, [(False, 10.7, 10)])
    _episodes(runs / "s1", "str", 0, [(False, 10.0, 10), (False, 11.5, 10), (False, 8.5, 10)])
    row = _str_row("fair/success_margin.py", sweep, tmp_path)
    # 8 episodes: fell 1, far short 1, short 2 (-1, -1.5), hit 2, past 2 (+0.7, +1.5);
    # at 1 m: hit + 0.7 + (-1) = 4 of 8; at 2 m: all alive but -3, 6 of 8; runs: s0 1/5, s1 1/3
    assert row == ("| str | PM-FSM | 8 | 12 % | 12 % | 25 % | 25 % | 25 % | 50 % | 50 % "
                   "| 75 % | -0.41 (1.41) | 20-33 % (2 runs) |")


def test_falls_where_counts_the_falls_by_time_distance_and_target(tmp_path):
    sweep = _sweep(tmp_path / "s", {"pmfsm": [5.0]})
    # (fell, distance, target, steps): falls at 2 s / 1 m, 12 s / 6.5 m, 21 s / 9.6 m (0.4 m
    # short of its target: at the stop), 24.9 s / 11 m (past); one alive episode
    _episodes(sweep / "train-stairs" / "pmfsm" / "s0", "str", 0, [
        (True, 1.0, 10.0, 80), (True, 6.5, 10.0, 480), (True, 9.6, 10.0, 840),
        (True, 11.0, 10.0, 996), (False, 10.0, 10.0, 1000)])
    row = _str_row("fair/falls_where.py", sweep, tmp_path)
    assert row == ("| str | PM-FSM | 5 | 4 | 1 | 0 | 1 | 0 | 2 "
                   "| 0-2: 1, 6-8: 1, 8-10: 1, 10-12: 1 | 2 |")


def test_overshoot_splits_the_end_error_by_phase_of_the_profile():
    import importlib.util

    spec = importlib.util.spec_from_file_location("exp_overshoot", EXP / "fair" / "overshoot.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    dt = 0.5
    # target: ramp 0.25 (2 steps), hold 0.5 (4 steps), ramp 0.25 (2 steps), stop (4 steps)
    v_t = np.array([0.25, 0.25, 0.5, 0.5, 0.5, 0.5, 0.25, 0.25, 0, 0, 0, 0])[:, None]
    v_r = v_t + np.array([0, 0, 0.1, 0.1, 0.1, 0.1, 0, 0, 0.2, 0.2, 0.2, 0.2])[:, None]
    x = np.cumsum(v_r * dt, axis=0)                     # [T, 1] m after each step
    x = np.concatenate([x, x + 1.0], axis=1)            # a second robot, shifted start
    after, stop_s, by_phase = module.phase_errors(x, np.repeat(v_t, 2, 1), dt)
    # the first step's distance is not counted (x before it is unknown): ramp_up -0.125 m
    assert np.allclose(by_phase["ramp_up"], -0.125)
    assert np.allclose(by_phase["hold"], 0.4 * 0.5)     # 0.1 m/s too fast for 2 s
    assert np.allclose(by_phase["ramp_down"], 0.0)
    assert np.allclose(by_phase["after_stop"], 0.2 * 0.5 * 4)
    assert np.allclose(stop_s, 2.0) and np.allclose(after, 0.2 * 0.5 * 4)


def _module(script: str):
    import importlib.util

    spec = importlib.util.spec_from_file_location(f"exp_{Path(script).stem}", EXP / script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_overshoot_averages_rho_by_phase_of_the_profile():
    module = _module("fair/overshoot.py")
    # 2 ramp-up steps, 2 at the top speed, 1 ramp-down, then 3 stopped; two robots
    v_t = np.repeat(np.array([0.3, 0.3, 0.6, 0.6, 0.3, 0, 0, 0])[:, None], 2, 1)
    stop, phases = module.profile_phases(v_t)
    assert stop.tolist() == [5, 5] and phases["after_stop"][:, 0].tolist() == [0] * 5 + [1] * 3
    assert phases["hold"][:, 0].tolist() == [0, 0, 1, 1, 0, 0, 0, 0]
    rho = np.zeros((8, 2, 3))
    rho[:, :, 1] = np.where(phases["after_stop"], 0.1, 0.3)  # A 0.3 rad walking, 0.1 stopped
    rho[:, 1, 1] += 0.2                                      # robot 1 0.2 rad higher
    cells = phases["after_stop"] & np.array([True, False])[None]
    assert module.mean_rho(rho, cells) == [0.0, 0.1, 0.0]
    assert module.mean_rho(rho, np.zeros((8, 2), bool)) is None
    row = {"rho_low": [3.0, 0.0, 0.04], "rho_hold": {"past": [4, 0.3, 0.1], "near": None},
           "rho_after_stop": {"past": [3.6, 0.1, 0.08], "near": [4.1, 0.31, 0.08]}}
    assert module.amplitudes(row) == "0.30 → 0.10; 0.31; 0.00"
    assert module.amplitudes({}) == "-"  # a result written before ρ was recorded


def test_stand_at_stop_sets_only_the_amplitude_where_the_command_stops():
    import torch
    from tensordict import TensorDict

    module = _module("fair/stand_at_stop.py")
    raw = torch.tensor([[0.5, 0.2, -0.3, 0.1], [0.5, 0.2, -0.3, 0.1], [0.5, 0.2, -0.3, 0.1]])
    actor = lambda td: td.set("action", raw.clone())  # noqa: E731
    td = TensorDict({"info": {"target_velocity": torch.tensor([[0.3], [0.0], [-0.2]])}},
                    batch_size=[3])
    out = module.standing_at_stop(actor)(td)["action"]
    assert out[0].tolist() == raw[0].tolist()               # told to walk: the policy's
    for i in (1, 2):                                        # told to stop (0) or step back
        assert out[i, 1] == -1.0 and torch.equal(out[i, [0, 2, 3]], raw[i, [0, 2, 3]])


@pytest.mark.slow
def test_stand_at_stop_scores_a_committed_checkpoint_as_eval_does(tmp_path):
    run = REPO / "results/sweeps/fair-tracking-sharp/train-stairs-tracking-sharp/pmfsm-reflex/s3-13b04963"
    r = _py("fair/stand_at_stop.py", run / "latest.pt", "--task",
            REPO / "envs/variants/str-tracking-back.yaml", "--seeds", "0", "--json",
            tmp_path / "s.json", timeout=900)
    assert r.returncode == 0, r.stderr
    out = json.loads((tmp_path / "s.json").read_text())[0]
    summary = json.loads((run / "eval" / "str-tracking-back.json").read_text())["summary"]
    trained = out["as_trained"]  # the eval's episodes exactly, all 20
    assert trained["value"] == pytest.approx(summary["value"], abs=1e-6)
    assert (trained["falls"], trained["stalls"], trained["overshoots"]) == (
        summary["falls"], summary["stalls"], summary["overshoots"])
    assert out["standing_at_stop"]["overshoots"] <= trained["overshoots"]
