"""pmfsm works when installed: a wheel, and a wheel built from the sdist, each installed
into a fresh virtual environment and run from an empty folder, find their stock gaits,
reflexes, tasks, robot and configs inside the package.

The fresh environment reuses this interpreter's installed packages (torch, mujoco, ...)
through a `.pth` line, so nothing is downloaded; pmfsm itself comes only from the wheel.
"""
from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
import tarfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.packaging

# the stock files every install must carry (pmfsm.assets reads them)
SHIPPED = ("gaits/trot.fsm", "gaits/tg/trot.yaml", "reflexes/upstairs.fsm",
           "reflexes/downstairs.fsm", "envs/vel.yaml", "envs/str.yaml", "envs/robots/a1.xml", "envs/robots/a1.yaml",
           "configs/ppo.yaml", "configs/smoke.yaml")


def run(cmd, cwd: Path, env=None, timeout=300) -> subprocess.CompletedProcess:
    r = subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True,
                       timeout=timeout)
    assert r.returncode == 0, f"{' '.join(map(str, cmd))}\n{r.stdout[-2000:]}\n{r.stderr[-4000:]}"
    return r


def clean_copy(dest: Path) -> Path:
    """The checkout's files (tracked and new, not ignored) without build leftovers: a wheel
    built in place would also pack stale files from an earlier build/ folder."""
    listed = run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], REPO)
    for name in filter(None, listed.stdout.split("\0")):
        src = REPO / name
        if src.is_file() and not name.startswith("results/"):
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            (dest / name).write_bytes(src.read_bytes())
    return dest


def build_wheel(source: Path, out: Path) -> Path:
    run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
         "-w", out, source], cwd=out)
    (wheel,) = out.glob("pmfsm-*.whl")
    return wheel


def fresh_venv(folder: Path) -> Path:
    """A new venv without pip that sees this interpreter's site-packages after its own."""
    run([sys.executable, "-m", "venv", "--without-pip", folder], cwd=folder.parent)
    (site,) = (folder / "lib").glob("python*/site-packages")
    (site / "reuse-installed.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    return folder / "bin"


def check_installed(wheel: Path, tmp: Path) -> None:
    bin_dir = fresh_venv(tmp / "venv")
    python = bin_dir / "python"
    # without the caller's PYTHONPATH, for pip too: a checkout on it (with its egg-info)
    # reads as pmfsm already installed, and pip would skip the wheel
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
    run([python, "-m", "pip", "install", "-q", "--no-deps", "--no-index", wheel], tmp, env)
    work = tmp / "empty"
    work.mkdir()
    # pmfsm and its data come from the new venv, not from the checkout
    where = run([python, "-c", "import pmfsm.assets as a; print(a.data_root())"], work, env)
    root = Path(where.stdout.strip())
    assert root.is_relative_to(tmp / "venv") and root.name == "_data", root
    for name in SHIPPED:
        assert (root / name).is_file(), name
    pmfsm = bin_dir / "pmfsm"
    run([pmfsm, "compile", "trot", "--check"], work, env)
    demo = run([pmfsm, "demo", "--seconds", "2"], work, env)
    assert "robot 0: distance" in demo.stdout
    run([pmfsm, "train", "--agent", "pmfsm", "--task", "train-flat", "--config", "smoke",
         "--frames", "128", "--out", "run", "--no-progress"], work, env)  # one batch
    assert (work / "run" / "latest.pt").is_file()
    assert sorted(p.name for p in work.iterdir()) == ["run"]  # nothing else written here


def test_wheel_installs_and_runs_from_an_empty_folder(tmp_path):
    source = clean_copy(tmp_path / "src")
    out = tmp_path / "dist"
    out.mkdir()
    check_installed(build_wheel(source, out), tmp_path)


@pytest.mark.slow  # the wheel test above covers the installed package by default; this adds the sdist path
def test_sdist_builds_a_wheel_that_installs_and_runs(tmp_path):
    # the PEP 517 hook, as `python -m build --sdist --no-isolation` calls it
    code = "import sys; from setuptools import build_meta; build_meta.build_sdist(sys.argv[1])"
    run([sys.executable, "-c", code, tmp_path], cwd=clean_copy(tmp_path / "checkout"))
    (sdist,) = tmp_path.glob("pmfsm-*.tar.gz")
    with tarfile.open(sdist) as tar:
        safe = {"filter": "data"} if hasattr(tarfile, "data_filter") else {}  # 3.10.12+
        tar.extractall(tmp_path / "src", **safe)
    (source,) = (tmp_path / "src").iterdir()
    for name in SHIPPED:
        assert (source / name).is_file(), name
    out = tmp_path / "dist"
    out.mkdir()
    check_installed(build_wheel(source, out), tmp_path)


def test_every_package_is_listed_in_pyproject():
    """Packages are listed by hand (mapped data folders defeat discovery): a new
    subpackage of pmfsm/ must be added there, or the wheel would lack it."""
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+
    listed = set(tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]
                 ["packages"])
    on_disk = {".".join(p.parent.relative_to(REPO).parts)
               for p in (REPO / "pmfsm").rglob("__init__.py")}
    assert on_disk <= listed, sorted(on_disk - listed)
