"""The model checker and the runtime agree: every reachable configuration of the checker
(pmfsm.dsl.modelcheck), reached by its shortest trace, is what FSMExecutor reaches when
driven with that trace's events (contacts set, joints put at or away from the commanded
targets), configuration by configuration."""
from __future__ import annotations

import pytest
import torch

import runtime_fixtures as F
from pmfsm.dsl import compile_file, modelcheck as mc
from pmfsm.runtime import FSMExecutor

FAR = 0.5  # rad from the commanded target: neither reached nor "at targets"
CASES = [("gaits/trot.fsm", ("upstairs", "downstairs")),
         ("gaits/crawl.fsm", ("upstairs", "downstairs")),
         ("tests/dsl/checker/trot_lifted.fsm", ())]


def observed(ex: FSMExecutor, model: mc.Model) -> tuple:
    row, S = int(ex.reflex_row[0]), ex.reflexes.max_steps if ex.reflexes else 1
    reflex, step = ((row - 1) // S, (row - 1) % S) if row else (-1, 0)
    return int(ex.state[0]), reflex, step, int(ex.reflex_leg[0]) if row else -1


def expected(c: mc.Config) -> tuple:
    return c.state, c.reflex, c.step, c.leg


@pytest.mark.parametrize("gait,reflexes", CASES, ids=[f"{g}+{len(r)}" for g, r in CASES])
def test_the_runtime_visits_the_checkers_configurations(gait, reflexes, monkeypatch):
    monkeypatch.chdir(F.__file__.rsplit("/tests/", 1)[0])
    fsm = compile_file(gait, reflexes=list(reflexes))
    model = mc.Model(fsm)
    graph = mc.explore(model)
    rho = torch.tensor([[model.f, 0.2, 0.06]])
    checked = 0
    for target in graph.order:
        ex = FSMExecutor(fsm, 1, model.dt, F.kinematics(len(fsm.legs)))
        for before, edge in graph.trace(target):
            assert observed(ex, model) == expected(before)
            for contact, near in model.witness(before, edge):
                cmd = ex.last_target.clone()
                cmd = torch.where(torch.isfinite(cmd), cmd, torch.zeros_like(cmd))
                off = torch.tensor([[0.0 if n else FAR for n in near]]).unsqueeze(-1)
                joints = torch.cat((torch.zeros(1, len(fsm.legs), 1), cmd + off), -1)
                ex.step(rho, torch.tensor([contact]), joints)
        assert observed(ex, model) == expected(target), (target, graph.trace(target))
        checked += 1
    assert checked == len(graph.order) > 5
