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


# ---------------------------------------------------------------------------- piecewise contours
def _stadium(length: float = 0.08, r: float = 0.02) -> Contour:
    import math

    from graspcore.pieces import arc_piece, line_piece

    rows = [line_piece((0, -r), (length, -r)), arc_piece((length, 0), r, -math.pi / 2, math.pi)]
    rows += [line_piece((length, r), (0, r)), arc_piece((0, 0), r, math.pi / 2, math.pi)]
    return Contour.from_pieces(np.array(rows))


def _polygon(vertices: list[tuple[float, float]]) -> Contour:
    from graspcore.pieces import line_piece

    v = np.asarray(vertices, dtype=np.float64)
    return Contour.from_pieces(np.array([line_piece(v[i], v[(i + 1) % len(v)]) for i in range(len(v))]))


def test_stadium_arc_length_and_area_are_exact() -> None:
    length, r = 0.08, 0.02
    c = _stadium(length, r)
    assert c.is_piecewise and c.n_pieces == 4 and c.n_control == 0 and len(c.corners) == 0
    assert c.perimeter == pytest.approx(2 * length + 2 * np.pi * r, rel=1e-15)
    assert c.signed_area == pytest.approx(2 * r * length + np.pi * r * r, rel=1e-15)
    # the joints sit at u = i / 4, at the exact arc lengths
    joints = np.cumsum([0.0, length, np.pi * r, length])
    np.testing.assert_allclose(c.s_of_u(np.arange(4) / 4), joints, rtol=0, atol=1e-17)
    # halfway along each piece
    np.testing.assert_allclose(c.s_of_u((np.arange(4) + 0.5) / 4), joints + 0.5 * np.diff(np.r_[joints, c.perimeter]),
                               rtol=1e-15)  # fmt: skip
    s = np.linspace(0, c.perimeter, 101, endpoint=False)
    np.testing.assert_allclose(c.s_of_u(c.u_of_s(s)), s, rtol=0, atol=1e-16)


def test_stadium_frames_lines_and_arcs() -> None:
    r = 0.02
    c = _stadium(0.08, r)
    fr = c.frame(np.array([0.1, 0.3, 0.6, 0.9]))
    np.testing.assert_array_equal(fr.kappa, [0.0, 1 / r, 0.0, 1 / r])
    np.testing.assert_array_equal(fr.dkappa, [0.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(fr.n[[0, 2]], [[0, -1], [0, 1]], atol=1e-16)
    # an opposite pair across the straight sides: a parallel grasp, S = 0, l = 2r
    from graspcore.grasp import evaluate_grasps

    g = evaluate_grasps(c, np.array([0.1]), np.array([0.65]))[0]
    assert g.feasible and g.length == pytest.approx(2 * r, rel=1e-14) and g.friction == pytest.approx(0.0, abs=1e-14)


def test_piecewise_contour_analyses() -> None:
    """The whole pipeline runs on lines and arcs (seed semantics on straight runs aside)."""
    from graspcore.analysis import analyze

    res = analyze(_stadium(), grid=64)
    assert res.seeds and all(np.isfinite(sd.grasp.friction) for sd in res.seeds)
    assert all(sd.on_hull for sd in res.seeds if sd.type == "1")


def test_polygon_corners_and_normal_cones() -> None:
    """An L-shape: five convex corners of +90° and one concave corner of -90°."""
    c = _polygon([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    cor = c.corners
    assert len(cor) == 6
    np.testing.assert_array_equal(cor.index, np.arange(6))
    np.testing.assert_allclose(cor.u, np.arange(6) / 6)
    np.testing.assert_allclose(cor.angle, np.pi / 2 * np.array([1, 1, 1, -1, 1, 1]), rtol=1e-15)
    np.testing.assert_allclose(cor.point, [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)], atol=1e-16)
    # the normal cone at (2, 0): the bottom edge's normal, then the right edge's
    np.testing.assert_allclose(cor.normals[1], [[0, -1], [1, 0]], atol=1e-16)
    # the concave corner (1, 1): from the top of the lower arm (normal +y) to the inner side (+x)
    np.testing.assert_allclose(cor.normals[3], [[0, 1], [1, 0]], atol=1e-16)
    assert c.perimeter == pytest.approx(8.0, rel=1e-15) and c.signed_area == pytest.approx(3.0, rel=1e-15)
    fr = c.frame(np.array([1 / 12]))
    assert fr.kappa[0] == 0.0 and fr.speed[0] == pytest.approx(12.0)


def test_clockwise_table_is_reversed() -> None:
    cw = _polygon([(0, 0), (0, 1), (1, 1), (1, 0)])
    assert cw.input_was_clockwise and cw.signed_area == pytest.approx(1.0, rel=1e-15)
    assert np.all(cw.corners.angle > 0)
    arc = _stadium().pieces[1:2].copy()
    from graspcore.pieces import reversed_pieces

    back = reversed_pieces(reversed_pieces(_stadium().pieces))
    np.testing.assert_allclose(back, _stadium().pieces, atol=1e-17)
    assert arc[0, 5] > 0 and reversed_pieces(arc)[0, 5] < 0


def test_transformed_piecewise_contour() -> None:
    c = _stadium()
    moved = c.transformed(rotation=0.7, translation=(0.1, -0.2), scale=2.0)
    assert moved.is_piecewise and moved.perimeter == pytest.approx(2 * c.perimeter, rel=1e-14)
    rot = np.array([[np.cos(0.7), -np.sin(0.7)], [np.sin(0.7), np.cos(0.7)]])
    u = np.linspace(0, 1, 40, endpoint=False)
    np.testing.assert_allclose(moved.point(u), 2 * c.point(u) @ rot.T + [0.1, -0.2], atol=1e-15)


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda t: t.__setitem__((0, 2), np.nan), r"^piece 0 holds a value that is not a finite number"),
        (lambda t: t.__setitem__((1, 3), -0.01), r"^arc piece 1 has radius -0.01: it must be > 0"),
        (lambda t: t.__setitem__((2, 1), 0.001), r"^pieces 1 and 2 do not join: a gap of"),
        (lambda t: t.__setitem__((0, 0), 2.0), r"^piece 0 has an unknown kind 2"),
    ],
)
def test_bad_piece_tables_are_refused_in_one_line(mutate: object, message: str) -> None:
    tab = np.array(_stadium().pieces)
    mutate(tab)  # type: ignore[operator]
    with pytest.raises(ContourError, match=message) as info:
        Contour.from_pieces(tab)
    assert "\n" not in str(info.value)


def test_zero_length_piece_and_shape_are_refused() -> None:
    from graspcore.pieces import line_piece

    tab = np.array([line_piece((0, 0), (1, 0)), line_piece((1, 0), (1, 0)), line_piece((1, 0), (0, 1)),
                    line_piece((0, 1), (0, 0))])  # fmt: skip
    with pytest.raises(ContourError, match=r"^piece 1 has zero length$"):
        Contour.from_pieces(tab)
    with pytest.raises(ContourError, match=r"^a piece table must be an \(m, 14\) array"):
        Contour.from_pieces(np.zeros((3, 5)))
    with pytest.raises(ContourError, match=r"encloses no area"):
        Contour.from_pieces(np.array([line_piece((0, 0), (1, 0)), line_piece((1, 0), (0, 0))]))
