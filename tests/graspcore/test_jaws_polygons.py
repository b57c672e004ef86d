"""Parallel jaws on exact piecewise contours: the squeeze function (Goldberg 1993)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from graspcore.jaws import exact_support, jaw_profile, squeeze_orientations
from graspcore.path import Path

RECT = [[0.0, 0.0], [0.08, 0.0], [0.08, 0.04], [0.0, 0.04]]


def test_rectangle_squeeze_function() -> None:
    got = squeeze_orientations(Path.polygon(RECT).to_contour())
    assert [k for _, _, k in got] == ["stable", "unstable", "stable", "unstable"]
    th = [t for t, _, _ in got]
    assert th == pytest.approx([0.0, math.atan2(0.04, 0.08), math.pi / 2, math.pi - math.atan2(0.04, 0.08)])
    assert [w for _, w, _ in got] == pytest.approx([0.08, math.hypot(0.08, 0.04), 0.04, math.hypot(0.08, 0.04)])


def test_pentagon_flush_edges_stable_diagonals_unstable() -> None:
    r = 0.03
    pent = Path.polygon([[r * math.cos(2 * math.pi * k / 5), r * math.sin(2 * math.pi * k / 5)] for k in range(5)])
    got = squeeze_orientations(pent.to_contour())
    stable = [w for _, w, k in got if k == "stable"]
    unstable = [w for _, w, k in got if k == "unstable"]
    assert len(stable) == 5 and len(unstable) == 5
    assert stable == pytest.approx([r * (1 + math.cos(math.pi / 5))] * 5, rel=1e-13)
    assert unstable == pytest.approx([2 * r * math.sin(2 * math.pi / 5)] * 5, rel=1e-13)


def test_slot_and_rounded_rectangle() -> None:
    slot = squeeze_orientations(Path.slot(0.05, 0.01).to_contour())
    assert [(round(t, 9), round(w, 12), k) for t, w, k in slot] == [
        (0.0, 0.07, "unstable"),
        (1.570796327, 0.02, "stable"),
    ]
    rr = squeeze_orientations(Path.rounded_polygon(RECT, 0.005).to_contour())
    assert [k for _, _, k in rr] == ["stable", "unstable", "stable", "unstable"]


def test_exact_support_and_profile_on_a_polygon() -> None:
    c = Path.polygon(RECT).to_contour()
    theta = np.linspace(0, 2 * np.pi, 37)
    e = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    h, _, p = exact_support(c, e)
    verts = np.array(RECT)
    assert np.allclose(h, np.max(e @ verts.T, axis=1), rtol=0, atol=1e-16)
    assert np.allclose(np.einsum("ij,ij->i", e, p), h, rtol=0, atol=1e-16)
    prof = jaw_profile(c, 180)
    assert prof.width.min() == pytest.approx(0.04) and prof.width.max() <= math.hypot(0.08, 0.04) + 1e-15
    assert prof.friction[0] == 0.0 and prof.friction[90] < 1e-15  # flush edges: the chord along e
