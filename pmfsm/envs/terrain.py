"""Flat ground and random stairs courses (paper Fig. "testenv"), as per-robot box geometry.

A course runs along +x from the robot's start (x = 0): a flat run-up of `flat_before` m on
the floor, a zone of random steps up and down (`zone_length` m at most: treads uniform in
[min_tread, max_tread], each step's height differs from its neighbour's by at most
`max_rise`, the first from the floor's), then one flat box at the last step's height from
the zone's end to the course's end at `flat_before + zone_length + flat_after`. Heights
are a random walk reflected at the floor (never below it). Every step spans the full
`width` (centred on y = 0).

The course is the task's `StairsSpec` (`envs/*.yaml`, `terrain.stairs`). Geometry:
each robot's model holds `num_boxes(spec)` boxes in one static body (`pmfsm.envs.robot`);
`sample_courses` draws the courses of the robots being reset (vectorised over robots, a
loop over the few dozen steps), and `box_geometry` turns them into box centres and
half-sizes that `pmfsm.envs.sim` writes into the per-robot model fields. Unused boxes are
parked far below the floor. A box reaches from `BOX_BOTTOM` below the floor up to its
step's height, so a foot never finds a gap between the floor and a step.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pmfsm.envs.task import StairsSpec  # the course's fields, bounds and length

BOX_BOTTOM = -0.1  # m: bottom face of every stairs box (below the floor plane at z = 0)
HIDDEN_Z = -10.0  # m: centre height of an unused box


def max_zone_steps(spec: StairsSpec) -> int:
    """The most steps a zone can hold (all treads at min_tread)."""
    return int(math.floor(spec.zone_length / spec.min_tread + 1e-9))


def num_boxes(spec: StairsSpec) -> int:
    """Boxes each model needs: the zone's steps plus the final flat."""
    return max_zone_steps(spec) + 1


@dataclass
class Courses:
    """Per-robot stairs, numpy, batch first. Box j of robot i covers x in [x0, x1] at height
    `height` when `active[i, j]`; the last active box of a robot is its final flat."""

    x0: np.ndarray  # [N, B] m
    x1: np.ndarray  # [N, B] m
    height: np.ndarray  # [N, B] m, top face above the floor
    active: np.ndarray  # [N, B] bool

    @classmethod
    def flat(cls, num_envs: int, num_boxes: int) -> "Courses":
        z = np.zeros((num_envs, num_boxes))
        return cls(x0=z.copy(), x1=z.copy(), height=z.copy(), active=np.zeros_like(z, dtype=bool))

    def assign(self, mask: np.ndarray, other: "Courses") -> None:
        """Overwrite the rows of `mask` with `other` (which has mask.sum() rows)."""
        self.x0[mask], self.x1[mask] = other.x0, other.x1
        self.height[mask], self.active[mask] = other.height, other.active

    def height_at(self, x: np.ndarray) -> np.ndarray:
        """Terrain height (m) under x [N] or [N, M] (floor = 0 outside every box)."""
        x = np.asarray(x, dtype=float)
        squeeze = x.ndim == 1
        xq = x[:, :, None] if not squeeze else x[:, None, None]  # [N, M, 1]
        inside = self.active[:, None, :] & (xq >= self.x0[:, None, :]) & (xq < self.x1[:, None, :])
        h = np.where(inside, self.height[:, None, :], 0.0).max(axis=-1, initial=0.0)
        return h[:, 0] if squeeze else h


def sample_courses(spec: StairsSpec, n: int, rng: np.random.Generator) -> Courses:
    """Draw `n` random courses (vectorised over robots)."""
    k_max = max_zone_steps(spec)
    treads = rng.uniform(spec.min_tread, spec.max_tread, size=(n, k_max))
    rises = rng.uniform(-spec.max_rise, spec.max_rise, size=(n, k_max))
    ends = np.cumsum(treads, axis=1)
    in_zone = ends <= spec.zone_length + 1e-12  # [n, k_max]; a prefix of each row
    starts = ends - treads
    heights = np.empty((n, k_max))
    h = np.zeros(n)
    for k in range(k_max):  # reflected random walk: |h + rise| stays within max_rise of h
        h = np.abs(h + rises[:, k])
        heights[:, k] = h
    num_steps = in_zone.sum(axis=1)  # [n]
    # the zone ends where its last step ends, at that step's height (floor if no step fits)
    pick = num_steps[:, None]
    zone_end = np.take_along_axis(np.concatenate([np.zeros((n, 1)), ends], axis=1), pick, 1)[:, 0]
    last_h = np.take_along_axis(np.concatenate([np.zeros((n, 1)), heights], axis=1), pick, 1)[:, 0]
    x0 = np.concatenate([starts, zone_end[:, None]], axis=1) + spec.flat_before
    x1 = np.concatenate([ends + spec.flat_before, np.full((n, 1), spec.length)], axis=1)
    height = np.concatenate([heights, last_h[:, None]], axis=1)
    active = np.concatenate([in_zone, np.ones((n, 1), dtype=bool)], axis=1)
    # Inactive step slots: zero them so the arrays read cleanly in tests and evals.
    x0 = np.where(active, x0, 0.0)
    x1 = np.where(active, x1, 0.0)
    height = np.where(active, height, 0.0)
    return Courses(x0=x0, x1=x1, height=height, active=active)


def box_geometry(courses: Courses, width: float) -> tuple[np.ndarray, np.ndarray]:
    """Box centres [N, B, 3] and half-sizes [N, B, 3] (m) for the courses; inactive boxes
    are small cubes parked at HIDDEN_Z."""
    half_x = 0.5 * (courses.x1 - courses.x0)
    half_z = 0.5 * (courses.height - BOX_BOTTOM)
    centre = np.stack(
        [
            0.5 * (courses.x0 + courses.x1),
            np.zeros_like(half_x),
            BOX_BOTTOM + half_z,
        ],
        axis=-1,
    )
    size = np.stack([half_x, np.full_like(half_x, 0.5 * width), half_z], axis=-1)
    # unused slots: small cubes under the course's end, so that the boxes' bounding-volume
    # tree (built over slots in x order) stays tight around the active ones
    hidden = ~courses.active
    park_x = np.broadcast_to(courses.x1.max(axis=1, keepdims=True), hidden.shape)
    centre[..., 0] = np.where(hidden, park_x, centre[..., 0])
    centre[..., 2] = np.where(hidden, HIDDEN_Z, centre[..., 2])
    size[hidden] = (0.05, 0.05, 0.05)
    return centre, size
