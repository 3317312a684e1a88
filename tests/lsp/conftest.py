"""The language server's tests: the real `pmfsm lsp` started as a subprocess, driven over
stdio by pygls's LanguageClient (`pmfsm.lsp.client.Client`), checked against the
compiler's own output (`pmfsm compile --check --format json`, also a real subprocess;
lsp_helpers.py). Without the `[lsp]` extra (pygls) they are not collected."""
from __future__ import annotations

import importlib.util
import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

if importlib.util.find_spec("pygls") is None:
    collect_ignore_glob = ["test_*.py"]


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    """A folder with copies of the stock gaits and reflexes (the server's working folder)."""
    root = tmp_path_factory.mktemp("lsp")
    shutil.copytree(REPO / "gaits", root / "gaits")
    shutil.copytree(REPO / "reflexes", root / "reflexes")
    return root


@pytest.fixture(scope="module")
def client(workdir):
    from pmfsm.lsp.client import Client

    with Client(cwd=workdir) as c:
        yield c
