"""Compilation: the tables and records the runtime executes, against hand-worked values."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from pmfsm.dsl import CompiledFSM, SpecError, check_files, compile_file, load_spec
from pmfsm.dsl.expr import evaluate

REPO = Path(__file__).resolve().parents[2]

# The YAML contract of issue 2, exactly as written there.
CONTRACT = """\
gait: trot
legs: [FL, FR, RL, RR]
matrix:
  - T S S T
  - S T T S
durations: {extension: 0.34, retraction: 0.16, support: 0.50}
"""


def pose_value(fsm: CompiledFSM, leg: str, state: str, field: str, A=0.2, h=0.05, f=2.0):
    return evaluate(getattr(fsm.poses[leg][state], field), {"A": A, "h": h, "f": f})


def test_yaml_contract_compiles_to_the_papers_trot(spec):
    fsm = compile_file(spec(CONTRACT, "trot.yaml"))
    assert fsm.legs == ("FL", "FR", "RL", "RR") and fsm.start == "0.extension"
    assert [s.name for s in fsm.states] == ["0.extension", "0.retraction", "1.extension",
                                            "1.retraction"]
    s0, s1, s2, s3 = fsm.states
    assert s0.phases == {"FL": "extension", "FR": "support", "RL": "support", "RR": "extension"}
    assert s1.phases == {"FL": "retraction", "FR": "support", "RL": "support", "RR": "retraction"}
    assert s2.phases == {"FL": "support", "FR": "extension", "RL": "extension", "RR": "support"}
    assert (s0.exit, s0.next) == ("targets_reached", "0.retraction")
    assert (s1.exit, s1.next) == ("swing_contact", "1.extension")
    assert (s3.exit, s3.next) == ("swing_contact", "0.extension")  # cyclic
    assert s2.swing_legs == ("FR", "RL")
    # defaults: the paper and the lead's settled numbers
    assert fsm.durations == {"extension": 0.34, "retraction": 0.16, "support": 0.50}
    assert (fsm.modulation["f"].min, fsm.modulation["f"].max) == (1.0, 3.0)
    assert (fsm.modulation["A"].min, fsm.modulation["A"].max) == (0.0, 0.5)
    assert (fsm.modulation["h"].min, fsm.modulation["h"].max) == (0.02, 0.10)
    assert (fsm.feedback_scale, fsm.tolerance, fsm.timeout) == (0.2, 0.1, 2.0)
    # poses at A = 0.2 rad, h = 0.05 m: hip_nom 0.9 -/+ k*A, lift in m
    assert pose_value(fsm, "FL", "extension", "hip") == pytest.approx(0.9 - 0.3)
    assert pose_value(fsm, "FL", "extension", "lift") == pytest.approx(0.05)
    assert pose_value(fsm, "RR", "retraction", "hip") == pytest.approx(0.8)
    assert pose_value(fsm, "RR", "retraction", "lift") == pytest.approx(-0.02)
    assert pose_value(fsm, "FR", "support", "hip") == pytest.approx(1.0)
    assert fsm.poses["FR"]["support"].knee is None
    assert fsm.groups == {"front": ("FL", "FR"), "rear": ("RL", "RR"),
                          "left": ("FL", "RL"), "right": ("FR", "RR")}
    assert fsm.reflexes == ()


def test_constants_are_folded_into_the_ast(spec):
    fsm = compile_file(spec(CONTRACT, "trot.yaml"))
    assert fsm.poses["FL"]["extension"].hip == ["sub", ["num", 0.9], ["mul", ["num", 1.5],
                                                                       ["var", "A"]]]
    assert fsm.poses["FL"]["retraction"].lift == ["num", -0.02]


@pytest.mark.parametrize("fsm_name,yaml_name", [("gaits/trot.fsm", "gaits/trot.yaml"),
                                                ("reflexes/upstairs.fsm", "reflexes/upstairs.yaml")])
def test_fsm_and_yaml_twins_compile_to_identical_tables(fsm_name, yaml_name):
    if fsm_name.startswith("reflexes"):
        a = compile_file(REPO / "gaits/trot.fsm", reflexes=[REPO / fsm_name])
        b = compile_file(REPO / "gaits/trot.fsm", reflexes=[REPO / yaml_name])
    else:
        a, b = compile_file(REPO / fsm_name), compile_file(REPO / yaml_name)
    da, db = a.to_dict(), b.to_dict()
    da.pop("source"), db.pop("source")
    assert da == db


def test_twins_have_the_same_ir():
    a, _ = load_spec(REPO / "gaits/trot.fsm")
    b, _ = load_spec(REPO / "gaits/trot.yaml")
    assert a.model_dump(exclude={"source"}) == b.model_dump(exclude={"source"})


STOCK = sorted(p for p in [*REPO.glob("gaits/*.fsm"), *REPO.glob("gaits/*.yaml"),
                           *REPO.glob("reflexes/*.fsm"), *REPO.glob("reflexes/*.yaml")])


@pytest.mark.parametrize("path", STOCK, ids=[p.name for p in STOCK])
def test_every_stock_spec_is_clean(path):
    assert check_files([path]) == []


def test_stock_gaits_with_both_reflexes_are_clean():
    extra = [REPO / "reflexes/upstairs.fsm", REPO / "reflexes/downstairs.fsm"]
    for path in REPO.glob("gaits/*.fsm"):
        if "reflexes" not in path.read_text():
            assert check_files([path], reflexes=extra) == [], path


def test_stock_reflexes_are_the_papers():
    fsm = compile_file(REPO / "gaits/trot.fsm",
                       reflexes=[REPO / "reflexes/upstairs.fsm", REPO / "reflexes/downstairs.fsm"])
    ur, dr = fsm.reflexes
    assert (ur.id, ur.code, ur.resume) == ("UR", 1, "retry")
    assert (ur.trigger.event, ur.trigger.state, ur.trigger.when) == \
        ("contact", "extension", "before_targets")
    # guards: a contact after 0.05 s airborne that lasts 2 control steps
    assert (ur.trigger.airborne, ur.trigger.dwell, ur.trigger.within) == (0.05, 2, 0.0)  # 0: δ
    assert len(ur.steps) == 2
    lift, retract = ur.steps[0].actions
    assert (lift.kind, lift.selector.kind, lift.amount) == ("lift", "self", 0.04)
    assert (retract.kind, retract.selector.kind) == ("retract", "swing")
    (bend,) = ur.steps[1].actions
    assert (bend.kind, bend.selector.kind, bend.selector.legs, bend.amount) == \
        ("bend", "legs", ("RL", "RR"), 0.03)
    assert [s.exit for s in ur.steps] == ["targets_reached", "targets_reached"]
    assert (dr.id, dr.code, dr.resume) == ("DR", 2, "next")
    assert (dr.trigger.event, dr.trigger.state, dr.trigger.when) == \
        ("no_contact", "retraction", "at_targets")
    # evidence of lower ground: within 0.02 rad of the retraction target, 3 steps unfelt
    assert (dr.trigger.airborne, dr.trigger.dwell, dr.trigger.within) == (0.0, 3, 0.02)
    (step,) = dr.steps
    assert (step.exit, step.steps) == ("contact", 0)  # 0: the frozen state's ideal duration
    assert [(a.kind, a.selector.kind, a.amount) for a in step.actions] == \
        [("extend", "self", 0.05), ("lower_torso", "stance", 0.02)]


def test_included_reflexes_resolve_from_the_repo(tmp_path):
    gait = tmp_path / "g.fsm"
    gait.write_text((REPO / "gaits/trot.fsm").read_text() + "reflexes downstairs upstairs\n")
    fsm = compile_file(gait)
    assert [(r.id, r.code) for r in fsm.reflexes] == [("DR", 2), ("UR", 1)]  # declared codes


def test_undeclared_codes_follow_include_order(spec):
    body = "on contact during support\nstep {\n    hold all\n    until steps 5\n}\nresume continue\n"
    spec("reflex A\n" + body, "a.fsm")
    spec("reflex B\n" + body, "b.fsm")
    spec("reflex C\ncode 1\n" + body, "c.fsm")
    gait = spec((REPO / "gaits/trot.fsm").read_text() + 'reflexes "b.fsm" "a.fsm" "c.fsm"\n',
                "g.fsm")
    fsm = compile_file(gait)
    # B is first but 1 is declared by C: B takes the next free code
    assert [(r.id, r.code) for r in fsm.reflexes] == [("B", 2), ("A", 3), ("C", 1)]
    assert fsm.reflexes[0].steps[0].exit == "steps" and fsm.reflexes[0].steps[0].steps == 5


def test_crawl_expands_four_rows_into_eight_states():
    fsm = compile_file(REPO / "gaits/crawl.fsm")
    assert len(fsm.states) == 8
    assert [s.swing_legs for s in fsm.states[::2]] == [("RL",), ("FL",), ("RR",), ("FR",)]
    assert fsm.states[-1].next == "0.extension"
    assert fsm.durations["support"] == pytest.approx(0.75)


def test_hexapod_has_six_legs_and_declared_groups():
    fsm = compile_file(REPO / "gaits/hexapod_tripod.fsm")
    assert fsm.legs == ("L1", "L2", "L3", "R1", "R2", "R3")
    assert fsm.states[0].swing_legs == ("L1", "L3", "R2")
    assert fsm.groups["tripod_a"] == ("L1", "R2", "L3")
    assert "front" in fsm.groups and fsm.groups["front"] == ("L1", "R1")


def test_pose_overrides_per_group_and_knee_replaces_lift(spec):
    text = CONTRACT.replace("trot", "t") + (
        "constants: {tilt: 0.1}\n"
        "poses:\n  support: {lift: 0.01}\n"
        "pose_overrides:\n  rear: {support: {hip: hip_nom + tilt, knee: knee_nom * 2}}\n")
    fsm = compile_file(spec(text, "t.yaml"))
    front, rear = fsm.poses["FL"]["support"], fsm.poses["RR"]["support"]
    assert evaluate(front.hip, {"A": 0.2}) == pytest.approx(1.0)  # default hip kept
    assert front.lift == ["num", 0.01] and front.knee is None
    assert rear.hip == ["num", pytest.approx(1.0)] and rear.knee == ["num", -3.6]
    assert rear.lift is None


def test_group_selector_resolves_to_legs_in_leg_order(spec):
    spec("reflex X\non contact during extension\nstep {\n    bend right front by 0.01\n"
         "    until targets_reached timeout 7\n}\nresume next\n", "x.fsm")
    gait = spec((REPO / "gaits/trot.fsm").read_text() + 'reflexes "x.fsm"\n', "g.fsm")
    (step,) = compile_file(gait).reflexes[0].steps
    assert step.actions[0].selector.legs == ("FL", "FR", "RR")
    assert step.steps == 7


def test_json_round_trip_has_the_contract_keys(tmp_path):
    fsm = compile_file(REPO / "gaits/trot.fsm", reflexes=[REPO / "reflexes/upstairs.fsm",
                                                          REPO / "reflexes/downstairs.fsm"])
    data = json.loads(fsm.to_json())
    assert {"legs", "start", "states", "reflexes"} <= set(data)
    assert set(data["states"][0]) >= {"name", "phases", "exit", "next"}
    assert CompiledFSM.from_json(fsm.to_json()) == fsm


def test_compiling_a_reflex_alone_is_an_error():
    with pytest.raises(SpecError) as err:
        compile_file(REPO / "reflexes/upstairs.fsm")
    assert err.value.diagnostics[0].code == "E011"


def test_warnings_do_not_stop_compilation(spec):
    path = spec("gait g\nlegs FL FR\nmatrix {\n    T S\n    S S\n}\n")
    assert {d.code for d in check_files([path])} >= {"W201", "W202"}
    assert len(compile_file(path).states) == 4
