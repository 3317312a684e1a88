"""The stairs boxes' bounding volumes written at reset are exactly the unions of the boxes
under each tree node, as the masked min/max over every (node, box) pair computes them."""
from __future__ import annotations

import numpy as np

from pmfsm.envs.sim import node_ranges
from pmfsm.envs.terrain import sample_courses


def masked_bounds(members: np.ndarray, lo: np.ndarray, hi: np.ndarray):
    """The reference: min/max over a [n, M, K, 3] broadcast masked by members [M, K]."""
    mask = members[None, :, :, None]
    return (np.where(mask, lo[:, None], np.inf).min(axis=2),
            np.where(mask, hi[:, None], -np.inf).max(axis=2))


def test_node_ranges_reduce_to_the_masked_min_max():
    rng = np.random.default_rng(0)
    members = rng.random((9, 14)) < 0.3
    members[np.arange(9), rng.integers(0, 14, 9)] = True  # every node holds a box
    lo, hi = rng.normal(size=(2, 5, 14, 3))
    gather, starts = node_ranges(members)
    expected_lo, expected_hi = masked_bounds(members, lo, hi)
    np.testing.assert_array_equal(np.minimum.reduceat(lo[:, gather], starts, axis=1), expected_lo)
    np.testing.assert_array_equal(np.maximum.reduceat(hi[:, gather], starts, axis=1), expected_hi)


def test_reset_writes_the_union_of_each_nodes_boxes(stairs_sim):
    sim = stairs_sim
    sim.reset(np.array([True, False, True, True]), sample_courses(sim.terrain, 3, np.random.default_rng(4)))
    geoms, nodes = sim.index.step_geom_ids, sim.index.step_bvh_nodes
    centre = sim.per_robot_model_field("geom_pos")[:, geoms]  # [N, K, 3] m, world
    size = sim.per_robot_model_field("geom_size")[:, geoms]  # [N, K, 3] half-sizes
    lo, hi = masked_bounds(sim.index.step_bvh_members, centre - size, centre + size)
    aabb = sim.per_robot_model_field("bvh_aabb")[:, nodes]  # [N, M, 6] centre, half-size
    # to the last bits: MuJoCo 4.2 leaves the half-sizes 1 ulp (~1e-15 m) off 0.5 (hi - lo),
    # 4.1 left them exact; a box that missed a step would be off by centimetres
    np.testing.assert_allclose(aabb[..., :3], 0.5 * (lo + hi), rtol=0, atol=1e-12)
    np.testing.assert_allclose(aabb[..., 3:], 0.5 * (hi - lo), rtol=0, atol=1e-12)
    assert len(nodes) > 1 and np.any(aabb[..., 3:] > 1.0)  # a real tree over a real course
