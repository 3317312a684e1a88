"""pmfsm.assets: bare names are stock files, anything else is a path from the working
directory, a spec's includes resolve beside the spec, and the module stays light."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from pmfsm import assets
from pmfsm.dsl import loader
from pmfsm.envs.task import load_task
from pmfsm.errors import UserError


def test_stock_tasks_are_the_task_files():
    assert sorted(assets.STOCK_TASKS) == assets.stock_names("task")


@pytest.mark.parametrize("kind, name, file", [
    ("gait", "trot", "gaits/trot.fsm"), ("tg", "trot", "gaits/tg/trot.yaml"),
    ("reflex", "upstairs", "reflexes/upstairs.fsm"), ("task", "train-flat", "envs/train-flat.yaml"),
    ("robot", "a1", "envs/robots/a1.yaml"), ("config", "smoke", "configs/smoke.yaml"),
])
def test_bare_names_are_stock_files(kind, name, file):
    assert assets.find(name, kind) == assets.data_root() / file


def test_paths_resolve_from_the_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "gaits").mkdir()
    mine = tmp_path / "gaits" / "trot.fsm"
    mine.write_text((assets.data_root() / "gaits" / "trot.fsm").read_text())
    assert assets.find("gaits/trot.fsm", "gait") == Path("gaits/trot.fsm")  # not the stock one
    (tmp_path / "vel.yaml").write_text((assets.folder("task") / "vel.yaml").read_text())
    assert load_task("vel.yaml").source == "vel.yaml"
    assert Path(load_task("vel").source) == assets.folder("task") / "vel.yaml"


def test_unknown_names_and_missing_paths_are_user_errors(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(UserError, match="unknown task 'stairz'") as err:
        assets.find("stairz", "task")
    assert "vel, per, str, train-flat, train-stairs" in err.value.hint
    with pytest.raises(UserError, match="gait spec file not found: gaits/nope.fsm"):
        assets.find("gaits/nope.fsm", "gait")


def test_a_specs_includes_resolve_beside_the_spec_first(tmp_path):
    stock = assets.data_root()
    (tmp_path / "reflexes").mkdir()
    (tmp_path / "gait.fsm").write_text((stock / "gaits" / "trot.fsm").read_text())
    local = tmp_path / "reflexes" / "upstairs.fsm"
    local.write_text((stock / "reflexes" / "upstairs.fsm").read_text())
    assert loader.resolve_include("upstairs", tmp_path / "gait.fsm") == local
    assert loader.resolve_include("downstairs", tmp_path / "gait.fsm") == \
        stock / "reflexes" / "downstairs.fsm"  # not beside it: the stock one


def test_assets_and_compile_check_import_neither_torch_nor_mujoco():
    code = ("import sys; from pmfsm import assets; from pmfsm.cli import main; "
            "assert main(['compile', 'trot', '--check']) == 0; "
            "print(sorted(m for m in ('torch', 'mujoco') if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "[]"
