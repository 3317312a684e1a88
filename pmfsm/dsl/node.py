"""The IR's base class: declared like a pydantic model, validated by one, built without.

An IR class (`pmfsm.dsl.ir`) declares annotated fields with defaults, as a pydantic model
does. Its pydantic model (its "twin": same name, fields, defaults, `extra="forbid"`) is
made from that declaration on first use: the validating constructor `Cls(**fields)`,
`model_dump`, `model_fields`, `model_validate` and the rest of pydantic's class API go to
it. The front end builds its nodes with `Cls.of` (`model_construct`), which never needs
pydantic, so checking a spec (`pmfsm compile --check`, the language server) imports no
pydantic model machinery and builds no model class: about 40 ms of a check's start-up on
an idle core (benchmarks/bench_compile.py). tests/dsl/test_ir_of.py checks that every node
the front end builds is exactly what the validating constructor makes of its fields.
"""
from __future__ import annotations

from typing import Any

from pmfsm.dsl.diagnostics import Span

_MISSING = object()


class FieldInfo:
    """A field's default, default factory, and whether dumps and reprs leave it out."""

    __slots__ = ("default", "default_factory", "exclude", "repr")

    def __init__(self, default=_MISSING, default_factory=None, exclude: bool = False,
                 repr: bool = True):
        self.default, self.default_factory = default, default_factory
        self.exclude, self.repr = exclude, repr


def Field(default=_MISSING, *, default_factory=None, exclude: bool = False,
          repr: bool = True) -> Any:
    """pydantic.Field's arguments that the IR uses, for its declarations."""
    return FieldInfo(default, default_factory, exclude, repr)


class NodeType(type):
    """Class attributes of pydantic's API (model_fields, ...) from the class's twin;
    `__pydantic_complete__` is False until a twin's validator is built."""

    def __getattr__(cls, name: str):
        if name == "__pydantic_complete__":
            twin = cls.__dict__.get("_twin")
            return bool(twin is not None and twin.__pydantic_complete__)
        if name.startswith(("model_", "__pydantic")):
            return getattr(twin_of(cls), name)
        raise AttributeError(f"type object {cls.__name__!r} has no attribute {name!r}")


_NODES: list[type] = []  # every node class, in declaration order
_BY_TWIN: dict[type, type] = {}


class Node(metaclass=NodeType):
    """An IR node. `Cls(**fields)` validates (pydantic: unknown fields, types); `Cls.of`
    builds one from fields the builder has checked, with the same defaults."""

    span: Span | None = Field(default=None, exclude=True)  # the whole node
    spans: dict[str, Span] = Field(default_factory=dict, exclude=True)  # field -> its value

    _fields: dict[str, FieldInfo] = {}
    _annotations: dict[str, str] = {}
    _twin = None

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        fields, annotations = {}, {}
        for klass in reversed(cls.__mro__):  # a base's fields first, as pydantic orders them
            for name, annotation in vars(klass).get("__annotations__", {}).items():
                if name.startswith("_"):
                    continue
                value = vars(klass).get(name, _MISSING)
                fields[name] = value if isinstance(value, FieldInfo) else FieldInfo(value)
                annotations[name] = annotation
        cls._fields, cls._annotations, cls._twin = fields, annotations, None
        _NODES.append(cls)

    @classmethod
    def model_construct(cls, **values):
        """A node from `values` and the defaults, not validated (pydantic's semantics:
        a value for no field is dropped)."""
        self = object.__new__(cls)
        data = self.__dict__
        for name, info in cls._fields.items():
            if name in values:
                data[name] = values[name]
            elif info.default_factory is not None:
                data[name] = info.default_factory()
            elif info.default is not _MISSING:
                data[name] = info.default
        return self

    @classmethod
    def of(cls, **fields):
        """A node from fields the builder has checked and reported on (every key, every
        value's type: pmfsm.dsl.build), not validated a second time."""
        return cls.model_construct(**fields)

    def __init__(self, **values):
        validated = twin_of(type(self))(**{k: to_twin(v) for k, v in values.items()})
        for name in type(self)._fields:
            self.__dict__[name] = from_twin(getattr(validated, name))

    def at(self, name: str) -> Span | None:
        """Where field `name` was written (or the node itself, if it was defaulted)."""
        return self.spans.get(name, self.span)

    def __eq__(self, other) -> bool:
        return type(self) is type(other) and self.__dict__ == other.__dict__

    __hash__ = None  # mutable, like a pydantic model

    def __repr__(self) -> str:
        shown = ", ".join(f"{k}={v!r}" for k, v in self.__dict__.items()
                          if type(self)._fields[k].repr and k not in ("span", "spans"))
        return f"{type(self).__name__}({shown})"

    def model_dump(self, **kwargs) -> dict:
        return to_twin(self).model_dump(**kwargs)

    def model_dump_json(self, **kwargs) -> str:
        return to_twin(self).model_dump_json(**kwargs)

    def model_copy(self, *, update: dict | None = None, deep: bool = False):
        import copy

        out = copy.deepcopy(self) if deep else copy.copy(self)
        out.__dict__.update(update or {})
        return out


def twin_of(cls: type) -> type:
    """The pydantic model of a node class (all of them made at the first call)."""
    if cls.__dict__.get("_twin") is None:
        _make_twins()
    return cls.__dict__["_twin"]


def _make_twins() -> None:
    from pydantic import ConfigDict, create_model
    from pydantic import Field as PydanticField

    namespace: dict[str, Any] = {"Span": Span, "Any": Any}
    made = []
    for cls in _NODES:
        if cls.__dict__.get("_twin") is not None:
            continue
        fields = {}
        for name, info in cls._fields.items():
            extra: dict[str, Any] = {"exclude": info.exclude or None, "repr": info.repr}
            if info.default_factory is not None:  # a node's default, as its twin
                extra["default_factory"] = lambda make=info.default_factory: to_twin(make())
            elif info.default is not _MISSING:
                extra["default"] = info.default
            fields[name] = (cls._annotations[name], PydanticField(**extra))
        twin = create_model(cls.__name__, __config__=ConfigDict(extra="forbid", defer_build=True),
                            __module__=__name__, **fields)  # names resolve to twins
        namespace[cls.__name__] = twin
        made.append((cls, twin))
    for cls, twin in made:
        cls._twin = twin
        _BY_TWIN[twin] = cls
    for _, twin in made:
        twin.model_rebuild(_types_namespace=namespace, force=True)


def to_twin(value):
    """Nodes (in lists and dicts too) as instances of their twins, not validated."""
    if isinstance(value, Node):
        twin = twin_of(type(value))
        return twin.model_construct(**{k: to_twin(v) for k, v in value.__dict__.items()})
    if isinstance(value, list):
        return [to_twin(v) for v in value]
    if isinstance(value, dict):
        return {k: to_twin(v) for k, v in value.items()}
    return value


def from_twin(value):
    """`to_twin`'s inverse: twins (validated) back as nodes."""
    cls = _BY_TWIN.get(type(value))
    if cls is not None:
        return cls.model_construct(**{k: from_twin(getattr(value, k)) for k in cls._fields
                                      if k in value.__dict__})
    if isinstance(value, list):
        return [from_twin(v) for v in value]
    if isinstance(value, dict):
        return {k: from_twin(v) for k, v in value.items()}
    return value
