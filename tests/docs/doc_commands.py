"""The commands of the docs: read from the ```bash blocks of README.md and docs/*.md, with the
tags of their trailing comments (the convention is in test_doc_commands.py's docstring).

No heavy imports: parsing a doc is text work, so the test collects in milliseconds.
"""
from __future__ import annotations

import re
import shlex
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

# a tag opens a command's trailing comment: `cmd  # (long) what it does`
TAG = re.compile(r"^\s*\((long|gpu|setup|slow|exit (\d+))\)")
# what a placeholder in a doc command stands for; an upper-case word that is not here is
# left as it is (and fails where it is run or parsed, naming itself)
PLACEHOLDERS = {
    # a committed checkpoint of an FSM agent with reflexes (the levelling trot with UR, run s0
    # of experiments/table1.yaml on train-stairs): --no-reflexes and --reflex apply to it
    "CHECKPOINT": "results/experiments/table1/runs/pmfsm-reflex-level/train-stairs/s0/latest.pt",
    "CKPT": "results/experiments/table1/runs/pmfsm-reflex-level/train-stairs/s0/latest.pt",
    # a bundle exported from CHECKPOINT into the scratch folder before the doc's commands run
    "BUNDLE": "_bundle/",
}
# the scratch folder a doc's commands run in: copies of the repository's small folders and
# files (a command may write there: `cp gaits/trot.fsm gaits/mine.fsm`), links to the large
# read-only ones (results/ is mirrored down to results/experiments/<name>/, whose files are
# copies, so `pmfsm experiment report` writes its report there, not into the repository)
COPIED = ("gaits", "envs", "reflexes", "configs", "experiments", "benchmarks", "README.md",
          "pyproject.toml")
LINKED = ("results", "tests")
# flags whose value is a file or folder a command writes
OUTPUT_FLAGS = {"-o", "--out", "--json", "--plot", "--video", "--plot-feet"}
SHELL_OPERATORS = {"&&", "||", "|", ";", "&"}


@dataclass(frozen=True)
class DocCommand:
    doc: str  # path relative to the repository, e.g. docs/robots.md
    line: int  # 1-based line of the command's first line
    text: str  # the command as written (continuations joined), comment removed
    comment: str  # the trailing comment, without '#'
    kind: str  # run | slow | long | gpu | setup
    exit_code: int  # what a run must exit with

    @property
    def where(self) -> str:
        return f"{self.doc}:{self.line}"

    @property
    def runs(self) -> bool:
        return self.kind in ("run", "slow")

    def substituted(self) -> str:
        text = self.text
        for word, value in PLACEHOLDERS.items():
            text = re.sub(rf"\b{word}\b", value, text)
        return text


def doc_files() -> list[Path]:
    return [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]


def split_comment(line: str) -> tuple[str, str]:
    """`cmd  # comment` -> ("cmd", "comment"): the first '#' outside quotes that starts a
    word (as bash reads it)."""
    quote = None
    for i, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch == "#" and (i == 0 or line[i - 1].isspace()):
            return line[:i].rstrip(), line[i + 1:].strip()
    return line.rstrip(), ""


@dataclass(frozen=True)
class DocFile:
    """A block whose info string names a file (```yaml file=experiments/mine.yaml): the
    doc's reader writes it, so the scratch folder gets it at that point of the doc."""
    doc: str
    line: int
    path: str  # relative to the scratch folder
    text: str


FILE_INFO = re.compile(r"^\S+\s+file=(\S+)$")


def items(path: Path) -> list[DocCommand | DocFile]:
    """Every command of the file's ```bash blocks and every file block, in order."""
    doc = path.relative_to(REPO).as_posix() if path.is_relative_to(REPO) else path.name
    out: list[DocCommand | DocFile] = []
    lines = path.read_text(encoding="utf-8").split("\n")
    in_bash = in_block = False
    file_block: tuple[int, str, list[str]] | None = None
    pending: tuple[int, str] | None = None  # a command continued with a trailing backslash
    for number, raw in enumerate(lines, 1):
        stripped = raw.strip()
        if stripped.startswith("```"):
            if in_block:
                if file_block is not None:
                    start, name, body = file_block
                    out.append(DocFile(doc, start, name, "".join(body)))
                in_block, in_bash, file_block = False, False, None
            else:
                info = stripped[3:].strip()
                in_block, in_bash = True, info == "bash"
                m = FILE_INFO.match(info)
                if m:
                    file_block = (number, m.group(1), [])
            continue
        if file_block is not None:
            file_block[2].append(raw + "\n")
        if not in_bash:
            continue
        start, text = pending if pending else (number, "")
        text += (" " if text else "") + stripped
        if text.endswith("\\"):
            pending = (start, text[:-1].rstrip())
            continue
        pending = None
        command, comment = split_comment(text)
        if not command:
            continue  # a comment line, or blank
        tag = TAG.match(comment)
        kind = "run" if tag is None else tag.group(1).split()[0]
        exit_code = int(tag.group(2)) if tag is not None and tag.group(2) else 0
        if kind == "exit":
            kind = "run"
        out.append(DocCommand(doc, start, command, comment, kind, exit_code))
    return out


def commands(path: Path) -> list[DocCommand]:
    return [c for c in items(path) if isinstance(c, DocCommand)]


def all_commands() -> list[DocCommand]:
    return [c for path in doc_files() for c in commands(path)]


def segments(text: str) -> list[list[str]]:
    """The simple commands of a line (split at && || | ; &), each without its leading
    VAR=value assignments and `nice -n N`."""
    lexer = shlex.shlex(text, posix=True, punctuation_chars=";&|")
    lexer.whitespace_split = True
    out: list[list[str]] = [[]]
    for token in lexer:
        if token in SHELL_OPERATORS:
            out.append([])
        else:
            out[-1].append(token)
    result = []
    for argv in out:
        while argv and re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*=.*", argv[0]):
            argv = argv[1:]
        if argv[:1] == ["nice"]:
            argv = argv[3:] if argv[1:2] == ["-n"] else argv[1:]
        if argv:
            result.append(argv)
    return result


def never_run(text: str) -> str:
    """Why a command must not be run by the docs suite even untagged ("" if it may): an
    install (pip would point the venv's editable pmfsm at the scratch folder) or the test
    suite itself (it would run this test again)."""
    for argv in segments(text):
        program = argv[0].rsplit("/", 1)[-1]
        module = argv[2] if program.startswith("python") and argv[1:2] == ["-m"] else ""
        if program in ("pip", "pip3", "uv", "conda", "apt", "apt-get") or module == "pip":
            return "an install: tag it (setup)"
        if program in ("pytest", "py.test") or module == "pytest":
            return "the test suite: tag it (long)"
    return ""


def pmfsm_argv(argv: list[str]) -> list[str] | None:
    """The arguments after `pmfsm` (or `python -m pmfsm`), else None."""
    if argv[0] == "pmfsm":
        return argv[1:]
    if argv[0] == "python" and argv[1:3] == ["-m", "pmfsm"]:
        return argv[3:]
    return None


def repo_paths(argv: list[str]) -> list[str]:
    """The arguments that name a file of the repository to read (a linked folder's path, not
    the value of an output flag; a glob or a placeholder left out)."""
    found = []
    for before, arg in zip([""] + argv[:-1], argv):
        if before in OUTPUT_FLAGS or any(ch in arg for ch in "*?{<$"):
            continue
        if arg.split("/", 1)[0] in COPIED + LINKED and "/" in arg:
            found.append(arg)
    return found


def outputs_into_repo(argv: list[str]) -> list[str]:
    """Output paths of a command that would land in a folder linked to the repository's."""
    return [arg for before, arg in zip([""] + argv[:-1], argv)
            if before in OUTPUT_FLAGS and arg.split("/", 1)[0] in LINKED]


def parse_errors(argvs: list[list[str]]) -> list[str]:
    """For each `pmfsm` argument list, what pmfsm's own parser says of it ("" when it parses),
    without running it. Called in a child process (`python doc_commands.py`): building the
    parsers imports every subcommand's module."""
    import contextlib
    import io

    from pmfsm.cli import SUBCOMMANDS, build_parser

    errors = []
    for argv in argvs:
        parser = build_parser(argv[0] if argv and argv[0] in SUBCOMMANDS else None)
        stderr = io.StringIO()
        try:
            with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
                parser.parse_args(argv)
            errors.append("")
        except SystemExit as exc:
            errors.append(stderr.getvalue().strip() or f"exit {exc.code}")
        except Exception as exc:  # a renamed flag: UsageError("... was renamed to ...")
            errors.append(f"{type(exc).__name__}: {exc}")
    return errors


def flag_errors(words: list[list[str]]) -> list[str]:
    """For each `pmfsm SUB [SUBSUB] ... --flag ...` mention (prose, a synopsis), the long
    flags its (sub)command does not have, or has only as an old spelling ("" when none)."""
    import argparse

    from pmfsm.cli import SUBCOMMANDS, build_parser
    from pmfsm.cli.argtypes import _Renamed

    errors = []
    for argv in words:
        if not argv or argv[0] not in SUBCOMMANDS:
            errors.append(f"no subcommand {argv[:1]}")
            continue
        parser, rest = build_parser(argv[0]), argv
        while rest:  # down to the deepest (sub)parser the words name
            subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
            if not subs or rest[0] not in subs[0].choices:
                break
            parser, rest = subs[0].choices[rest[0]], rest[1:]
        bad = []
        for word in rest:
            for flag in re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", word):
                action = parser._option_string_actions.get(flag)
                if action is None:
                    bad.append(f"{flag} (no such flag of `pmfsm {' '.join(argv[:len(argv) - len(rest)])}`)")
                elif isinstance(action, _Renamed):
                    bad.append(f"{flag} (renamed to {action.new})")
        errors.append("; ".join(bad))
    return errors


def mentions(path: Path) -> list[tuple[int, str]]:
    """(line, text) of every `pmfsm ...` a doc names outside its ```bash blocks: a code
    span in prose or a table, or a line of a synopsis block."""
    found = []
    in_block = in_bash = False
    for number, line in enumerate(path.read_text(encoding="utf-8").split("\n"), 1):
        if line.strip().startswith("```"):
            in_block = not in_block
            in_bash = in_block and line.strip()[3:].strip().startswith("bash")
            continue
        if in_bash:
            continue
        if in_block:
            if line.lstrip().startswith("pmfsm "):
                found.append((number, line.strip()))
            continue
        found += [(number, m) for m in re.findall(r"`(pmfsm [^`]+)`", line)]
    return found


if __name__ == "__main__":  # JSON {"parse": [argv...], "flags": [argv...]} on stdin -> errors
    import json
    import sys

    todo = json.load(sys.stdin)
    json.dump({"parse": parse_errors(todo["parse"]), "flags": flag_errors(todo["flags"])},
              sys.stdout)
