"""Parallel jaws on exact piecewise contours: the squeeze function (Goldberg 1993)."""

from __future__ import annotations

import math
from pathlib import Path as FilePath

import numpy as np
import pytest

from graspcore.formats import load_contour
from graspcore.jaws import exact_support, jaw_profile, squeeze_orientations
from graspcore.path import Path

RECT = [[0.0, 0.0], [0.08, 0.0], [0.08, 0.04], [0.0, 0.04]]
SAMPLES = FilePath(__file__).resolve().parents[2] / "samples"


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


def test_exact_support_of_cubic_pieces_is_the_densely_sampled_maximum() -> None:
    """On a B-spline (cubic pieces, whose support points are roots of a quadratic in closed
    form) h(e) is the maximum of e · r over the curve: no dense sample exceeds it, and the
    densest sample falls short by no more than its spacing allows."""
    th = np.linspace(0.0, 2 * np.pi, 997, endpoint=False)
    e = np.stack([np.cos(th), np.sin(th)], axis=1)
    for name in ("ellipse", "kidney", "star"):
        c = load_contour(SAMPLES / f"{name}.json")
        h, _, p = exact_support(c, e)
        dense = np.asarray(c.point(np.linspace(0.0, 1.0, 200_001)))
        h_dense = (e @ dense.T).max(axis=1)
        assert np.all(h >= h_dense - 1e-15), name
        assert np.all(h - h_dense < 1e-9), name
        assert np.allclose(np.einsum("ij,ij->i", e, p), h, rtol=0, atol=1e-15), name


def test_squeeze_orientations_of_an_ellipse_are_its_axes() -> None:
    """An ellipse's opening w(θ) is least across its minor axis (stable) and largest across its
    major axis (unstable), with widths 2b and 2a."""
    c = load_contour(SAMPLES / "ellipse.json")
    got = squeeze_orientations(c)
    assert [cls for _, _, cls in got].count("stable") == 1 and len(got) == 2
    (t_s, w_s, _), (t_u, w_u, _) = sorted(got, key=lambda r: r[2] != "stable")
    dense = np.asarray(c.point(np.linspace(0.0, 1.0, 20_001)))
    span = dense.max(axis=0) - dense.min(axis=0)
    assert w_s == pytest.approx(span.min(), rel=1e-6) and w_u == pytest.approx(span.max(), rel=1e-6)
    assert abs(math.remainder(t_s - t_u, math.pi)) == pytest.approx(math.pi / 2, abs=1e-6)


@pytest.mark.parametrize("name", ["plug", "star"])
def test_squeeze_orientations_of_a_bspline_are_the_extrema_of_the_exact_opening(name: str) -> None:
    """On B-splines (kinked minima where a plate rocks between two tips, smooth maxima) every
    orientation found is the extremum of the exact opening w(θ) = h(e) + h(-e) on 2,001 angles
    within ±1e-3 rad of it, to 1e-15 of the size; and every extremum of w on 7,200 angles
    (a 10x finer scan than the search's own) is within 1e-3 rad of one found."""
    c = load_contour(SAMPLES / f"{name}.json")
    got = squeeze_orientations(c)

    def width(th: np.ndarray) -> np.ndarray:
        e = np.stack([np.cos(th), np.sin(th)], axis=1)
        h, _, _ = exact_support(c, np.concatenate([e, -e]))
        return h[: th.size] + h[th.size :]

    tol = 1e-15 * c.size
    for t, w, cls in got:
        near = width(t + np.linspace(-1e-3, 1e-3, 2001))
        assert w == pytest.approx(float(width(np.array([t]))[0]), rel=0, abs=tol)
        assert (w <= near.min() + tol) if cls == "stable" else (w >= near.max() - tol), (t, cls)
    th = np.arange(7200) * (math.pi / 7200)
    ws = width(th)
    ext = th[((ws < np.roll(ws, 1)) & (ws < np.roll(ws, -1))) | ((ws > np.roll(ws, 1)) & (ws > np.roll(ws, -1)))]
    found = np.array([t for t, _, _ in got])
    for t in ext:
        assert np.min(np.abs(np.remainder(found - t + math.pi / 2, math.pi) - math.pi / 2)) < 1e-3, t
