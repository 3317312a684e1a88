"""Where the cursor is: the word under it, the line's statement, the enclosing block
(`.fsm`) or the keys above it (YAML). Plain text scanning: it works on a document with
errors, which is when an editor asks most."""
from __future__ import annotations

import re
from dataclasses import dataclass

NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
PATH_CHARS = re.compile(r"[A-Za-z0-9_./~-]*")
YAML_KEY = re.compile(r"^(\s*)(?:-\s+)?([A-Za-z_][A-Za-z0-9_]*)\s*:(?:\s|$)")


def code_part(line: str, suffix: str) -> str:
    """The line without its comment (a `#` outside double quotes; YAML: after a space)."""
    quoted = False
    for i, ch in enumerate(line):
        if ch == '"':
            quoted = not quoted
        elif ch == "#" and not quoted and (suffix == ".fsm" or i == 0 or line[i - 1] in " \t"):
            return line[:i]
    return line


@dataclass
class Cursor:
    lines: list[str]
    line0: int  # 0-based line
    char: int  # 0-based code-point column
    suffix: str
    word: str = ""  # the name under (or just before) the cursor
    start: int = 0  # its columns, 0-based, end exclusive
    end: int = 0
    in_comment: bool = False

    @property
    def line(self) -> str:
        return self.lines[self.line0] if 0 <= self.line0 < len(self.lines) else ""

    @property
    def code(self) -> str:
        return code_part(self.line, self.suffix)

    @property
    def before(self) -> str:
        """The line's code before the cursor."""
        return self.code[:self.char]

    @property
    def words(self) -> list[str]:
        return NAME.findall(self.code)

    @property
    def first(self) -> str:
        """The statement's first word (a YAML line: its key)."""
        if self.suffix != ".fsm":
            m = YAML_KEY.match(self.code)
            return m.group(2) if m else ""
        words = self.code.split()
        return words[0] if words else ""

    def path_word(self) -> tuple[str, int, int]:
        """The file-name-like word around the cursor (an include: `reflexes ../x.fsm`)."""
        line = self.line
        start = self.char
        while start > 0 and PATH_CHARS.fullmatch(line[start - 1]):
            start -= 1
        end = start + len(PATH_CHARS.match(line, start).group())
        return line[start:end], start, end

    def block(self) -> str | None:
        """`.fsm`: the block the cursor is in (matrix, modulation, step) or None."""
        depth = 0
        for i in range(self.line0, -1, -1):
            text = code_part(self.lines[i], ".fsm")
            if i == self.line0:
                text = text[:self.char]
            for ch in reversed(text):
                if ch == "}":
                    depth += 1
                elif ch == "{":
                    if depth == 0:
                        words = text.split()
                        return words[0] if words else None
                    depth -= 1
        return None

    def yaml_parents(self) -> list[str]:
        """YAML: the keys of the mappings enclosing the cursor, outermost first."""
        line = self.line
        indent = len(line) - len(line.lstrip(" -")) if line.strip() else self.char
        out: list[str] = []
        for i in range(self.line0 - 1, -1, -1):
            text = code_part(self.lines[i], ".yaml")
            if not text.strip():
                continue
            m = YAML_KEY.match(text)
            lead = len(text) - len(text.lstrip(" -"))
            if m and lead < indent and not text[m.end():].strip():
                out.insert(0, m.group(2))
                indent = lead
            elif lead < indent:
                indent = lead
            if indent == 0:
                break
        return out


def cursor_at(text: str, line0: int, char: int, suffix: str) -> Cursor:
    lines = [x.rstrip("\r") for x in text.split("\n")]
    if not 0 <= line0 < len(lines):  # past the end (a stale or hostile request): the end
        line0, char = len(lines) - 1, len(lines[-1])
    c = Cursor(lines, line0, min(char, len(lines[line0])), suffix)
    line = c.line
    c.in_comment = char > len(c.code)
    for m in NAME.finditer(line):
        if m.start() <= char <= m.end():
            c.word, c.start, c.end = m.group(), m.start(), m.end()
            break
    return c


def occurrences(text: str, word: str, suffix: str) -> list[tuple[int, int, int]]:
    """(line0, start, end) of every whole-word use of `word` outside comments."""
    out = []
    pattern = re.compile(rf"(?<![A-Za-z0-9_]){re.escape(word)}(?![A-Za-z0-9_])")
    for i, line in enumerate(text.split("\n")):
        code = prose_blanked(code_part(line.rstrip("\r"), suffix), suffix)
        out += [(i, m.start(), m.end()) for m in pattern.finditer(code)]
    return out


QUOTED = re.compile(r'"(?:[^"\\]|\\.)*"')


def prose_blanked(code: str, suffix: str) -> str:
    """A line with its prose blanked (same length): `.fsm` strings, a YAML description."""
    if suffix != ".fsm":
        m = YAML_KEY.match(code)
        return code[:m.end()] + " " * (len(code) - m.end()) if m and m.group(2) == "description" \
            else code
    return QUOTED.sub(lambda m: " " * len(m.group()), code)


def yaml_context(c: Cursor) -> tuple[list[str], str | None]:
    """YAML: (the keys of the mappings around the cursor, outermost first; the key whose
    value the cursor is in, or None where a key is being written). Block mappings by
    indentation, and a flow mapping (`trigger: {event: contact, st|`) on the line."""
    before = c.before
    parents = c.yaml_parents()
    line = YAML_KEY.match(c.code)
    if before.count("{") > before.count("}"):  # inside a flow mapping
        if line and line.end() <= len(before):
            parents = parents + [line.group(2)]
        segment = re.split(r"[{,]", before)[-1]
        return parents, segment.split(":")[0].strip() if ":" in segment else None
    stripped = before.strip().lstrip("- ").strip()
    return parents, (c.first if ":" in stripped else None)
