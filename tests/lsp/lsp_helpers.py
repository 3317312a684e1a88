"""Helpers of the language server's tests (tests/lsp): the compiler's own output
(`pmfsm compile --check --format json`, a real subprocess) and LSP diagnostics in its terms."""
from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def dsl_module(name: str):
    """A test module of tests/dsl (its spec fixtures: one bad spec per code, ...)."""
    spec = importlib.util.spec_from_file_location(f"dsl_{name}", REPO / "tests/dsl" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def compiler_json(cwd: Path, files: list[str]) -> dict[str, list[dict]]:
    """`pmfsm compile --check --format json FILES` in `cwd`: file -> its diagnostics."""
    run = subprocess.run([sys.executable, "-m", "pmfsm", "compile", "--check", "--format",
                          "json", *files], cwd=cwd, capture_output=True, text=True, timeout=120)
    assert run.returncode in (0, 1, 2), run.stderr
    out: dict[str, list[dict]] = {f: [] for f in files}
    for d in json.loads(run.stdout):
        out.setdefault(d["file"], []).append(d)
    return out


def as_compiler(diag, file: str) -> dict:
    """An LSP diagnostic in the terms of the compiler's JSON (1-based columns)."""
    message, _, rest = diag.message.partition("\nhint: ")
    hint = rest.split("\ncounterexample, ")[0] if rest else None
    if not rest:
        message = message.split("\ncounterexample, ")[0]
    return {"file": file, "line": diag.range.start.line + 1,
            "column": diag.range.start.character + 1, "end_column": diag.range.end.character + 1,
            "severity": "warning" if diag.severity == 2 else "error", "code": diag.code,
            "name": diag.data["name"], "message": message, "hint": hint}


def comparable(d: dict) -> tuple:
    keys = ("file", "line", "column", "end_column", "severity", "code", "name", "message", "hint")
    return tuple(d[k] for k in keys)
