"""Domain randomisation: every random quantity of a task's episodes, drawn and applied here.

The env calls `Randomization.reset(mask)` at every (partial) reset, the one entry point
for what an episode draws, and, inside the step, `push_force(t)` and `hold_dropped(...)`
(the schedule drawn at reset, and the per-step drop draw). N robots, K = the task's maximum
push count, B = the stairs course's box count.

| quantity | task key | shape, units | drawn | generator |
|---|---|---|---|---|
| ground friction | terrain.friction | every geom's sliding coefficient | constant: written once, at construction | none |
| stairs course | terrain.stairs | `Courses` [n, B]: box x0, x1, height (m) | reset, stairs tasks | numpy, 1st |
| trunk CoM offset | randomization.com_offset_max | [n, 3] m, uniform in ±max per axis | reset, when max > 0 | numpy, 2nd |
| velocity profile | velocity | v_max (m/s), t_up, t_hold, t_down (s) [N] | reset | torch, 1st |
| pushes | pushes | start, end (s) [N, K], force (N, world) [N, K, 3] | reset | torch, 2nd |
| dropped control steps | randomization.drop_probability | [N] bool | every step, when p > 0 | torch |

(n = the robots being reset.) Scheme 1 (the default, training): two streams, both seeded by `seed(s)`: a torch `Generator`
(seed s) for the episode schedule and the drops, drawn as batched tensors for all N
robots whatever the mask (a partial reset keeps the new values only where the mask is set,
so the numbers consumed never depend on the mask's contents); and a numpy `Generator`,
seeded from the torch one, for the physics draws, which the physics applies on the host
for the n reset robots (`PhysicsBackend.reset`). A reset syncs once (the mask to the
host); no per-robot Python loop. Scheme 2 (`key_by_episode()`, every evaluation): each
of these draws is keyed by (seed, robot k, its episode count) instead (pmfsm.envs.keyed_draws),
so robot k's first episode is the same whatever N is.
"""
from __future__ import annotations

import math

import numpy as np
import torch

from pmfsm.envs import keyed_draws
from pmfsm.envs.task import TaskSpec
from pmfsm.envs.terrain import Courses, sample_courses


class Randomization:
    """The random draws of N robots' episodes on `physics` (a PhysicsBackend)."""

    def __init__(self, task: TaskSpec, num_envs: int, physics, device="cpu"):
        self.task, self.physics = task, physics
        self.scenario = Scenario(task, num_envs, device)
        self.drops = task.randomization.drop_probability > 0
        self.pushes = task.pushes.count[1] > 0 and (task.pushes.f_xy_max > 0
                                                    or task.pushes.f_z_max > 0)
        if task.terrain.friction is not None:  # else the model's own (pmfsm.envs.physics)
            set_friction(physics.sim, task.terrain.friction)
        self.seed(0)

    def seed(self, seed: int | None) -> None:
        """Both streams from `seed` (None = 0); scheme 1 until `key_by_episode()`."""
        dev = self.scenario.device
        self.seed_value, self.keyed = 0 if seed is None else int(seed), None
        self.gen = torch.Generator(device=dev)
        self.gen.manual_seed(0 if seed is None else int(seed))
        # the physics' numpy generator is derived from the torch one (seeding only)
        physics_seed = torch.randint(0, 2**62, (1,), generator=self.gen, device=dev)
        self.rng = np.random.default_rng(int(physics_seed.cpu()))

    def key_by_episode(self) -> None:
        """Scenario scheme 2 from the current seed: every later reset's and step's draws
        keyed by (seed, robot, episode), so robot k's next episode depends on nothing else."""
        self.keyed = keyed_draws.KeyedDraws(self.seed_value, self.scenario.num_envs)

    def reset(self, mask: torch.Tensor) -> None:
        """New physics draws (courses, CoM offsets), applied, then a new episode schedule,
        for the robots where mask [N] bool is set; the others keep theirs."""
        mask_np = mask.cpu().numpy()
        n = int(mask_np.sum())
        rng, gen = self.rng, self.gen
        if self.keyed is not None:
            self.keyed.begin(mask_np)
            rng = self.keyed.reset_rows(keyed_draws.PHYSICS, mask_np)
            gen = self.keyed.reset_rows(keyed_draws.SCHEDULE)
        courses, offset = physics_draws(self.task, n, rng) if n else (None, None)
        self.physics.reset(mask_np, courses, offset)
        self.scenario.sample(mask, gen)

    def push_force(self, t: torch.Tensor) -> torch.Tensor | None:
        """[N,3] N on each trunk's CoM at times t [N] s (world frame); None without pushes."""
        return self.scenario.force(t) if self.pushes else None

    def hold_dropped(self, ctrl: torch.Tensor, previous: torch.Tensor) -> torch.Tensor:
        """ctrl [N,3k] rad with the robots whose control step is dropped holding `previous`
        (one draw per step, only when the task drops steps)."""
        if not self.drops:
            return ctrl
        gen = self.gen if self.keyed is None else self.keyed.step_rows()
        return torch.where(self.scenario.dropped(gen)[:, None], previous, ctrl)


def physics_draws(task: TaskSpec, n: int, rng: np.random.Generator
                  ) -> tuple[Courses | None, np.ndarray | None]:
    """The physics' draws for n reset robots, in stream order: the stairs courses (a
    stairs task; None: flat), then the trunk CoM offsets [n, 3] m (None: no offset)."""
    stairs = task.terrain.stairs if task.terrain.kind == "stairs" else None
    courses = sample_courses(stairs, n, rng) if stairs is not None else None
    c = task.randomization.com_offset_max  # m per axis
    offset = rng.uniform(-c, c, size=(n, 3)) if c > 0 else None
    return courses, offset


def set_friction(sim, friction: float) -> None:
    """Give every geom (ground, steps, feet, trunk) of `sim` (an engine: BatchedSim or a
    Physics) the task's sliding friction.

    MuJoCo takes the larger of the two geoms' coefficients, so all of them are set. The
    model's own value (0.8, the paper's) needs no write; another value is written into
    every robot's copy of `geom_friction` (a per-robot model field of the batch).
    """
    model_friction = sim.model.geom_friction[:, 0]
    if np.allclose(model_friction, friction):
        return
    per_robot = sim.per_robot_model_field("geom_friction")  # [N, ngeom, 3]
    per_robot[:, :, 0] = friction


class Scenario:
    """The episode schedule of N robots (velocity profile, pushes), and its value at a
    given time. Times in s, forces in N (world frame)."""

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
    def _rand(self, shape, gen) -> torch.Tensor:
        """Uniform [0, 1) from a torch Generator (scheme 1) or keyed rows (scheme 2)."""
        if isinstance(gen, torch.Generator):
            return torch.rand(shape, generator=gen, device=self.device)
        return gen.rand(shape, self.device)

    def _uniform(self, lo: float, hi: float, shape, gen) -> torch.Tensor:
        return lo + (hi - lo) * self._rand(shape, gen)

    def sample(self, mask: torch.Tensor, gen) -> None:
        """Draw a new episode for the robots where `mask` ([N] bool) is set."""
        n, k = self.num_envs, self.push_start.shape[1]
        vel, push = self.task.velocity, self.task.pushes
        new = {
            "v_max": self._uniform(vel.v_max.min, vel.v_max.max, n, gen),
            "t_up": self._uniform(vel.ramp_up.min, vel.ramp_up.max, n, gen),
            "t_hold": self._uniform(vel.hold.min, vel.hold.max, n, gen),
            "t_down": self._uniform(vel.ramp_down.min, vel.ramp_down.max, n, gen),
        }
        count = (torch.randint(push.count[0], push.count[1] + 1, (n, 1), generator=gen,
                               device=self.device) if isinstance(gen, torch.Generator) else
                 gen.randint(push.count[0], push.count[1] + 1, (n, 1), self.device))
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
        return self._rand(self.num_envs, gen) < p
