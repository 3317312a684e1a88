"""Files -> checked specs: read, parse by suffix, build the IR, validate, follow includes.

`check` is the one place that runs the whole front end on a gait (with its reflexes) or on
a lone reflex, and gathers every diagnostic of every file involved.
"""
from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from pmfsm import assets
from pmfsm.dsl import ir, parse_fsm, parse_yaml, validate
from pmfsm.dsl.build import build
from pmfsm.dsl.diagnostics import Diagnostic, Span, SpecError
from pmfsm.dsl.limits import MAX_FILE_BYTES, too_large
from pmfsm.dsl.resolve import Resolved
from pmfsm.errors import UsageError
from pmfsm.inputs import NotRegularFile, read_capped

SUFFIXES = {".fsm": parse_fsm.parse, ".yaml": parse_yaml.parse, ".yml": parse_yaml.parse}


@dataclass
class Checked:
    spec: ir.Spec | None
    reflexes: list[ir.ReflexSpec] = field(default_factory=list)
    diagnostics: list[Diagnostic] = field(default_factory=list)
    sources: dict[str, str] = field(default_factory=dict)  # file -> text, for rendering
    included: dict[str, Ref] = field(default_factory=dict)  # include name -> what it found
    resolved: Resolved | None = None  # a gait's constants, groups, poses: what compile uses

    @property
    def ok(self) -> bool:
        return not any(d.severity == "error" for d in self.diagnostics)


def display(path: Path) -> str:
    """A path as people read it: relative to the working directory when inside it."""
    try:
        return os.path.relpath(path) if not os.path.relpath(path).startswith("..") else str(path)
    except ValueError:
        return str(path)


class Unreadable(UsageError):
    """A spec file that cannot be read at all: missing, a folder, not a spec's suffix.
    A usage error (exit 2); `diagnostic` is the same problem for tools listing them all."""

    def __init__(self, code: str, problem: str, path: str | Path, hint: str | None = None):
        super().__init__(f"{path}: {problem}", hint=hint)
        self.diagnostic = Diagnostic(code, problem, display(Path(path)), Span(1, 1), hint)


def read_text(path: str | Path) -> str:
    """The text of a spec file. Unreadable if it cannot be read; SpecError (E014, E015)
    if it is too large or not UTF-8 text, which is a problem of the file, not the command."""
    p = Path(path)
    if p.suffix not in SUFFIXES:
        stock = ", ".join(assets.stock_names("gait") + assets.stock_names("reflex"))
        raise Unreadable("E011", "not a spec file (expected .fsm, .yaml or .yml)", path,
                         hint=f"or a stock spec: {stock}" if assets.is_bare_name(str(path)) else None)
    try:
        data = read_capped(p, MAX_FILE_BYTES)
    except FileNotFoundError:
        raise Unreadable("E006", "no such file", path) from None
    except IsADirectoryError:
        raise Unreadable("E006", "is a directory, not a spec file", path) from None
    except NotRegularFile:  # a fifo or a device would never end
        raise Unreadable("E006", "is not a regular file", path) from None
    except OSError as err:
        raise Unreadable("E006", f"cannot read ({err.strerror})", path) from None
    file = display(p)
    big = too_large(p.stat().st_size if len(data) > MAX_FILE_BYTES else len(data), "the file")
    if big:
        raise SpecError([Diagnostic("E014", big, file, Span(1, 1))], {})
    try:  # a leading byte-order mark is dropped, as YAML's reader does: same in .fsm
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise SpecError([_not_text(data, err.start, file)], {}) from None
    if "\0" in text:
        raise SpecError([_not_text(data, data.index(b"\0"), file)], {})
    return text


def _not_text(data: bytes, start: int, file: str) -> Diagnostic:
    """A binary or non-UTF-8 file, blamed on its start, naming the first bad byte."""
    line = data.count(b"\n", 0, start) + 1
    column = len(data[data.rfind(b"\n", 0, start) + 1:start].decode("utf-8", "replace")) + 1
    return Diagnostic("E015", f"not UTF-8 text: the byte 0x{data[start]:02x} at line {line}, "
                      f"column {column} is not a character", file, Span(1, 1),
                      "a spec is a UTF-8 text file; save it as UTF-8")


def parse_text(text: str, file: str, suffix: str) -> tuple[ir.Spec | None, list[Diagnostic]]:
    """Text of a spec -> (IR or None, diagnostics of parsing and building)."""
    root, diagnostics = SUFFIXES[suffix](text, file)
    if root is None:
        return None, diagnostics
    spec, more = build(root, file, file)
    return spec, diagnostics + more


def load_spec(path: str | Path) -> tuple[ir.Spec | None, list[Diagnostic]]:
    text = read_text(path)
    return parse_text(text, display(Path(path)), Path(path).suffix)


def include_problem(name: str) -> str | None:
    """Why a gait's include name is refused before any file is looked at, or None: an
    include is a reflex name or a path relative to the gait, never an absolute or home
    path (a shared gait naming "/etc/x.yaml" would make pmfsm read, and quote, any file)."""
    if name.startswith(("/", "\\", "~")) or Path(name).is_absolute() or ":" in name[:3]:
        return (f"'{name[:80]}' is not a reflex spec this gait may include: an absolute "
                "path (a gait includes reflexes by name or by a path relative to its own "
                "file); nothing was read")
    return None


def looks_like_reflex(text: str, suffix: str) -> bool:
    """Whether an included file's text claims to be a spec at all: a .fsm whose first word
    is `reflex` (or `gait`), a YAML file with a top-level `reflex:` (or `gait:`) key. A file
    that does not is not parsed, so none of its lines are ever quoted in a diagnostic."""
    if suffix == ".fsm":
        for line in text.splitlines():
            words = line.split("#", 1)[0].split()
            if words:
                return words[0] in ("reflex", "gait")
        return False
    return re.search(r"^(reflex|gait)[ \t]*:", text, re.MULTILINE) is not None


def resolve_include(name: str, gait_file: Path) -> Path | None:
    """A reflex named by a gait: relative to the gait file, else in a reflexes/ folder
    (beside the gait or above it, or pmfsm's stock reflexes); the suffix may be left out.
    An absolute name is never looked up (`include_problem`); a match is a regular file."""
    if include_problem(name) is not None:
        return None
    candidates = [name] if Path(name).suffix in SUFFIXES else [name + s for s in SUFFIXES]
    candidates.append(name)  # found as written, a file without a spec's suffix is named
    for folder in include_folders(gait_file):
        for candidate in candidates:
            path = folder / candidate
            if path.is_file():
                return path
    return None


def include_folders(gait_file: Path) -> list[Path]:
    """Where a gait's included reflexes are looked for, first match wins."""
    folders = [gait_file.parent]
    folders += [parent / "reflexes" for parent in gait_file.resolve().parents]
    folders.append(assets.folder("reflex"))
    return folders


@dataclass(frozen=True)
class Ref:
    """A reflex spec the loader will read: from a file (`file_ref`), or a text stored in a
    checkpoint (`text_ref`: nothing on the filesystem is looked at)."""

    key: str  # identity: a reflex named twice (include and --reflex) is read once
    file: str  # the name its diagnostics show
    suffix: str  # picks the parser
    read: Callable[[], str]  # its text; Unreadable / SpecError as `read_text`


def file_ref(path: Path) -> Ref:
    return Ref(str(path.resolve()), display(path), path.suffix, lambda: read_text(path))


def text_ref(text: str, file: str, suffix: str, key: str | None = None) -> Ref:
    """A stored text, checked against the same size and text limits as a file."""
    def read() -> str:
        big = too_large(len(text.encode("utf-8", "surrogatepass")), "the file")
        if big:
            raise SpecError([Diagnostic("E014", big, file, Span(1, 1))], {})
        if "\0" in text:
            raise SpecError([_not_text(text.encode("utf-8", "replace"),
                                       text.encode("utf-8", "replace").index(b"\0"), file)], {})
        return text

    return Ref(key or file, file, suffix, read)


def check(path: str | Path, reflexes: tuple[str | Path, ...] | list = (),
          unsaved: Callable[[Path], str | None] | None = None) -> Checked:
    """Load and validate a gait (with included and extra reflexes) or a lone reflex.
    `path` and `reflexes` are paths or stock names (`trot`, `upstairs`: pmfsm.assets).
    `unsaved(path)`: the text of a file an editor holds (pmfsm.lsp), read instead of the
    file and held to the same limits, or None to read the file."""
    path = assets.resolve(path, "gait", "reflex")
    reflexes = [assets.resolve(extra, "reflex") for extra in reflexes]
    file = display(path)

    def ref(found: Path) -> Ref:
        text = unsaved(found) if unsaved is not None and found.suffix in SUFFIXES else None
        if text is None:
            return file_ref(found)
        return text_ref(text, display(found), found.suffix, key=str(found.resolve()))

    def include(name: str) -> Ref | None:
        found = resolve_include(name, path)
        return None if found is None else ref(found)

    return check_refs(ref(path), [ref(Path(extra)) for extra in reflexes], include,
                      f"looked beside {file} and in reflexes/ folders")


def check_refs(gait: Ref, extras: list[Ref], include: Callable[[str], Ref | None],
               not_found: str) -> Checked:
    """`check` on refs: `include(name)` finds a reflex the gait names (None: an E006 with
    the hint `not_found`); `extras` are the command line's reflexes (a usage error if
    unreadable). Checked.included maps each include name to the Ref it found."""
    file = gait.file
    text = gait.read()
    result = Checked(spec=None, sources={file: text})
    spec, diagnostics = parse_text(text, file, gait.suffix)
    result.spec, result.diagnostics = spec, diagnostics
    if spec is None:
        return result
    if isinstance(spec, ir.ReflexSpec):
        result.diagnostics += validate.check_reflex(spec, file)
        return result
    result.resolved, problems = validate.validate_gait(spec, file)
    result.diagnostics += problems
    legs = [leg.value for leg in spec.legs]
    known = result.resolved.groups
    wanted: list[tuple[Ref, ir.Name | None]] = []
    for name in spec.reflexes:
        refused = include_problem(name.value)
        if refused is not None:
            result.diagnostics.append(Diagnostic("E011", refused, file, name.span,
                                                 "copy the reflex beside the gait, or into "
                                                 "a reflexes/ folder, and name it"))
            continue
        found = include(name.value)
        if found is None:
            result.diagnostics.append(Diagnostic(
                "E006", f"reflex spec '{name.value}' not found", file, name.span, not_found))
        else:
            wanted.append((found, name))
            result.included[name.value] = found
    for extra in extras:
        extra.read()  # a missing command-line reflex is a usage error
        wanted.append((extra, None))
    seen: set[str] = set()
    for found, name in wanted:
        if found.key in seen:
            continue
        seen.add(found.key)
        rfile = found.file
        rtext = _read_include(found, name, file, result)
        if rtext is None:
            continue
        result.sources[rfile] = rtext
        rspec, rdiags = parse_text(rtext, rfile, found.suffix)
        result.diagnostics += rdiags
        if isinstance(rspec, ir.GaitSpec):
            result.diagnostics.append(Diagnostic(
                "E011", f"{rfile} is a gait spec, not a reflex", file if name else rfile,
                name.span if name else Span(1, 1), "include reflex specs only"))
        elif rspec is not None:
            result.diagnostics += validate.check_reflex(rspec, rfile, legs, known)
            result.reflexes.append(rspec)
    result.diagnostics += validate.check_reflex_set(result.reflexes)
    return result


def _read_include(found: Ref, name: ir.Name | None, file: str, result: Checked) -> str | None:
    """The text of a reflex the gait names; a file that is no spec is the gait's error
    (at the name), a binary or oversized one the reflex file's. None if unreadable."""
    try:
        text = found.read()
    except Unreadable as err:
        if name is None:  # given on the command line: a usage error
            raise
        result.diagnostics.append(Diagnostic(
            "E011", f"'{name.value}' is not a reflex spec: {err.diagnostic.message}", file,
            name.span, "include .fsm or .yaml reflex specs"))
    except SpecError as err:
        result.diagnostics += err.diagnostics
    else:
        if name is None or looks_like_reflex(text, found.suffix):
            return text
        result.diagnostics.append(Diagnostic(  # the foreign file is neither parsed nor quoted
            "E011", f"'{name.value}' names {found.file}, which is not a reflex spec (no "
            f"{'first word' if found.suffix == '.fsm' else 'top-level key'} `reflex`); "
            "it is not read further", file, name.span, "include .fsm or .yaml reflex specs"))
    return None


def check_text(text: str, suffix: str = ".fsm", file: str = "<spec>") -> Checked:
    """Check spec text without files: no includes are followed (for tests and tools)."""
    result = Checked(spec=None, sources={file: text})
    spec, result.diagnostics = parse_text(text, file, suffix)
    result.spec = spec
    if isinstance(spec, ir.GaitSpec):
        result.resolved, problems = validate.validate_gait(spec, file)
        result.diagnostics += problems
    elif isinstance(spec, ir.ReflexSpec):
        result.diagnostics += validate.check_reflex(spec, file)
    return result
