"""Contour: basis, arc length, differential geometry, orientation, validation, fitting."""

from __future__ import annotations

import numpy as np
import pytest

from graspcore.contour import Contour, _piece_matrix, fit_points
from graspcore.errors import ContourError
from tests.conftest import ELLIPSE_A, ELLIPSE_B, ellipse_contour, star_contour


@pytest.mark.parametrize("k", [3, 4, 5, 7])
def test_basis_is_a_partition_of_unity(k: int) -> None:
    t = np.linspace(0, 1, 11)
    weights = (t[:, None] ** np.arange(k + 1)) @ _piece_matrix(k).T
    np.testing.assert_allclose(weights.sum(axis=1), 1.0, atol=1e-14)
    assert np.all(weights >= -1e-14)


def test_cubic_basis_matches_textbook() -> None:
    np.testing.assert_allclose(
        _piece_matrix(3) * 6, [[1, -3, 3, -1], [4, 0, -6, 3], [1, 3, 3, -3], [0, 0, 0, 1]], atol=1e-14
    )


def test_ellipse_perimeter_area_and_curvature(ellipse: Contour) -> None:
    a, b = ELLIPSE_A, ELLIPSE_B
    h = ((a - b) / (a + b)) ** 2
    ramanujan = np.pi * (a + b) * (1 + 3 * h / (10 + np.sqrt(4 - 3 * h)))
    assert ellipse.perimeter == pytest.approx(ramanujan, rel=1e-7)
    assert ellipse.signed_area == pytest.approx(np.pi * a * b, rel=1e-7)
    # fits start at the lowest-leftmost sample and run counter-clockwise
    fr = ellipse.frame(np.array([0.0, 0.25]))
    np.testing.assert_allclose(fr.r, [[-a, 0], [0, -b]], atol=1e-7)
    np.testing.assert_allclose(fr.n, [[-1, 0], [0, -1]], atol=1e-6)
    np.testing.assert_allclose(fr.kappa, [a / b**2, b / a**2], rtol=5e-3)


def test_arc_length_round_trip_and_consistency() -> None:
    c = star_contour(3)
    u = np.random.default_rng(0).random(200)
    np.testing.assert_allclose(c.u_of_s(c.s_of_u(u)), u, atol=1e-13)
    # arc length against a very fine polyline
    uu = np.linspace(0, 1, 400001)
    pts = c.point(uu)
    poly = np.hypot(*np.diff(pts, axis=0).T).sum()
    assert c.perimeter == pytest.approx(poly, rel=1e-9)
    # ds/du equals the speed
    h = 1e-6
    ds = (c.s_of_u(u + h) - c.s_of_u(u - h)) / (2 * h)
    ok = (u > 2 * h) & (u < 1 - 2 * h)
    np.testing.assert_allclose(ds[ok], c.frame(u[ok]).speed, rtol=1e-7)


def test_curvature_and_its_derivative_match_finite_differences() -> None:
    c = star_contour(5)
    s = np.linspace(0.01, 0.99, 37) * c.perimeter
    h = 1e-5 * c.perimeter

    def angle(ss: np.ndarray) -> np.ndarray:
        t = c.frame(c.u_of_s(ss)).t
        return np.unwrap(np.arctan2(t[:, 1], t[:, 0]))

    fr = c.frame(c.u_of_s(s))
    kappa_fd = (angle(s + h) - angle(s - h)) / (2 * h)
    np.testing.assert_allclose(fr.kappa, kappa_fd, rtol=1e-5, atol=1e-4)
    dk_fd = (c.frame(c.u_of_s(s + h)).kappa - c.frame(c.u_of_s(s - h)).kappa) / (2 * h)
    # dκ/ds jumps at knots (C² cubic): compare away from them
    x = c.u_of_s(s) * c.n_control
    away = np.abs(x - np.round(x)) > 0.01
    np.testing.assert_allclose(fr.dkappa[away], dk_fd[away], rtol=1e-4, atol=1e-2)


def test_normal_is_outward_and_convex_curvature_positive(ellipse: Contour) -> None:
    fr = ellipse.frame(np.linspace(0, 1, 50, endpoint=False))
    assert np.all(np.einsum("ij,ij->i", fr.r, fr.n) > 0)  # centred ellipse: normal points away
    assert np.all(fr.kappa > 0)


def test_clockwise_input_is_reversed() -> None:
    ccw = star_contour(1)
    cw = Contour.from_control_points(ccw.control_points[::-1])
    assert cw.input_was_clockwise and not ccw.input_was_clockwise
    assert cw.signed_area == pytest.approx(ccw.signed_area, rel=1e-14)
    np.testing.assert_allclose(cw.control_points, ccw.control_points)


@pytest.mark.parametrize(
    ("points", "message"),
    [
        ([[0, 0], [1, 0], [0, 1]], "at least 4"),
        ([[0, 0], [1, 0], [np.nan, 1], [0, 1]], "not a finite"),
        ([[0, 0], [1, 0], [1, 0], [1, 1], [0, 1]], "coincide"),
        ([[0, 0], [1, 0], [2, 0], [3, 0]], "no area"),
        ([[0, 0], [1, 1], [2, 0], [2, 1], [1, 0], [0, 1]] * 1, "crosses itself"),
        ("abc", "array"),
    ],
)
def test_validation_errors(points: object, message: str) -> None:
    with pytest.raises(ContourError, match=message):
        Contour.from_control_points(points)  # type: ignore[arg-type]


def test_self_intersection_reports_where() -> None:
    t = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    eight = np.c_[np.sin(t), np.sin(t) * np.cos(t)]  # figure of eight through the origin
    with pytest.raises(ContourError) as info:
        Contour.from_control_points(eight)
    assert info.value.where is not None
    x, y = info.value.where
    assert np.hypot(x, y) < 0.05


def test_fit_of_dense_clockwise_samples() -> None:
    t = np.linspace(0, 2 * np.pi, 3000, endpoint=False)[::-1]
    pts = np.c_[ELLIPSE_A * np.cos(t), ELLIPSE_B * np.sin(t)]
    fit = fit_points(pts)
    assert fit.contour.input_was_clockwise
    assert fit.max_error < 1e-4 * fit.contour.size
    np.testing.assert_allclose(fit.contour.point(fit.u), pts, atol=2 * fit.max_error)


def test_inflections_and_hull_of_a_bean() -> None:
    t = np.linspace(0, 2 * np.pi, 2000, endpoint=False)
    r = 0.05 * (1 + 0.35 * np.cos(2 * t)) * (1 - 0.0) + 0.012 * np.sin(t)
    pts = np.c_[r * np.cos(t), 0.6 * r * np.sin(t) - 0.02 * np.cos(2 * t)]
    c = fit_points(pts, n_control=40).contour
    infl = c.inflections()
    kappa = c.frame(infl).kappa
    assert infl.size % 2 == 0 and infl.size >= 2
    np.testing.assert_allclose(kappa, 0, atol=1e-9)
    # concave points are never on the hull; the extreme point in x always is
    concave = c.frame(np.linspace(0, 1, 400, endpoint=False)).kappa < 0
    on = c.on_hull(np.linspace(0, 1, 400, endpoint=False))
    assert not np.any(on & concave)
    _, u_max = c.support(np.array([[1.0, 0.0]]))
    assert c.on_hull(u_max).all()


def test_support_is_exact() -> None:
    c = ellipse_contour()
    theta = np.linspace(0, np.pi, 7)
    e = np.c_[np.cos(theta), np.sin(theta)]
    h, _ = c.support(e)
    np.testing.assert_allclose(h, np.hypot(ELLIPSE_A * e[:, 0], ELLIPSE_B * e[:, 1]), rtol=1e-6)
