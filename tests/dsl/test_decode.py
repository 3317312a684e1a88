"""A compiled FSM's JSON is decoded and validated once (pmfsm.dsl.decode): bad Literal
values, missing fields, wrong types and inconsistent FSMs are refused with a message that
names the field, before the runtime sees them."""
import subprocess
import sys

import pytest

from pmfsm.dsl import compile_file
from pmfsm.dsl.compiled import CompiledFSM
from pmfsm.dsl.decode import CompiledFSMError
from pmfsm.errors import UserError


@pytest.fixture(scope="module")
def good():
    return compile_file("gaits/trot.fsm", reflexes=["reflexes/upstairs.fsm"]).to_dict()


def refused(data) -> str:
    with pytest.raises(CompiledFSMError) as info:
        CompiledFSM.from_dict(data)
    assert isinstance(info.value, UserError)
    return str(info.value)


def test_the_stock_gait_round_trips(good):
    fsm = CompiledFSM.from_dict(good)
    assert fsm.to_dict() == good and isinstance(fsm.states[0].swing_legs, tuple)
    assert isinstance(fsm.reflexes[0].steps[0].actions[0].selector.legs, tuple)


@pytest.mark.parametrize("edit, where, what", [
    (lambda d: d["states"][1].update(exit="maybe"), "states[1].exit", "'targets_reached' or 'swing_contact'"),
    (lambda d: d["states"][0]["phases"].update(FL="flying"), "states[0].phases.FL", "'extension'"),
    (lambda d: d["reflexes"][0].update(resume="later"), "reflexes[0].resume", "'retry'"),
    (lambda d: d["reflexes"][0]["trigger"].update(event="bump"), "reflexes[0].trigger.event", "'contact'"),
    (lambda d: d["reflexes"][0]["steps"][0]["actions"][0]["selector"].update(kind="mine"),
     "reflexes[0].steps[0].actions[0].selector.kind", "'self'"),
    (lambda d: d.pop("tolerance"), "tolerance", "Field required"),
    (lambda d: d["states"][0].pop("next"), "states[0].next", "Field required"),
    (lambda d: d.update(tolerance="tight"), "tolerance", "valid number"),
    (lambda d: d.update(legs=4), "legs", "valid tuple"),
    (lambda d: d["modulation"].update(f={"min": "low", "max": 2.0}), "modulation.f.min", "valid number"),
])
def test_bad_fields_are_named(good, edit, where, what):
    import copy

    data = copy.deepcopy(good)
    edit(data)
    text = refused(data)
    assert f"  {where}: " in text and what in text, text
    assert "recompile it" in text.split("\n")[-1] or "hint" not in text


def test_inconsistent_fsms_and_other_versions_are_refused(good):
    import copy

    data = copy.deepcopy(good)
    data["start"] = "9.extension"
    assert "state '9.extension' is referenced but not defined" in refused(data)
    data = copy.deepcopy(good)
    data["durations"]["support"] = 0.0
    assert "the duration of support must be positive" in refused(data)
    data = copy.deepcopy(good)
    data["reflexes"][0]["steps"] = []
    assert "has no steps" in refused(data)
    assert "format version 7" in refused({**good, "version": 7})
    assert "JSON object" in refused([1, 2])


def test_check_builds_no_adapter():
    """`pmfsm compile --check` does not import what the decode needs (built on first use)."""
    code = ("import sys; from pmfsm.cli import main\n"
            "try: main(['compile', 'gaits/trot.fsm', '--check'])\n"
            "except SystemExit: pass\n"
            "import pmfsm.dsl.decode as d; print(d._adapter.cache_info().currsize)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.stdout.strip().splitlines()[-1] == "0", out.stderr


@pytest.mark.parametrize("edit, what", [
    (lambda d: d["poses"]["FL"]["support"].update(hip=["var", "speed"]),
     "the support hip of leg FL: ['var', 'speed']: variables are f, A, h, roll, pitch"),
    (lambda d: d["poses"]["RR"]["extension"].update(lift=["exp", ["num", 1.0]]),
     "the extension lift of leg RR: ['exp', ['num', 1.0]]: unknown node 'exp'"),
    (lambda d: d["poses"]["FR"]["retraction"].update(hip=["add", ["num", 1.0]]),
     "the retraction hip of leg FR: ['add', ['num', 1.0]]: add takes 2 operand(s)"),
    (lambda d: d["poses"]["FR"]["retraction"].update(hip=["num", "0.9"]),
     "a num node holds one finite number"),
    (lambda d: d["poses"]["RL"]["support"].update(hip=["call", "clip", [["var", "A"]]]),
     "not a call of min, max, abs, clip, sin, cos, sqrt with its arguments"),
    (lambda d: d["modulation"].update(h={"min": 0.2, "max": 0.1}),
     "the modulation range of h is [0.2, 0.1]"),
    (lambda d: d.update(legs=["FL", "FL", "RL", "RR"]), "a leg is listed twice"),
])
def test_hand_edited_tables_are_refused_at_load(good, edit, what):
    """The integrity check of a table from disk: the runtime trusts what passes it."""
    import copy

    data = copy.deepcopy(good)
    edit(data)
    assert what in refused(data)


def test_a_truncated_table_is_refused_with_where_it_stops(good):
    import json

    text = json.dumps(good, indent=2)
    with pytest.raises(CompiledFSMError) as info:
        CompiledFSM.from_json(text[: len(text) // 2], "runs/trot.json")
    message = str(info.value)
    assert message.startswith("runs/trot.json: not JSON at line ") and "truncated" in message
    assert CompiledFSM.from_json(text).to_dict() == good
