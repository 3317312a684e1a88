"""`pmfsm compile --check` as a model checker: one spec per property that violates it
(tests/dsl/checker/), asserting the code, the shortest trace and its carets; the stock
specs pass; bounds; `require` in both syntaxes."""
from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from pmfsm.cli import main
from pmfsm.dsl import loader, modelcheck as mc, properties
from pmfsm.dsl.compile import compile_gait

REPO = Path(__file__).resolve().parents[2]
CHECKER = "tests/dsl/checker"
STOCK_GAITS = sorted(str(p.relative_to(REPO)) for p in (REPO / "gaits").glob("*.*")
                     if p.suffix in (".fsm", ".yaml"))
REFLEXES = ["--reflex", "upstairs", "--reflex", "downstairs"]


@pytest.fixture(autouse=True)
def at_repo(monkeypatch):
    monkeypatch.chdir(REPO)  # spec paths display relative to the working directory


def run(capsys, *args):
    code = main(["compile", "--check", *args])
    out, err = capsys.readouterr()
    return code, out, err


def diagnostics(path, *reflexes):
    checked = loader.check(path, reflexes)
    fsm = compile_gait(checked.spec, checked.reflexes)
    found, bounds = properties.check(fsm, checked.spec, checked.reflexes)
    return {d.code: d for d in found}, bounds


def block(err: str, code: str) -> str:
    """The rendered text of the diagnostic `code`, up to the next diagnostic."""
    start = err.rfind("\n", 0, err.index(f"[{code} ")) + 1
    out = [err[start:].splitlines()[0]]
    for line in err[start:].splitlines()[1:]:
        if "error[" in line or "warning[" in line or line.endswith("warning(s)"):
            break
        out.append(line)
    return "\n".join(out)


# gaits whose timeouts leave the stock DR no time to fire (a real mismatch the checker
# finds: a 2-step retraction at f >= 3 Hz with timeout 1.0, DR's dwell is 3 steps)
DR_NEVER_FIRES = {"gaits/trot_quick.fsm", "gaits/trot_level.fsm"}


@pytest.mark.parametrize("gait", STOCK_GAITS)
def test_every_stock_gait_passes_with_the_stock_reflexes(capsys, gait):
    code, out, err = run(capsys, gait, *REFLEXES, "--strict")
    if gait in DR_NEVER_FIRES:
        assert code == 1 and "warning[W401 reflex-never-fires]: reflex DR never fires" in err
        assert err.count("warning[") == 1 and "error[" not in err
        assert run(capsys, gait, "--reflex", "upstairs", "--strict")[0] == 0
    else:
        assert code == 0 and err == ""


def test_stock_reflexes_alone_pass(capsys):
    assert run(capsys, "reflexes/upstairs.fsm", "reflexes/upstairs.yaml",
               "reflexes/downstairs.fsm")[0] == 0


def test_transfer_twice_E401_trace_and_carets(capsys):
    code, _, err = run(capsys, f"{CHECKER}/trot_lifted.fsm")
    assert code == 1
    text = block(err, "E401")
    assert text.startswith(f"{CHECKER}/trot_lifted.fsm:5:5: error[E401 transfer-twice]: leg FL "
                           "is off the ground in two successive gait states (rows 1 and 2)")
    lines = text.splitlines()
    steps = [l for l in lines if l[:6].strip().isdigit()]
    assert [l.split()[1] for l in steps] == ["0.extension", "0.retraction", "1.extension",
                                             "1.extension,"]
    assert "LS fires on FR: contact before targets" in steps[2]
    assert "FL:sup^" in steps[3]  # FL carries the lift into row 2, where it is in support
    # the trigger line of the reflex file, with a caret under it
    i = lines.index(f"         {CHECKER}/lift_stance.fsm:5:1")
    assert lines[i + 1].endswith("| on contact during extension before targets")
    assert set(lines[i + 2].split("|")[1].strip()) == {"^"}


def test_invariant_E403_require_support(capsys):
    found, _ = diagnostics(f"{CHECKER}/trot_lifted.fsm")
    d = found["E403"]
    assert (d.line, d.column) == (7, 9)
    assert "require support >= 2 fails: 0 leg(s) in support" in d.message
    assert [s.state for s in d.trace] == ["0.extension", "0.extension, LS step 1 (FL)"]
    assert d.trace[0].at[0][0] == f"{CHECKER}/lift_stance.fsm"
    assert d.trace[0].at[0][1].line == 5
    assert d.trace[-1].phases == "FL:ext FR:sup^ RL:sup^ RR:ext"


def test_trap_E402_a_leg_that_never_touches_down(capsys):
    code, _, err = run(capsys, f"{CHECKER}/stilt.fsm")
    assert code == 1
    text = block(err, "E402")
    assert "leg(s) RR keep a carried lift and never touch down" in text
    assert "LRR step 1 ends: targets reached (1 step), resume retry" in text
    assert f"{CHECKER}/lift_rr.fsm:7:8" in text and " 7 | resume retry" in text


def test_reflex_never_fires_W401(capsys):
    code, _, err = run(capsys, "gaits/trot.fsm", "--reflex", f"{CHECKER}/slow_trigger.fsm")
    assert code == 0
    assert f"{CHECKER}/slow_trigger.fsm:3:1: warning[W401 reflex-never-fires]: reflex SLOW " \
           "never fires: its trigger needs 41 control step(s)" in err
    assert run(capsys, "gaits/trot.fsm", "--reflex", f"{CHECKER}/slow_trigger.fsm",
               "--strict")[0] == 1


def test_unreachable_W402_state():
    """A table the compiler never writes (an orphan state): built by hand."""
    checked = loader.check("gaits/trot.fsm")
    fsm = compile_gait(checked.spec, [])
    from dataclasses import replace

    s = fsm.states
    orphan = (replace(s[0], next="1.extension"),) + s[1:]  # 0.extension skips 0.retraction
    found, _ = properties.check(replace(fsm, states=orphan), checked.spec, [])
    w = [d for d in found if d.code == "W402"]
    assert [d.message for d in w] == ["state 0.retraction is never reached"]


def test_search_bound_E404(capsys):
    code, _, err = run(capsys, "gaits/trot.fsm", *REFLEXES, "--max-configs", "10")
    assert code == 1
    assert "error[E404 search-bound]: the model checker stopped after 10 configurations" in err


def test_json_carries_the_trace(capsys):
    assert main(["compile", "--check", "--format", "json", f"{CHECKER}/trot_lifted.fsm"]) == 1
    data = {d["code"]: d for d in json.loads(capsys.readouterr().out)}
    trace = data["E403"]["trace"]
    assert trace[0]["event"].startswith("LS fires on FL")
    assert trace[0]["at"] == [{"file": f"{CHECKER}/lift_stance.fsm", "line": 5, "column": 1,
                               "end_column": 43}]
    assert "trace" not in data.get("W201", {})


def test_bounds_of_the_stock_trot(capsys):
    code, out, _ = run(capsys, "gaits/trot.fsm", *REFLEXES, "--bounds")
    assert code == 0
    # at f = 2 Hz, 40 Hz: an extension times out after ceil(20 x 0.68) = 14 steps; UR fires
    # at the 13th at the latest, holds 7 + 7 steps, the retried extension 14, then DR in
    # the retraction at its 6th step, 4 steps: 13 + 14 + 14 + 6 + 4 = 51
    assert "back to the nominal cycle within 51 control steps" in out
    assert "longest reflex hold: UR 14 steps, DR 4 steps" in out
    _, no_reflex = diagnostics("gaits/trot.fsm")
    assert no_reflex.recovery == 14 and no_reflex.airborne["FL"] == 14 + 7


def test_require_in_yaml_and_fmt(tmp_path, capsys):
    yaml_spec = tmp_path / "t.yaml"
    yaml_spec.write_text("gait: t\nlegs: [FL, FR, RL, RR]\nmatrix: [T S S T, S T T S]\n"
                         "require: {support: 3}\n")
    code, _, err = run(capsys, str(yaml_spec))
    assert code == 1 and "require support >= 3 fails: 2 leg(s) in support (FR RL)" in err
    fsm = tmp_path / "t.fsm"
    fsm.write_text("gait t\nlegs FL FR RL RR\nmatrix {\n    T S S T\n    S T T S\n}\n"
                   "require   support>=2\n")
    assert run(capsys, str(fsm))[0] == 0
    assert main(["fmt", str(fsm)]) == 0
    assert "\nrequire support >= 2\n" in fsm.read_text()
    bad = tmp_path / "b.yaml"
    bad.write_text("gait: t\nlegs: [FL, FR]\nmatrix: [T S, S T]\nrequire: {legs: 1}\n")
    assert "unknown key 'legs' in require" in run(capsys, str(bad))[2]


def test_the_check_imports_no_torch():
    import subprocess
    import sys

    code = ("import sys; from pmfsm.cli import main; main(['compile', '--check', "
            "'gaits/trot.fsm', '--reflex', 'upstairs']); assert 'torch' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], cwd=REPO, check=True,
                   env={**os.environ, "PYTHONPATH": str(REPO)})


def test_graph_highlight_draws_the_trace(capsys):
    assert main(["graph", f"{CHECKER}/trot_lifted.fsm", "--highlight", "E401"]) == 0
    out = capsys.readouterr().out
    # links: 0 [*], 1-4 the states' (0.ext->0.ret, 0.ret->1.ext, ...), 5-8 the reflex's
    assert out.rstrip().endswith("linkStyle 1,2,7 stroke:red,stroke-width:3px")
    assert main(["graph", f"{CHECKER}/trot_lifted.fsm", "--highlight", "E403", "--format",
                 "dot"]) == 0
    red = [l for l in capsys.readouterr().out.splitlines() if "color=red" in l]
    assert red == ['    "0.extension" -> "reflex LS" [style=dashed, label="contact in extension '
                   'before targets", color=red, penwidth=3];']
    assert main(["graph", "gaits/trot.fsm", "--highlight", "E401"]) == 2
    assert "reports no E401" in capsys.readouterr().err


def test_poses_that_read_the_body_leave_the_abstraction_unchanged(capsys):
    """The levelling trot is the quick trot plus stance lifts from roll and pitch: pose
    values are no part of the checker's configurations, so both give the same search and
    bounds (a proof holds for every roll and pitch)."""
    _, level, _ = run(capsys, "gaits/trot_level.fsm", "--bounds", "--reflex", "upstairs")
    _, quick, _ = run(capsys, "gaits/trot_quick.fsm", "--bounds", "--reflex", "upstairs")
    assert "30 configurations" in level
    assert level.replace("trot_level", "X") == quick.replace("trot_quick", "X")
