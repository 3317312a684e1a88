"""`pmfsm bench`'s raw-physics reference is part of the package (pmfsm.envs.physics_rate),
so it works from an installed wheel: no script of the checkout is loaded."""
import ast
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def test_bench_takes_raw_physics_from_the_package():
    """The function is the package's (an installed wheel has it), not a checkout script's."""
    from pmfsm.cli import bench
    from pmfsm.envs import physics_rate

    raw = bench._raw_physics()
    assert raw is physics_rate.raw_physics_rate and raw.__module__ == "pmfsm.envs.physics_rate"
    assert raw(2, False, num_steps=5, repeats=1) > 0


def test_no_command_loads_a_file_of_the_checkout():
    for path in (REPO / "pmfsm").rglob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        names = {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)}
        assert "spec_from_file_location" not in names, path
