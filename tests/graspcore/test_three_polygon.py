"""Exact minima of μ* > 0 on polygons (graspcore.three.polygon; MATH.md, "Minima on a polygon"):
no count, value or extent depends on the grid."""

from __future__ import annotations

import math

import numpy as np
import pytest

from graspcore.path import Path
from graspcore.three import mu_star_at, three_seeds, trace_spacing
from graspcore.three.polygon import polygon_faces, polygon_minima

SQRT3 = math.sqrt(3.0)


def _rectangle(w: float = 0.08, h: float = 0.04):
    return Path.polygon([[0, 0], [w, 0], [w, h], [0, h]]).to_contour()


def _minima(seeds):
    return [(sd.kind, sd.s, sd.mu_star, sd.extent) for sd in seeds if sd.mu_star > 0]


@pytest.mark.parametrize(("d", "grids"), [(0.010, (16, 32, 64)), (0.020, (16, 32))])
def test_rectangle_minima_do_not_depend_on_the_grid(d: float, grids: tuple[int, ...]) -> None:
    """80 × 40 mm: the grid search gave 5, 14 and 4 minima at grids 16, 32, 64 (d = 10 mm), the
    μ* = 1 plateaus cut at the vertices. Exactly there are none: every plateau is a terrace
    (MATH.md), and the μ* = 0 set is the four bands."""
    c = _rectangle()
    per = [three_seeds(c, d, n) for n in grids]
    for seeds in per:
        assert _minima(seeds) == []
        assert [sd.kind for sd in seeds] == ["band"] * 4


def test_rectangle_plateau_is_a_terrace_by_hand() -> None:
    """Thumb at a = 49.5 mm on the bottom, pair on the right face straddling the thumb's 45°
    mirror point (height 30.5 mm): μ* = 1, the span bound. Slid up until finger B passes the
    corner onto the top face at x_B, the thumb and B alone close as two fingers:
    μ* = |a − x_B| / H = (79.99 − 49.5) / 40 = 0.76225 at x_B = 79.99 mm."""
    c, d = _rectangle(), 0.01
    s2 = np.array([0.1092, 0.1149])  # pair centred at heights 29.2 and 34.9 mm on the right face
    assert mu_star_at(c, [0.0495] * 2, s2, d) == pytest.approx([1.0, 1.0], abs=1e-12)
    s2_past = 0.12 + 0.00001 - d / 2  # B at 0.01 mm past the top right corner
    assert mu_star_at(c, [0.0495], [s2_past], d)[0] == pytest.approx((0.07999 - 0.0495) / 0.04, rel=1e-9)


def test_equilateral_triangle_has_no_minimum_above_zero() -> None:
    """The 1/√3 band of MATH.md (thumb on the base, pair on the next side about its mirror
    point) is a plateau, not a minimum: it runs into lower μ* as the pair crosses the apex."""
    c = Path.polygon([[0, 0], [1, 0], [0.5, SQRT3 / 2]]).to_contour()
    d = 0.1
    assert polygon_minima(c, polygon_faces(c), d) == []  # type: ignore[arg-type]
    assert mu_star_at(c, [0.5], [1.5], d)[0] == pytest.approx(1 / SQRT3, abs=1e-12)


def test_trapezoid_minima_are_local_minima_and_grid_free() -> None:
    """A trapezoid has minima with μ* > 0: each one's μ* is not undercut by 3000 random grasps
    within 1e-3 L of it, and three_seeds reports the same ones at grids 16 and 24."""
    c = Path.polygon([[0, 0], [0.08, 0], [0.06, 0.03], [0.01, 0.04]]).to_contour()
    L, d = c.perimeter, 0.04 * c.perimeter
    found = polygon_minima(c, polygon_faces(c), d)  # type: ignore[arg-type]
    assert len(found) == 4 and sum(m.plateau for m in found) == 1
    rng = np.random.default_rng(5)
    for m in found:
        x = (np.array(m.s) + rng.uniform(-1e-3, 1e-3, (3000, 2)) * L) % L
        assert mu_star_at(c, x[:, 0], x[:, 1], d).min() >= m.mu_star * (1 - 1e-9)
    plateau = next(m for m in found if m.plateau)
    assert mu_star_at(c, [plateau.s[0]], [plateau.s[1]], d)[0] == pytest.approx(plateau.mu_star, rel=1e-12)
    a, b = (_minima(three_seeds(c, d, n)) for n in (16, 24))
    assert a == b and len(a) == 4
    assert [x[2] for x in a] == sorted(x[2] for x in a)


def test_rectangle_bands_are_exact_and_the_trace_does_not_depend_on_the_grid() -> None:
    """The four bands |a − b| < d/2 in closed form, even 2.5 mm wide against grid 16's 15 mm
    cells (the grid found none there): each at its centre, shares 1/2, 1/4, 1/4, its extent
    the band's corners. The trace from d = 0: the four antipodal face pairs (both ways round)
    continue as the bands, the four corner diagonals end at 0; the same at grids 16 and 24."""
    c = _rectangle()
    seeds = three_seeds(c, 0.005, 16)
    assert [sd.kind for sd in seeds] == ["band"] * 4
    centres = {(0.04, 0.16), (0.16, 0.04), (0.1, 0.22), (0.22, 0.1)}
    assert {tuple(round(x, 12) for x in sd.s) for sd in seeds} == centres
    assert all(sd.margin == pytest.approx(0.25, abs=1e-12) and sd.mu_star == 0 for sd in seeds)
    bottom = next(sd for sd in seeds if round(sd.s[0], 12) == 0.04)
    # thumb on the bottom (s1 = x), pair on the top (s2 = 0.2 − x_pair): |s1 + s2 − 0.2| < d/2
    assert np.allclose(bottom.extent, [(0.0, 0.1975), (0.005, 0.1975), (0.075, 0.1225), (0.08, 0.1225)], atol=1e-15)
    traces = [trace_spacing(c, [0.0, 0.005, 0.02], n) for n in (16, 24)]
    for tr in traces:
        assert [len(step) for step in tr.seeds] == [8, 4, 4]
        assert sorted(len(br) for br in tr.branches) == [1, 1, 1, 1, 3, 3, 3, 3]
    assert traces[0].branches == traces[1].branches
