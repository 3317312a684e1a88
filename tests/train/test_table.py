"""Table I writing from stored evaluations (hand-made results, no training)."""
import json

from pmfsm.train.table import AGENTS, write_table

MEANS = {  # agent -> (vel E_v, per D, str D); PM-FSM-reflex best on per/str, PM-FSM on vel
    "pmtg": (0.30, 6.0, 1.0), "pmtg-contact": (0.20, 8.0, 2.0),
    "pmfsm": (0.05, 9.0, 3.0), "pmfsm-reflex": (0.07, 11.0, 4.0),
}


def _write_evals(results, means):
    for agent, values in means.items():
        for test, mean in zip(("vel", "per", "str"), values):
            p = results / "eval" / test / f"{agent}.json"
            p.parent.mkdir(parents=True, exist_ok=True)
            task = "train-stairs" if test == "str" else "train-flat"
            p.write_text(json.dumps({
                "checkpoint": str(results / "checkpoints" / task / f"{agent}.pt"),
                "agent": agent, "train_task": task, "trained_frames": 4096, "task": test,
                "episodes": 10, "seed": 3, "mean": mean, "std": 0.5, "falls": 2}))


def test_table_has_the_twelve_numbers_beside_the_papers(tmp_path):
    _write_evals(tmp_path, MEANS)
    made = {(t, a): {"seed": 3} for a in AGENTS for t in ("train-flat", "train-stairs")}
    text = write_table(tmp_path, made, None).read_text()
    assert "| PM-FSM-reflex | 0.070 ± 0.500 [0.064] | 11.00 ± 0.50 [10.25] | 4.00 ± 0.50 [5.34] |" in text
    assert "| PMTG | 0.300 ± 0.500 [0.254] | 6.00 ± 0.50 [7.38] | 1.00 ± 0.50 [0.84] |" in text
    # VEL lower is better: the same order as the paper's; PER differs (PMTG-contact 9.2 > PM-FSM 8.35)
    assert "VEL: ours PM-FSM > PM-FSM-reflex > PMTG-contact > PMTG; paper PM-FSM > " \
           "PM-FSM-reflex > PMTG-contact > PMTG — the same as" in text
    assert "PER: ours PM-FSM-reflex > PM-FSM > PMTG-contact > PMTG; paper PM-FSM-reflex > " \
           "PMTG-contact > PM-FSM > PMTG — DIFFERENT from" in text
    assert "`pmfsm train --agent pmfsm --task train-stairs --frames 4096 --seed 3`" in text
    assert "--task str --episodes 10 --seed 3`" in text
    assert text.count("| 2/10 |") == 12


def test_hand_written_notes_are_appended(tmp_path):
    _write_evals(tmp_path, MEANS)
    (tmp_path / "notes.md").write_text("## Notes\n\nWhy the numbers differ.\n")
    text = write_table(tmp_path, {}, None).read_text()
    assert text.rstrip().endswith("Why the numbers differ.")
