"""TrajectoryGenerator: the PMTG baseline's TG (Iscen et al., CoRL 2018), batched.

One phase φ ∈ [0, 2π) per robot, advanced each step by the modulated frequency f:
    dφ/dt = 2π f (r+1)/(2r) while φ < π (stance half), 2π f (r+1)/2 otherwise (swing half);
each leg's phase φ_leg = φ + 2π·offset_leg (mod 2π). With intensity A and centre
extension h:
    s = A (c_s + α cos φ_leg),   e = h + A·a·sin φ_leg  (a = a_stance if φ_leg < π else a_swing)
    hip = hip0 − s − k_h·e,      knee = knee0 + k_k·e,  abduction = nominal,
clamped to the joint limits; (hip0, knee0) is the robot's home pose unless the spec says.
`step` first advances φ with this step's f, then returns the targets at the new phase and
the phase itself as (cos φ, sin φ). `transition({"phase": φ}, rho)` is the same step as a
pure function of any batch (what `pmfsm export` traces into the bundle's graph).
"""
from __future__ import annotations

import math
from pathlib import Path

import torch

from pmfsm.dsl.compiled import CompiledFSM
from pmfsm.errors import UserError
from pmfsm.runtime.kinematics import HIP, KNEE, LegKinematics
from pmfsm.runtime.output import PriorOutput
from pmfsm.runtime.prior import PriorTelemetry
from pmfsm.runtime.tg_spec import TWO_PI, TGSpec, load_tg_spec, offsets_from_gait

__all__ = ["TGSpec", "TrajectoryGenerator", "load_tg_spec", "offsets_from_gait"]


class TrajectoryGenerator:
    def __init__(self, spec: TGSpec | str | Path | dict, num_envs: int, dt: float,
                 kinematics: LegKinematics, device: torch.device | str | None = None,
                 gait: CompiledFSM | None = None):
        if isinstance(spec, (str, Path)):
            spec = load_tg_spec(spec)
        elif isinstance(spec, dict):
            spec = TGSpec.model_validate(spec)
        if len(spec.legs) != kinematics.num_legs:
            raise UserError(
                f"trajectory generator {spec.name!r} has {len(spec.legs)} legs, the robot has "
                f"{kinematics.num_legs}"
            )
        if spec.offsets == "gait":
            if gait is None:
                raise UserError(
                    f"trajectory generator {spec.name!r} takes its leg offsets from a gait",
                    hint="pass the compiled gait (gait=...) or list the offsets in the spec",
                )
            if tuple(gait.legs) != tuple(spec.legs):
                raise UserError(f"gait legs {gait.legs} differ from the TG's legs {spec.legs}")
            offsets = offsets_from_gait(gait)
        else:
            offsets = spec.offsets
        if num_envs < 1 or dt <= 0:
            raise ValueError(f"need num_envs >= 1 and dt > 0, got {num_envs}, {dt}")
        self.spec, self.num_envs, self.dt = spec, int(num_envs), float(dt)
        self.legs = tuple(spec.legs)
        self.device = torch.device(device) if device is not None else kinematics.nominal.device
        dev = self.device
        self.kinematics = kinematics.to(dev)
        self.modulation, self.feedback_scale = spec.modulation, spec.feedback_scale
        self._offsets = torch.tensor([TWO_PI * offsets[leg] for leg in self.legs], device=dev)  # [L]
        r = spec.swing_stance_ratio
        # phase speed per unit f (rad per s per Hz) in the stance and swing halves
        self._rate_stance = TWO_PI * (r + 1.0) / (2.0 * r)
        self._rate_swing = TWO_PI * (r + 1.0) / 2.0
        nominal = self.kinematics.nominal
        if spec.center == "nominal":
            self._hip0, self._knee0 = nominal[:, HIP], nominal[:, KNEE]  # [L]
        else:
            self._hip0 = torch.full((len(self.legs),), spec.center.hip, device=dev)
            self._knee0 = torch.full((len(self.legs),), spec.center.knee, device=dev)
        self._lower = self.kinematics.lower.unsqueeze(0)
        self._upper = self.kinematics.upper.unsqueeze(0)
        self._abduction = nominal[:, 0].unsqueeze(0)  # [1, L] (any batch: expanded per step)
        self.phase = torch.zeros(self.num_envs, device=dev)
        self._targets = self._joint_targets(
            self.phase, torch.zeros(self.num_envs, 3, device=dev)
        )

    @torch.no_grad()
    def reset(self, mask: torch.Tensor | None = None) -> None:
        """Phase 0 (and the targets of A = h = 0) for the masked robots (all if None)."""
        zero_rho = torch.zeros(self.num_envs, 3, device=self.device)
        fresh = self._joint_targets(torch.zeros_like(self.phase), zero_rho)
        if mask is None:
            self.phase, self._targets = torch.zeros_like(self.phase), fresh
        else:
            mask = mask.to(self.device)
            self.phase = torch.where(mask, 0.0, self.phase)
            self._targets = torch.where(mask.view(-1, 1, 1), fresh, self._targets)

    def _joint_targets(self, phase: torch.Tensor, rho: torch.Tensor) -> torch.Tensor:
        spec = self.spec
        A, h = rho[:, 1:2], rho[:, 2:3]  # [N, 1]
        leg_phase = torch.remainder(phase.unsqueeze(-1) + self._offsets, TWO_PI)  # [N, L]
        swing = A * (spec.swing_center + spec.alpha * torch.cos(leg_phase))
        amplitude = torch.where(leg_phase < math.pi, spec.a_stance, spec.a_swing)
        extension = h + A * amplitude * torch.sin(leg_phase)
        hip = self._hip0 - swing - spec.hip_per_extension * extension
        knee = self._knee0 + spec.knee_per_extension * extension
        targets = torch.stack((self._abduction.expand_as(hip), hip, knee), dim=-1)
        return torch.clamp(targets, self._lower, self._upper)

    @torch.inference_mode()  # as FSMExecutor.step: its outputs leave through copies
    def step(self, rho: torch.Tensor, contacts: torch.Tensor | None = None,
             joint_pos: torch.Tensor | None = None, feedback: torch.Tensor | None = None,
             body: torch.Tensor | None = None) -> PriorOutput:
        """rho [N, 3] = (f Hz, A, h); contacts, joint_pos, feedback and body are accepted
        for the shared call shape and not used (the TG is open loop)."""
        rho = rho.to(self.phase.dtype)
        self.phase = self._advance(self.phase, rho)
        self._targets = self._joint_targets(self.phase, rho)
        return self.observe()

    def _advance(self, phase: torch.Tensor, rho: torch.Tensor) -> torch.Tensor:
        """φ [N] rad after one step at frequency rho[:, 0] (Hz)."""
        rate = torch.where(phase < math.pi, self._rate_stance, self._rate_swing)
        return torch.remainder(phase + rate * rho[:, 0] * self.dt, TWO_PI)

    def fresh_state(self) -> dict[str, torch.Tensor]:
        """One robot's state right after a reset: {"phase": [1]}."""
        return {"phase": torch.zeros(1, device=self.device)}

    def transition(self, state: dict[str, torch.Tensor], rho: torch.Tensor, *unused
                   ) -> tuple[dict[str, torch.Tensor], PriorOutput]:
        """`step` as a pure function of any batch: ({"phase": [B]}, rho [B, 3]) -> (the next
        state, the PriorOutput); the generator's own phase is left as it was."""
        rho = rho.to(state["phase"].dtype)
        phase = self._advance(state["phase"], rho)
        return {"phase": phase}, self._output(phase, self._joint_targets(phase, rho))

    def initial_features(self) -> dict[str, torch.Tensor]:
        """Features right after a reset (phase 0), for all N."""
        zeros = torch.zeros(self.num_envs, device=self.device)
        return {"phase": torch.stack((zeros + 1.0, zeros), dim=-1)}

    reflex_ids: tuple[str, ...] = ()  # a TG runs no reflexes (pmfsm.runtime.prior)

    def telemetry(self) -> PriorTelemetry:
        """No reflex: code 0, and [N, 0] firings and steps."""
        empty = torch.zeros(self.num_envs, 0, device=self.device)
        return PriorTelemetry(torch.zeros(self.num_envs, 1, device=self.device), empty, empty)

    def observe(self) -> PriorOutput:
        return self._output(self.phase, self._targets)

    @staticmethod
    def _output(phase: torch.Tensor, targets: torch.Tensor) -> PriorOutput:
        features = {"phase": torch.stack((torch.cos(phase), torch.sin(phase)), dim=-1)}
        return PriorOutput(targets=targets, features=features)
