"""The compiled fixed-cost stages of the smooth analysis (``graspcore/_smooth_c.pyx``) against
the numpy code they replace: the same floats, bit for bit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from graspcore._hull import support
from graspcore.contour import Contour
from graspcore.formats import load_contour

SAMPLES = Path(__file__).resolve().parents[2] / "samples"


def _directions(seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    # random ones, the jaw profile's 1° steps and the support table's bin edges (ties and seams)
    th = np.concatenate(
        [rng.uniform(0.0, 2.0 * np.pi, 1000), np.arange(180) * (np.pi / 180), np.arange(1024) * (2 * np.pi / 1024)]
    )
    e = np.stack([np.cos(th), np.sin(th)], axis=1)
    return np.concatenate([e, -e, np.eye(2), -np.eye(2)])


@pytest.mark.parametrize("name", ["ellipse", "star", "kidney", "wedge"])
def test_compiled_support_is_the_numpy_support_bitwise(name: str) -> None:
    c = load_contour(SAMPLES / f"{name}.json")
    e = _directions()
    want = support(c._support_table, e)  # the numpy query
    got = c.support_points(e)  # the compiled one (a cubic B-spline, no arcs)
    for w, g in zip(want, got, strict=True):
        np.testing.assert_array_equal(g, w)
    # and it is the support: no dense sample lies beyond h(e)
    dense = np.asarray(c.dense_points)
    assert np.all(dense @ e.T <= got[0][None, :] + 1e-12 * c.size)


def test_compiled_support_of_a_quadratic_hodograph_and_a_flat_side() -> None:
    # a square-ish spline: straight spans (no interior extreme) beside bent ones
    pts = np.array([[0, 0], [1, 0], [2, 0], [3, 0], [3, 1], [3, 2], [2, 2.5], [0, 2], [-0.5, 1]]) * 0.01
    c = Contour.from_control_points(pts)
    e = _directions(1)
    want = support(c._support_table, e)
    got = c.support_points(e)
    for w, g in zip(want, got, strict=True):
        np.testing.assert_array_equal(g, w)
