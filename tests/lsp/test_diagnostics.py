"""Live diagnostics are `pmfsm compile --check`'s: the same codes, severities, messages,
hints and positions, for one bad spec of every code (tests/dsl/test_errors.py's cases),
for the model checker's findings (tests/dsl/checker) with their counterexamples, and for
the stock specs (clean)."""
from __future__ import annotations

import shutil

from lsp_helpers import REPO, as_compiler, comparable, compiler_json, dsl_module


def test_every_bad_spec_class_matches_the_compiler(client, workdir):
    cases = dsl_module("test_errors").CASES
    folder = workdir / "cases"
    folder.mkdir()
    names = []
    for i, (_, name, text, _, _) in enumerate(cases):
        path = folder / f"case_{i:02d}{name[name.index('.'):]}"
        path.write_text(text)
        names.append(f"cases/{path.name}")
    expected = compiler_json(workdir, names)
    uris = {name: client.open(name) for name in names}
    for (code, *_), name in zip(cases, names):
        got = sorted(comparable(as_compiler(d, name)) for d in client.diagnostics(uris[name]))
        want = sorted(comparable({**d, "hint": d["hint"]}) for d in expected[name])
        assert got == want, name
        assert code in {g[5] for g in got}, name


def test_model_checker_findings_match_with_their_counterexamples(client, workdir):
    shutil.copytree(REPO / "tests/dsl/checker", workdir / "checker")
    names = sorted(f"checker/{p.name}" for p in (workdir / "checker").glob("*.fsm"))
    expected = compiler_json(workdir, names)
    traced = 0
    for name in names:
        uri = client.open(name)
        got = client.diagnostics(uri)
        # the gait's own (an included reflex's are shown at the include: test_includes.py)
        want_own = sorted(comparable(d) for d in expected[name])
        got_own = sorted(comparable(as_compiler(d, name)) for d in got
                         if not d.message.startswith("in "))
        assert got_own == want_own, name
        for d, lsp_d in zip(sorted(expected[name], key=comparable),
                            sorted((x for x in got if not x.message.startswith("in ")),
                                   key=lambda x: comparable(as_compiler(x, name)))):
            if not d.get("trace"):
                continue
            traced += 1
            related = [r for r in lsp_d.related_information or []
                       if r.message.startswith("counterexample step")]
            places = [(at["line"], at["column"]) for step in d["trace"] for at in step["at"]]
            assert [(r.location.range.start.line + 1, r.location.range.start.character + 1)
                    for r in related] == places, name
            assert f"counterexample, {len(d['trace']) - 1} transition(s)" in lsp_d.message
    assert traced >= 3  # the checker's fixtures fail with counterexamples


def test_stock_specs_are_clean_as_the_compiler_says(client, workdir):
    names = sorted(f"gaits/{p.name}" for p in (workdir / "gaits").glob("*.fsm")) + \
        sorted(f"reflexes/{p.name}" for p in (workdir / "reflexes").iterdir())
    expected = compiler_json(workdir, names)
    for name in names:
        got = [comparable(as_compiler(d, name)) for d in client.diagnostics(client.open(name))]
        assert sorted(got) == sorted(comparable(d) for d in expected[name]), name
