"""The command line: exit codes, outputs, files written or not, and what gets imported."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from pmfsm.cli import main
from pmfsm.dsl import CompiledFSM

REPO = Path(__file__).resolve().parents[2]
TROT = str(REPO / "gaits/trot.fsm")
BAD = "gait g\nlegs FL FR\nmatrix {\n    T S\n    T X\n}\n"
WARN = "gait g\nlegs FL FR\nmatrix {\n    T S\n    S S\n}\n"


def test_check_clean_spec_exits_0_and_prints_nothing(capsys):
    assert main(["compile", "--check", TROT, str(REPO / "reflexes/upstairs.fsm")]) == 0
    out, err = capsys.readouterr()
    assert out == "" and err == ""


def test_errors_exit_1_with_located_messages(spec, capsys):
    path = spec(BAD)
    assert main(["compile", "--check", str(path)]) == 1
    err = capsys.readouterr().err
    assert ":5:5: error[E103 successive-transfer]" in err
    assert ":5:7: error[E102 bad-symbol]" in err
    assert "Traceback" not in err


def test_warnings_pass_unless_strict(spec, capsys):
    path = str(spec(WARN))
    assert main(["compile", "--check", path]) == 0
    assert "warning[W202" in capsys.readouterr().err
    assert main(["compile", "--check", "--strict", path]) == 1


def test_json_diagnostics(spec, capsys):
    assert main(["compile", "--check", "--format", "json", str(spec(BAD))]) == 1
    items = json.loads(capsys.readouterr().out)
    assert {(d["code"], d["line"], d["column"], d["severity"]) for d in items} >= \
        {("E103", 5, 5, "error"), ("E102", 5, 7, "error")}
    assert all({"file", "line", "column", "severity", "code", "message"} <= set(d) for d in items)


def test_output_writes_json_and_nothing_on_error(spec, tmp_path, capsys):
    out = tmp_path / "trot.json"
    assert main(["compile", TROT, "--reflex", str(REPO / "reflexes/downstairs.fsm"),
                 "-o", str(out)]) == 0
    fsm = CompiledFSM.from_json(out.read_text())
    assert fsm.legs == ("FL", "FR", "RL", "RR") and fsm.reflexes[0].id == "DR"
    bad_out = tmp_path / "bad.json"
    assert main(["compile", str(spec(BAD)), "-o", str(bad_out)]) == 1
    assert not bad_out.exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith(".tmp")] == []


def test_table_shows_reflex_guards_and_the_default_step_timeout(spec, capsys):
    reflex = spec("reflex X\non contact during extension before targets, dwell 2 steps\n"
                  "step {\n    hold all\n    until targets_reached\n}\nstep {\n    hold all\n"
                  "    until contact timeout 7\n}\nresume retry\n", "r.fsm")
    assert main(["compile", TROT, "--reflex", str(reflex)]) == 0
    out = capsys.readouterr().out
    assert "on contact in extension before targets, dwell 2 steps; resume retry" in out
    assert "until targets_reached (timeout: the frozen state's ideal duration)" in out
    assert "until contact (timeout 7 steps)" in out and "timeout 0" not in out


def test_table_printed_without_output(capsys):
    assert main(["compile", TROT]) == 0
    out = capsys.readouterr().out
    assert "0.extension   extension   support     support     extension   targets_reached" in out


@pytest.mark.parametrize("argv", [
    ["compile", "--check", "no/such/spec.fsm"],
    ["compile", "--bogus", TROT],
    ["compile", TROT, TROT, "-o", "x.json"],
    ["compile", "--check", TROT, "--reflex", "no/such/reflex.fsm"],
    ["compile", "--check", str(REPO / "pyproject.toml")],
    ["fmt", str(REPO / "gaits/trot.yaml")],
])
def test_usage_errors_exit_2(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as exit_:  # argparse exits by itself
        code = exit_.code
    assert code == 2
    assert "Traceback" not in capsys.readouterr().err


def test_compile_check_imports_no_torch_mujoco_numpy():
    code = ("import sys; from pmfsm.cli import main; rc = main(['compile', '--check', %r]); "
            "heavy = [m for m in sys.modules if m.split('.')[0] in ('torch', 'mujoco', 'numpy')]; "
            "print(rc, heavy)") % TROT
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO)
    assert run.stdout.strip() == "0 []", run.stderr


def test_console_script_end_to_end(spec):
    run = subprocess.run([sys.executable, "-m", "pmfsm", "compile", "--check", str(spec(BAD))],
                         capture_output=True, text=True)
    assert run.returncode == 1 and "E103" in run.stderr and "Traceback" not in run.stderr


def test_graph_mermaid_and_dot(capsys):
    assert main(["graph", str(REPO / "gaits/trot.fsm"), "--reflex", "upstairs",
                 "--reflex", "downstairs"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("stateDiagram-v2")
    assert "s_0_extension --> s_0_retraction: targets_reached" in out
    assert "s_1_retraction --> s_0_extension: swing_contact" in out
    assert "s_0_extension --> r_UR" in out and "r_UR --> s_0_extension: retry" in out
    assert "r_DR --> s_1_extension: next" in out  # DR fires in 0.retraction, resumes next
    assert main(["graph", "--format", "dot", TROT]) == 0
    out = capsys.readouterr().out
    assert out.startswith('digraph "trot"') and '"0.extension" -> "0.retraction"' in out


def test_graph_of_bad_spec_exits_1(spec, capsys):
    assert main(["graph", str(spec(BAD))]) == 1


def test_schema_describes_the_yaml_form(capsys):
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    gait = schema["$defs"]["gait"]
    assert gait["required"] == ["gait", "legs", "matrix"]
    assert gait["additionalProperties"] is False
    data = yaml.safe_load((REPO / "gaits/trot.yaml").read_text())
    assert set(data) <= set(gait["properties"])
    reflex = yaml.safe_load((REPO / "reflexes/upstairs.yaml").read_text())
    assert set(reflex) <= set(schema["$defs"]["reflex"]["properties"])
    assert schema["$defs"]["reflex"]["properties"]["steps"]["items"]["properties"]["exit"][
        "enum"] == ["targets_reached", "contact", "steps"]


def test_fmt_check_and_rewrite(spec, capsys):
    path = spec("gait   g   # name\nlegs FL  FR\nmatrix {\n  T   S\n      S T\n}\n")
    assert main(["fmt", "--check", str(path)]) == 1
    assert "would reformat" in capsys.readouterr().err
    assert main(["fmt", str(path)]) == 0
    assert path.read_text() == "gait g  # name\nlegs FL FR\nmatrix {\n    T S\n    S T\n}\n"
    assert main(["fmt", "--check", str(path)]) == 0


def test_stock_fsm_files_are_formatted():
    files = [str(p) for p in [*REPO.glob("gaits/*.fsm"), *REPO.glob("reflexes/*.fsm")]]
    assert main(["fmt", "--check", *files]) == 0


def test_pre_commit_hook_runs_compile_check():
    hooks = yaml.safe_load((REPO / ".pre-commit-hooks.yaml").read_text())
    entries = {h["id"]: h for h in hooks}
    assert entries["pmfsm-check"]["entry"] == "pmfsm compile --check"
    assert "fsm" in entries["pmfsm-check"]["files"]
