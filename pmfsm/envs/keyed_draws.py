"""Scenario draws keyed by (scenario seed, robot, episode): scenario scheme 2.

Scheme 1 (Randomization's generators) draws every quantity as one batch for all N robots,
so robot k's scenario depends on N: an eval of 10 episodes and one of 20 shared none. Here
each number is a hash of its key instead (a counter-based stream, as Philox is, but on the
host in numpy uint64 so it is the same on every CPU and for every N):

    value = splitmix64-chain(seed, robot k, episode e of robot k, stream, call c, column j)

`c` counts the draws of one reset (or of one step, for the dropped steps) in the order the
sampler makes them, `j` the column of a [n, m] draw. Robot k's first episode after
`KeyedDraws(seed, N)` is therefore a function of (seed, k) alone. Batched: one numpy
expression per draw, no per-robot loop. Uniform floats take the top 53 bits (float64, the
physics' numpy draws) or 24 bits (float32, the schedule's torch draws), both exact.
"""
from __future__ import annotations

import numpy as np
import torch

SCENARIO_SCHEME = 2  # recorded in every eval JSON; a JSON without it is scheme 1
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1, _M2 = np.uint64(0xBF58476D1CE4E5B9), np.uint64(0x94D049BB133111EB)
PHYSICS, SCHEDULE, STEP = 1, 2, 3  # stream tags: a reset's physics and schedule draws, a step's


def mix(z: np.ndarray) -> np.ndarray:
    """splitmix64's output function on a uint64 array (wraps mod 2**64 by design)."""
    z = z + _GOLDEN
    z = (z ^ (z >> np.uint64(30))) * _M1
    z = (z ^ (z >> np.uint64(27))) * _M2
    return z ^ (z >> np.uint64(31))


class _Rows:
    """The draws of one reset for the robots `keys` [n] uint64 (their (seed, k, e) keys), in
    call order; `uniform` has numpy Generator.uniform's signature for sample_courses."""

    def __init__(self, keys: np.ndarray, tag: int):
        self.keys, self.tag, self.calls = keys, tag, 0

    def bits(self, cols: int) -> np.ndarray:
        """[n, cols] uint64: the next call's hashes."""
        call = mix(self.keys ^ np.uint64((self.tag << 48) | self.calls))  # [n]
        self.calls += 1
        return mix(call[:, None] ^ np.arange(cols, dtype=np.uint64)[None, :])

    def uniform(self, low: float, high: float, size) -> np.ndarray:
        """float64 uniform in [low, high) of shape (n,) or (n, m)."""
        shape = (size,) if np.isscalar(size) else tuple(size)
        u = (self.bits(int(np.prod(shape[1:], dtype=np.int64))) >> np.uint64(11)) * 2.0**-53
        return low + (high - low) * u.reshape(shape)

    def rand(self, shape, device) -> torch.Tensor:
        """float32 uniform in [0, 1) of shape (n,) or (n, m), on `device`."""
        shape = (shape,) if isinstance(shape, int) else tuple(shape)
        u = (self.bits(int(np.prod(shape[1:], dtype=np.int64))) >> np.uint64(40)) * 2.0**-24
        return torch.from_numpy(u.astype(np.float32).reshape(shape)).to(device)

    def randint(self, low: int, high: int, shape, device) -> torch.Tensor:
        """int64 in [low, high) (a span far below 2**40, so the modulo bias is < 1e-6)."""
        b = self.bits(int(np.prod(shape[1:], dtype=np.int64))).reshape(shape)
        return torch.from_numpy((b % np.uint64(high - low)).astype(np.int64) + low).to(device)


class KeyedDraws:
    """Per-robot keyed draws for N robots from `seed` (any integer 0..2**64 - 1)."""

    def __init__(self, seed: int, num_envs: int):
        robot = mix(mix(np.full(num_envs, seed, dtype=np.uint64)) ^ np.arange(num_envs,
                                                                              dtype=np.uint64))
        self.robot = robot  # [N] uint64: the (seed, k) key
        self.episode = np.full(num_envs, -1, dtype=np.int64)  # [N] episodes begun, minus 1
        self.step = np.zeros(num_envs, dtype=np.int64)  # [N] steps into the episode

    def begin(self, mask: np.ndarray) -> None:
        """A new episode for the robots where mask [N] bool is set."""
        self.episode[mask] += 1
        self.step[mask] = 0

    def _keys(self, extra: np.ndarray) -> np.ndarray:
        return mix(self.robot ^ mix(self.episode.astype(np.uint64) ^ (extra << np.uint64(32))))

    def reset_rows(self, tag: int, mask: np.ndarray | None = None) -> _Rows:
        """A reset's draws of stream `tag` (PHYSICS, SCHEDULE) for the robots in mask
        (None: all N, as the schedule draws them before masking)."""
        keys = self._keys(np.zeros(len(self.robot), dtype=np.uint64))
        return _Rows(keys if mask is None else keys[mask], tag)

    def step_rows(self) -> _Rows:
        """This step's draws for all N robots (then every robot's step count advances)."""
        rows = _Rows(self._keys(self.step.astype(np.uint64) + np.uint64(1)), STEP)
        self.step += 1
        return rows
