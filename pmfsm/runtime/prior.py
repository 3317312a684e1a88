"""The interface every prior offers the environment (`FSMExecutor`, `TrajectoryGenerator`):
the env calls these and nothing else, with no probing for optional attributes.

Shapes: N robots, L legs, R reflexes (R = 0 for a prior without any).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import torch

from pmfsm.runtime.output import PriorOutput


@dataclass
class PriorTelemetry:
    """What a prior reports beside its targets, per robot since its reset.
    code [N, 1] float: the active reflex's observed code (0: none); firings [N, R] and
    steps [N, R]: how often each reflex fired, and control steps spent in it."""

    code: torch.Tensor
    firings: torch.Tensor
    steps: torch.Tensor


@runtime_checkable
class Prior(Protocol):
    legs: tuple[str, ...]  # leg order of every per-leg tensor
    reflex_ids: tuple[str, ...]  # the reflexes in code order (the telemetry's columns)

    def reset(self, mask: torch.Tensor | None = None) -> None:
        """Reset the masked robots ([N] bool; None: all)."""

    def step(self, rho: torch.Tensor, contacts: torch.Tensor, joint_pos: torch.Tensor,
             feedback: torch.Tensor | None = None, body: torch.Tensor | None = None
             ) -> PriorOutput:
        """One control step: rho [N, 3] (f Hz, A, h m), contacts [N, L] bool, joint_pos
        [N, L, 3] rad, feedback [N, L, 2] rad added to the last targets (or None), body
        [N, 2] rad the trunk's (roll, pitch) (ZYX Euler angles: roll > 0 left side up,
        pitch > 0 nose down; None: level). The FSM's poses may read it; the TG ignores it."""

    def observe(self) -> PriorOutput:
        """The current targets and features, without stepping."""

    def initial_features(self) -> dict[str, torch.Tensor]:
        """The observed features right after a reset, for all N."""

    def telemetry(self) -> PriorTelemetry:
        """Reflex code, firings and steps (see PriorTelemetry)."""
