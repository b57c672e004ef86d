"""The compiled, output-sensitive pair search of exact_type1 against the all-pairs reference.

The reference is the search as it was: every piece with every piece, every corner with every
piece and every other corner, then the quadratic de-duplication and family test. The compiled
search (graspcore._kernels.antiparallel_pairs) must give the same families and points, in the
same order, on random polygons (spiky stars, so that corner cones are wide), rounded polygons
(arcs, concentric ones) and outlines with Bézier edges.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from graspcore import _kernels
from graspcore.errors import ContourError
from graspcore.families import (
    _POS_TOL,
    Family,
    Type1Point,
    _type1_elements,
    _type1_of_pairs,
    exact_type1,
)
from graspcore.path import Bezier, Line, Path


def _reference(path: Path) -> tuple[list[Family], list[Type1Point]]:
    m = len(path.segments)
    corners = [c for c in path.corners if c.convex]
    nc = len(corners)
    families, points = _type1_of_pairs(
        path,
        corners,
        [(i, j) for i in range(m) for j in range(i, m)],
        [(k, j) for k in range(nc) for j in range(m)],
        [(k, q) for k in range(nc) for q in range(k + 1, nc)],
    )
    h = 1e3 * _POS_TOL * path.size
    kept: list[Type1Point] = []
    for p in points:
        if not any(
            np.max(np.abs(p.points - q.points)) <= h or np.max(np.abs(p.points[::-1] - q.points)) <= h for q in kept
        ):
            kept.append(p)
    return families, [p for p in kept if not any(f.contains(p.points[0], p.points[1], h) for f in families)]


def _assert_same(path: Path) -> tuple[int, int]:
    fa, pa = _reference(path)
    fb, pb = exact_type1(path)
    assert len(fa) == len(fb) and len(pa) == len(pb)
    for x, y in zip(fa, fb, strict=True):
        assert (x.kind, x.pieces) == (y.kind, y.pieces)
        np.testing.assert_array_equal(x.u_ends, y.u_ends)
        np.testing.assert_array_equal(x.u_rep, y.u_rep)
    for x, y in zip(pa, pb, strict=True):
        assert (x.pieces, x.at_corner) == (y.pieces, y.at_corner)
        np.testing.assert_array_equal(x.u, y.u)
        np.testing.assert_array_equal(x.points, y.points)
    return len(fa), len(pa)


def _star(rng: np.random.Generator, n: int, spread: float) -> np.ndarray:
    ang = np.linspace(0, 2 * np.pi, n, endpoint=False) + rng.uniform(0, 1)
    r = rng.uniform(1.0 - spread, 1.0, n)
    return 0.05 * np.column_stack([r * np.cos(ang), r * np.sin(ang)])


@pytest.mark.parametrize("seed", range(12))
def test_random_polygons_match_the_all_pairs_search(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 40))
    spread = (0.0, 0.05, 0.4, 0.7)[seed % 4]  # regular (families), gentle, spiky (wide cones)
    _assert_same(Path.polygon(_star(rng, n, spread)))


@pytest.mark.parametrize("seed", range(10))
def test_random_rounded_polygons_match_the_all_pairs_search(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    v = _star(rng, int(rng.integers(3, 16)), (0.0, 0.3)[seed % 2])
    edges = np.hypot(*(np.roll(v, -1, axis=0) - v).T)
    short = np.minimum(edges, np.roll(edges, 1))
    radii = rng.uniform(0.05, 0.4, len(v)) * short * (rng.random(len(v)) < 0.8)
    if seed % 3 == 0:
        radii = np.full(len(v), 0.3 * float(np.min(short)))  # equal fillets of a regular polygon: concentric pairs
    path = Path.polygon(v)
    for _ in range(6):
        try:
            path = Path.rounded_polygon(v, radii)
            break
        except ContourError:
            radii = radii * 0.5
    _assert_same(path)


@pytest.mark.parametrize("seed", range(6))
def test_polygons_with_bezier_edges_match_the_all_pairs_search(seed: int) -> None:
    rng = np.random.default_rng(200 + seed)
    v = _star(rng, int(rng.integers(4, 14)), 0.2)
    segs: list[Line | Bezier] = []
    for i in range(len(v)):
        a, b = v[i], v[(i + 1) % len(v)]
        if rng.random() < 0.5:
            segs.append(Line(tuple(a), tuple(b)))
            continue
        t = b - a
        n = np.array([t[1], -t[0]])  # outward on a counter-clockwise polygon
        c1 = a + t / 3 + rng.uniform(-0.3, 0.3) * n
        c2 = a + 2 * t / 3 + rng.uniform(-0.3, 0.3) * n
        segs.append(Bezier((tuple(a), tuple(c1), tuple(c2), tuple(b))))
    _assert_same(Path.from_segments(segs))


def test_the_cad_catalogue_matches_the_all_pairs_search() -> None:
    from pathlib import Path as FsPath

    from graspcore.families import path_of
    from graspcore.formats import parse_contour

    folder = FsPath(__file__).resolve().parents[2] / "samples" / "cad"
    counts = {}
    for f in sorted(folder.iterdir()):
        if f.suffix not in (".dxf", ".svg", ".csv") or f.name == "circle_360_lines.dxf":
            continue  # the 360-gon costs the quadratic reference 8 s; its 180 families are a golden case
        contour = parse_contour(f.read_bytes(), f.name)
        if contour.is_piecewise:
            counts[f.name] = _assert_same(path_of(contour))
    assert counts["gear20.dxf"] == (20, 280) and counts["hex_nut.dxf"] == (3, 3)


def test_candidates_are_few_on_a_polygonised_circle() -> None:
    """A regular 400-gon: each edge faces one edge and each vertex one vertex; the search keeps
    1,600 of the 320,000 pairs of its 800 elements (200 edge pairs, each edge with the two
    vertices at the ends of the opposite edge, each vertex with the opposite one and its two
    neighbours: the chords on the cones' edges, which the closed forms reject), and the 200
    families and 200 diagonals are found."""
    n = 400
    path = Path.polygon([[math.cos(2 * math.pi * k / n), math.sin(2 * math.pi * k / n)] for k in range(n)])
    corners = [c for c in path.corners if c.convex]
    a, b = _kernels.antiparallel_pairs(_type1_elements(path, corners), 1e-6 * path.size)
    assert a.size == 4 * n
    assert np.all(a <= b)
    fams, pts = exact_type1(path)
    assert len(fams) == n // 2 and len(pts) == n // 2


def test_antiparallel_pairs_on_hand_made_elements() -> None:
    """Lines facing each other across the inside pair; behind one another or side by side they
    do not; a full circle of normals (a Bézier loop's range) meets every corner."""
    rows = [
        [0, -math.pi / 2, 0, 1e-5, 0, 0, 1, 0],  # 0: bottom edge, normal -y
        [0, math.pi / 2, 0, 1e-5, 1, 1, 0, 1],  # 1: top edge above it, normal +y: a family
        [0, math.pi / 2, 0, 1e-5, 3, -1, 2, -1],  # 2: normal +y but below and to the side of 0
        [3, math.pi / 4, math.pi / 2, 1e-5, 0.5, 2, 0, 0],  # 3: a corner above 0, cone [45°, 135°]
        [2, 0, 2 * math.pi, 1e-5, 0, 0, 0, 0],  # 4: a polynomial piece, every normal
    ]
    a, b = _kernels.antiparallel_pairs(np.array(rows, dtype=np.float64), 1e-9)
    assert list(zip(a.tolist(), b.tolist(), strict=True)) == [(0, 1), (0, 3), (3, 4)]


def test_degenerate_roots_marks_lines_and_one_circle_per_root() -> None:
    """The per-root test of degenerate_roots against _same_circle on every piece pair: type 2
    roots on two lines or on two arcs of one circle (a slot's two ends are two circles, a rounded
    square's four fillets four), type 1 roots on two exact pieces."""
    from graspcore.families import _same_circle, degenerate_roots, path_of

    for path in (Path.slot(0.08, 0.02), Path.rounded_polygon([[0, 0], [0.04, 0], [0.04, 0.04], [0, 0.04]], 0.01)):
        contour = path.to_contour()
        segs = path_of(contour).segments
        m = len(segs)
        exclude = degenerate_roots(contour)
        assert exclude is not None
        i, j = np.meshgrid(np.arange(m), np.arange(m), indexing="ij")
        u1, u2 = (i.ravel() + 0.5) / m, (j.ravel() + 0.5) / m
        want = [
            (isinstance(segs[a], Line) and isinstance(segs[b], Line))
            or _same_circle(segs[a], segs[b], 1e-6 * path.size)
            for a, b in zip(i.ravel(), j.ravel(), strict=True)
        ]
        assert exclude("2s", u1, u2).tolist() == want
        assert exclude("1", u1, u2).all()  # lines and arcs only
        assert sum(want) > m  # beyond the diagonal: line pairs and the arcs of one circle
