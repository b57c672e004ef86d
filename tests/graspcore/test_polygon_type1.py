"""The compiled closed forms of the exact type 1 search (graspcore._polygon_c.line_families,
corner_line_points, corner_pairs, called by families._type1_of_pairs) against the Python they
replaced: every candidate pair of random polygons, all pairs, the same families and points bit
for bit, in the same order; and _polygon_c's hypot against math.hypot."""

from __future__ import annotations

import math

import numpy as np
import pytest

from graspcore import _polygon_c
from graspcore.families import (
    _POS_TOL,
    Family,
    Type1Point,
    _centroid,
    _corner_partners,
    _double_normal,
    _in_cone,
    _line_normal,
    _type1_of_pairs,
    _unit,
)
from graspcore.path import Line, Path


def _line_family(a: Line, b: Line, i: int, j: int, m: int, size: float, centroid: np.ndarray) -> Family | None:
    """families._line_family as it was in Python (two antiparallel lines overlapping across)."""
    na, nb = _line_normal(a), _line_normal(b)
    if float(na @ nb) > 0 or abs(float(na[0] * nb[1] - na[1] * nb[0])) > 1e-9:
        return None
    t = _unit(a.end - a.start)
    h = float((b.start - a.start) @ -na)
    if h <= 1e3 * _POS_TOL * size:
        return None
    xa0, xa1 = float(a.start @ t), float(a.end @ t)
    xb0, xb1 = float(b.end @ t), float(b.start @ t)
    lo, hi = max(xa0, xb0), min(xa1, xb1)
    if hi - lo <= 1e3 * _POS_TOL * size:
        return None

    def ends(x: float) -> tuple[float, float, np.ndarray, np.ndarray]:
        ta = (x - xa0) / (xa1 - xa0)
        tb = (xb1 - x) / (xb1 - xb0)
        return ta, tb, a.point(ta)[0], b.point(tb)[0]

    ta0, tb0, pa0, pb0 = ends(lo)
    ta1, tb1, pa1, pb1 = ends(hi)
    tar, tbr, _, _ = ends(min(max(float(centroid @ t), lo), hi))
    eps = 1e-12
    tar, tbr = min(max(tar, eps), 1 - eps), min(max(tbr, eps), 1 - eps)
    return Family(
        kind="edges",
        pieces=(i, j),
        u_ends=np.array([[(i + ta0) / m, (j + tb0) / m], [(i + ta1) / m, (j + tb1) / m]]),
        point_ends=np.array([[pa0, pb0], [pa1, pb1]]),
        u_rep=np.array([(i + tar) / m, (j + tbr) / m]),
    )


def _reference(path: Path) -> tuple[list[Family], list[Type1Point]]:
    """The Python loops over all pairs of a polygon (lines and convex corners only)."""
    segs = path.segments
    m = len(segs)
    size = path.size
    tol = _POS_TOL * size
    corners = [c for c in path.corners if c.convex]
    centroid = _centroid(path)
    fams = [
        f
        for i in range(m)
        for j in range(i + 1, m)
        if (f := _line_family(segs[i], segs[j], i, j, m, size, centroid))  # type: ignore[arg-type]
    ]
    pts: list[Type1Point] = []

    def add(ua, ub, pa, na, pb, nb, ca, cb, ia, ib):  # type: ignore[no-untyped-def]
        if ua > ub:
            ua, ub, pa, na, pb, nb, ca, cb, ia, ib = ub, ua, pb, nb, pa, na, cb, ca, ib, ia
        pts.append(Type1Point(np.array([ua, ub]), np.array([pa, pb]), np.array([na, nb]), (ca, cb), (ia, ib)))

    for k, c in enumerate(corners):
        for j in range(m):
            for ps, ns, ts in _corner_partners(c, segs[j], size):
                if math.hypot(*(c.point - ps)) <= 1e3 * tol:
                    continue
                d = _unit(c.point - ps)
                if _in_cone(c, d) and _double_normal(ps, ns, c.point, d, size):
                    add((j + ts) / m, c.index / m, ps, ns, c.point, d, False, True, j, c.index)
        for c2 in corners[k + 1 :]:
            v = c2.point - c.point
            if math.hypot(*v) <= tol:
                continue
            d = _unit(v)
            if _in_cone(c, -d) and _in_cone(c2, d):
                add(c.index / m, c2.index / m, c.point, -d, c2.point, d, True, True, c.index, c2.index)
    return fams, pts


@pytest.mark.parametrize("seed", range(8))
def test_compiled_pairs_equal_the_python_closed_forms(seed: int) -> None:
    rng = np.random.default_rng(300 + seed)
    n = int(rng.integers(4, 48))
    ang = np.sort(rng.uniform(0, 2 * np.pi, n)) if seed % 2 else np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = rng.uniform((1.0, 0.9, 0.5, 0.3)[seed % 4], 1.0, n)
    path = Path.polygon(0.05 * np.column_stack([r * np.cos(ang), r * np.sin(ang)]))
    m = len(path.segments)
    corners = [c for c in path.corners if c.convex]
    nc = len(corners)
    fa, pa = _reference(path)
    fb, pb = _type1_of_pairs(
        path,
        corners,
        [(i, j) for i in range(m) for j in range(i, m)],
        [(k, j) for k in range(nc) for j in range(m)],
        [(k, q) for k in range(nc) for q in range(k + 1, nc)],
    )
    assert len(fa) == len(fb) and len(pa) == len(pb) and len(pa) > 0
    for x, y in zip(fa, fb, strict=True):
        assert (x.kind, x.pieces) == (y.kind, y.pieces)
        for name in ("u_ends", "point_ends", "u_rep"):
            np.testing.assert_array_equal(getattr(x, name), getattr(y, name))
    for x, y in zip(pa, pb, strict=True):
        assert (x.pieces, x.at_corner) == (y.pieces, y.at_corner)
        for name in ("u", "points", "normals"):
            np.testing.assert_array_equal(getattr(x, name), getattr(y, name))


def test_hypot_is_math_hypot() -> None:
    rng = np.random.default_rng(0)
    xy = rng.normal(size=(20000, 2)) * np.exp(rng.uniform(-40, 40, size=(20000, 1)))
    xy[:10] = [[0, 0], [0, -3], [5e-324, 0], [1e-310, 3e-310], [math.inf, 1], [1, -math.inf], [1e308, 1e308],
               [-2, 0], [3, 4], [1e-300, 1e-300]]  # fmt: skip
    assert all(_polygon_c.py_hypot(x, y) == math.hypot(x, y) for x, y in xy.tolist())
    assert math.isnan(_polygon_c.py_hypot(math.nan, 1.0))


def test_dedupe_mask_equals_the_quadratic_greedy() -> None:
    """Each point dropped iff an earlier kept one matches it to h in every coordinate, in
    either order: near copies, swapped copies and copies just outside h."""
    rng = np.random.default_rng(5)
    base = rng.uniform(0, 1, (300, 2, 2))
    h = 1e-3
    noise = rng.uniform(-1.5 * h, 1.5 * h, (300, 2, 2))
    extra = base[rng.integers(0, 300, 400)] + noise[rng.integers(0, 300, 400)]
    extra[::3] = extra[::3, ::-1]  # the same grasp with the fingers swapped
    pts = np.concatenate([base, extra])[rng.permutation(700)]
    kept = np.zeros((0, 2, 2))
    want = []
    for p in pts:
        near = np.max(np.abs(kept - p), axis=(1, 2)) <= h
        swapped = np.max(np.abs(kept - p[::-1]), axis=(1, 2)) <= h
        dup = bool(np.any(near | swapped))
        want.append(not dup)
        if not dup:
            kept = np.concatenate([kept, p[None]])
    got = _polygon_c.dedupe_mask(np.ascontiguousarray(pts), h)
    assert got.tolist() == want and 300 < sum(want) < 700


def test_edges_contain_equals_family_contains() -> None:
    """Chords of a regular 12-gon's edge families, moved by up to tol in each coordinate, in either order,
    against every family: the compiled test and Family.contains agree on each."""
    from graspcore.families import exact_type1

    path = Path.polygon([[math.cos(2 * math.pi * k / 12), math.sin(2 * math.pi * k / 12)] for k in range(12)])
    fams, _ = exact_type1(path)
    assert len(fams) == 6
    rng = np.random.default_rng(9)
    tol = 1e-6
    f_of = rng.integers(0, 6, 600)
    lam = rng.uniform(-0.02, 1.02, 600)
    pe = np.array([f.point_ends for f in fams])[f_of]  # (600, end, finger, xy)
    pairs = (1 - lam)[:, None, None] * pe[:, 0] + lam[:, None, None] * pe[:, 1] + rng.uniform(-tol, tol, (600, 2, 2))
    pairs[::2] = pairs[::2, ::-1]
    fam = np.repeat(np.arange(6), 600)
    pt = np.tile(np.arange(600), 6)
    ends = np.ascontiguousarray(np.array([f.point_ends for f in fams]))
    got = _polygon_c.edges_contain(ends, fam, np.ascontiguousarray(pairs), pt, tol)
    want = [fams[f].contains(pairs[g, 0], pairs[g, 1], tol) for f, g in zip(fam.tolist(), pt.tolist(), strict=True)]
    assert got.tolist() == want and 50 < sum(want) < 600
