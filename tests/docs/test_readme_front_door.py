"""The README is a front door: at most 120 lines, the set-up, main-job and test commands at
the top, and a verdict table that is exactly what the committed reports generate."""
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
README = (REPO / "README.md").read_text(encoding="utf-8")


def test_short_and_opens_with_the_three_commands():
    assert len(README.splitlines()) <= 120
    first = re.search(r"```bash\n(.*?)```", README, flags=re.S).group(1).splitlines()
    assert [line.split("#")[0].split()[:2] for line in first] == [
        ["pip", "install"], ["pmfsm", "experiment"], ["python", "-m"]]
    assert "python -m pytest" in (REPO / ".ci" / "run").read_text()  # CI runs the README's tests


def test_the_verdict_table_is_the_reports():
    from pmfsm.experiment.render import readme_block

    block = readme_block(REPO / "results" / "experiments")
    assert block in README, "rerun `pmfsm experiment report FILE --readme README.md`"
    assert block.count("\n| ") >= 6  # the header and at least the committed Table I claims


def test_every_verdict_file_matches_its_report_json():
    """verdicts.md is written from report.json; a hand edit of either shows here."""
    import json

    from pmfsm.experiment.render import verdict_rows
    from pmfsm.experiment.spec import load

    for rep in sorted((REPO / "results" / "experiments").glob("*/report.json")):
        exp = load(REPO / "experiments" / f"{rep.parent.name}.yaml")
        rows = verdict_rows(exp, json.loads(rep.read_text()))
        assert (rep.parent / "verdicts.md").read_text().splitlines() == rows
