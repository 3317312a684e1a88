"""The pose language's calls with one argument: min(x) and max(x) are x, in the checker's
folding and finiteness check and the torch runtime (which the deploy graph is traced from; a one-argument
max(A) used to be reported as E125, "not finite", because Python's max wants an iterable)."""
from __future__ import annotations

import pytest
import torch

from pmfsm.dsl import compile_checked, loader
from pmfsm.runtime.expr import ExprBank

SPEC = """\
gait probe
legs FL FR RL RR
matrix {
    T S S T
    S T T S
}
const c = max(0.25)
pose extension: hip = hip_nom - min(A), lift = max(h)
pose support: hip = hip_nom + c * min(A, 0.2), knee = min(-1.8)
"""


def test_one_argument_min_and_max_check_and_fold():
    checked = loader.check_text(SPEC, ".fsm", "probe.fsm")
    assert checked.ok, [(d.code, d.message) for d in checked.diagnostics]
    fsm = compile_checked(checked, "probe.fsm")
    assert fsm.poses["FL"]["support"].knee == ["num", -1.8]
    assert fsm.poses["FL"]["extension"].lift == ["call", "max", [["var", "h"]]]


@pytest.mark.parametrize("name", ["min", "max"])
def test_one_argument_call_is_its_argument_at_run_time(name):
    exprs = [["call", name, [["var", "A"]]], ["call", name, [["num", 0.4]]]]
    rho = torch.tensor([[2.0, 0.3, 0.05], [1.0, -0.1, 0.0]])  # [robots, (f, A, h)]
    out = ExprBank(exprs)(rho)  # [robots, 2]
    assert torch.allclose(out, torch.tensor([[0.3, 0.4], [-0.1, 0.4]]))
