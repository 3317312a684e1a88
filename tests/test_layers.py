"""The package layers of pmfsm: no module imports a higher layer, and no two modules of a
package import each other, at module level or inside a function (read from the source
with `ast`, nothing is imported). The order, lowest first (docs/architecture.md):

    base      pmfsm.errors, atomic, signals, provenance, inputs, assets, progress, budget,
              bytecode
    dsl       the spec language: text -> CompiledFSM (no torch)
    yaml      pmfsm.typed_yaml: typed YAML files with the DSL's located diagnostics
    runtime   the batched torch runtime (FSMExecutor, TrajectoryGenerator, ActionMap)
    deploy    an exported bundle's controller (numpy + onnxruntime only)
    envs      TorchRL envs on MuJoCo, and the run resolution (pmfsm.envs.run_spec)
    train     PPO and checkpoints
    export    a checkpoint -> a deployable bundle (torch side)
    evaluate  scoring checkpoints, bundles and open-loop priors; the push ladder
    report    Table I over seeds (stats, aggregation, rendering)
    experiment  experiment files: runs (on Ray: engine, reaper), evaluations and reports
    lsp       the language server (pygls): the DSL's specs and experiment files (their
              checks are pmfsm.experiment.spec's, imported only when one is opened)
    cli       the `pmfsm` commands
    top       pmfsm/__init__.py (the public facade) and pmfsm/__main__.py

A module may import its own package and any lower layer. `TYPE_CHECKING` imports count
too: a type from a higher layer is a design smell the same as a call.
"""
from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "pmfsm"
LAYERS = [
    ("base", ["errors", "atomic", "signals", "provenance", "inputs", "assets", "affine",
              "progress", "budget", "bytecode"]),
    ("dsl", ["dsl"]),
    ("yaml", ["typed_yaml"]),
    ("runtime", ["runtime"]),
    ("deploy", ["deploy"]),
    ("envs", ["envs"]),
    ("train", ["train"]),
    ("export", ["export"]),
    ("evaluate", ["evaluate"]),
    ("report", ["report"]),
    ("experiment", ["experiment"]),
    ("lsp", ["lsp"]),
    ("cli", ["cli"]),
    ("top", ["__init__", "__main__"]),
]
RANK = {name: rank for rank, (_, names) in enumerate(LAYERS) for name in names}


def _modules() -> dict[str, Path]:
    """Dotted module name -> file, for every module of the package."""
    out = {}
    for path in ROOT.rglob("*.py"):
        if "_data" in path.parts:
            continue
        parts = path.relative_to(ROOT.parent).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


MODULES = _modules()


FACADE = {"make_env": "pmfsm.envs"}  # what pmfsm/__init__.py hands out, and from where


def _imports(path: Path) -> set[str]:
    """The pmfsm modules a file imports, anywhere in it (`from pmfsm import assets` is
    pmfsm.assets; `from pmfsm.dsl import loader` is pmfsm.dsl.loader; `from pmfsm import
    make_env` is pmfsm.envs). The bare package `pmfsm` (its `__version__`) is every
    module's parent, imported with any of them, and not counted."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("pmfsm.")}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0 \
                and (node.module == "pmfsm" or node.module.startswith("pmfsm.")):
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                if sub in MODULES:
                    found.add(sub)
                elif node.module == "pmfsm":
                    found |= {FACADE[alias.name]} if alias.name in FACADE else set()
                else:
                    found.add(node.module)
    return found


def _layer(module: str) -> str:
    parts = module.split(".")
    return "__init__" if len(parts) == 1 else parts[1]


def test_every_package_has_a_layer():
    unplaced = {_layer(m) for m in MODULES} - set(RANK)
    assert not unplaced, f"give these a layer in tests/test_layers.py: {sorted(unplaced)}"


def test_no_module_imports_a_higher_layer():
    upward = []
    for module, path in sorted(MODULES.items()):
        own = RANK[_layer(module)]
        for target in sorted(_imports(path)):
            if target in MODULES and RANK[_layer(target)] > own:
                upward.append(f"{path.relative_to(ROOT.parent)}: imports {target}")
    assert not upward, "upward imports:\n" + "\n".join(upward)


def test_no_import_cycle_between_modules():
    """Within a package a module may use another, not both ways round (package __init__
    files re-export their modules and are left out)."""
    graph = {m: {t for t in _imports(p) if t in MODULES and not MODULES[t].name == "__init__.py"}
             for m, p in MODULES.items() if p.name != "__init__.py"}
    cycles = sorted({tuple(sorted((a, b))) for a, targets in graph.items() for b in targets
                     if a != b and a in graph.get(b, ())})
    assert not cycles, f"modules importing each other: {cycles}"


def test_the_checker_sees_an_upward_import(tmp_path, monkeypatch):
    """The test itself fails on a violation (a dsl module importing the envs)."""
    bad = tmp_path / "bad.py"
    bad.write_text("def f():\n    from pmfsm.envs import make_env\n")
    assert "pmfsm.envs" in _imports(bad)
    assert RANK[_layer("pmfsm.envs")] > RANK[_layer("pmfsm.dsl.bad")]


def test_the_env_calls_its_prior_through_the_protocol_only():
    """pmfsm/envs/env.py never probes the prior with getattr/hasattr (pmfsm.runtime.Prior),
    and both priors satisfy the protocol."""
    from pmfsm.runtime import FSMExecutor, Prior, TrajectoryGenerator

    tree = ast.parse((ROOT / "envs" / "env.py").read_text(encoding="utf-8"))
    probes = [n.lineno for n in ast.walk(tree) if isinstance(n, ast.Call)
              and isinstance(n.func, ast.Name) and n.func.id in ("getattr", "hasattr")
              and ast.unparse(n.args[0]).startswith("self.prior")]
    assert not probes, f"env.py probes the prior at lines {probes}"
    for cls in (FSMExecutor, TrajectoryGenerator):
        missing = [m for m in ("reset", "step", "observe", "initial_features", "telemetry",
                               "reflex_ids") if not hasattr(cls, m)]
        assert not missing, (cls.__name__, missing)
    assert Prior is not None


def test_the_env_reaches_the_physics_through_its_backend_only():
    """One env class on every physics: pmfsm/envs/env.py imports no engine (BatchedSim,
    WarpSim, MujocoPhysics) and no backend class, only the factory, and both backends
    have every member of the PhysicsBackend protocol."""
    import typing

    from pmfsm.envs.backends import PhysicsBackend
    from pmfsm.envs.backends.device import DeviceBackend
    from pmfsm.envs.backends.host import HostBackend

    engines = {"pmfsm.envs.sim", "pmfsm.envs.backends.warp_sim", "pmfsm.envs.backends.host",
               "pmfsm.envs.backends.device", "pmfsm.envs.backends.mujoco_physics"}
    assert not _imports(ROOT / "envs" / "env.py") & engines
    members = set(typing.get_type_hints(PhysicsBackend)) | {
        m for m in vars(PhysicsBackend) if not m.startswith("_")}
    for cls in (HostBackend, DeviceBackend):
        missing = [m for m in sorted(members) if m not in ("name", "sim") and not hasattr(cls, m)]
        assert not missing, (cls.__name__, missing)


def test_every_random_draw_of_an_episode_is_in_the_randomisation_module():
    """The env and the physics draw no random numbers: no generator call (torch.rand*,
    np.random, rng.*/gen.* draws) outside pmfsm/envs/randomization.py and the course
    generator it calls (pmfsm/envs/terrain.py)."""
    drawing = ("rand", "randn", "randint", "uniform", "normal", "integers", "random",
               "default_rng", "bernoulli", "multinomial", "choice")
    files = [ROOT / "envs" / "env.py", ROOT / "envs" / "sim.py"] + sorted(
        (ROOT / "envs" / "backends").glob("*.py"))
    found = []
    for path in files:
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) \
                    and node.func.attr in drawing:
                found.append(f"{path.relative_to(ROOT.parent)}:{node.lineno}: {ast.unparse(node.func)}")
    assert not found, "random draws outside pmfsm/envs/randomization.py:\n" + "\n".join(found)
