"""A run is resolved once (pmfsm.envs.run_spec): defaults, the agent/reflex rule, and every
spec text it reads (a gait's includes too), stored and restored without the filesystem."""
from pathlib import Path

import pytest

from pmfsm import assets
from pmfsm.cli import main
from pmfsm.dsl import SpecError
from pmfsm.envs.run_spec import BlindInclude, RunSpec, resolve_run
from pmfsm.errors import UsageError, UserError

REPO = Path(__file__).resolve().parents[2]
TROT = (REPO / "gaits" / "trot.fsm").read_text()
UPSTAIRS = (REPO / "reflexes" / "upstairs.fsm").read_text()
# a reflex of the user's own, under a stock reflex's name: id UX, not the stock UR
MINE = UPSTAIRS.replace("reflex UR", "reflex UX")


def _gait_including(folder: Path, reflex_text: str = MINE) -> Path:
    """A trot that includes `upstairs`, with its own upstairs.fsm beside it."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "upstairs.fsm").write_text(reflex_text)
    gait = folder / "mytrot.fsm"
    gait.write_text(TROT.replace("legs FL FR RL RR", "legs FL FR RL RR\nreflexes upstairs"))
    return gait


def _ids(run: RunSpec) -> list[str]:
    return [r.id for r in run.compiled().reflexes]


def test_none_is_the_stock_default_and_an_empty_list_is_none():
    assert [r.name for r in resolve_run("pmfsm-reflex", None).reflexes] == [
        "upstairs.fsm", "downstairs.fsm"]
    assert resolve_run("pmfsm-reflex", None, reflexes=[]).reflexes == ()
    assert resolve_run("pmfsm", None).reflexes == ()
    assert resolve_run("pmfsm", None).gait.name == "trot.fsm"
    assert resolve_run("pmtg", None).gait.path == str(assets.stock("tg", "trot"))


def test_reflexes_for_an_agent_that_observes_none_are_a_usage_error():
    with pytest.raises(UsageError, match="--reflex needs --agent pmfsm-reflex"):
        resolve_run("pmfsm", "train-flat", reflexes=["upstairs"])


def test_a_gait_including_a_reflex_is_refused_for_the_plain_agent_at_the_include(tmp_path):
    """The bug: agent pmfsm compiled an included reflex in while observing 12 numbers, so
    the policy was blind to a reflex that acted. Now refused, located, with a caret."""
    gait = _gait_including(tmp_path / "g")
    with pytest.raises(BlindInclude) as err:
        resolve_run("pmfsm", "train-flat", gait)
    text = err.value.render()
    assert f"{gait}:6:10: the gait includes the reflex 'upstairs'" in text.replace(
        str(gait.resolve()), str(gait))
    assert "reflexes upstairs" in text and "^^^^^^^^" in text
    assert "--agent pmfsm-reflex" in text


def test_train_refuses_it_and_writes_nothing(tmp_path, capsys):
    gait = _gait_including(tmp_path / "g")
    out = tmp_path / "run"
    code = main(["train", "--agent", "pmfsm", "--task", "train-flat", "--gait", str(gait),
                 "--config", "smoke", "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 1 and "agent pmfsm does not observe a reflex state" in err, err
    assert "Traceback" not in err and not out.exists()


def test_the_reflex_agent_runs_and_stores_the_include(tmp_path):
    gait = _gait_including(tmp_path / "g")
    run = resolve_run("pmfsm-reflex", "train-flat", gait, reflexes=[])
    assert _ids(run) == ["UX"]  # the user's file beside the gait, not the stock UR
    stored = run.stored()
    assert stored["includes"]["upstairs"]["text"] == MINE
    assert stored["gait"]["text"] == gait.read_text()


def test_demo_runs_what_the_gait_includes(tmp_path, capsys):
    gait = _gait_including(tmp_path / "g")
    assert main(["demo", "--seconds", "0.5", "--gait", str(gait)]) == 0
    assert "UX" in capsys.readouterr().out


def test_restore_reads_no_file_and_no_planted_reflex(tmp_path, monkeypatch):
    """An included reflex resolves to the stored text only: not to the file beside the
    gait (edited since), not to a stock file of that name, not to a planted
    $TMPDIR/reflexes/upstairs.fsm (a shared folder), and no file is opened at all."""
    gait = _gait_including(tmp_path / "g")
    stored = resolve_run("pmfsm-reflex", "train-flat", gait, reflexes=[]).stored()
    (tmp_path / "g" / "upstairs.fsm").write_text(UPSTAIRS.replace("reflex UR", "reflex UE"))
    planted = tmp_path / "tmp" / "reflexes"
    planted.mkdir(parents=True)
    (planted / "upstairs.fsm").write_text(UPSTAIRS.replace("reflex UR", "reflex UP"))
    monkeypatch.setenv("TMPDIR", str(tmp_path / "tmp"))
    monkeypatch.chdir(tmp_path / "tmp")

    def no_file(*args, **kwargs):
        raise AssertionError(f"restore looked at the filesystem: {args}")

    from pmfsm.dsl import loader

    for module, name in ((loader, "read_text"), (loader, "resolve_include"),
                         (assets, "resolve"), (assets, "find"), (assets, "folder")):
        monkeypatch.setattr(module, name, no_file)
    monkeypatch.setattr(Path, "open", no_file)
    monkeypatch.setattr(Path, "read_text", no_file)
    run = RunSpec.restore(stored, "pmfsm-reflex")
    assert _ids(run) == ["UX"]


def test_an_env_built_from_a_restored_run_runs_the_stored_include(tmp_path):
    from pmfsm.envs import make_env

    gait = _gait_including(tmp_path / "g")
    stored = resolve_run("pmfsm-reflex", "vel", gait, reflexes=[]).stored()
    (tmp_path / "g" / "upstairs.fsm").unlink()
    env = make_env("vel", "pmfsm-reflex", num_envs=1, run=RunSpec.restore(stored, "pmfsm-reflex"))
    assert env.reflex_ids == ("UX",)
    assert env.observation_spec["observation"].shape[-1] == 13
    env.close()


def test_a_checkpoint_without_stored_includes_is_refused_not_filled_from_disk(tmp_path):
    """Checkpoints written before includes were stored hold none: a gait of theirs that
    includes a reflex is an E006 at the include, never the stock file of that name."""
    gait = _gait_including(tmp_path / "g", UPSTAIRS)
    stored = resolve_run("pmfsm-reflex", "vel", gait, reflexes=[]).stored()
    del stored["includes"]
    with pytest.raises(SpecError) as err:
        RunSpec.restore(stored, "pmfsm-reflex").compiled()
    assert [d.code for d in err.value.diagnostics] == ["E006"]
    assert "stored specs hold no reflex of that name" in err.value.render()


def test_a_restored_plain_agent_with_an_including_gait_is_refused(tmp_path):
    gait = _gait_including(tmp_path / "g")
    stored = resolve_run("pmfsm-reflex", "vel", gait, reflexes=[]).stored()
    with pytest.raises(BlindInclude):
        RunSpec.restore(stored, "pmfsm").compiled()


def test_a_reflex_both_included_and_given_is_one_reflex(tmp_path):
    gait = _gait_including(tmp_path / "g")
    run = resolve_run("pmfsm-reflex", None, gait, reflexes=[tmp_path / "g" / "upstairs.fsm"])
    assert _ids(run) == ["UX"]
    assert _ids(RunSpec.restore(run.stored(), "pmfsm-reflex")) == ["UX"]


def test_a_damaged_stored_spec_is_a_user_error():
    with pytest.raises(UserError, match="does not hold the text of its gait"):
        RunSpec.restore({"gait": {"name": "trot.fsm"}}, "pmfsm")
    with pytest.raises(UserError, match="includes is not a table"):
        RunSpec.restore({"gait": {"name": "trot.fsm", "text": TROT}, "includes": [1]}, "pmfsm")

