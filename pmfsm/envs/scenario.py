"""Per-episode random draws of a task: velocity profiles, push schedules, dropped steps.

Everything is drawn with the environment's own seeded `torch.Generator` as batched
tensors, for all N robots at once; a partial reset draws for every robot and keeps the new
values only where the mask is set, so the number of random numbers consumed never depends
on the mask's contents (no data-dependent shapes, no per-robot loop).

Shapes: N robots, K = the task's maximum push count. Times in s, forces in N (world frame).
"""
from __future__ import annotations

import math

import torch

from pmfsm.envs.task import TaskSpec


class Scenario:
    """The episode parameters of N robots, and their value at a given time."""

    def __init__(self, task: TaskSpec, num_envs: int, device: torch.device | str = "cpu"):
        self.task, self.num_envs, self.device = task, num_envs, torch.device(device)
        n, k = num_envs, max(task.pushes.count[1], 1)
        z = lambda *s: torch.zeros(*s, device=self.device)  # noqa: E731
        self.v_max = z(n) + task.velocity.v_max.min  # m/s
        self.t_up, self.t_hold, self.t_down = z(n) + 1.0, z(n), z(n) + 1.0  # s
        self.push_start = z(n, k) + math.inf  # s; inf = slot unused
        self.push_end = z(n, k) + math.inf  # s, exclusive
        self.push_force = z(n, k, 3)  # N, world frame

    # ---- drawing ------------------------------------------------------------------
    def _uniform(self, lo: float, hi: float, shape, gen: torch.Generator) -> torch.Tensor:
        u = torch.rand(shape, generator=gen, device=self.device)
        return lo + (hi - lo) * u

    def sample(self, mask: torch.Tensor, gen: torch.Generator) -> None:
        """Draw a new episode for the robots where `mask` ([N] bool) is set."""
        n, k = self.num_envs, self.push_start.shape[1]
        vel, push = self.task.velocity, self.task.pushes
        new = {
            "v_max": self._uniform(vel.v_max.min, vel.v_max.max, n, gen),
            "t_up": self._uniform(vel.ramp_up.min, vel.ramp_up.max, n, gen),
            "t_hold": self._uniform(vel.hold.min, vel.hold.max, n, gen),
            "t_down": self._uniform(vel.ramp_down.min, vel.ramp_down.max, n, gen),
        }
        count = torch.randint(push.count[0], push.count[1] + 1, (n, 1), generator=gen,
                              device=self.device)
        used = torch.arange(k, device=self.device)[None, :] < count  # [N,K]
        start = self._uniform(push.window.min, push.window.max, (n, k), gen)
        duration = self._uniform(push.duration.min, push.duration.max, (n, k), gen)
        angle = self._uniform(0.0, 2.0 * math.pi, (n, k), gen)
        f_xy = self._uniform(push.f_xy_min, push.f_xy_max, (n, k), gen)
        u = self._uniform(-1.0, 1.0, (n, k), gen)  # sign and size of F_z in one draw
        f_z = torch.sign(u) * (push.f_z_min + (push.f_z_max - push.f_z_min) * u.abs())
        force = torch.stack((f_xy * torch.cos(angle), f_xy * torch.sin(angle), f_z), -1)
        inf = torch.full_like(start, math.inf)
        new["push_start"] = torch.where(used, start, inf)
        new["push_end"] = torch.where(used, start + duration, inf)
        new["push_force"] = force * used[..., None]
        # one torch.where per field: a TensorDict.where over the same fields measured
        # 2.5x slower (benchmarks/bench_executor_reset.py), and this runs at every fall
        mask = mask.reshape(n)
        for name, value in new.items():
            current = getattr(self, name)
            setattr(self, name, torch.where(mask.view(-1, *([1] * (current.ndim - 1))),
                                            value, current))

    # ---- evaluation at time t -------------------------------------------------------
    def target_velocity(self, t: torch.Tensor) -> torch.Tensor:
        """[N] m/s at times t [N] s: ramp up, hold, ramp down, then 0."""
        up = torch.clamp(t / self.t_up.clamp_min(1e-6), max=1.0)
        t_end = self.t_up + self.t_hold + self.t_down
        down = (t_end - t) / self.t_down.clamp_min(1e-6)
        return self.v_max * torch.clamp(torch.minimum(up, down), 0.0, 1.0)

    def force(self, t: torch.Tensor) -> torch.Tensor:
        """[N,3] N: the sum of the pushes active at t (start <= t < end), world frame."""
        active = (self.push_start <= t[:, None]) & (t[:, None] < self.push_end)  # [N,K]
        return (self.push_force * active[..., None]).sum(1)

    def dropped(self, gen: torch.Generator) -> torch.Tensor:
        """[N] bool: robots whose control step is dropped (they hold their last target)."""
        p = self.task.randomization.drop_probability
        u = torch.rand(self.num_envs, generator=gen, device=self.device)
        return u < p
