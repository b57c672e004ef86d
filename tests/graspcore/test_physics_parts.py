"""Physics on every kind of part: exact mass properties of lines, arcs and B-splines, and trials
on the CAD catalogue (samples/cad)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from graspcore.contour import Contour
from graspcore.errors import ContourError
from graspcore.formats import load_contour
from graspcore.physics import contour_moments, polygon_moments
from graspcore.physics.mass import AreaMoments, pieces_moments
from graspcore.pieces import arc_piece, line_piece

CAD = "samples/cad"


def _dense_moments(c: Contour, n: int = 400_000) -> AreaMoments:
    """Shapely's polygon of a very dense sampling (area, centroid) and the polygon forms."""
    return polygon_moments(c.point(np.arange(n) / n))


def _assert_close(m: AreaMoments, ref: AreaMoments, size: float, rtol: float) -> None:
    """Each moment within ``rtol`` of its natural scale (A, A·size, A·size²)."""
    assert m.area == pytest.approx(ref.area, rel=rtol)
    np.testing.assert_allclose(m.first, ref.first, rtol=0, atol=rtol * ref.area * size)
    np.testing.assert_allclose(m.second, ref.second, rtol=0, atol=rtol * ref.area * size * size)


def test_hex_nut_area_is_the_hexagon_across_flats() -> None:
    c = load_contour(f"{CAD}/hex_nut.dxf")  # the bore is a hole the reader ignores
    m = contour_moments(c)
    flats = 0.019
    assert m.area == pytest.approx(math.sqrt(3) / 2 * flats**2, rel=1e-13)
    # a regular hexagon: polar moment 5√3/144 · (2a)⁴ ... with a the side, a = flats/√3
    a = flats / math.sqrt(3)
    cx, cy = m.centroid
    central = m.second[:2] - m.area * np.array([cx * cx, cy * cy])
    assert central.sum() == pytest.approx(5 * math.sqrt(3) / 8 * a**4, rel=1e-12)
    assert central[0] == pytest.approx(central[1], rel=1e-12)  # isotropic
    poly = shapely.Polygon(c.point(np.arange(6) / 6))
    np.testing.assert_allclose(m.centroid, [poly.centroid.x, poly.centroid.y], atol=1e-15)


def test_circle_and_slot_in_closed_form() -> None:
    r, length = 0.008, 0.04
    # the slot (stadium): π r² + 2 r L, centred
    slot = load_contour(f"{CAD}/slot.dxf")
    m = contour_moments(slot)
    assert m.area == pytest.approx(math.pi * r * r + 2 * r * length, rel=1e-13)
    circle = load_contour(f"{CAD}/circle.dxf")
    mc = contour_moments(circle)
    assert mc.area == pytest.approx(math.pi * 0.01**2, rel=1e-13)
    cx, cy = mc.centroid
    # ∫x² dA about the centre of a disc: π r⁴ / 4
    assert mc.second[0] - mc.area * cx * cx == pytest.approx(math.pi * 0.01**4 / 4, rel=1e-12)
    assert mc.second[2] - mc.area * cx * cy == pytest.approx(0.0, abs=1e-13 * 0.01**4)


def test_an_off_centre_quarter_disc_in_closed_form() -> None:
    """A quarter disc of radius R at (x0, y0): two lines and one arc of 90°."""
    rad, x0, y0 = 0.02, 0.013, -0.007
    tab = np.array(
        [
            line_piece((x0, y0), (x0 + rad, y0)),
            arc_piece((x0, y0), rad, 0.0, math.pi / 2),
            line_piece((x0, y0 + rad), (x0, y0)),
        ]
    )
    m = pieces_moments(Contour.from_pieces(tab).pieces)
    area = math.pi * rad * rad / 4
    xbar = 4 * rad / (3 * math.pi)
    assert m.area == pytest.approx(area, rel=1e-14)
    np.testing.assert_allclose(m.centroid, [x0 + xbar, y0 + xbar], rtol=1e-13)
    # about the corner: ∫x² dA = ∫y² dA = π R⁴ / 16, ∫xy dA = R⁴ / 8; then shift to the origin
    ixx = math.pi * rad**4 / 16 + 2 * x0 * xbar * area + x0 * x0 * area
    iyy = math.pi * rad**4 / 16 + 2 * y0 * xbar * area + y0 * y0 * area
    ixy = rad**4 / 8 + (x0 * xbar + y0 * xbar) * area + x0 * y0 * area
    np.testing.assert_allclose(m.second, [ixx, iyy, ixy], rtol=1e-12)


@pytest.mark.parametrize("name", ["l_bracket.dxf", "gear20.dxf", "keyhole.dxf", "rounded_rect.svg", "noisy_rect.csv"])
def test_parts_against_a_dense_polygon(name: str) -> None:
    c = load_contour(f"{CAD}/{name}")
    m = contour_moments(c)
    ref = _dense_moments(c)
    _assert_close(m, ref, c.size, 1e-6)
    poly = shapely.Polygon(c.point(np.arange(100_000) / 100_000))
    assert m.area == pytest.approx(poly.area, rel=1e-6)
    np.testing.assert_allclose(m.centroid, [poly.centroid.x, poly.centroid.y], atol=1e-6 * c.size)


def _old_bspline_moments(c: Contour) -> AreaMoments:
    """The former B-spline path: 16-point Gauss–Legendre per control-point segment."""
    n = c.n_control
    x, w = np.polynomial.legendre.leggauss(16)
    t, w = 0.5 * (x + 1.0), 0.5 * w
    u = (np.arange(n)[:, None] + t[None, :]).ravel() / n
    r, r1 = c.derivatives(u, order=1)
    ww = np.tile(w, n) / n
    x, y = r[:, 0], r[:, 1]
    dx, dy = r1[:, 0] * ww, r1[:, 1] * ww
    return AreaMoments(
        area=0.5 * float(np.sum(x * dy - y * dx)),
        first=np.array([0.5 * np.sum(x * x * dy), -0.5 * np.sum(y * y * dx)]),
        second=np.array([np.sum(x**3 * dy) / 3.0, -np.sum(y**3 * dx) / 3.0, 0.5 * np.sum(x * x * y * dy)]),
    )


@pytest.mark.parametrize("name", ["star.json", "kidney.json", "ellipse.json"])
def test_bsplines_unchanged(name: str) -> None:
    c = load_contour(f"samples/{name}")
    _assert_close(contour_moments(c), _old_bspline_moments(c), c.size, 1e-13)


def test_degree_seven_bspline_against_dense_polygon() -> None:
    t = np.arange(24) * 2 * np.pi / 24
    c = Contour.from_control_points(np.c_[0.03 * np.cos(t), 0.02 * np.sin(t) + 0.004 * np.cos(3 * t)], degree=7)
    _assert_close(contour_moments(c), _dense_moments(c), c.size, 1e-9)
    _assert_close(contour_moments(c), _old_bspline_moments(c), c.size, 1e-13)


def test_a_clockwise_table_is_refused() -> None:
    tab = np.array([line_piece((0, 0), (0, 1)), line_piece((0, 1), (1, 0)), line_piece((1, 0), (0, 0))])
    with pytest.raises(ContourError, match="positive area"):
        pieces_moments(tab)
