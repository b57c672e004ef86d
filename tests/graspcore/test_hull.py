"""graspcore._hull: the compiled monotone-chain hull against scipy's Qhull, and the exact support
function and hull flags of every kind of piece (lines, arcs, B-spline segments) against shapely."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from scipy.spatial import ConvexHull

from graspcore._hull import convex_hull
from graspcore.contour import Contour
from graspcore.formats import load_contour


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


# ---------------------------------------------------------------------- exact support of every kind of piece
PARTS = [
    "samples/cad/gear20.dxf",
    "samples/cad/keyhole.dxf",
    "samples/cad/l_bracket.dxf",
    "samples/cad/notched_plate.dxf",
    "samples/star.json",
    "samples/kidney.json",
    "samples/cad/rounded_rect.svg",
    "samples/cad/circle_360_lines.dxf",
]
DIRECTIONS = np.stack([np.cos(np.arange(720) * np.pi / 360), np.sin(np.arange(720) * np.pi / 360)], axis=1)


def _dense(c: Contour, per_piece: int) -> tuple[np.ndarray, float]:
    """Samples of every piece from its start (t = 0: every corner is one), and the largest
    gap between their polygon and the curve (the sagitta bound κ h² / 8 per chord, +10 %)."""
    u = ((np.arange(c.n_pieces)[:, None] + np.arange(per_piece)[None, :] / per_piece) / c.n_pieces).ravel()
    fr = c.frame(u, with_s=False, with_dkappa=False)
    p = fr.r
    chord = np.hypot(*(np.roll(p, -1, axis=0) - p).T)
    kap = np.maximum(np.abs(fr.kappa), np.abs(np.roll(fr.kappa, -1)))
    # at a joint the next sample is on the next piece: its chord is a straight corner-to-point segment
    return p, 1.1 * float(np.max(kap * chord**2 / 8.0))


@pytest.mark.parametrize("path", PARTS)
def test_support_against_shapely_hull_of_a_dense_sampling(path: str) -> None:
    c = load_contour(path)
    p, chord_err = _dense(c, max(100, 200_000 // c.n_pieces))
    hull = np.asarray(shapely.MultiPoint(p).convex_hull.exterior.coords)
    h_ref = (DIRECTIONS @ hull.T).max(axis=1)
    h, u, pts = c.support_points(DIRECTIONS)
    err = h - h_ref
    assert err.min() >= -1e-9 * c.size  # the curve's maximum is never below its samples'
    assert err.max() <= chord_err + 1e-12 * c.size  # nor above by more than they miss
    # the answer is a curve point with that value
    np.testing.assert_allclose(c.point(u), pts, rtol=0, atol=1e-13 * c.size)
    np.testing.assert_allclose(np.einsum("ij,ij->i", DIRECTIONS, pts), h, rtol=0, atol=1e-14 * c.size)


def test_support_of_lines_and_arcs_in_closed_form() -> None:
    circle = load_contour("samples/cad/circle.dxf")  # r = 10 mm about the origin
    h, _ = circle.support(DIRECTIONS)
    centre = circle.pieces[0, 1:3]
    np.testing.assert_allclose(h, DIRECTIONS @ centre + 0.010, rtol=0, atol=1e-17)
    hexagon = load_contour("samples/cad/hex_nut.dxf")
    verts = hexagon.point(np.arange(6) / 6)
    h, _ = hexagon.support(DIRECTIONS)
    np.testing.assert_allclose(h, (DIRECTIONS @ verts.T).max(axis=1), rtol=0, atol=1e-17)


def _arc_mid_u(c: Contour, radius: float) -> np.ndarray:
    tab = c.pieces
    idx = np.flatnonzero((tab[:, 0] == 1) & np.isclose(tab[:, 3], radius))
    return (idx + 0.5) / c.n_pieces


def test_gear_tips_are_on_the_hull_and_roots_are_not() -> None:
    gear = load_contour("samples/cad/gear20.dxf")
    tips, roots = _arc_mid_u(gear, 0.030), _arc_mid_u(gear, 0.024)
    assert tips.size == roots.size == 20
    assert gear.on_hull(tips).all()
    assert not gear.on_hull(roots).any()
    # a root-to-root grasp is not on the hull; tip-to-tip is (the seeds' flag)
    g = np.concatenate([tips[:1], tips[10:11]])
    assert gear.on_hull(g).all()
    assert not gear.on_hull(np.concatenate([roots[:1], roots[10:11]])).any()


def test_notch_floor_and_fillet_are_not_on_the_hull() -> None:
    plate = load_contour("samples/cad/notched_plate.dxf")  # 60 x 40, 6 x 10 notch in the top
    m = plate.n_pieces
    mids = (np.arange(m) + 0.5) / m
    pts = plate.point(mids)
    floor = np.isclose(pts[:, 1], 0.030)
    walls = np.isclose(pts[:, 1], 0.035)  # the notch's side walls, halfway down
    assert floor.sum() == 1 and walls.sum() == 2
    flags = plate.on_hull(mids)
    assert not flags[floor].any() and not flags[walls].any()
    assert flags[~(floor | walls)].all()  # the plate's four sides (the top on both sides of the notch)
    bracket = load_contour("samples/cad/l_bracket.dxf")
    fillet = np.flatnonzero(bracket.pieces[:, 0] == 1)
    assert fillet.size == 1
    t = np.linspace(0.05, 0.95, 7)
    assert not bracket.on_hull((fillet[0] + t) / bracket.n_pieces).any()
    star = load_contour("samples/star.json")
    e = np.array([[0.0, 1.0], [0.0, -1.0]])
    _, u = star.support(e)
    assert star.on_hull(u).all()


def test_a_corner_is_on_the_hull_for_every_normal_of_its_cone_only() -> None:
    hexagon = load_contour("samples/cad/hex_nut.dxf")
    cn = hexagon.corners
    assert len(cn) == 6
    a_in = np.arctan2(cn.normals[:, 0, 1], cn.normals[:, 0, 0])
    turn = cn.angle  # the cone spans the turning angle (60°) from the incoming edge's normal
    for f, expect in ((0.0, True), (0.5, True), (1.0, True), (-0.05, False), (1.05, False)):
        ang = a_in + f * turn
        nrm = np.stack([np.cos(ang), np.sin(ang)], axis=1)
        assert (hexagon.supports_at(cn.point, nrm) == expect).all(), f


@pytest.mark.parametrize("path", ["samples/cad/hex_nut.dxf", "samples/cad/l_bracket.dxf", "samples/cad/gear20.dxf"])
def test_hull_polygon_has_every_corner_on_the_hull(path: str) -> None:
    c = load_contour(path)
    cn = c.corners
    a_in = np.arctan2(cn.normals[:, 0, 1], cn.normals[:, 0, 0])
    on = np.zeros(len(cn), dtype=bool)
    for f in (0.01, 0.5, 0.99):  # on the hull for some normal of its cone
        ang = a_in + f * cn.angle
        on |= c.supports_at(cn.point, np.stack([np.cos(ang), np.sin(ang)], axis=1)) & (cn.angle > 0)
    assert on.any()
    poly = c.hull_polygon
    for q in cn.point[on]:
        assert np.min(np.hypot(*(poly - q).T)) == 0.0  # a vertex exactly, not a nearby sample


@pytest.mark.parametrize("degree", [3, 5, 7])
def test_support_of_high_degree_bsplines(degree: int) -> None:
    t = np.arange(18) * 2 * np.pi / 18
    rad = 0.03 * (1 + 0.35 * np.cos(5 * t))  # five lobes: a non-convex outline
    c = Contour.from_control_points(np.c_[rad * np.cos(t), rad * np.sin(t)], degree=degree)
    p, chord_err = _dense(c, 10_000)
    hull = np.asarray(shapely.MultiPoint(p).convex_hull.exterior.coords)
    err = c.support(DIRECTIONS)[0] - (DIRECTIONS @ hull.T).max(axis=1)
    assert err.min() >= -1e-9 * c.size and err.max() <= chord_err + 1e-12 * c.size


def test_unit_roots_against_numpy() -> None:
    from graspcore._hull import unit_roots

    rng = np.random.default_rng(3)
    for q in range(1, 7):
        c = rng.normal(size=(200, q + 1))
        got = unit_roots(c)
        for row, g in zip(c, got, strict=True):
            ref = np.roots(row[::-1])
            ref = np.sort(ref.real[(np.abs(ref.imag) < 1e-9) & (ref.real >= 0) & (ref.real <= 1)])
            found = np.sort(g[np.isfinite(g)])
            # every real root in [0, 1] is found (near-double roots may add their real part)
            for r in ref:
                assert np.min(np.abs(found - r)) <= 1e-9
            assert np.all(np.abs(np.polyval(row[::-1], found)) <= 1e-6 * np.abs(row).sum())


def test_plates_reach_the_gears_tips_but_not_its_roots() -> None:
    from graspcore.grasp import evaluate_grasp
    from graspcore.gripper import GripperModel, reachability

    gear = load_contour("samples/cad/gear20.dxf")
    tips, roots = _arc_mid_u(gear, 0.030), _arc_mid_u(gear, 0.024)
    plates = GripperModel(finger="plates", plate_width=0.03)
    assert reachability(gear, evaluate_grasp(gear, tips[0], tips[10]), plates).reachable
    root = reachability(gear, evaluate_grasp(gear, roots[0], roots[10]), plates)
    assert not root.reachable and "inside the convex hull" in root.reason


def test_a_flower_of_arcs_whose_joints_all_lie_inside_the_hull() -> None:
    """Four half-circles joined at concave corners: no piece end is on the hull."""
    import math

    from graspcore.pieces import arc_piece

    s = 0.01
    tab = np.array(
        [
            arc_piece(c, s, a, math.pi)
            for c, a in [((s, 0), -math.pi / 2), ((0, s), 0.0), ((-s, 0), math.pi / 2), ((0, -s), math.pi)]
        ]
    )
    flower = Contour.from_pieces(tab)
    h, _ = flower.support(DIRECTIONS)
    centres = tab[:, 1:3]
    np.testing.assert_allclose(h, (DIRECTIONS @ centres.T).max(axis=1) + s, rtol=0, atol=1e-17)
    assert not flower.on_hull(np.arange(4) / 4).any()  # the joints
    assert flower.on_hull((np.arange(4) + 0.5) / 4).all()  # the petals' tips
