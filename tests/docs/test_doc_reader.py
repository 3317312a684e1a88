"""The docs suite's reader (doc_commands.py): what counts as a command, a tag, a file."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from doc_commands import (DocCommand, DocFile, items, never_run, outputs_into_repo,  # noqa: E402
                          repo_paths, segments, split_comment)

DOC = '''# A doc

```bash
# a comment line
pmfsm demo --seconds 5            # runs
pmfsm train --agent pmfsm \\
            --task train-flat     # (long) two lines, one command
pmfsm compile bad.fsm --check     # (exit 1) shown failing
pmfsm eval CHECKPOINT --task str  # (slow) a while
pip install -e '.[deploy]'        # (setup)
python -c "print('#not a comment')"   # (gpu) the hash is quoted
```

```text
pmfsm demo [--seconds S]
```

```yaml file=experiments/mine.yaml
name: mine
```
'''


def test_commands_tags_and_files_in_document_order(tmp_path):
    (tmp_path / "doc.md").write_text(DOC, encoding="utf-8")
    found = items(tmp_path / "doc.md")
    commands = [i for i in found if isinstance(i, DocCommand)]
    assert [(c.line, c.kind, c.exit_code) for c in commands] == [
        (5, "run", 0), (6, "long", 0), (8, "run", 1), (9, "slow", 0), (10, "setup", 0),
        (11, "gpu", 0)]
    assert commands[1].text == "pmfsm train --agent pmfsm --task train-flat"
    assert commands[5].text == """python -c "print('#not a comment')\""""
    assert "CHECKPOINT" not in commands[3].substituted()
    assert commands[3].substituted().startswith("pmfsm eval results/experiments/")
    assert found[-1] == DocFile("doc.md", 18, "experiments/mine.yaml", "name: mine\n")


def test_segments_drop_assignments_and_nice():
    assert segments("A=1 B=2 nice -n 10 pmfsm demo && python x.py | head -1; pmfsm graph g") == [
        ["pmfsm", "demo"], ["python", "x.py"], ["head", "-1"], ["pmfsm", "graph", "g"]]
    assert split_comment("pmfsm demo  # (long) x") == ("pmfsm demo", "(long) x")
    assert split_comment("echo a#b") == ("echo a#b", "")


def test_paths_read_and_written():
    argv = ["pmfsm", "eval", "results/x/latest.pt", "--json", "results/out.json", "gaits/*.fsm"]
    assert repo_paths(argv) == ["results/x/latest.pt"]
    assert outputs_into_repo(argv) == ["results/out.json"]
    assert outputs_into_repo(["pmfsm", "export", "c.pt", "--out", "bundle/"]) == []


def test_installs_and_the_suite_are_never_run():
    assert never_run("pip install torch && pip install -e '.[dev]'")
    assert never_run("nice -n 10 .venv/bin/python -m pytest -q")
    assert not never_run("pmfsm compile gaits/trot.fsm --check")
