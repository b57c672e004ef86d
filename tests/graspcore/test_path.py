"""Exact piecewise paths: construction, validation, corners, pieces, offsets, JSON form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from graspcore.errors import ContourError
from graspcore.path import ARC, POLY, Arc, Bezier, Line, Path, arc_through, bspline_beziers, elliptic_arc_beziers

RECT = [[0.0, 0.0], [0.08, 0.0], [0.08, 0.04], [0.0, 0.04]]
L_SHAPE = [[0, 0], [0.06, 0], [0.06, 0.02], [0.02, 0.02], [0.02, 0.05], [0, 0.05]]


def test_polygon_pieces_are_exact_lines() -> None:
    p = Path.polygon(RECT)
    tab = p.pieces()
    assert tab.shape == (4, 14)
    assert np.all(tab[:, 0] == POLY)
    # x(t) = a0 + a1 t: the first edge runs from (0, 0) to (0.08, 0)
    assert tab[0, 1:3].tolist() == [0.0, 0.08] and tab[0, 7:9].tolist() == [0.0, 0.0]
    assert np.all(tab[:, 3:7] == 0) and np.all(tab[:, 9:] == 0)
    assert p.area == pytest.approx(0.0032, rel=1e-15)
    assert p.length == pytest.approx(0.24, rel=1e-15)
    assert not p.input_was_clockwise


def test_clockwise_polygon_is_reversed() -> None:
    p = Path.polygon(RECT[::-1])
    assert p.input_was_clockwise
    assert p.area == pytest.approx(0.0032, rel=1e-15)


def test_corners_and_normal_cones() -> None:
    p = Path.polygon(RECT)
    assert len(p.corners) == 4
    c0 = p.corners[0]
    assert c0.point.tolist() == [0.0, 0.0]
    assert c0.turn == pytest.approx(math.pi / 2)
    assert c0.normal_in.tolist() == pytest.approx([-1.0, 0.0])
    assert c0.normal_out.tolist() == pytest.approx([0.0, -1.0])
    # inside the cone: 0; beyond its edges: the angle to the nearer edge
    d = np.array([[-1.0, -1.0], [-1.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    d /= np.hypot(d[:, 0], d[:, 1])[:, None]
    assert c0.cone_angle(d) == pytest.approx([0.0, 0.0, math.pi / 2, math.pi / 2])
    concave = [c for c in Path.polygon(L_SHAPE).corners if not c.convex]
    assert len(concave) == 1 and concave[0].point.tolist() == [0.02, 0.02]


def test_collinear_vertex_is_not_a_corner() -> None:
    p = Path.polygon([[0, 0], [0.04, 0], [0.08, 0], [0.08, 0.04], [0, 0.04]])
    assert len(p) == 5 and len(p.corners) == 4


def test_a_polygons_corners_and_polyline_are_the_general_loops() -> None:
    """A path of lines builds its corners and polyline from arrays at once: the same corners
    (index, point, turn, both normals) and points bit for bit as the per-segment loops, on a
    random 300-gon with collinear vertices (not corners) and on a square."""
    rng = np.random.default_rng(5)
    ang = np.sort(rng.uniform(0.0, 2 * np.pi, 300))
    pts = (1.0 + 0.2 * rng.random(300))[:, None] * np.column_stack([np.cos(ang), np.sin(ang)])
    pts[10] = 0.5 * (pts[9] + pts[11])  # collinear: a smooth join
    for path in (Path.polygon(pts), Path.polygon([[0, 0], [1, 0], [1, 1], [0, 1]])):
        fast = path.corners
        general = Path(segments=path.segments)
        general.__dict__["_all_lines"] = False  # the loop for every kind of segment
        loop = general.corners
        assert len(fast) == len(loop) > 3 and len(fast) in (4, 299)
        for a, b in zip(fast, loop, strict=True):
            assert a.index == b.index and a.turn == b.turn
            for name in ("point", "normal_in", "normal_out"):
                assert np.array_equal(getattr(a, name), getattr(b, name)), name
        assert np.array_equal(path.polyline(), general.polyline())


def test_rounded_rectangle_area_and_smooth_joins() -> None:
    r = 0.003
    p = Path.rounded_polygon(RECT, r)
    assert len(p) == 8 and len(p.corners) == 0
    assert p.area == pytest.approx(0.0032 - (4 - math.pi) * r * r, rel=1e-13)
    assert p.length == pytest.approx(0.24 - 8 * r + 2 * math.pi * r, rel=1e-13)
    kinds = p.pieces()[:, 0]
    assert sorted(kinds.tolist()) == [POLY] * 4 + [ARC] * 4


def test_slot_and_circle() -> None:
    s = Path.slot(0.05, 0.01)
    assert s.area == pytest.approx(0.05 * 0.02 + math.pi * 1e-4, rel=1e-14)
    assert len(s.corners) == 0
    c = Path.circle(0.02, (0.1, 0.0))
    assert c.area == pytest.approx(math.pi * 4e-4, rel=1e-14)


@pytest.mark.parametrize(
    ("vertices", "message"),
    [
        ([[0, 0], [1, 0]], "at least 3"),
        ([[0, 0], [1, 0], [2, 0]], "no area"),
        ([[0, 0], [1, 1], [1, 0], [0, 1]], "crosses itself"),
        ([[0, 0], [1, 0], [float("nan"), 1]], "finite"),
    ],
)
def test_invalid_polygons_give_one_line(vertices: list, message: str) -> None:
    with pytest.raises(ContourError, match=message) as info:
        Path.polygon(vertices)
    assert "\n" not in str(info.value)


def test_open_chain_is_refused() -> None:
    with pytest.raises(ContourError, match="not closed"):
        Path.from_segments([Line((0, 0), (1, 0)), Line((1, 0), (1, 1)), Line((1, 1), (0.1, 0.0))])


def test_fillet_too_large_is_refused() -> None:
    with pytest.raises(ContourError, match="do not fit"):
        Path.rounded_polygon(RECT, 0.03)


def test_offset_of_polygon_is_exact() -> None:
    rho = 0.005
    p = Path.polygon(RECT).offset(rho)
    # lines moved out, each convex corner an arc of radius ρ on the corner
    assert len(p) == 8 and len(p.corners) == 0
    assert p.area == pytest.approx(0.0032 + 0.24 * rho + math.pi * rho * rho, rel=1e-13)
    arcs = [s for s in p.segments if isinstance(s, Arc)]
    assert {a.center for a in arcs} == {(0.0, 0.0), (0.08, 0.0), (0.08, 0.04), (0.0, 0.04)}
    assert all(a.radius == rho and a.dtheta == pytest.approx(math.pi / 2) for a in arcs)


def test_offset_trims_concave_corner() -> None:
    rho = 0.004
    base = Path.polygon(L_SHAPE)
    p = base.offset(rho)
    convex_turn = 2 * math.pi + math.pi / 2
    expect = base.area + base.length * rho + rho * rho * (convex_turn / 2 - math.tan(math.pi / 4))
    assert p.area == pytest.approx(expect, rel=1e-13)
    assert [c.convex for c in p.corners] == [False]
    assert p.corners[0].point.tolist() == pytest.approx([0.02 + rho, 0.02 + rho])


def test_offset_of_arcs_changes_radius() -> None:
    s = Path.slot(0.05, 0.01).offset(0.002)
    assert s.area == pytest.approx(0.05 * 0.024 + math.pi * 0.012**2, rel=1e-13)


def test_offset_of_bezier_is_within_tolerance() -> None:
    # a circle of four cubic arcs, offset, stays within 1e-7 of the size of the true offset
    from scipy.spatial import cKDTree

    quarter = elliptic_arc_beziers((0, 0), np.array([[0.02, 0.0], [0.0, 0.012]]), 0.0, 2 * math.pi, math.pi / 2)
    base = Path.from_segments(quarter)
    p = base.offset(0.003)
    dense = np.vstack([b.point(np.linspace(0, 1, 200001)) for b in quarter])
    dist, _ = cKDTree(dense).query(p.polyline())
    # every point of the offset lies ρ from the curve (to the sampling's own 1e-10)
    assert np.max(np.abs(dist - 0.003)) < 1e-7 * base.size


def test_concave_feature_narrower_than_finger_is_bridged() -> None:
    # a 2 mm notch, 20 mm deep, and a 4 mm disc: the disc bridges it (two arcs of radius ρ about
    # the mouth's corners crossing over the mouth); the notch is a hole of the dilation, dropped
    notch = [[0, 0], [0.05, 0], [0.05, 0.03], [0.026, 0.03], [0.026, 0.01], [0.024, 0.01], [0.024, 0.03], [0, 0.03]]
    rho, h = 0.004, 0.001
    p = Path.polygon(notch).offset(rho)
    beta = math.asin(h / rho)
    assert p.length == pytest.approx(2 * (0.05 + 0.03) + 2 * math.pi * rho - 2 * h + 2 * rho * beta, rel=1e-13)
    area = 0.05 * 0.03 + 0.16 * rho + math.pi * rho**2 - 2 * h * rho + h * math.sqrt(rho**2 - h**2) + rho**2 * beta
    assert p.area == pytest.approx(area, rel=1e-13)
    assert [c.convex for c in p.corners] == [False]
    assert p.corners[0].point.tolist() == pytest.approx([0.025, 0.03 + math.sqrt(rho**2 - h**2)], abs=1e-15)


def test_json_round_trip_and_pieces_round_trip() -> None:
    p = Path.rounded_polygon(L_SHAPE, [0.003, 0.002, 0.001, 0.002, 0, 0.004])
    q = Path.from_dict(p.to_dict())
    assert np.array_equal(p.pieces(), q.pieces()) or np.allclose(p.pieces(), q.pieces(), rtol=0, atol=1e-15)
    r = Path.from_pieces(p.pieces())
    assert np.allclose(r.pieces(), p.pieces(), rtol=0, atol=1e-16)


def test_bezier_power_basis_and_area() -> None:
    # a cubic Bézier closing a straight edge: the area under it is exact
    b = Bezier(((1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (0.0, 0.0)))
    p = Path.from_segments([Line((0.0, 0.0), (1.0, 0.0)), b])
    # signed area of the Bézier loop: 3/20 (x0y1 stuff) computed by Green's theorem
    t = np.linspace(0.0, 1.0, 200001)
    pts = b.point(t)
    ref = 0.5 * np.trapezoid(pts[:, 0] * np.gradient(pts[:, 1], t) - pts[:, 1] * np.gradient(pts[:, 0], t), t)
    assert p.area == pytest.approx(ref, rel=1e-8)
    assert b.piece()[1:5].tolist() == [1.0, 0.0, -3.0, 2.0]


def test_bspline_beziers_reproduce_the_spline() -> None:
    from scipy.interpolate import BSpline

    ctrl = np.array([[0, 0], [1, 2], [2, -1], [3, 1], [4, 0]], dtype=float)
    knots = [0, 0, 0, 0, 0.4, 1, 1, 1, 1]
    pieces = bspline_beziers(ctrl, 3, knots)
    assert len(pieces) == 2
    spl = BSpline(np.array(knots, dtype=float), ctrl, 3)
    assert np.allclose(pieces[0].point([0.0, 0.5, 1.0]), spl([0.0, 0.2, 0.4]), atol=1e-14)
    assert np.allclose(pieces[1].point([0.0, 0.5, 1.0]), spl([0.4, 0.7, 1.0]), atol=1e-14)


def test_bulge_arc() -> None:
    a = arc_through((0.0, 0.0), (1.0, 0.0), math.tan(math.pi / 4))  # a half circle, CCW
    assert isinstance(a, Arc)
    assert a.center == pytest.approx((0.5, 0.0), abs=1e-15)
    assert a.radius == pytest.approx(0.5)
    assert a.dtheta == pytest.approx(math.pi)
    assert a.point(0.5)[0] == pytest.approx([0.5, -0.5])


@pytest.mark.parametrize("clockwise", [False, True])
def test_a_fillet_that_does_not_fit_names_the_input_vertices_from_1(clockwise: bool) -> None:
    v = [[0.0, 0.0], [0.08, 0.0], [0.08, 0.04], [0.0, 0.04]]
    radii = [0.0, 0.03, 0.03, 0.0]  # the fillets at the 2nd and 3rd vertices overlap on a 40 mm edge
    if clockwise:
        v, radii = v[::-1], radii[::-1]
    with pytest.raises(ContourError, match=r"the fillets at vertices (2 and 3|3 and 2) do not fit"):
        Path.rounded_polygon(v, radii)


def test_bezier_tangent_range() -> None:
    # a quarter-circle-like cubic: hodograph vectors at 90°, 135° and 180°
    a = 0.55
    q = Bezier(((1.0, 0.0), (1.0, a), (a, 1.0), (0.0, 1.0)))
    start, width = q.tangent_range
    assert start == pytest.approx(math.pi / 2, abs=1e-15)
    assert width == pytest.approx(math.pi / 2, abs=1e-15)
    assert q.tangent_range is q.tangent_range  # kept on the Bézier
    # a repeated control point adds no direction; an S whose hodograph spans π or more: the circle
    assert Bezier(((0.0, 0.0), (0.0, 0.0), (1.0, 0.0))).tangent_range == (0.0, 0.0)
    assert Bezier(((0.0, 0.0), (1.0, 1.0), (0.0, 1.0), (1.0, 0.0))).tangent_range == (0.0, 2 * math.pi)


def test_polyline_is_kept_and_the_same() -> None:
    p = Path.from_segments(
        [Line((0.0, 0.0), (1.0, 0.0)), Bezier(((1.0, 0.0), (1.5, 0.5), (1.0, 1.0))), Line((1.0, 1.0), (0.0, 0.0))]
    )
    first = p.polyline()
    assert p.polyline() is first and not first.flags.writeable
    np.testing.assert_array_equal(first, p._polyline(256))
    assert first.shape == (1 + 32 + 1, 2)  # a line's start, the Bézier's 32 samples, a line's start
    assert p.polyline(64) is not p.polyline(64)  # other densities are not kept


def test_primed_end_tangents_equal_tangent_bit_for_bit() -> None:
    """The corner scan's batched end tangents are Bezier.tangent's floats; a piece whose end
    handle vanishes is left to the method's fallback (the next distinct control point)."""
    from graspcore.path import _prime_end_tangents

    rng = np.random.default_rng(7)
    pieces = [Bezier(tuple((float(x), float(y)) for x, y in rng.normal(size=(q, 2)))) for q in (3, 4, 4, 6)]
    degenerate = Bezier(((0.0, 0.0), (0.0, 0.0), (1.0, 2.0), (3.0, 1.0)))
    _prime_end_tangents([*pieces, degenerate])
    for b in pieces:
        kept = b.__dict__["_end_tangents"]
        want = Bezier(b.control).tangent(np.array([0.0, 1.0]))
        assert kept == (tuple(want[0].tolist()), tuple(want[1].tolist()))
    assert "_end_tangents" not in degenerate.__dict__
    assert degenerate._end_tangents[0] == pytest.approx((1 / math.sqrt(5), 2 / math.sqrt(5)), abs=1e-15)
