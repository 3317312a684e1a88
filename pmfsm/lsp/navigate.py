"""Go-to-definition and references for constants, legs, groups, sub-automaton states,
reflex ids and include paths. Definitions come from the IR's spans (where the compiler
read each name); references are the whole-word uses in the gait and the reflexes it
includes (or, in a reflex, the open gaits that include it)."""
from __future__ import annotations

from pathlib import Path

from lsprotocol import types as lsp

from pmfsm.dsl import ir
from pmfsm.dsl.diagnostics import Span
from pmfsm.lsp.analysis import Analysis
from pmfsm.lsp.convert import uri_of
from pmfsm.lsp.positions import Codec
from pmfsm.lsp.words import Cursor, occurrences


class Navigator:
    def __init__(self, a: Analysis, others: list[Analysis], encoding: str):
        self.a, self.others, self.encoding = a, others, encoding

    # ---- the documents involved -------------------------------------------------------
    def gaits(self) -> list[Analysis]:
        """The gait itself, or the open gaits that include this reflex."""
        if isinstance(self.a.spec, ir.GaitSpec):
            return [self.a]
        me = self.a.path.resolve()
        return [o for o in self.others if isinstance(o.spec, ir.GaitSpec)
                and me in {p.resolve() for p in o.reflex_paths}]

    def texts(self) -> dict[Path, str]:
        """path -> text of every document a name of this one may be used in."""
        out = {self.a.path.resolve(): self.a.text}
        for g in self.gaits():
            out.setdefault(g.path.resolve(), g.text)
            sources = g.checked.sources if g.checked else {}
            for file, text in sources.items():
                path = g.files.get(file)
                if path is not None:
                    out.setdefault(path.resolve(), text)
        return out

    def location(self, path: Path, span: Span | None, text: str | None = None) -> lsp.Location:
        text = text if text is not None else self.texts().get(path.resolve(), "")
        return lsp.Location(uri=uri_of(path), range=Codec(text, self.encoding).span_range(span))

    # ---- what the cursor names --------------------------------------------------------
    def symbol(self, c: Cursor) -> tuple[str, str] | None:
        """(kind, name) of the word under the cursor."""
        if c.in_comment:
            return None
        if c.first == "reflexes" or (c.suffix != ".fsm" and "reflexes" in c.yaml_parents()):
            name = c.path_word()[0]
            return ("include", name) if name else None
        word = c.word
        if not word:
            return None
        for g in self.gaits():
            spec = g.spec
            if word in {k.name for k in spec.constants}:
                return "constant", word
            if word in [leg.value for leg in spec.legs]:
                return "leg", word
            if word in {grp.name for grp in spec.groups}:
                return "group", word
        if word in ir.SUB_STATES:
            return "state", word
        if isinstance(self.a.spec, ir.ReflexSpec) and word == self.a.spec.reflex:
            return "reflex", word
        return None

    def definition(self, c: Cursor) -> list[lsp.Location]:
        found = self.symbol(c)
        if found is None:
            return []
        kind, name = found
        if kind == "include":
            ref = next((g.checked.included.get(name) for g in self.gaits() if g.checked), None)
            return [lsp.Location(uri=uri_of(Path(ref.key)),
                                 range=lsp.Range(lsp.Position(0, 0), lsp.Position(0, 0)))] \
                if ref else []
        if kind == "reflex":
            return [self.location(self.a.path, self.a.spec.at("reflex"), self.a.text)]
        out = []
        for g in self.gaits():
            spec = g.spec
            if kind == "constant":
                spans = [k.span for k in spec.constants if k.name == name]
            elif kind == "leg":
                spans = [leg.span for leg in spec.legs if leg.value == name]
            elif kind == "group":
                spans = [grp.span for grp in spec.groups if grp.name == name]
            else:  # a sub-automaton state: the gait's pose of it, else its duration
                pose = spec.poses.get(name)
                spans = [pose.span] if pose is not None and pose.span else \
                    [spec.durations.at(name)] if spec.durations.at(name) else []
            out += [self.location(g.path, s, g.text) for s in spans[:1] if s is not None]
        return out

    def references(self, c: Cursor, include_declaration: bool) -> list[lsp.Location]:
        found = self.symbol(c)
        if found is None:
            return []
        kind, name = found
        out = []
        if kind == "include":  # every gait's include naming the same file
            ref = next((g.checked.included.get(name) for g in self.gaits() if g.checked), None)
            target = Path(ref.key) if ref else None
            for g in [self.a, *self.others]:
                if not isinstance(g.spec, ir.GaitSpec) or g.checked is None:
                    continue
                for n in g.spec.reflexes:
                    r = g.checked.included.get(n.value)
                    if r is not None and target is not None and Path(r.key) == target:
                        out.append(self.location(g.path, n.span, g.text))
            return out
        texts = self.texts() if kind != "reflex" else {self.a.path.resolve(): self.a.text}
        for path, text in texts.items():
            suffix = path.suffix
            codec = Codec(text, self.encoding)
            for line0, start, end in occurrences(text, name, suffix):
                out.append(lsp.Location(uri=uri_of(path), range=lsp.Range(
                    codec.to_client(line0, start), codec.to_client(line0, end))))
        if not include_declaration:
            decl = {(d.uri, d.range.start.line, d.range.start.character)
                    for d in self.definition(c)}
            out = [x for x in out if (x.uri, x.range.start.line, x.range.start.character)
                   not in decl]
        return out
