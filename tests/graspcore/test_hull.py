"""graspcore._hull: the compiled monotone-chain hull against scipy's Qhull."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from graspcore._hull import convex_hull


def _signed_area(p: np.ndarray) -> float:
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


@pytest.mark.parametrize("seed", range(6))
def test_same_vertices_as_qhull_counter_clockwise(seed: int) -> None:
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(40 + 200 * seed, 2)) * rng.uniform(0.01, 10.0)
    idx = convex_hull(pts)
    ref = ConvexHull(pts)
    assert set(idx.tolist()) == set(ref.vertices.tolist())
    assert _signed_area(pts[idx]) > 0  # counter-clockwise
    assert _signed_area(pts[idx]) == pytest.approx(ref.volume, rel=1e-12)  # 2-D "volume" is the area
    lowest_left = np.lexsort((pts[:, 1], pts[:, 0]))[0]
    assert idx[0] == lowest_left


def test_points_on_edges_and_inside_are_not_vertices() -> None:
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    extra = np.array([[0.5, 0.0], [1.0, 0.5], [0.5, 0.5], [0.2, 0.7]])
    idx = convex_hull(np.vstack([extra, square]))
    assert sorted(idx.tolist()) == [4, 5, 6, 7]
    np.testing.assert_array_equal(np.vstack([extra, square])[idx], square)


def test_a_circle_keeps_every_point() -> None:
    t = np.linspace(0, 2 * np.pi, 257)[:-1]
    pts = np.c_[np.cos(t), np.sin(t)]
    idx = convex_hull(pts[::-1])
    assert len(idx) == 256 and _signed_area(pts[::-1][idx]) > 0
