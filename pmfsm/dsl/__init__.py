"""The PM-FSM spec language: gait and reflex specs (`.fsm` or YAML) -> `CompiledFSM`.

Pipeline, one module per stage: `parse_fsm` / `parse_yaml` (text -> positioned tree),
`build` (tree -> IR of `ir`, keys from `schema`), `validate` (every check, as diagnostics,
and what `resolve` resolved: constants, groups, poses), `expr` (pose expressions -> folded
ASTs), `compile` (IR + what validation resolved -> `compiled.CompiledFSM`).
`loader` ties them together per file. Imports neither torch nor mujoco.

    >>> from pmfsm.dsl import compile_file
    >>> fsm = compile_file("gaits/trot.fsm", reflexes=["reflexes/upstairs.fsm"])
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from pmfsm.dsl.diagnostics import Diagnostic, SpecError

if TYPE_CHECKING:
    from pmfsm.dsl.compiled import CompiledFSM

__all__ = ["CompiledFSM", "Diagnostic", "SpecError", "check_files", "compile_checked", "compile_file", "load_spec"]


def __getattr__(name: str):
    # CompiledFSM on first use: checking a spec never builds the compiled table's classes
    if name == "CompiledFSM":
        from pmfsm.dsl.compiled import CompiledFSM

        return CompiledFSM
    raise AttributeError(f"module 'pmfsm.dsl' has no attribute {name!r}")


def load_spec(path: str | Path):
    """(IR of the spec or None, diagnostics of parsing it). No semantic checks."""
    from pmfsm.dsl import loader

    return loader.load_spec(path)


def check_files(paths, reflexes=()) -> list[Diagnostic]:
    """Every diagnostic (errors and warnings) of each spec and the reflexes it runs."""
    from pmfsm.dsl import loader

    out: list[Diagnostic] = []
    for path in paths:
        out.extend(loader.check(path, tuple(reflexes)).diagnostics)
    return out


def compile_file(path: str | Path, reflexes=()) -> CompiledFSM:
    """Compile a gait spec with its included reflexes and `reflexes` (paths) added.

    Raises `SpecError` (a `UserError`, rendered with file:line:col and carets) if the gait
    or any reflex has an error; `UsageError` if a file is missing.
    """
    from pmfsm.dsl import loader

    return compile_checked(loader.check(path, tuple(reflexes)), path)


def compile_checked(checked, path: str | Path) -> CompiledFSM:
    """A `loader.Checked` gait -> CompiledFSM; SpecError if it has an error or is a reflex
    (`path`: the gait as messages name it)."""
    from pmfsm.dsl import ir, loader
    from pmfsm.dsl.compile import compile_gait

    if not checked.ok:
        raise SpecError(checked.diagnostics, checked.sources)
    if not isinstance(checked.spec, ir.GaitSpec):
        file = loader.display(Path(path))
        diag = Diagnostic("E011", f"{file} is a reflex spec; compile a gait that includes "
                          "it (or pass it with --reflex)", file)
        raise SpecError([diag], checked.sources)
    return compile_gait(checked.spec, checked.reflexes, checked.resolved)
