"""Docs that stay true (issue 37): every command in the ```bash blocks of README.md and
docs/*.md is run for real, or, where it takes longer, checked against pmfsm's own parser.

The convention, for whoever writes a doc:

* A command is a line of a ```bash block; a trailing `\\` continues it on the next line;
  a line that starts with `#` is a comment. Only ```bash blocks are read: a synopsis with
  [optional] parts, or a command's output, goes in a ```text block.
* A trailing comment may open with a tag in parentheses, `cmd  # (long) what it does`:
  - no tag: the command is run, in the default suite, and must exit 0; write it so it
    takes well under a minute on 2 cores (a smoke config, a few episodes, a short demo);
  - `(exit N)`: run, must exit N (an error the doc shows on purpose);
  - `(slow)`: run like an untagged one, but only in the slow suite (`-m slow`): 10 s to a
    minute, where the default suite's time would not pay for it;
  - `(long)`: a minute or more (training beyond `--config smoke`, a full evaluation, a
    benchmark, an experiment run): not run. A `pmfsm` command is parsed by pmfsm's own argparse
    parser (`pmfsm.cli.build_parser`), so a flag that does not exist, an old spelling
    ("renamed to ...") or a bad value fails; `python -m MOD` must find MOD, `python -c`
    code must compile;
  - `(gpu)`: needs a CUDA device: checked as `(long)`;
  - `(setup)`: an install: not run; every extra of a `pip install '.[a,b]'` must be one
    of pyproject.toml's.
  In every command, a path into the repository that is read (gaits/..., envs/...,
  results/..., experiments/..., benchmarks/...) must exist.
* Placeholders: CHECKPOINT and CKPT stand for a committed checkpoint, BUNDLE for a bundle
  exported from it (`doc_commands.PLACEHOLDERS`); any other upper-case word is taken
  literally.
* A file the reader is to write is a block whose info string names it, after the
  language: ```yaml file=experiments/mine.yaml (GitHub shows it as plain yaml). The test
  writes it into the scratch folder at that point of the doc, and later commands may name it.
* The commands of one doc run in its order, through bash (the venv's `pmfsm` and `python`
  first on PATH), in one scratch folder: a fresh temporary folder holding copies of the
  repository's gaits/ envs/ reflexes/ configs/ experiments/ benchmarks/ README.md and
  pyproject.toml, a link to its tests/, and results/ mirrored (every folder a link, but
  results/experiments/<name>/ real folders whose runs/ and priors/ are links and whose
  files are copies, so `pmfsm experiment report experiments/table1.yaml` writes its report
  there); the folder is a git checkout of its own (one commit of all that), as a clone
  is. So `pmfsm export CHECKPOINT --out bundle/` then `pmfsm eval --bundle bundle/`
  work, and what a command writes stays in the scratch folder. A run command may not name
  an output under results/ or tests/ (`--out results/...`): tag it `(long)` or write
  elsewhere.
"""
from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tomllib
from importlib.util import find_spec
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from doc_commands import (COPIED, LINKED, PLACEHOLDERS, REPO, DocCommand,  # noqa: E402
                          DocFile, all_commands, commands, doc_files, items, mentions,
                          never_run, outputs_into_repo, pmfsm_argv, repo_paths, segments)

HANG_S = 600  # a guard against a hung command, not a speed check: `(long)` is the doc's word
COMMANDS = all_commands()
DOCS = [p.relative_to(REPO).as_posix() for p in doc_files()]


def _id(c: DocCommand) -> str:
    return c.where


def _extras() -> set[str]:
    data = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
    return set(data["project"]["optional-dependencies"])


MENTIONS = [(p.relative_to(REPO).as_posix(), line, text)
            for p in doc_files() for line, text in mentions(p)]


@pytest.fixture(scope="module")
def parse_results() -> dict[str, str]:
    """doc:line -> pmfsm's parser's complaint about each `pmfsm` segment of every command
    that is not run, and about the flags of every mention outside the bash blocks ("" when
    all is well): one child process checks them all."""
    argvs, owners = [], []
    for c in COMMANDS:
        if c.runs:
            continue
        for argv in segments(c.substituted()):
            rest = pmfsm_argv(argv)
            if rest is not None:
                argvs.append(rest)
                owners.append(c.where)
    words = [text.split()[1:] for _, _, text in MENTIONS]
    done = subprocess.run([sys.executable, str(Path(__file__).with_name("doc_commands.py"))],
                          input=json.dumps({"parse": argvs, "flags": words}),
                          capture_output=True, text=True, cwd=REPO, timeout=HANG_S)
    assert done.returncode == 0, done.stderr[-2000:]
    answer = json.loads(done.stdout)
    results: dict[str, str] = {}
    places = owners + [f"{doc}:{line}" for doc, line, _ in MENTIONS]
    texts = [""] * len(owners) + [f"`{text}`: " for _, _, text in MENTIONS]
    for where, text, error in zip(places, texts, answer["parse"] + answer["flags"]):
        results[where] = results.get(where, "") + (text + error + "\n" if error else "")
    return results


@pytest.mark.parametrize("doc", DOCS)
def test_commands_named_in_prose_have_real_flags(doc: str, parse_results):
    """`pmfsm ...` in a code span, a table or a synopsis: every long flag it shows exists
    on that (sub)command, in its current spelling."""
    wrong = {f"{d}:{line}": parse_results[f"{d}:{line}"] for d, line, _ in MENTIONS
             if d == doc and parse_results.get(f"{d}:{line}")}
    assert not wrong, "\n".join(f"{where}: {error}" for where, error in wrong.items())


def test_the_docs_have_commands():
    """The reader finds the blocks (a renamed fence or a broken reader would pass vacuously)."""
    assert any(c.runs for c in COMMANDS)
    assert {c.doc for c in COMMANDS} >= {"docs/robots.md", "docs/training.md"}


def _declared(command: DocCommand) -> set[str]:
    """The files its doc's file blocks write before the command."""
    return {i.path for i in items(REPO / command.doc)
            if isinstance(i, DocFile) and i.line < command.line}


@pytest.mark.parametrize("command", COMMANDS, ids=_id)
def test_repository_paths_exist(command: DocCommand):
    """A path a command reads from the repository is there (a deleted script or result
    named in a doc fails here, run or not), or a file block of its doc wrote it."""
    declared = _declared(command)
    for argv in segments(command.substituted()):
        paths = repo_paths(argv) + ([argv[0]] if "/" in argv[0] else [])
        missing = [p for p in paths if not (REPO / p).exists() and p not in declared]
        assert not missing, f"{command.where}: {command.text}\n  no such file: {missing}"


@pytest.mark.parametrize("command", [c for c in COMMANDS if c.runs], ids=_id)
def test_run_commands_write_outside_the_repository(command: DocCommand):
    for argv in segments(command.substituted()):
        into = outputs_into_repo(argv)
        assert not into, (f"{command.where}: {command.text}\n  writes {into} into the "
                          f"repository ({', '.join(LINKED)} are links): write elsewhere, "
                          "or tag it (long)")


@pytest.mark.parametrize("command", [c for c in COMMANDS if c.runs], ids=_id)
def test_run_commands_are_neither_installs_nor_the_suite(command: DocCommand):
    """An untagged `pip install -e .` would repoint the venv's pmfsm at a temporary folder,
    an untagged `python -m pytest` would run this test again: both are refused unrun."""
    why = never_run(command.substituted())
    assert not why, f"{command.where}: {command.text}\n  {why}"


@pytest.mark.parametrize("command", [c for c in COMMANDS if not c.runs], ids=_id)
def test_unrun_commands_are_valid(command: DocCommand, parse_results):
    """`(long)`, `(gpu)` and `(setup)` commands: what can be checked without running them."""
    error = parse_results.get(command.where, "")
    assert not error, f"{command.where}: {command.text}\n{error}"
    for argv in segments(command.substituted()):
        if argv[0] in ("python", "python3") and len(argv) > 2 and argv[1] == "-m":
            assert find_spec(argv[2]) is not None, f"{command.where}: no module {argv[2]}"
        if argv[0] in ("python", "python3") and len(argv) > 2 and argv[1] == "-c":
            compile(argv[2], command.where, "exec")
        if argv[0] in ("pip", "pip3") and "install" in argv:
            for arg in argv:
                m = re.fullmatch(r"\.\[([a-z0-9_,-]+)\]", arg)
                unknown = set(m.group(1).split(",")) - _extras() if m else set()
                assert not unknown, f"{command.where}: no extra {sorted(unknown)} in pyproject.toml"


def _scratch(tmp_path: Path) -> Path:
    """The folder a doc's commands run in (doc_commands.COPIED, LINKED)."""
    for name in COPIED:
        if (REPO / name).is_dir():
            shutil.copytree(REPO / name, tmp_path / name, symlinks=True,
                            ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(REPO / name, tmp_path / name)
    (tmp_path / "tests").symlink_to(REPO / "tests", target_is_directory=True)
    results = tmp_path / "results"
    results.mkdir()
    for entry in (REPO / "results").iterdir():
        if entry.name != "experiments":
            (results / entry.name).symlink_to(entry)
    for experiment in (REPO / "results" / "experiments").iterdir():
        if not experiment.is_dir():
            continue
        mine = results / "experiments" / experiment.name
        mine.mkdir(parents=True)
        for entry in experiment.iterdir():
            if entry.is_dir():
                (mine / entry.name).symlink_to(entry, target_is_directory=True)
            else:
                shutil.copy2(entry, mine / entry.name)
    # a checkout of its own, as a clone is (`pmfsm experiment` trains from a commit)
    for git in (["init", "-q"], ["add", "-A"],
                ["-c", "user.name=docs", "-c", "user.email=docs@localhost", "-c",
                 "commit.gpgsign=false", "commit", "-q", "-m", "scratch"]):
        subprocess.run(["git", *git], cwd=tmp_path, check=True, capture_output=True)
    return tmp_path


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env["MPLBACKEND"] = "Agg"
    env.pop("PMFSM_DEBUG", None)
    return env


def _run_doc(doc: str, kinds: tuple[str, ...], tmp_path: Path) -> None:
    """Run the doc's commands of these kinds in its order; every failure reported at once."""
    todo = [c for c in items(REPO / doc) if isinstance(c, DocFile) or c.kind in kinds]
    if not any(isinstance(c, DocCommand) for c in todo):
        pytest.skip(f"{doc} has no command of kind {'/'.join(kinds)}")
    cwd, env = _scratch(tmp_path), _env()
    if any(isinstance(c, DocCommand) and "BUNDLE" in c.text for c in todo):
        made = subprocess.run(["pmfsm", "export", PLACEHOLDERS["CHECKPOINT"], "--out",
                               PLACEHOLDERS["BUNDLE"]], cwd=cwd, env=env, capture_output=True,
                              text=True, timeout=HANG_S)
        assert made.returncode == 0, f"exporting BUNDLE: {made.stderr[-1500:]}"
    failures = []
    for c in todo:
        if isinstance(c, DocFile):
            (cwd / c.path).parent.mkdir(parents=True, exist_ok=True)
            (cwd / c.path).write_text(c.text, encoding="utf-8")
            continue
        why = never_run(c.substituted())
        if why:
            failures.append(f"{c.where}: {c.text}\n  not run: {why}")
            continue
        try:
            done = subprocess.run(["bash", "-c", c.substituted()], cwd=cwd, env=env,
                                  capture_output=True, text=True, timeout=HANG_S,
                                  stdin=subprocess.DEVNULL)
        except subprocess.TimeoutExpired:
            failures.append(f"{c.where}: {c.text}\n  still running after {HANG_S} s: tag it (long)")
            continue
        if done.returncode != c.exit_code:
            tail = (done.stderr.strip() or done.stdout.strip())[-1500:]
            failures.append(f"{c.where}: {c.text}\n  exit {done.returncode} (the doc says "
                            f"{c.exit_code})\n  " + tail.replace("\n", "\n  "))
    assert not failures, "\n\n".join(failures)


@pytest.mark.parametrize("doc", DOCS)
def test_doc_commands_run(doc: str, tmp_path: Path):
    _run_doc(doc, ("run",), tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("doc", DOCS)
def test_doc_commands_run_slow_ones_too(doc: str, tmp_path: Path):
    """The doc's `(slow)` commands, in its order among the untagged ones they may need."""
    if not any(c.kind == "slow" for c in commands(REPO / doc)):
        pytest.skip(f"{doc} has no (slow) command")
    _run_doc(doc, ("run", "slow"), tmp_path)
