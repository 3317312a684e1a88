"""One check of an open document, exactly as `pmfsm compile --check` checks the file.

The front end is `pmfsm.dsl.loader.check` (with the editor's unsaved texts read in place of
the files), the model checker `pmfsm.dsl.properties.prove`: the same two functions the
command runs, so the diagnostics are the same. The check and the model checker are timed
apart (`check_ms`, `prove_ms`: benchmarks/bench_lsp.py reports the checker's share).
"""
from __future__ import annotations

import re
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from pmfsm.dsl import loader
from pmfsm.dsl.diagnostics import Diagnostic, Span, SpecError

SPEC_SUFFIXES = tuple(loader.SUFFIXES)  # .fsm, .yaml, .yml
# a YAML file is a spec if it has a top-level gait or reflex key, or lies in a gaits/ or
# reflexes/ folder (a spec missing its first key); other YAML (tasks, configs) is not ours
YAML_SPEC_KEY = re.compile(r"^(gait|reflex)\s*:", re.MULTILINE)
SPEC_FOLDERS = ("gaits", "reflexes")
# a YAML file that is no spec is an experiment file (docs/experiments.md) if it has the
# top-level keys `arms:` and `tests:` or `claims:` (keys at column 0, as YAML_SPEC_KEY)
EXPERIMENT_KEY = re.compile(r"^(arms|tests|claims)\s*:", re.MULTILINE)


def is_spec(path: Path, text: str) -> bool:
    if path.suffix == ".fsm":
        return True
    if path.suffix not in SPEC_SUFFIXES:
        return False
    return bool(YAML_SPEC_KEY.search(text[:loader.MAX_FILE_BYTES])) or \
        path.parent.name in SPEC_FOLDERS  # gaits/tg/*.yaml: trajectory generators, not ours


def is_experiment(path: Path, text: str) -> bool:
    """An experiment file: YAML, no spec, with top-level `arms:` and `tests:`/`claims:`."""
    if path.suffix not in (".yaml", ".yml") or is_spec(path, text):
        return False
    keys = set(EXPERIMENT_KEY.findall(text[:loader.MAX_FILE_BYTES]))
    return "arms" in keys and bool(keys & {"tests", "claims"})


@dataclass
class Analysis:
    """What checking one version of a document found."""

    path: Path
    file: str  # the name diagnostics give it (relative to the server's working folder)
    text: str
    version: int | None
    diagnostics: list[Diagnostic] = field(default_factory=list)  # all, as compile --check
    checked: loader.Checked | None = None  # None if the file could not be read at all
    fsm: object | None = None  # the CompiledFSM when the gait passed validation
    bounds: object | None = None  # modelcheck.Bounds when the model checker proved it
    files: dict[str, Path] = field(default_factory=dict)  # diagnostic file name -> path
    check_ms: float = 0.0  # parse, build, validate, includes
    prove_ms: float = 0.0  # compile + model checker

    @property
    def spec(self):
        return self.checked.spec if self.checked is not None else None

    @property
    def reflex_paths(self) -> set[Path]:
        """The reflex files this gait includes (for rechecking it when one changes)."""
        if self.checked is None:
            return set()
        return {Path(ref.key) for ref in self.checked.included.values()}


def analyze(path: Path, text: str, version: int | None,
            unsaved: Callable[[Path], str | None], control_hz: float, max_configs: int) -> Analysis:
    """Check `text` as the file `path` (its includes read from the editor where open)."""
    from pmfsm.dsl.properties import prove

    out = Analysis(path=path, file=loader.display(path), text=text, version=version)
    out.files[out.file] = path

    def buffer(p: Path) -> str | None:
        return text if p.resolve() == path.resolve() else unsaved(p)

    start = time.perf_counter()
    try:
        out.checked = loader.check(path, (), unsaved=buffer)
    except loader.Unreadable as err:
        out.diagnostics = [err.diagnostic]
    except SpecError as err:  # too large, not text
        out.diagnostics = list(err.diagnostics)
    middle = time.perf_counter()
    if out.checked is not None:
        out.fsm, out.bounds = prove(out.checked, control_hz, max_configs)
        out.diagnostics = out.checked.diagnostics
        for ref in out.checked.included.values():
            out.files[ref.file] = Path(ref.key)
    end = time.perf_counter()
    out.check_ms, out.prove_ms = (middle - start) * 1e3, (end - middle) * 1e3
    return out


def analyze_experiment(path: Path, text: str, version: int | None) -> Analysis:
    """Check `text` as the experiment file `path`, exactly as `pmfsm experiment` reads it
    (`pmfsm.experiment.spec.parse`, which `load` calls): its relative paths resolve against
    `path`'s folder. Imported here, when an experiment file is first opened (it imports
    no torch: tests/lsp/test_light.py)."""
    from pmfsm.dsl.limits import too_large
    from pmfsm.experiment import spec

    out = Analysis(path=path, file=loader.display(path), text=text, version=version)
    out.files[out.file] = path
    start = time.perf_counter()
    big = too_large(len(text.encode("utf-8", "surrogatepass")), "the file")
    try:
        if big:  # the limit `pmfsm experiment` reads the file within (typed_yaml.read_limited)
            raise SpecError([Diagnostic("E014", big, out.file, Span(1, 1))], {})
        spec.parse(text, path, out.file)
    except SpecError as err:  # TypedYAMLError: every problem, located
        out.diagnostics = list(err.diagnostics)
    out.check_ms = (time.perf_counter() - start) * 1e3
    return out
