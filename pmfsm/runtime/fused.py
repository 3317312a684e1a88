"""The FSM executor's pure step compiled by torch.compile (the CPU inductor), opt-in.

`FSMExecutor.step` runs `transition` (state tensors in, state tensors out) compiled into a
few fused C++ loops when the executor is built with `compile=True` (an API switch for
measurements; no training config turns it on): one call instead of ~150 torch ops, each of which costs a few µs at
N = 64 whatever its size. Off by default, because the result is not bit-identical to
eager: inductor's own vectorised exp/log/cos/acos and its unfused `a + α·b` (eager uses an
FMA) move the float targets by a few float32 ulps (≤ 6e-7 rad at N = 64 over 120 steps),
the discrete outputs stayed the same there and the pinned trace holds (PRIOR_TOL = 1e-5),
but a run with it on is not the same run bit for bit. Measurements and the choice:
docs/runtime.md, "Speed". The exported graph (pmfsm export) traces the eager code always.
"""
from __future__ import annotations

from typing import Callable

import torch

def fused_transition(executor) -> Callable:
    """executor.transition compiled: (state dict [N, ...], rho, contacts, joint_pos,
    feedback, body) -> (next state dict, PriorOutput). The batch is fixed (dynamic=False:
    the env's N never changes); feedback/body None or not is one guarded variant each.
    Compiled on the first call (seconds; inductor caches the kernels on disk)."""
    return torch.compile(executor.transition, backend="inductor", dynamic=False)


def step(executor, names, rho, contacts, joint_pos, feedback=None, body=None):
    """FSMExecutor.step through executor._fused: the state buffers in, the next ones set.
    The inputs are made contiguous: the compiled step is specialised to its inputs'
    strides (the env's contacts are a transposed view), and another layout would
    recompile it. names: the executor's state buffers (executor.STATE; passed in, so this
    module imports nothing of the executor's)."""
    c = lambda x: x if x is None else x.contiguous()  # noqa: E731
    state, out = executor._fused({name: getattr(executor, name) for name in names}, c(rho),
                                 c(contacts), c(joint_pos), c(feedback), c(body))
    for name in names:
        setattr(executor, name, state[name])
    return out
