"""What keeps `pmfsm compile --check` light (issue 40; benchmarks/bench_compile.py): no
pydantic at all (the IR's models are made on first validation: pmfsm.dsl.node), and
pmfsm's bytecode cached privately where Python writes none (pmfsm.bytecode)."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from pmfsm import bytecode

REPO = Path(__file__).resolve().parents[2]


def _run(code: str, env: dict) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=REPO, env={**os.environ, **env}, timeout=120)


def test_compile_check_imports_no_pydantic(tmp_path):
    code = ("import sys; from pmfsm.cli import main; "
            "rc = main(['compile', '--check', 'gaits/trot.fsm', '--reflex', 'upstairs']); "
            "print(rc, sorted({m.split('.')[0] for m in sys.modules} & {'pydantic', 'torch', 'mujoco'}))")
    run = _run(code, {"XDG_CACHE_HOME": str(tmp_path)})
    assert run.stdout.strip() == "0 []", run.stderr


def test_bytecode_is_cached_privately_when_python_writes_none(tmp_path):
    code = "from pmfsm.cli import main; raise SystemExit(main(['compile', '--check', 'trot']))"
    env = {"PYTHONDONTWRITEBYTECODE": "1", "XDG_CACHE_HOME": str(tmp_path)}
    assert _run(code, env).returncode == 0
    cached = sorted(p.name for p in (tmp_path / "pmfsm/bytecode").iterdir())
    assert any(name.endswith("%dsl%loader.py." + sys.implementation.cache_tag + ".pyc")
               for name in cached), cached
    assert (tmp_path / "pmfsm/bytecode").stat().st_mode & 0o077 == 0
    assert _run(code, env).returncode == 0  # read back: the same run, from the cache
    assert sorted(p.name for p in (tmp_path / "pmfsm/bytecode").iterdir()) == cached
    off = tmp_path / "off"
    assert _run(code, {**env, "XDG_CACHE_HOME": str(off), "PMFSM_NO_CACHE": "1"}).returncode == 0
    assert not (off / "pmfsm/bytecode").exists()


def test_a_changed_source_is_compiled_again_and_a_foreign_cache_never_read(tmp_path):
    folder = tmp_path / "cache"
    folder.mkdir(mode=0o700)
    source = tmp_path / "mod.py"
    source.write_text("VALUE = 1\n")
    bytecode.CachedLoader.folder = folder
    loader = bytecode.CachedLoader("pmfsm.mod", str(source))
    first = {}
    exec(loader.get_code("pmfsm.mod"), first)
    (cached,) = folder.iterdir()
    source.write_text("VALUE = 222\n")  # another size: the cache is stale
    second = {}
    exec(loader.get_code("pmfsm.mod"), second)
    assert (first["VALUE"], second["VALUE"]) == (1, 222)
    # a cache file others can write is never executed: rewritten from the source instead
    evil = compile("VALUE = 'evil'\n", str(source), "exec")
    import marshal

    cached.write_bytes(cached.read_bytes()[:16] + marshal.dumps(evil))
    os.chmod(cached, 0o666)
    third = {}
    exec(loader.get_code("pmfsm.mod"), third)
    assert third["VALUE"] == 222
