"""`pmfsm bench`'s raw-physics reference is part of the package (pmfsm.envs.physics_rate),
so it works from an installed wheel: no script of the checkout is loaded."""
import ast
from pathlib import Path

from pmfsm import assets

REPO = Path(__file__).resolve().parents[2]


def test_bench_takes_raw_physics_from_the_package_even_without_a_checkout(monkeypatch):
    from pmfsm.cli import bench

    monkeypatch.setattr(assets, "checkout_root", lambda: None)  # as an installed wheel
    rate = bench._raw_physics()(2, False, num_steps=5, repeats=1)
    assert rate > 0


def test_no_command_loads_a_file_of_the_checkout():
    for path in (REPO / "pmfsm").rglob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        names = {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)}
        assert "spec_from_file_location" not in names, path
