"""Typed YAML files: task specs, trajectory-generator specs, training configs.

Each is a pydantic model (unknown keys rejected) read from YAML. Every problem — bad YAML,
a duplicate key, an unknown or missing key, a wrong type, a bad value — becomes a
spec-language diagnostic (`pmfsm.dsl.diagnostics`): file:line:col, the source line and a
caret, all problems of a file at once. The limits of the spec language hold here too
(`pmfsm.dsl.limits`: file size, nesting depth, aliases expanded, numbers that are finite and
fit a float32). Imports neither torch nor mujoco.
"""
from __future__ import annotations

import typing
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError, field_validator, model_validator
from pydantic_core import PydanticCustomError

from pmfsm.dsl import parse_yaml
from pmfsm.dsl.diagnostics import Diagnostic, SpecError, Span, did_you_mean, render_all
from pmfsm.dsl.limits import MAX_FILE_BYTES, MAX_INT_DIGITS, shown, too_large, unrepresentable
from pmfsm.errors import UsageError, UserError
from pmfsm.inputs import NotRegularFile, read_capped

Model = TypeVar("Model", bound=BaseModel)
Loc = tuple  # a path of keys / indices into the document


def _representable(value: Any) -> Any:
    """Every number finite and within float32 (`1e309` or `.nan` would reach the physics),
    in lists and mappings too; nested models check their own fields."""
    todo = [value]
    while todo:
        item = todo.pop()
        if isinstance(item, (list, tuple)):
            todo.extend(item)
        elif isinstance(item, dict):
            todo.extend(item.values())
        elif isinstance(item, (int, float)) and not isinstance(item, bool):
            why = unrepresentable(item)
            if why:
                huge = isinstance(item, int) and abs(item) >= 10 ** MAX_INT_DIGITS
                raise PydanticCustomError(
                    "number_range", "the value {number} {why}; numbers must be finite and "
                    "fit a float32", {"number": f"(an integer of more than {MAX_INT_DIGITS} digits)" if huge
                     else shown(repr(item)), "why": why})
    return value


def _holds_model(cls, name: str) -> bool:
    """The field `name` of model `cls` is a model (or an optional one): a mapping written
    there is that model's, whose own validators locate a bad number at its key."""
    field = cls.model_fields.get(name)
    kinds = typing.get_args(field.annotation) or (field.annotation,) if field else ()
    return any(isinstance(k, type) and issubclass(k, BaseModel) for k in kinds)


class Strict(BaseModel):
    """Base of every typed file's models: unknown keys are errors; values are frozen."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    @field_validator("*", mode="before")
    @classmethod
    def _representable_as_written(cls, value: Any, info) -> Any:
        if isinstance(value, dict) and _holds_model(cls, info.field_name):
            return value  # a nested model checks its own fields, each at its own line
        return _representable(value)  # before bounds (`gt=0`) judge a NaN

    @field_validator("*", mode="after")
    @classmethod
    def _representable_as_read(cls, value: Any) -> Any:
        return _representable(value)  # after "1e309" (a YAML string) became a float


class Interval(Strict):
    """A closed interval [min, max] (a quantity drawn uniformly, or a parameter's range)."""

    min: float
    max: float

    @model_validator(mode="after")
    def _ordered(self) -> "Interval":
        if not self.min <= self.max:
            raise ValueError(f"min ({self.min}) must not exceed max ({self.max})")
        return self


class TypedYAMLError(SpecError):
    """A bad typed YAML file. `problems` lists (line, column, message) for tools and tests."""

    def __init__(self, what: str, path: str, problems: list[tuple],
                 text: str, hint: str | None = None):
        # a problem is (line, column, message, code[, its own hint])
        diagnostics = [Diagnostic(p[3], p[2], file=path, span=Span(p[0], p[1]),
                                  hint=p[4] if len(p) > 4 and p[4] else hint)
                       for p in problems]
        super().__init__(diagnostics, {path: text})
        self.what = what
        self.message = f"{len(diagnostics)} error(s) in {what} {path}"
        self.problems = [(d.line, d.column, d.message) for d in self.diagnostics]

    def render(self) -> str:
        text = render_all(self.diagnostics, self.sources)
        return f"{text}\n{len(self.diagnostics)} error(s) in {self.what} file"


def _positions(node: yaml.Node, loc: Loc, out: dict, problems: list) -> None:
    """Record (line, col) (1-based) for every key path; flag duplicate keys."""
    out.setdefault(loc, (node.start_mark.line + 1, node.start_mark.column + 1))
    if isinstance(node, yaml.MappingNode):
        seen: set = set()
        for key_node, value_node in node.value:
            key = key_node.value
            mark = (key_node.start_mark.line + 1, key_node.start_mark.column + 1)
            if key in seen:
                problems.append((*mark, f"duplicate key {key!r}", "E007"))
            seen.add(key)
            out[loc + (key, "__key__")] = mark
            out[loc + (key,)] = (value_node.start_mark.line + 1, value_node.start_mark.column + 1)
            _positions(value_node, loc + (key,), out, problems)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _positions(item, loc + (i,), out, problems)


def _where(loc: Loc, positions: dict, unknown_key: bool) -> tuple[int, int]:
    """The position of the deepest part of `loc` the document has (a key's own position
    for an unknown key, so the caret sits under the key, not its value)."""
    if unknown_key and loc + ("__key__",) in positions:
        return positions[loc + ("__key__",)]
    while loc:
        if loc in positions:
            return positions[loc]
        loc = loc[:-1]
    return positions.get((), (1, 1))


def _message(err: dict) -> str:
    loc = ".".join(str(p) for p in err["loc"])
    kind = err["type"]
    if kind == "extra_forbidden":
        return f"unknown key {err['loc'][-1]!r}"
    if kind == "missing":
        return f"missing key {err['loc'][-1]!r}"
    msg = err["msg"].removeprefix("Value error, ")
    return f"{loc}: {msg}" if loc else msg


def _model_at(model: type[BaseModel], loc: Loc) -> type[BaseModel] | None:
    """The pydantic model that holds the last key of `loc` (None if it is not one)."""
    for part in loc[:-1]:
        field = model.model_fields.get(part) if isinstance(part, str) else None
        if field is None:
            return None
        models = [t for t in (field.annotation, *typing.get_args(field.annotation))
                  if isinstance(t, type) and issubclass(t, BaseModel)]
        if not models:
            return None
        model = models[0]
    return model


def _suggest(model: type[BaseModel], err: dict) -> str | None:
    """"did you mean ...?" for an unknown key close to a field of its model."""
    if err["type"] != "extra_forbidden":
        return None
    holder = _model_at(model, tuple(err["loc"]))
    if holder is None:
        return None
    return did_you_mean(str(err["loc"][-1]), holder.model_fields)


def _code(err: dict) -> str:
    kind = err["type"]
    if kind == "extra_forbidden":
        return "E003"
    if kind == "missing":
        return "E004"
    if kind == "number_range":
        return "E012"
    if kind.endswith("_type") or kind.endswith("_parsing"):
        return "E005"
    return "E010"


def parse_model(model: type[Model], text: str, path: str, what: str,
                hint: str | None = None, set_fields: dict[str, Any] | None = None,
                error: type[TypedYAMLError] = TypedYAMLError) -> Model:
    """Validate YAML `text` as `model`; raise TypedYAMLError listing every problem.

    set_fields: values the program sets (e.g. the file's own path, command-line
    overrides); a set field that is also a key of the file replaces it, except `source`,
    which a file may not write. error: the TypedYAMLError subclass to raise.
    """
    set_fields = set_fields or {}

    def fail(problems):
        return error(what, path, problems, text, hint)

    # the spec language's YAML checks: syntax (caret where the error is), characters YAML
    # forbids, alias cycles; then load the plain data
    _, syntax = parse_yaml.parse(text, path)
    if syntax:
        prefix = lambda d: "invalid YAML: " if d.code == "E002" else ""  # noqa: E731
        raise fail([(d.line, d.column, f"{prefix(d)}{d.message}", d.code, d.hint)
                    for d in syntax])
    loader = parse_yaml.BoundedLoader(text)
    try:
        node = loader.get_single_node()
        data = loader.construct_document(node) if node is not None else None
    finally:
        loader.dispose()
    if data is None:  # an empty file: every key takes its default (or is missing)
        data = {}
    if not isinstance(data, dict):
        # not the kind of file it should be (a key file, a password file, a list): say what
        # it is and stop, quoting none of its lines
        raise error(what, path, [(1, 1, f"a {what} file must be a YAML mapping of keys; this "
                                 f"file is a YAML {type(data).__name__}", "E005")], "", hint)
    positions: dict = {}
    problems: list = []
    if node is not None:
        _positions(node, (), positions, problems)
    if "source" in data and "source" in set_fields:
        problems.append((*positions[("source", "__key__")], "unknown key 'source'", "E003"))
    if problems:
        raise fail(problems)
    try:
        return model.model_validate({**data, **set_fields})
    except ValidationError as exc:
        given = [e for e in exc.errors() if e["loc"] and e["loc"][0] in set_fields]
        if given:  # a value the program set (a command-line flag): the file is not to blame
            raise UsageError("; ".join(
                f"{'.'.join(map(str, e['loc']))} = {set_fields[e['loc'][0]]!r} (given on the "
                f"command line): {e['msg'].removeprefix('Value error, ')}" for e in given)) from None
        for err in exc.errors():
            loc = tuple(err["loc"])
            where = _where(loc, positions, err["type"] == "extra_forbidden")
            problems.append((*where, _message(err), _code(err), _suggest(model, err)))
        raise fail(sorted(set(problems))) from None


def read_limited(path: str | Path, what: str) -> str:
    """The UTF-8 text of a config-like file, within the size limit; else a UserError."""
    path = Path(path)
    try:
        data = read_capped(path, MAX_FILE_BYTES)  # a regular file only, read to the limit
        big = too_large(path.stat().st_size if len(data) > MAX_FILE_BYTES else len(data),
                        f"{what} file {path}")
        if big:
            raise UserError(big)
        return data.decode("utf-8-sig")  # a byte-order mark is no part of the text
    except FileNotFoundError:
        raise UserError(f"{what} file not found: {path}") from None
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        column = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise UserError(f"{what} file {path} is not UTF-8 text ({exc.reason} at byte "
                        f"{exc.start}, line {line}, column {column})") from None
    except NotRegularFile:
        raise UserError(f"{what} file {path} is not a regular file (a device, fifo or "
                        "socket); give a YAML file") from None
    except OSError as exc:
        raise UserError(f"cannot read {what} file {path}: {exc.strerror}") from None


def load_model(model: type[Model], path: str | Path, what: str, hint: str | None = None,
               set_fields: dict[str, Any] | None = None,
               error: type[TypedYAMLError] = TypedYAMLError) -> Model:
    """Read `path` and `parse_model` it; a missing or unreadable file is a UserError."""
    text = read_limited(path, what)
    return parse_model(model, text, str(path), what, hint, set_fields, error)


def key_span(text: str, loc: Loc, value: bool = False) -> tuple[int, int, int]:
    """(line, column, end column), 1-based, of the key at path `loc` in YAML `text` (its
    value with `value=True`; the deepest part of it the document has), for a caret under
    what the program judged after loading (e.g. a robot file's `legs`, a missing MJCF
    name). (1, 1, 2) when nothing matches."""
    try:
        loader = parse_yaml.BoundedLoader(text)
        try:
            node = loader.get_single_node()
        finally:
            loader.dispose()
    except yaml.YAMLError:
        node = None
    positions: dict = {}
    if node is not None:
        _positions(node, (), positions, [])
    line, col = _where(tuple(loc), positions, unknown_key=not value)
    name = str(loc[-1]) if loc and positions.get(tuple(loc) + ("__key__",)) == (line, col) else "x"
    return line, col, col + max(1, len(name))
