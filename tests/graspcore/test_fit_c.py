"""The compiled loops of sampled-point fitting (graspcore._fit_c) against their definitions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import sparse
from scipy.sparse import linalg as splinalg

from graspcore import _fit_c
from graspcore import _outline_refine as refine
from graspcore.contour import (
    Contour,
    _basis_rows,
    _control_polygon_spline_area,
    _periodic_second_difference,
    _spline_fit,
    fit_points,
)
from graspcore.formats import _fast_rows, parse_contour
from graspcore.outline_fit import _primitive
from graspcore.path import Arc, Line, Path
from graspcore.pieces import _piece_matrix


def _ellipse_samples(m: int, noise: float, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    th = np.sort(rng.uniform(0.0, 2 * np.pi, m))
    pts = np.c_[np.cos(th), 0.6 * np.sin(th)] + rng.normal(0.0, noise, (m, 2))
    return np.ascontiguousarray(pts), th / (2 * np.pi)


def _sparse_solution(u: np.ndarray, pts: np.ndarray, n: int, k: int, smoothing: float) -> np.ndarray:
    """The normal equations as scipy's sparse LU solved them before the band."""
    m = pts.shape[0]
    cols, w = _basis_rows(u, n, k)
    a = sparse.csr_matrix((w.ravel(), (np.repeat(np.arange(m), k + 1), cols.ravel())), shape=(m, n))
    reg = sparse.identity(n, format="csc") * 1e-14 * (m * (k + 1) / n)
    if smoothing:
        d2 = _periodic_second_difference(n)
        reg = smoothing * (m / n) * (d2.T @ d2) + reg
    return splinalg.splu((a.T @ a + reg).tocsc()).solve(np.asarray(a.T @ pts))


@pytest.mark.parametrize("k", [3, 5])
@pytest.mark.parametrize("n", [None, 12, 64, 512])
@pytest.mark.parametrize("smoothing", [0.0, 0.3])
def test_banded_least_squares_equals_sparse_lu(k: int, n: int | None, smoothing: float) -> None:
    pts, u = _ellipse_samples(1500, 1e-3)
    n = 2 * k + 2 if n is None else n  # the smallest band that does not wrap onto itself
    mat = np.ascontiguousarray(_piece_matrix(k))
    m = pts.shape[0]
    got = _fit_c.lsq_control_points(u, pts, n, mat, 1e-14 * (m * (k + 1) / n), smoothing * (m / n))
    ref = _sparse_solution(u, pts, n, k, smoothing)
    assert got.shape == (n, 2)
    assert np.max(np.abs(got - ref)) < 2e-13


def test_banded_least_squares_needs_a_band_that_does_not_wrap() -> None:
    pts, u = _ellipse_samples(100, 0.0)
    with pytest.raises(ValueError):
        _fit_c.lsq_control_points(u, pts, 7, np.ascontiguousarray(_piece_matrix(3)), 1e-14, 0.0)


def test_projection_reaches_closest_points() -> None:
    pts, u = _ellipse_samples(800, 1e-3)
    mat = np.ascontiguousarray(_piece_matrix(3))
    ctrl = _fit_c.lsq_control_points(u, pts, 32, mat, 1e-14, 0.0)
    contour = Contour.from_control_points(ctrl)
    uu = _fit_c.project(ctrl, mat, pts, u)
    r, r1 = contour.derivatives(uu, order=1)
    # the residual is normal to the curve at the closest point: a Newton step of below 1e-13
    step = np.einsum("ij,ij->i", r - pts, r1) / np.einsum("ij,ij->i", r1, r1)
    assert np.max(np.abs(step)) < 1e-13
    dist = _fit_c.distances(ctrl, mat, pts, uu)
    np.testing.assert_allclose(dist, np.hypot(*(r - pts).T), rtol=0, atol=1e-15)
    assert np.all((uu >= 0) & (uu < 1))


def test_dense_samples_and_area_are_the_contours() -> None:
    pts, u = _ellipse_samples(400, 0.0)
    mat = np.ascontiguousarray(_piece_matrix(3))
    ctrl = _fit_c.lsq_control_points(u, pts, 24, mat, 1e-14, 0.0)
    contour = Contour.from_control_points(ctrl)
    dense, speed = _fit_c.dense_samples(ctrl, mat, 32)
    np.testing.assert_allclose(dense, contour.dense_points, rtol=0, atol=1e-15)
    np.testing.assert_allclose(speed, contour.dense_frames[:, 5], rtol=1e-14)
    # the ellipse of semi-axes 1 and 0.6: area 0.6 π, to the fit's accuracy
    area = _fit_c.spline_area(ctrl, mat)
    assert area == pytest.approx(_control_polygon_spline_area(ctrl, 3), rel=1e-14)
    assert area == pytest.approx(0.6 * math.pi, rel=1e-4)


def test_control_stats() -> None:
    ctrl = np.ascontiguousarray([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0], [-1.0, 4.0]])
    finite, size, far, gap = _fit_c.control_stats(ctrl)
    assert finite and size == 5.656854249492381 and far == 4.0 and gap == 3.0
    ctrl[1, 0] = math.nan
    assert not _fit_c.control_stats(ctrl)[0]


def test_primitive_line_arc_or_none() -> None:
    t = np.linspace(0.0, 1.0, 21)
    line = np.c_[2.0 * t, 1.0 + t]
    assert isinstance(_primitive(line, 1e-9, False), Line)
    th = np.linspace(0.2, 1.4, 30)
    arc_pts = np.c_[1.0 + 2.0 * np.cos(th), -1.0 + 2.0 * np.sin(th)]
    arc = _primitive(arc_pts, 1e-9, False)
    assert isinstance(arc, Arc)
    assert arc.radius == pytest.approx(2.0, abs=1e-12)
    assert np.allclose(arc.center, (1.0, -1.0), atol=1e-12)
    assert arc.dtheta == pytest.approx(1.2, abs=1e-12)
    zigzag = np.c_[t, 0.1 * (np.arange(21) % 2)]
    assert _primitive(zigzag, 1e-3, False) is None


def test_douglas_peucker_keeps_the_corners() -> None:
    side = np.linspace(0.0, 1.0, 11)[:-1]
    square = np.vstack(
        [np.c_[side, 0 * side], np.c_[1 + 0 * side, side], np.c_[1 - side, 1 + 0 * side], np.c_[0 * side, 1 - side]]
    )
    square[:, 1] += 1e-4 * np.sin(np.arange(40))  # noise below the tolerance
    keep = _fit_c.douglas_peucker(np.ascontiguousarray(np.vstack([square, square[:1]])), 1e-3)
    assert np.flatnonzero(keep).tolist() == [0, 10, 20, 30, 40]


def test_fillet_residuals_and_normal_equations() -> None:
    path = Path.rounded_polygon([[0.0, 0.0], [3.0, 0.0], [3.0, 2.0], [0.0, 2.0]], [0.4, 0.0, 0.3, 0.2])
    poly = path.polyline(600)
    pts = poly + np.random.default_rng(2).normal(0.0, 1e-3, poly.shape)
    segs = list(path.segments)
    model = refine._Model(segs)
    which = refine._nearest_piece(segs, pts)
    groups = [(idx, pts[idx]) for idx in (np.flatnonzero(which == k) for k in range(len(segs)))]
    batch = model.batch_residuals(groups, pts.shape[0])
    xs = model.x0[None] + np.random.default_rng(3).normal(0.0, 1e-3, (4, model.x0.size))
    got = batch(xs)
    for row in range(4):
        np.testing.assert_array_equal(got[row], model.residuals(xs[row], groups, pts.shape[0]))
    jac = np.ascontiguousarray(((batch(xs[0][None] + np.diag(np.full(xs.shape[1], 1e-7)))) - got[0]) / 1e-7).T
    jtj, g = _fit_c.normal_equations(np.ascontiguousarray(jac), got[0])
    np.testing.assert_allclose(jtj, jac.T @ jac, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(g, jac.T @ got[0], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize(
    "text",
    ["x,y\n1,2\n3,4.5\n-5,6e-3\n", "1 2\r\n3 4\r\n5 6\r\n", ",1,,2\n3;4\n5\t6", "X;Y\n.5,+1.\n3,4\n5,6\n"],
)
def test_fast_rows_reads_plain_tables_as_the_line_reader(text: str) -> None:
    rows = _fast_rows(text)
    assert rows is not None
    body = text.splitlines()[1:] if text[0].isalpha() else text.splitlines()
    expected = [[float(f) for f in line.replace(",", " ").replace(";", " ").split()] for line in body]
    np.testing.assert_array_equal(rows, np.array(expected))


@pytest.mark.parametrize(
    "text",
    ["# c\n1,2\n3,4\n5,6\n", "1,2\n\n3,4\n5,6\n", "1,2,3\n1,2\n3,4\n", "1e400,2\n3,4\n5,6\n", "1-2,3\n3,4\n5,6\n"],
)
def test_fast_rows_leaves_the_rest_to_the_line_reader(text: str) -> None:
    assert _fast_rows(text) is None


def test_line_reader_messages_unchanged() -> None:
    with pytest.raises(Exception, match="CSV line 2: expected two numbers"):
        parse_contour(b"x,y\n1,2,3\n3,4\n5,6\n", "part.csv")
    with pytest.raises(Exception, match="CSV line 2: number too large"):
        parse_contour(b"x,y\n1e400,2\n3,4\n5,6\n", "part.csv")


def test_unbuilt_spline_fit_is_fit_points() -> None:
    rng = np.random.default_rng(4)
    path = Path.rounded_polygon([[0.0, 0.0], [0.04, 0.0], [0.04, 0.03], [0.0, 0.03]], [0.005] * 4)
    poly = path.polyline(900)
    pts = poly + rng.normal(0.0, 5e-6, poly.shape)
    lazy = _spline_fit(pts, None, 3, 0.0, 1e-4)
    fit = fit_points(pts)
    assert lazy.n_control == fit.contour.n_control
    assert lazy.rms == pytest.approx(fit.rms, rel=1e-12)
    np.testing.assert_array_equal(
        np.asarray(lazy.result().contour.control_points), np.asarray(fit.contour.control_points)
    )


def test_nearest_piece_and_path_distances() -> None:
    path = Path.rounded_polygon([[0.0, 0.0], [3.0, 0.0], [3.0, 2.0], [0.0, 2.0]], [0.4, 0.0, 0.3, 0.2])
    segs = list(path.segments)
    rng = np.random.default_rng(5)
    pts = rng.uniform(-0.5, 3.5, (400, 2))
    # the definition: distances to every bounded piece, sampled densely (to within the spacing)
    dense = [s.point(np.linspace(0.0, 1.0, 20001)) for s in segs]
    each = np.array([np.min(np.hypot(*(q[None] - pts[:, None]).transpose(2, 0, 1)), axis=1) for q in dense])
    which = refine._nearest_piece(segs, pts)
    assert np.all(np.take_along_axis(each, which[None], axis=0)[0] <= each.min(axis=0) + 1e-4)
    from graspcore.outline_fit import _distances

    np.testing.assert_allclose(_distances(path, pts), each.min(axis=0), rtol=0, atol=1e-4)  # sampling: 1.5e-4 apart
