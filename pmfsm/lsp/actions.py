"""Code actions: the fixes a diagnostic's hint names.

"did you mean 'X'?" (an unknown key, name, state, action, statement) replaces the word the
diagnostic points at by X; "missing the key K" (E004) on a spec adds K with a value to edit.
"""
from __future__ import annotations

import re

from lsprotocol import types as lsp

from pmfsm.lsp.positions import Codec
from pmfsm.lsp.words import NAME

DID_YOU_MEAN = re.compile(r"did you mean '([^']+)'\?")
MISSING = re.compile(r"^the (gait|reflex) spec is missing the key '([a-z_]+)'")
# a required key's first value: what the person edits next (.fsm, YAML)
TEMPLATES = {
    ".fsm": {"gait": "gait {name}", "legs": "legs FL FR RL RR",
             "matrix": "matrix {{\n    T S S T\n    S T T S\n}}",
             "reflex": "reflex {name}", "trigger": "on contact during extension before targets",
             "steps": "step 1 {{\n    lift self by 0.04 m\n    until targets_reached\n}}",
             "resume": "resume retry"},
    ".yaml": {"gait": "gait: {name}", "legs": "legs: [FL, FR, RL, RR]",
              "matrix": "matrix:\n  - T S S T\n  - S T T S",
              "reflex": "reflex: {name}",
              "trigger": "trigger: {{event: contact, state: extension, when: before_targets}}",
              "steps": "steps:\n  - actions: [{{do: lift, legs: self, by: 0.04}}]",
              "resume": "resume: retry"},
}
FIRST_KEYS = ("gait", "reflex")  # written first in a spec, so added at the top


def code_actions(uri: str, text: str, suffix: str, stem: str, encoding: str,
                 diagnostics: list[lsp.Diagnostic]) -> list[lsp.CodeAction]:
    codec = Codec(text, encoding)
    out = []
    for d in diagnostics:
        data = d.data if isinstance(d.data, dict) else {}
        hint = data.get("hint") or ""
        m = DID_YOU_MEAN.search(hint)
        if m and d.range.start.line == d.range.end.line:
            start, end = codec.offset(d.range.start), codec.offset(d.range.end)
            if NAME.fullmatch(text[start:end] or "") and NAME.fullmatch(m.group(1)):
                out.append(_fix(f"Change '{text[start:end]}' to '{m.group(1)}'", uri, d,
                                [lsp.TextEdit(d.range, m.group(1))]))
            continue
        m = MISSING.match(d.message)
        template = TEMPLATES[".fsm" if suffix == ".fsm" else ".yaml"].get(m.group(2)) if m else None
        if template is None:
            continue
        key = m.group(2)
        value = template.format(name=re.sub(r"\W", "_", stem) or "spec")
        if key in FIRST_KEYS:
            edit = lsp.TextEdit(lsp.Range(lsp.Position(0, 0), lsp.Position(0, 0)), value + "\n")
        else:
            end = codec.end()
            lead = "" if not text or text.endswith("\n") else "\n"
            edit = lsp.TextEdit(lsp.Range(end, end), lead + value + "\n")
        out.append(_fix(f"Add the missing key '{key}'", uri, d, [edit]))
    return out


def _fix(title: str, uri: str, diag: lsp.Diagnostic, edits: list[lsp.TextEdit]) -> lsp.CodeAction:
    return lsp.CodeAction(title=title, kind=lsp.CodeActionKind.QuickFix, diagnostics=[diag],
                          is_preferred=True, edit=lsp.WorkspaceEdit(changes={uri: edits}))
