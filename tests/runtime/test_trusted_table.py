"""The executor trusts its CompiledFSM: a table is checked where it is made (compiled from
a validated spec) or read (`CompiledFSM.from_dict`, pmfsm.dsl.decode), never again."""
import runtime_fixtures as F
from pmfsm.dsl import decode
from pmfsm.runtime import FSMExecutor


def test_the_executor_does_not_check_the_table_again(monkeypatch):
    calls = []
    monkeypatch.setattr(decode, "consistency_problems", lambda fsm: calls.append(fsm) or [])
    fsm = F.trot()  # decoded from JSON data: checked once, here
    assert len(calls) == 1
    executor = FSMExecutor(fsm, 2, 0.025, F.kinematics(4))
    assert len(calls) == 1 and executor.legs == fsm.legs
