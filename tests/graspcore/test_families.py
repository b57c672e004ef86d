"""Exact families and corner double normals of lines, arcs and corners."""

from __future__ import annotations

import math

import numpy as np
import pytest

from graspcore.contour import Contour
from graspcore.families import FamilySeed, exact_type1
from graspcore.gripper import GripperModel
from graspcore.path import Path

RECT = [[0.0, 0.0], [0.08, 0.0], [0.08, 0.04], [0.0, 0.04]]


def _ngon(n: int, r: float = 0.03) -> Path:
    return Path.polygon([[r * math.cos(2 * math.pi * k / n), r * math.sin(2 * math.pi * k / n)] for k in range(n)])


def test_rectangle_two_families_and_two_diagonals() -> None:
    fams, pts = exact_type1(Path.polygon(RECT))
    assert len(fams) == 2
    bottom_top, right_left = sorted(fams, key=lambda f: f.pieces)
    assert bottom_top.pieces == (0, 2) and right_left.pieces == (1, 3)
    # every vertical chord: from (0, 0)-(0, 0.04) to (0.08, 0)-(0.08, 0.04)
    assert bottom_top.u_ends.tolist() == [[0.0, 0.75], [0.25, 0.5]]
    assert bottom_top.point_ends.tolist() == [[[0.0, 0.0], [0.0, 0.04]], [[0.08, 0.0], [0.08, 0.04]]]
    assert right_left.point_ends.tolist() == [[[0.08, 0.0], [0.0, 0.0]], [[0.08, 0.04], [0.0, 0.04]]]
    # the representative chords pass through the centroid (0.04, 0.02)
    assert bottom_top.u_rep.tolist() == pytest.approx([0.125, 0.625])
    assert right_left.u_rep.tolist() == pytest.approx([0.375, 0.875])
    # corners: only the two diagonals lie inside both cones (the edge chords lie on the cones' edges)
    assert len(pts) == 2
    assert all(p.at_corner == (True, True) for p in pts)
    assert sorted(p.points.tolist() for p in pts) == [[[0.0, 0.0], [0.08, 0.04]], [[0.08, 0.0], [0.0, 0.04]]]


def test_regular_hexagon_three_families() -> None:
    fams, pts = exact_type1(_ngon(6))
    assert len(fams) == 3
    assert sorted(f.pieces for f in fams) == [(0, 3), (1, 4), (2, 5)]
    for f in fams:
        i, j = f.pieces
        assert np.allclose(f.u_ends, [[i / 6, (j + 1) / 6], [(i + 1) / 6, j / 6]], rtol=0, atol=1e-15)
        assert f.u_rep.tolist() == pytest.approx([(i + 0.5) / 6, (j + 0.5) / 6])
    # and the three long diagonals, corner to corner
    assert len(pts) == 3 and all(p.at_corner == (True, True) for p in pts)
    assert np.allclose(sorted(p.u.tolist() for p in pts), [[0, 0.5], [1 / 6, 4 / 6], [2 / 6, 5 / 6]], atol=1e-15)


@pytest.mark.parametrize("n", [3, 5, 7, 9])
def test_odd_ngons_have_no_families(n: int) -> None:
    fams, pts = exact_type1(_ngon(n))
    assert fams == []
    vertex_edge = [p for p in pts if sum(p.at_corner) == 1]
    vertex_vertex = [p for p in pts if all(p.at_corner)]
    # each vertex faces the middle of the opposite edge, and the (n - 1)/2-th vertices either way
    assert len(vertex_edge) == n and len(vertex_vertex) == n
    for p in vertex_edge:
        edge = p.points[0] if not p.at_corner[0] else p.points[1]
        assert np.hypot(*edge) == pytest.approx(0.03 * math.cos(math.pi / n), rel=1e-12)


@pytest.mark.parametrize("n", [4, 8, 10, 12])
def test_even_ngons(n: int) -> None:
    fams, pts = exact_type1(_ngon(n))
    assert len(fams) == n // 2 and len(pts) == n // 2


def test_slot_one_family_and_the_axis() -> None:
    fams, pts = exact_type1(Path.slot(0.05, 0.01))
    assert len(fams) == 1
    (f,) = fams
    assert np.allclose(f.point_ends[:, 0], [[-0.025, -0.01], [0.025, -0.01]], rtol=0, atol=1e-17)
    assert np.allclose(f.point_ends[:, 1], [[-0.025, 0.01], [0.025, 0.01]], rtol=0, atol=1e-17)
    assert len(pts) == 1
    assert sorted(pts[0].points[:, 0].tolist()) == pytest.approx([-0.035, 0.035])
    assert pts[0].points[:, 1].tolist() == pytest.approx([0.0, 0.0], abs=1e-15)


def test_circle_is_one_arc_family() -> None:
    fams, pts = exact_type1(Path.circle(0.02))
    assert len(fams) == 1 and fams[0].kind == "arcs" and pts == []


def test_rounded_rectangle_families_and_fillet_diagonals() -> None:
    r = 0.003
    fams, pts = exact_type1(Path.rounded_polygon(RECT, r))
    assert len(fams) == 2
    ends = sorted(f.point_ends[:, 0].tolist() for f in fams)
    assert np.allclose(ends[0], [[0.003, 0.0], [0.077, 0.0]], rtol=0, atol=1e-17)
    assert np.allclose(ends[1], [[0.08, 0.003], [0.08, 0.037]], rtol=0, atol=1e-17)
    # opposite fillets face each other along the line through their centres
    assert len(pts) == 2
    for p in pts:
        d = p.points[1] - p.points[0]
        c = np.array([0.04, 0.02])
        e = c - p.points[0]
        assert abs(d[0] * e[1] - d[1] * e[0]) < 1e-15


def test_l_shape_concave_corner() -> None:
    path = Path.polygon([[0, 0], [0.06, 0], [0.06, 0.02], [0.02, 0.02], [0.02, 0.05], [0, 0.05]])
    fams, pts = exact_type1(path)
    got = sorted((f.pieces, np.round(f.point_ends, 12).tolist()) for f in fams)
    assert got == [
        ((0, 2), [[[0.02, 0.0], [0.02, 0.02]], [[0.06, 0.0], [0.06, 0.02]]]),
        ((0, 4), [[[0.0, 0.0], [0.0, 0.05]], [[0.02, 0.0], [0.02, 0.05]]]),
        ((1, 5), [[[0.06, 0.0], [0.0, 0.0]], [[0.06, 0.02], [0.0, 0.02]]]),
        ((3, 5), [[[0.02, 0.02], [0.0, 0.02]], [[0.02, 0.05], [0.0, 0.05]]]),
    ]
    # corner pairs whose chord lies inside both cones; the concave corner takes part in none
    assert all(all(p.at_corner) for p in pts)
    assert not any(np.allclose(q, [0.02, 0.02]) for p in pts for q in p.points)
    assert len(pts) == 3


def test_disc_fingers_on_the_offset_rectangle() -> None:
    fams, pts = exact_type1(Path.polygon(RECT).offset(0.005))
    # the families survive (moved out by ρ) and the diagonals become arc-arc double normals
    assert len(fams) == 2 and len(pts) == 2
    assert all(p.at_corner == (False, False) for p in pts)
    lengths = sorted(float(np.hypot(*(p.points[1] - p.points[0]))) for p in pts)
    assert lengths == pytest.approx([math.hypot(0.08, 0.04) + 0.01] * 2)


def test_results_do_not_depend_on_position_or_start() -> None:
    base = Path.polygon(RECT)
    moved = base.transformed(rotation=0.7, translation=(0.3, -0.2))
    for p in (base, moved, Path.polygon(np.roll(RECT, 2, axis=0))):
        fams, pts = exact_type1(p)
        assert len(fams) == 2 and len(pts) == 2


# ------------------------------------------------------------- families judged over their extent
_CAD = __import__("pathlib").Path(__file__).resolve().parents[2] / "samples" / "cad"


def _family_seeds_of(name: str) -> tuple[Contour, list[FamilySeed]]:
    from graspcore.analysis import analyze
    from graspcore.formats import load_contour

    contour = load_contour(_CAD / name)
    return contour, [sd for sd in analyze(contour).seeds if isinstance(sd, FamilySeed)]


def _thin_2mm_40mm() -> GripperModel:
    from graspcore.gripper import thin

    return thin(radius=0.002, max_opening=0.04, stroke=0.015)


def test_keyhole_circle_family_is_reachable_on_its_horizontal_diameter() -> None:
    """The keyhole's circle family (r = 10 mm) is represented at the junction corner, where a
    2 mm finger hits the stem; judged over its extent it is reachable, its best member is the
    horizontal diameter, and its reachable sub-extent ends where a finger's disc reaches the
    stem wall x = ±3 mm (less the touching tolerance): cos θ* = (w + ρ − tol) / (r + ρ)."""
    from graspcore.gripper import best_reachable_member, reachability, touch_tolerance

    contour, fams = _family_seeds_of("keyhole.dxf")
    gripper = _thin_2mm_40mm()
    circle = next(sd for sd in fams if sd.family_kind == "arcs")
    assert not reachability(contour, circle, gripper).reachable  # the analysis's representative
    member, extent = best_reachable_member(contour, circle, gripper)
    assert reachability(contour, member, gripper).reachable
    assert member.reachable_extent is extent and extent.shape == (1, 2, 2)
    # the horizontal diameter (the middle of the reachable run; every member has the same range)
    pts = np.sort(member.grasp.points[:, 0])
    assert pts == pytest.approx([-0.01, 0.01], abs=1e-9) and np.abs(member.grasp.points[:, 1]).max() < 1e-9
    # safe range on a circle: the moved finger's chord turns by atan μ at a central angle 2 atan μ
    assert member.safe_range == pytest.approx([0.01 * 2 * math.atan(0.05)] * 2, rel=1e-9)
    r, w, rho = 0.01, 0.003, 0.002
    tol = touch_tolerance(contour, gripper)
    theta0 = -math.pi / 2 + math.asin(w / r)  # the arc starts at the junction corner
    theta_star = -math.acos((w + rho - tol) / (r + rho))
    start = r * (theta_star - theta0)
    length = circle.extent[1, 0] - circle.extent[0, 0]
    got = extent[0] - circle.extent[0]  # finger offsets from the family's first end
    assert got[0] == pytest.approx([start, start], abs=2e-9 * contour.size)
    assert got[1] == pytest.approx([length - start, length - start], abs=2e-9 * contour.size)
    # 1e-7 of the extent (2.5 nm) inside the refined ends the gripper succeeds, outside it fails
    from graspcore.grasp import evaluate_grasp

    ue = circle.u_ends
    lam0 = float((extent[0, 0, 0] - circle.extent[0, 0]) / length)
    lam1 = float((extent[0, 1, 0] - circle.extent[0, 0]) / length)
    for lam, ok in ((lam0 + 1e-7, True), (lam0 - 1e-7, False), (lam1 - 1e-7, True), (lam1 + 1e-7, False)):
        u = (1 - lam) * ue[0] + lam * ue[1]
        assert reachability(contour, evaluate_grasp(contour, u[0], u[1]), gripper).reachable is ok, lam
    out = member.to_dict()
    assert out["reachable_extent"] == extent.tolist()


def test_keyhole_stem_family_is_not_reachable() -> None:
    """The stem's two walls are 6 mm apart, below the 10 mm smallest opening: no member."""
    from graspcore.gripper import best_reachable_member

    contour, fams = _family_seeds_of("keyhole.dxf")
    stem = next(sd for sd in fams if sd.family_kind == "edges")
    member, extent = best_reachable_member(contour, stem, _thin_2mm_40mm())
    assert extent.shape == (0, 2, 2)
    assert member.grasp is stem.grasp and member.reachable_extent is not None
    assert stem.to_dict().get("reachable_extent") is None  # not judged: not written


def test_notched_plate_family_under_the_notch() -> None:
    """The notch (6 mm wide, x in [27, 33] mm) faces the bottom edge: a 2 mm finger fits in it
    for centres x in [29, 31] mm (± the touching tolerance); the sub-extent is exactly that."""
    from graspcore.gripper import best_reachable_member, reachability, touch_tolerance

    contour, fams = _family_seeds_of("notched_plate.dxf")
    gripper = _thin_2mm_40mm()
    tol = touch_tolerance(contour, gripper)
    notch = next(sd for sd in fams if abs(sd.extent[1, 0] - sd.extent[0, 0] - 0.006) < 1e-9)
    member, extent = best_reachable_member(contour, notch, gripper)
    assert extent.shape == (1, 2, 2)
    x = np.sort(extent[:, :, 0].ravel())  # finger 1 on the bottom edge: s = x
    assert x == pytest.approx([0.029 - tol, 0.031 + tol], abs=2e-9 * contour.size)
    assert reachability(contour, member, gripper).reachable
    assert member.grasp.points[0, 0] == pytest.approx(0.030, abs=1e-9)  # the middle, all equal


def test_best_reachable_member_rejects_a_seed_without_its_ends() -> None:
    from dataclasses import replace

    from graspcore.gripper import best_reachable_member

    contour, fams = _family_seeds_of("slot.dxf")
    with pytest.raises(ValueError, match="u_ends"):
        best_reachable_member(contour, replace(fams[0], u_ends=np.full((2, 2), np.nan)), _thin_2mm_40mm())


def test_best_reachable_members_equals_one_family_at_a_time() -> None:
    """All of a part's families judged in one batch of reach checks give each family's
    result as judged alone: the notched plate's families (one under the notch, others not)."""
    from graspcore.gripper import best_reachable_member, best_reachable_members

    contour, fams = _family_seeds_of("notched_plate.dxf")
    gripper = _thin_2mm_40mm()
    together = best_reachable_members(contour, fams, gripper)
    assert len(together) == len(fams) >= 2
    assert any(len(e) for _, e in together) and any(not len(e) for _, e in together)
    for sd, (member, extent) in zip(fams, together, strict=True):
        alone, alone_extent = best_reachable_member(contour, sd, gripper)
        assert np.array_equal(extent, alone_extent)
        assert np.array_equal(member.grasp.u, alone.grasp.u)
        assert np.array_equal(member.safe_range, alone.safe_range)
    assert best_reachable_members(contour, [], gripper) == []


def _gear_polygon(chords: int = 2, teeth: int = 12) -> Path:
    """A gear of square teeth, its tip (radius 1) and root (0.75) arcs as ``chords`` chords each, 5 cm."""
    verts = []
    pitch = 2 * math.pi / teeth
    for t in range(teeth):
        for r, a0 in ((1.0, t * pitch), (0.75, (t + 0.5) * pitch)):
            ang = a0 + np.linspace(0.0, pitch / 2, chords + 1)
            verts.extend(r * np.column_stack([np.cos(ang), np.sin(ang)]))
    return Path.polygon(0.025 * np.array(verts))


def test_polygon_seeds_come_ranked_with_exact_hull_flags() -> None:
    """The polygon path builds each seed once (the family representatives as family seeds, the
    ranks set in place): the ranks are the positions, rank_seeds keeps the order, each family
    of exact_type1 is reported once with its extent in arc length, and every hull flag is the
    support test against all vertices (the flags' prefilter reads the vertices alone)."""
    from graspcore.analysis import analyze
    from graspcore.families import CornerSeed
    from graspcore.seeds import rank_seeds

    path = _gear_polygon()
    contour = path.to_contour()
    seeds = analyze(contour, grid=64).seeds
    assert [sd.rank for sd in seeds] == list(range(len(seeds)))
    again = rank_seeds(list(seeds))
    assert all(
        a.grasp.u.tolist() == b.grasp.u.tolist() and type(a) is type(b) for a, b in zip(again, seeds, strict=True)
    )
    fams = [sd for sd in seeds if isinstance(sd, FamilySeed)]
    assert len(fams) == len(exact_type1(path)[0]) > 0
    for f in fams:
        assert f.extent.tolist() == contour.s_of_u(f.u_ends.ravel()).reshape(2, 2).tolist()
        trace = f.spring_hessian[0, 0] + f.spring_hessian[1, 1]
        assert f.stability == ("stable" if trace > 0 else "unstable")
    assert any(isinstance(sd, CornerSeed) for sd in seeds)
    assert {sd.on_hull for sd in seeds} == {True, False}  # tips' grasps on the hull, roots' not
    verts = np.array([s.p0 for s in path.segments])  # type: ignore[union-attr]
    tol = 1e-9 * contour.size
    for sd in seeds:
        p, n = sd.grasp.points, sd.grasp.normals
        support = np.max(n @ verts.T, axis=1)  # the exact support of a polygon: its best vertex
        assert sd.on_hull == bool(np.all(np.einsum("ij,ij->i", n, p) >= support - tol))


def test_path_of_rows_and_interned_beziers() -> None:
    from graspcore import families
    from graspcore.families import path_of
    from graspcore.path import Arc, Bezier, Line, _power_to_bezier

    part = Contour.from_control_points(np.c_[0.05 * np.cos(np.arange(12) / 2), 0.03 * np.sin(np.arange(12) / 2)])
    off = families.finger_offset(part, 0.003)
    tab = np.asarray(off.pieces)
    segs = path_of(off).segments
    assert len(segs) == tab.shape[0]
    for row, s in zip(tab, segs, strict=True):  # each row's piece, the same floats
        if row[0] == 1.0:
            assert isinstance(s, Arc) and (*s.center, s.radius, s.theta0, s.dtheta) == tuple(row[1:6])
        elif isinstance(s, Line):
            assert (*s.p0, *s.p1) == (row[1], row[7], row[1] + row[2], row[7] + row[8])
        else:
            assert isinstance(s, Bezier)
            coef = np.c_[row[1:7], row[7:13]][: s.degree + 1]
            assert not np.any(np.c_[row[1:7], row[7:13]][s.degree + 1 :])
            np.testing.assert_array_equal(np.array(s.control), _power_to_bezier(coef))
    # a new contour of the same rows gets the same Bézier objects (a drag's unmoved spans)
    again = path_of(Contour.from_pieces(off.pieces)).segments
    curved = [k for k, s in enumerate(segs) if isinstance(s, Bezier)]
    assert curved and all(again[k] is segs[k] for k in curved)
