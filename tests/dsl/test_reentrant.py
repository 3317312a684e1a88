"""`.fsm` parsing keeps no state between parses: threads parsing at once each get their own
comments (they were gathered in one module-global list)."""
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from pmfsm.dsl.parse_fsm import parse_tree

TROT = (Path(__file__).resolve().parents[2] / "gaits" / "trot.fsm").read_text()


def _comments(marker: str) -> list[str]:
    text = TROT + "".join(f"# {marker} {i}\n" for i in range(50))
    tree, comments, diagnostics = parse_tree(text, f"{marker}.fsm")
    assert tree is not None and not diagnostics
    return [c.value for c in comments]


def test_threads_parsing_at_once_each_get_their_own_comments():
    alone = {m: _comments(m) for m in ("MARK_A", "MARK_B", "MARK_C", "MARK_D")}
    with ThreadPoolExecutor(4) as pool:
        for _ in range(5):
            together = dict(zip(alone, pool.map(_comments, alone)))
            assert together == alone
    assert all(sum(marker in c for c in alone[marker]) == 50 for marker in alone)


def test_a_failed_parse_leaves_nothing_for_the_next():
    assert parse_tree("gait x\nmatrix {", "bad.fsm")[0] is None
    tree, comments, _ = parse_tree("# only\n" + TROT, "ok.fsm")
    assert comments[0].value == "# only" and len(comments) == TROT.count("#") + 1
