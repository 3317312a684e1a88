"""Document tree (from `.fsm` or YAML) -> IR, checking keys and value types.

Keys come from `pmfsm.dsl.schema` (unknown -> E003 with "did you mean", missing -> E004,
repeated -> E007); a value of the wrong kind is E005. A bad value is reported and replaced
by its default, so one pass reports every such error and validation still runs on the rest.
"""
from __future__ import annotations

import re

from pmfsm.dsl import ir
from pmfsm.dsl.diagnostics import Diagnostic, Span, did_you_mean
from pmfsm.dsl.limits import shown, unrepresentable
from pmfsm.dsl.schema import GAIT_SCALARS, KEYS
from pmfsm.dsl.tree import Entry, Map, Node, Scalar, Seq, kind_name

NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
TRIGGER_UNITS = {"airborne": "s", "dwell": "steps", "within": "rad"}  # trigger guards
START_HINT = "a gait spec starts with `gait NAME`; a reflex spec with `reflex ID`"
UNITS = {"f": "Hz", "A": "rad", "h": "m", **{k: key.unit for k, key in GAIT_SCALARS.items()}}


class Builder:
    def __init__(self, file: str):
        self.file = file
        self.diagnostics: list[Diagnostic] = []

    # ---- reporting -----------------------------------------------------------------
    def error(self, code: str, message: str, span: Span | None, hint: str | None = None):
        self.diagnostics.append(Diagnostic(code, message, self.file, span, hint))

    def wrong(self, node: Node, expected: str, what: str) -> None:
        self.error("E005", f"{what}: expected {expected}, found {kind_name(node)}", _span(node))

    # ---- structure -----------------------------------------------------------------
    def keys(self, node: Node, kind: str, what: str) -> dict[str, Entry] | None:
        """The entries of a mapping, checked against the schema's keys for `kind`."""
        if not isinstance(node, Map):
            self.wrong(node, "a mapping", what)
            return None
        allowed, required = KEYS[kind]
        seen: dict[str, Entry] = {}
        for entry in node.entries:
            if entry.key in seen:
                first = seen[entry.key].key_span
                self.error("E007", f"'{entry.key}' is given twice in {what}", entry.key_span,
                           f"first given at line {first.line}")
            elif entry.key not in allowed:
                self.error("E003", f"unknown key '{entry.key}' in {what}", entry.key_span,
                           did_you_mean(entry.key, allowed)
                           or f"allowed keys: {', '.join(allowed)}")
            else:
                seen[entry.key] = entry
        for key in required:
            if key not in seen:
                self.error("E004", f"{what} is missing the key '{key}'", _start(node),
                           START_HINT if key == kind else None)
        return seen

    def mapping(self, node: Node, what: str) -> list[Entry]:
        """A mapping with free keys (constants, groups, ...), duplicates reported."""
        if not isinstance(node, Map):
            self.wrong(node, "a mapping", what)
            return []
        seen: dict[str, Entry] = {}
        for entry in node.entries:
            if entry.key in seen:
                self.error("E007", f"'{entry.key}' is given twice in {what}", entry.key_span,
                           f"first given at line {seen[entry.key].key_span.line}")
            else:
                seen[entry.key] = entry
        return list(seen.values())

    # ---- scalars -------------------------------------------------------------------
    def number(self, node: Node, what: str, unit: str | None = "") -> float | None:
        if isinstance(node, Scalar) and isinstance(node.value, (int, float)) \
                and not isinstance(node.value, bool):
            self.unit(node, unit, what)
            why = unrepresentable(node.value)
            if why:  # 1e309 is inf, 1e-320 is 0 in float32: neither may reach the runtime
                self.error("E012", f"{what}: {shown(node.text or node.value)} {why}", node.span,
                           "numbers must be finite and fit a float32")
                return None
            return float(node.value)
        self.wrong(node, "a number", what)
        return None

    def integer(self, node: Node, what: str) -> int | None:
        value = self.number(node, what, unit=None)
        if value is not None and value != int(value):
            self.error("E005", f"{what}: expected a whole number, found {value:g}", _span(node))
            return None
        return None if value is None else int(value)

    def unit(self, node: Scalar | Seq, expected: str | None, what: str) -> None:
        if expected == "" or node.unit is None:
            return
        if node.unit != expected:
            want = f"'{expected}'" if expected else "no unit"
            self.error("E114", f"{what} is in {want}, not '{node.unit}'", node.unit_span,
                       f"write it in {expected}" if expected else "leave the unit out")

    def name(self, node: Node, what: str) -> ir.Name | None:
        if isinstance(node, Scalar) and isinstance(node.value, str) and NAME.match(node.value):
            return ir.Name.of(value=node.value, span=node.span)
        if isinstance(node, Scalar) and isinstance(node.value, str) and \
                all(NAME.match(w) for w in node.value.split()) and " " in node.value.strip():
            self.error("E005", f"{what}: expected a name, found '{node.value}'", node.span,
                       f"write a list: [{', '.join(node.value.split())}]")
            return None
        self.wrong(node, "a name (letters, digits, _)", what)
        return None

    def paths(self, node: Node, what: str) -> list[ir.Name]:
        items = node.items if isinstance(node, Seq) else [node]
        out = []
        for item in items:
            if isinstance(item, Scalar) and isinstance(item.value, str) and item.value.strip():
                out.append(ir.Name.of(value=item.value, span=item.span))
            else:
                self.wrong(item, "a file name", what)
        return out

    def names(self, node: Node, what: str) -> list[ir.Name]:
        items = node.items if isinstance(node, Seq) else [node]
        return [n for n in (self.name(item, what) for item in items) if n is not None]

    def legs(self, node: Node) -> list[ir.Name] | None:
        """The gait's legs; a bad name is reported and kept as written, so that the rows
        are still checked against the right number of legs (no knock-on E101)."""
        if isinstance(node, Scalar) and isinstance(node.value, str) and " " in node.value.strip():
            self.name(node, "legs")  # `legs: FL FR RL RR` in YAML: says to write a list
            column = node.text_column or node.span.column
            items = [Scalar(m.group(), Span(node.span.line, column + m.start(), node.span.line,
                                            column + m.end()), m.group())
                     for m in re.finditer(r"\S+", node.value)]
        elif isinstance(node, Seq):
            items = node.items
        elif isinstance(node, Scalar) and isinstance(node.value, str):
            items = [node]
        else:
            self.wrong(node, "a list of leg names", "legs")
            return None
        out = []
        for item in items:
            name = self.name(item, "legs")
            raw = item.text or str(item.value) if isinstance(item, Scalar) else "?"
            out.append(name or ir.Name.of(value=raw, span=item.span))
        return out

    def text(self, node: Node, what: str) -> str:
        if isinstance(node, Scalar) and isinstance(node.value, str):
            return node.value
        self.wrong(node, "a string", what)
        return ""

    def expression(self, node: Node, what: str) -> ir.Expression | None:
        if isinstance(node, Scalar) and not isinstance(node.value, bool) and \
                isinstance(node.value, (str, int, float)):
            text = node.value if isinstance(node.value, str) else node.text
            span = node.span
            if node.text_column:
                span = Span(span.line, node.text_column, span.line, node.text_column + len(text))
            return ir.Expression.of(text=text, span=span, tree=node.tree)
        self.wrong(node, "an expression", what)
        return None

    # ---- gait ----------------------------------------------------------------------
    def gait(self, root: Map, source: str) -> ir.GaitSpec:
        top = self.keys(root, "gait", "the gait spec") or {}
        fields: dict = {"source": source, "span": root.span, "spans": {}}
        for key, entry in top.items():
            fields["spans"][key] = entry.key_span
        v = lambda key: top[key].value  # noqa: E731
        name = self.name(v("gait"), "gait") if "gait" in top else None
        fields["gait"] = name.value if name else ""
        if "description" in top:
            fields["description"] = self.text(v("description"), "description")
        fields["legs"] = self.legs(v("legs")) if "legs" in top else []
        if fields["legs"] is None:  # not a list at all: reported; no "no legs" too
            fields["legs"] = []
            del fields["spans"]["legs"]
        fields["matrix"] = self.matrix(v("matrix")) if "matrix" in top else []
        if "durations" in top:
            fields["durations"] = self.durations(v("durations"))
        if "modulation" in top:
            fields["modulation"] = self.modulation(v("modulation"))
        for key in GAIT_SCALARS:
            if key in top:
                value = self.number(v(key), key, UNITS[key])
                if value is not None:
                    fields[key] = value
                    fields["spans"][key] = _span(v(key))
        if "constants" in top:
            fields["constants"] = [
                ir.Constant.of(name=e.key, expr=expr, span=e.key_span)
                for e in self.mapping(v("constants"), "constants")
                if (expr := self.expression(e.value, f"constant {e.key}")) is not None
            ]
        if "poses" in top:
            fields["poses"] = self.poses(v("poses"), "poses")
        if "pose_overrides" in top:
            fields["overrides"] = [
                ir.PoseOverride.of(target=ir.Name.of(value=e.key, span=e.key_span), state=state,
                                pose=pose, span=pose.span)
                for e in self.mapping(v("pose_overrides"), "pose_overrides")
                for state, pose in self.poses(e.value, f"poses for {e.key}").items()
            ]
        if "groups" in top:
            fields["groups"] = [
                ir.Group.of(name=e.key, legs=self.names(e.value, f"group {e.key}"), span=e.key_span)
                for e in self.mapping(v("groups"), "groups")
            ]
        if "reflexes" in top:
            fields["reflexes"] = self.paths(v("reflexes"), "reflexes")
        if "require" in top:
            fields["requires"] = self.requires(v("require"))
        return ir.GaitSpec.of(**fields)

    def requires(self, node: Node) -> list[ir.Invariant]:
        """`require support >= N` (.fsm) / `require: {support: N}` (YAML)."""
        out = []
        for key, entry in (self.keys(node, "require", "require") or {}).items():
            count = self.integer(entry.value, f"require {key}")
            if count is not None and count < 0:
                self.error("E113", f"require {key} >= {count}: it must be >= 0", _span(entry.value))
            elif count is not None:
                out.append(ir.Invariant.of(name=key, at_least=count, span=entry.key_span))
        return out

    def matrix(self, node: Node) -> list[ir.Row]:
        if not isinstance(node, Seq):
            self.wrong(node, "a list of rows", "matrix")
            return []
        rows = []
        for item in node.items:
            if isinstance(item, Seq):
                cells = []
                for c in item.items:
                    if isinstance(c, Scalar) and not isinstance(c.value, (bool, type(None))):
                        cells.append(ir.Cell.of(symbol=str(c.text or c.value), span=c.span))
                    else:
                        self.wrong(c, "S or T", "matrix cell")
                rows.append(ir.Row.of(cells=cells, span=item.span))
            elif isinstance(item, Scalar) and item.value is not None:
                rows.append(ir.Row.of(cells=self._cells(item), span=item.span))
            else:
                self.wrong(item, "a row such as 'T S S T'", "matrix row")
        return rows

    def _cells(self, row: Scalar) -> list[ir.Cell]:
        """Cells of a row written as one string, each with its own column."""
        text = row.value if isinstance(row.value, str) else row.text
        column = row.text_column or row.span.column
        cells = []
        for match in re.finditer(r"\S+", text):
            col = column + match.start()
            end = col + len(match.group())
            cells.append(ir.Cell.of(symbol=match.group(), span=Span(row.span.line, col,
                                                                    row.span.line, end)))
        return cells

    def durations(self, node: Node) -> ir.Durations:
        top = self.keys(node, "durations", "durations") or {}
        fields: dict = {"span": _span(node), "spans": {}}
        for key, entry in top.items():
            value = self.number(entry.value, f"durations.{key}", unit=None)
            if value is not None:
                fields[key] = value
                fields["spans"][key] = _span(entry.value)
        return ir.Durations.of(**fields)

    def modulation(self, node: Node) -> ir.Modulation:
        top = self.keys(node, "modulation", "modulation") or {}
        fields: dict = {"span": _span(node), "spans": {}}
        for key, entry in top.items():
            rng = entry.value
            if not (isinstance(rng, Seq) and len(rng.items) == 2):
                self.wrong(rng, "[min, max]", f"modulation range of {key}")
                continue
            self.unit(rng, UNITS[key], f"the range of {key}")
            lo, hi = (self.number(x, f"modulation range of {key}") for x in rng.items)
            if lo is not None and hi is not None:
                fields[key] = ir.Range.of(min=lo, max=hi, span=rng.span)
        return ir.Modulation.of(**fields)

    def poses(self, node: Node, what: str) -> dict[str, ir.Pose]:
        top = self.keys(node, "poses", what) or {}
        out = {}
        for state, entry in top.items():
            fields = self.keys(entry.value, "pose", f"the {state} pose") or {}
            pose = {k: self.expression(e.value, f"{state} {k}") for k, e in fields.items()}
            out[state] = ir.Pose.of(**pose, span=_span(entry.value),
                                 spans={k: e.key_span for k, e in fields.items()})
        return out

    # ---- reflex --------------------------------------------------------------------
    def reflex(self, root: Map, source: str) -> ir.ReflexSpec:
        top = self.keys(root, "reflex", "the reflex spec") or {}
        v = lambda key: top[key].value  # noqa: E731
        fields: dict = {"source": source, "span": root.span,
                        "spans": {k: _span(e.value) for k, e in top.items()}}
        name = self.name(v("reflex"), "reflex") if "reflex" in top else None
        fields["reflex"] = name.value if name else ""
        if "description" in top:
            fields["description"] = self.text(v("description"), "description")
        if "code" in top:
            fields["code"] = self.integer(v("code"), "code")
        trig = self.keys(v("trigger"), "trigger", "the trigger") if "trigger" in top else None
        tfields: dict = {"event": "", "state": "", "span": _span(v("trigger")) if trig is not None else None,
                         "spans": {}}
        for key, entry in (trig or {}).items():
            if key in TRIGGER_UNITS:  # guards: numbers
                value = self.number(entry.value, f"trigger {key}", TRIGGER_UNITS[key])
                if key == "dwell" and value is not None and value != int(value):
                    self.error("E005", f"trigger dwell: expected a whole number of control "
                               f"steps, found {value:g}", _span(entry.value))
                    value = None
                if value is not None:
                    tfields[key] = int(value) if key == "dwell" else value
            else:
                tfields[key] = self.text(entry.value, f"trigger {key}")
            tfields["spans"][key] = _span(entry.value)
        fields["trigger"] = ir.Trigger.of(**tfields)
        steps = v("steps") if "steps" in top else None
        if steps is not None and not isinstance(steps, Seq):
            self.wrong(steps, "a list of steps", "steps")
            steps = None
        fields["steps"] = [self.step(s, i + 1) for i, s in enumerate(steps.items if steps else [])]
        fields["resume"] = self.text(v("resume"), "resume") if "resume" in top else ""
        return ir.ReflexSpec.of(**fields)

    def step(self, node: Node, index: int) -> ir.Step:
        top = self.keys(node, "step", f"step {index}") or {}
        fields: dict = {"span": _span(node), "spans": {k: _span(e.value) for k, e in top.items()},
                        "actions": []}
        for key in ("number", "steps", "timeout"):
            if key in top:
                fields[key] = self.integer(top[key].value, f"step {index} {key}")
        if "exit" in top:
            fields["exit"] = self.text(top["exit"].value, f"step {index} exit")
        if "actions" in top:
            acts = top["actions"].value
            if isinstance(acts, Seq):
                fields["actions"] = [a for a in (self.action(x, index) for x in acts.items) if a]
            else:
                self.wrong(acts, "a list of actions", f"step {index} actions")
        return ir.Step.of(**fields)

    def action(self, node: Node, index: int) -> ir.Action | None:
        top = self.keys(node, "action", f"an action of step {index}")
        if top is None or "do" not in top or "legs" not in top:
            return None
        do = self.text(top["do"].value, "action")
        by = None
        if "by" in top:
            by = self.number(top["by"].value, f"{do} amount",
                             "rad" if do == "swing" else "m")
        return ir.Action.of(do=do, legs=self.names(top["legs"].value, f"{do} legs"), by=by,
                         span=_span(node), spans={k: _span(e.value) for k, e in top.items()})


def _span(node: Node) -> Span:
    return node.span


def _start(node: Node) -> Span:
    return Span(node.span.line, node.span.column)


def build(root: Node, file: str, source: str) -> tuple[ir.Spec | None, list[Diagnostic]]:
    """The IR of one spec (gait or reflex, told apart by its first key) and diagnostics."""
    builder = Builder(file)
    if not isinstance(root, Map):
        builder.wrong(root, "a mapping of keys (gait, legs, matrix, ...)", "the spec")
        return None, builder.diagnostics
    keys = {e.key for e in root.entries}
    if "gait" in keys and "reflex" in keys:
        entry = next(e for e in root.entries if e.key == "reflex")
        builder.error("E011", "a spec is a gait or a reflex, not both", entry.key_span,
                      "put the reflex in its own file and include it with `reflexes`")
        return None, builder.diagnostics
    if "reflex" in keys:
        return builder.reflex(root, source), builder.diagnostics
    if not root.entries:  # one error, not one per required key
        builder.error("E004", "the spec is empty", Span(1, 1), START_HINT)
        return None, builder.diagnostics
    return builder.gait(root, source), builder.diagnostics
