"""Completion: what may be written at the cursor, from the schema's keys and vocabularies,
the gait's legs, groups and constants, and the reflex files an include can name."""
from __future__ import annotations

import re
from pathlib import Path

from lsprotocol import types as lsp

from pmfsm.dsl import ir, loader
from pmfsm.dsl.operators import FUNCTIONS
from pmfsm.dsl.resolve import derived_groups
from pmfsm.lsp import keys
from pmfsm.lsp.analysis import Analysis
from pmfsm.lsp.words import Cursor, yaml_context

K = lsp.CompletionItemKind
SELECTORS = ir.SELECTOR_WORDS  # self, others, swing, stance, all
YAML_VALUES = {"do": ir.ACTIONS, "state": ir.SUB_STATES, "event": ir.EVENTS,
               "when": ir.WHENS, "exit": ir.STEP_EXITS, "resume": ir.RESUMES}
GUARDS = ("airborne", "dwell", "within")
REFLEX_START = re.compile(r"^reflex\b", re.MULTILINE)


def _items(words, kind, detail: str = "", docs: dict | None = None) -> list[lsp.CompletionItem]:
    return [lsp.CompletionItem(label=w, kind=kind, detail=detail or None,
                               documentation=(docs or {}).get(w)) for w in dict.fromkeys(words)]


def spec_kind(a: Analysis, c: Cursor) -> str:
    """"gait" or "reflex": the IR's, else the first statement's (a spec with errors)."""
    if isinstance(a.spec, ir.ReflexSpec):
        return "reflex"
    if isinstance(a.spec, ir.GaitSpec):
        return "gait"
    for line in c.lines:
        words = line.replace(":", " ").split()
        if words and not words[0].startswith("#"):
            return "reflex" if words[0] == "reflex" else "gait"
    return "gait"


def legs_and_groups(a: Analysis, others: list[Analysis]) -> tuple[list[str], list[str]]:
    """The gait's legs and groups; in a reflex, those of the open gaits that include it."""
    gaits = [a] if isinstance(a.spec, ir.GaitSpec) else [
        o for o in others if isinstance(o.spec, ir.GaitSpec) and a.path.resolve() in
        {p.resolve() for p in o.reflex_paths}]
    legs: list[str] = []
    groups: list[str] = []
    for g in gaits:
        names = [x.value for x in g.spec.legs]
        legs += names
        resolved = g.checked.resolved if g.checked else None
        groups += list(resolved.groups) if resolved else list(derived_groups(names))
        groups += [grp.name for grp in g.spec.groups]
    return list(dict.fromkeys(legs)), list(dict.fromkeys(groups))


def expression_names(a: Analysis) -> list[lsp.CompletionItem]:
    spec = a.spec
    constants = list(ir.DEFAULT_CONSTANTS)
    if isinstance(spec, ir.GaitSpec):
        constants += [k.name for k in spec.constants]
    out = _items(constants, K.Constant, "constant")
    out += _items(ir.VARIABLES, K.Variable, "modulation parameter")
    out += _items(ir.BODY_VARIABLES, K.Variable, "body input, rad")
    out += _items(ir.LEG_CONSTANTS, K.Constant, "per-leg constant (+1/-1)")
    out += _items(FUNCTIONS, K.Function, "function")
    return out


def include_files(a: Analysis) -> list[lsp.CompletionItem]:
    """Reflex specs an include can name: beside the gait (file names) and in the reflexes/
    folders the loader searches (names without suffix)."""
    names: list[str] = []
    for i, folder in enumerate(loader.include_folders(a.path)):
        if not folder.is_dir():
            continue
        for p in sorted(folder.iterdir())[:500]:
            if p.suffix in loader.SUFFIXES and p.resolve() != a.path.resolve() and _is_reflex(p):
                names.append(p.name if i == 0 else p.stem)
    return _items(names, K.File, "reflex spec")


def _is_reflex(path: Path) -> bool:
    """A reflex spec: its first statement is `reflex ID` (`reflex: ID`), read from its
    first 4 KiB (a gait beside it is no include)."""
    try:
        with open(path, "rb") as f:
            head = f.read(4096).decode("utf-8", "replace")
    except OSError:
        return False
    return bool(REFLEX_START.search(head))


def _key_items(kind: str) -> list[lsp.CompletionItem]:
    return [lsp.CompletionItem(label=k, kind=K.Property, documentation=keys.doc(kind, k))
            for k in keys.keys(kind)]


def completions(a: Analysis, c: Cursor, others: list[Analysis]) -> list[lsp.CompletionItem]:
    if c.in_comment:
        return []
    legs, groups = legs_and_groups(a, others)
    if c.suffix != ".fsm":
        return _yaml(a, c, legs, groups)
    before = c.before
    words = before.split()
    typing_first = not words or (len(words) == 1 and not before.endswith(" "))
    first = words[0] if words else ""
    block = c.block()
    if block == "matrix":
        return _items(("S", "T"), K.EnumMember, "S support, T transfer")
    if block == "modulation":
        return _items(ir.VARIABLES, K.Variable, "modulation parameter") if typing_first else []
    if block == "step":
        if typing_first:
            return _items([*ir.ACTIONS, "until"], K.Keyword, "action")
        if first == "until":
            return _items([*ir.STEP_EXITS, "timeout"], K.EnumMember, "step exit")
        return _items([*SELECTORS, *legs, *groups, "by"], K.EnumMember, "legs")
    if typing_first:
        kind = spec_kind(a, c)
        docs = {w: keys.doc(kind, w) for w in keys.FSM_STATEMENTS[kind]}
        return _items(keys.FSM_STATEMENTS[kind], K.Keyword, "statement", docs)
    if first in ("const",) and "=" in before or first == "pose" and before.rstrip().endswith(
            ("=", "+", "-", "*", "/", "(", "^")) or first == "pose" and _after_eq(before):
        return expression_names(a)
    if first == "pose":
        if len(words) == 1 or (len(words) == 2 and not before.endswith(" ")):
            return _items(ir.SUB_STATES, K.EnumMember, "sub-automaton state")
        if words[-1] == "for" or (len(words) >= 3 and words[-2] == "for" and not before.endswith(" ")):
            return _items([*groups, *legs], K.EnumMember, "group or leg")
        return _items(ir.POSE_FIELDS, K.Field, "pose field")
    if first == "group" and ":" in before:
        return _items(legs, K.EnumMember, "leg")
    if first == "on":
        if "," in before:
            return _items(GUARDS, K.Keyword, "guard")
        if "during" in words[:-1] or (words[-1] == "during" and before.endswith(" ")):
            after = words[words.index("during") + 1:]
            if not after or (len(after) == 1 and not before.endswith(" ")):
                return _items(ir.SUB_STATES, K.EnumMember, "sub-automaton state")
            return _items(("before", "at", "targets"), K.Keyword, "when")
        if len(words) <= 2 and not (len(words) == 2 and before.endswith(" ")):
            return _items(ir.EVENTS, K.EnumMember, "event")
        return _items(("during",), K.Keyword)
    if first == "durations":
        return _items(ir.SUB_STATES, K.Property, "fraction of the cycle")
    if first == "resume":
        return _items(ir.RESUMES, K.EnumMember, "where the FSM resumes")
    if first == "reflexes":
        return include_files(a)
    return []


def _after_eq(before: str) -> bool:
    """In a pose, the cursor is in a field's expression (after `=`, before the next `,`)."""
    tail = before.rsplit(",", 1)[-1]
    return "=" in tail


def _yaml(a: Analysis, c: Cursor, legs: list[str], groups: list[str]) -> list[lsp.CompletionItem]:
    parents, key = yaml_context(c)
    kind = keys.kind_of(parents, spec_kind(a, c))
    if key is None:  # a key being typed, or an item of a list
        if parents and parents[-1] == "reflexes":
            return include_files(a)
        return _key_items(kind) if kind in keys.MAPPINGS else []
    if key in YAML_VALUES:
        return _items(YAML_VALUES[key], K.EnumMember, key)
    if key == "legs" and kind == "action":
        return _items([*SELECTORS, *legs, *groups], K.EnumMember, "legs")
    if key == "reflexes":
        return include_files(a)
    if kind == "pose" or key in ir.POSE_FIELDS or parents[-1:] == ["constants"]:
        return expression_names(a)
    return []
