"""Convex decomposition of an outline: constrained Delaunay triangles merged by Hertel–Mehlhorn.

MuJoCo collides a mesh through its convex hull, so a non-convex outline needs convex pieces
(``docs/MATH.md``, "Physics"). The outline is first cut to a polyline whose chords stay within
``tol`` of the curve (denser where it bends), triangulated without new vertices (a constrained
Delaunay triangulation, which avoids the slivers ear clipping makes at boundary vertices), and
the triangles are merged greedily across their shared diagonals, longest first, as long as the
union stays convex (Hertel–Mehlhorn: at most four times the fewest pieces possible).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from graspcore._types import FloatArray
from graspcore.contour import Contour

DEFAULT_TOL = 2e-5  # largest gap between a chord of the polyline and the curve (m)
DEFAULT_TURN = math.radians(2.0)  # largest turn of the curve along one chord (rad)
_MAX_SPACING_REL = 0.04  # longest polyline edge, relative to the contour size


@dataclass(frozen=True, eq=False)
class Decomposition:
    """Convex pieces of a polygonal outline.

    Attributes
    ----------
    vertices : (m, 2) the polyline (counter-clockwise), contour frame.
    pieces : convex polygons, each a tuple of vertex indices, counter-clockwise.
    hull : (h,) vertex indices of the polyline's convex hull, counter-clockwise.
    """

    vertices: FloatArray
    pieces: tuple[tuple[int, ...], ...]
    hull: tuple[int, ...]

    def piece_points(self) -> list[FloatArray]:
        """Each piece as an (k, 2) array of points."""
        return [self.vertices[list(p)] for p in self.pieces]


def outline_polyline(contour: Contour, tol: float = DEFAULT_TOL, turn: float = DEFAULT_TURN) -> FloatArray:
    """Points on the curve (m, 2), counter-clockwise, whose chords stay within about ``tol`` of it
    and along each of which the curve turns by at most about ``turn`` (rad).

    The sagitta of a chord h on a bend of curvature κ is h²|κ|/8, and the curve turns by h|κ|
    along it, so the points are spread evenly in the measure
    ∫ max(√(|κ|/(8 tol)), |κ|/turn, 1/h_max) ds, h_max = 4 % of the contour size. The turn
    bounds the error of a facet's normal, which is the contact normal a finger feels: on a tip
    of 1.5 mm radius a 20 µm sagitta alone allows facets 19° apart, an error in S of ~0.17.
    """
    if not (math.isfinite(tol) and tol > 0):
        raise ValueError(f"the polyline tolerance must be a positive length, got {tol!r}")
    u = np.asarray(contour.dense_u)
    fr = np.asarray(contour.dense_frames)
    signed = fr[:, 4]
    kappa = np.abs(signed)
    ds = fr[:, 5] / u.size  # |dr/du| du
    h_max = _MAX_SPACING_REL * contour.size
    if not (math.isfinite(turn) and turn > 0):
        raise ValueError(f"the polyline's turn per chord must be a positive angle, got {turn!r}")
    # the turn on convex arcs only: a concave arc's extra points would all be reflex vertices,
    # each forcing a cut between convex pieces (and a finger fits a concave arc only where it
    # bends more gently than the finger)
    density = np.maximum(np.maximum(np.sqrt(kappa / (8.0 * tol)), np.maximum(signed, 0.0) / turn), 1.0 / h_max)
    g = density * ds
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (g + np.roll(g, -1)))])
    corner = np.asarray(contour.corners.index)
    if corner.size == 0:
        count = max(12, math.ceil(cum[-1]))
        targets = np.arange(count) * (cum[-1] / count)
    else:
        # every corner is a vertex (spread between corners, not across them: a chord across
        # a corner would cut it off, 0.9 mm deep on the L-bracket at 4 % spacing)
        step = u.size // contour.n_pieces  # dense samples per piece: the corner of piece i is 32 i
        at = cum[corner * step]
        span: FloatArray = np.diff(np.concatenate([at, [at[0] + cum[-1]]]))
        per = np.maximum(1, np.ceil(span * max(1.0, 12.0 / cum[-1])).astype(np.intp))
        first = np.repeat(np.cumsum(per) - per, per)
        k = np.arange(int(per.sum())) - first
        targets = np.mod(np.repeat(at, per) + k * np.repeat(span / per, per), cum[-1])
    uu = np.interp(targets, cum, np.concatenate([u, [1.0]]))
    return np.asarray(contour.point(np.mod(uu, 1.0)), dtype=np.float64)


def _cross(o: FloatArray, a: FloatArray, b: FloatArray) -> float:
    return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))


def triangulate(vertices: FloatArray) -> list[tuple[int, int, int]]:
    """Constrained Delaunay triangles of a simple CCW polygon (m, 2), as CCW index triples."""
    import shapely

    poly = shapely.Polygon(vertices)
    if not poly.is_valid:
        raise ValueError(f"the outline polyline is not a simple polygon ({shapely.is_valid_reason(poly)})")
    index = {(float(x), float(y)): i for i, (x, y) in enumerate(vertices)}
    if len(index) != vertices.shape[0]:
        raise ValueError("the outline polyline repeats a vertex")
    if not hasattr(shapely, "constrained_delaunay_triangles"):  # shapely < 2.1
        return ear_clip(vertices)
    tris: list[tuple[int, int, int]] = []
    for t in shapely.get_parts(shapely.constrained_delaunay_triangles(poly)):
        coords = np.asarray(t.exterior.coords)[:3]
        try:
            ijk = [index[(float(x), float(y))] for x, y in coords]
        except KeyError as exc:  # a Steiner point: not expected from a polygon's CDT
            raise ValueError("the triangulation added a vertex") from exc
        a, b, c = ijk
        if _cross(vertices[a], vertices[b], vertices[c]) < 0:
            a, b, c = a, c, b
        tris.append((a, b, c))
    return tris


def ear_clip(vertices: FloatArray) -> list[tuple[int, int, int]]:
    """Triangles of a simple CCW polygon (m, 2) by ear clipping, as CCW index triples.

    The fallback where shapely has no constrained Delaunay triangulation; each ear taken is the
    one with the largest smallest angle, which keeps slivers away from the boundary vertices.
    Clipping a vertex changes the score of its two neighbours (their triangles change) and can
    only free an ear that it blocked (a point inside its triangle): every other score stands, so
    only those are evaluated again, which gives the same ears as scoring all of them each time.
    """
    idx = list(range(vertices.shape[0]))
    v = vertices

    def quality(i: int) -> float:
        ia, ib, ic = idx[i - 1], idx[i], idx[(i + 1) % len(idx)]
        a, b, c = v[ia], v[ib], v[ic]
        if _cross(a, b, c) <= 0:
            return -1.0
        lo, hi = np.minimum(np.minimum(a, b), c), np.maximum(np.maximum(a, b), c)
        others = np.asarray(idx)
        p = v[others]
        near = np.all((p >= lo) & (p <= hi), axis=1) & (others != ia) & (others != ib) & (others != ic)
        p = p[near]
        if p.shape[0]:
            inside = (
                ((b[0] - a[0]) * (p[:, 1] - a[1]) - (b[1] - a[1]) * (p[:, 0] - a[0]) >= 0)
                & ((c[0] - b[0]) * (p[:, 1] - b[1]) - (c[1] - b[1]) * (p[:, 0] - b[0]) >= 0)
                & ((a[0] - c[0]) * (p[:, 1] - c[1]) - (a[1] - c[1]) * (p[:, 0] - c[0]) >= 0)
            )
            if np.any(inside):
                return -1.0
        sides = [b - a, c - b, a - c]
        angles = []
        for k in range(3):
            e1, e2 = -sides[k - 1], sides[k]
            angles.append(math.atan2(abs(float(e1[0] * e2[1] - e1[1] * e2[0])), float(e1 @ e2)))
        return min(angles)

    tris: list[tuple[int, int, int]] = []
    scores = [quality(i) for i in range(len(idx))]
    while len(idx) > 3:
        best = int(np.argmax(scores))
        if scores[best] < 0:
            raise ValueError("the outline polyline has no ear: it is not a simple polygon")
        tris.append((idx[best - 1], idx[best], idx[(best + 1) % len(idx)]))
        del idx[best]
        del scores[best]
        m = len(idx)
        for i in {(best - 1) % m, best % m} | {i for i, q in enumerate(scores) if q < 0}:
            scores[i] = quality(i)
    tris.append((idx[0], idx[1], idx[2]))
    return tris


def merge_convex(vertices: FloatArray, triangles: list[tuple[int, int, int]]) -> list[tuple[int, ...]]:
    """Hertel–Mehlhorn: merge CCW triangles across shared edges, longest first, while convex.

    A diagonal (a, b) between pieces P (edge a→b) and Q (edge b→a) is removed iff the merged
    polygon stays convex at a (between P's vertex before a and Q's vertex after a) and at b.
    """
    pieces: dict[int, list[int]] = {k: list(t) for k, t in enumerate(triangles)}
    owner: dict[tuple[int, int], int] = {}
    for k, t in pieces.items():
        for i in range(3):
            owner[(t[i], t[(i + 1) % 3])] = k
    diagonals = sorted(
        {(min(a, b), max(a, b)) for (a, b) in owner if (b, a) in owner},
        key=lambda e: -float(np.hypot(*(vertices[e[0]] - vertices[e[1]]))),
    )
    scale = float(np.max(np.ptp(vertices, axis=0))) ** 2
    eps = 1e-12 * scale
    for a0, b0 in diagonals:
        a, b = a0, b0
        if (a, b) not in owner or (b, a) not in owner:
            continue
        p_id, q_id = owner[(a, b)], owner[(b, a)]
        if p_id == q_id:
            continue
        p, q = pieces[p_id], pieces[q_id]
        ia, ja = p.index(a), q.index(a)
        ib, jb = p.index(b), q.index(b)
        p_prev_a, p_next_b = p[(ia - 1) % len(p)], p[(ib + 1) % len(p)]
        q_next_a, q_prev_b = q[(ja + 1) % len(q)], q[(jb - 1) % len(q)]
        v = vertices
        if _cross(v[p_prev_a], v[a], v[q_next_a]) < -eps or _cross(v[q_prev_b], v[b], v[p_next_b]) < -eps:
            continue
        # merged cycle: P from b round to a, then Q strictly between a and b
        merged = [p[(ib + i) % len(p)] for i in range((ia - ib) % len(p) + 1)]
        merged += [q[(ja + i) % len(q)] for i in range(1, (jb - ja) % len(q))]
        del owner[(a, b)], owner[(b, a)]
        del pieces[q_id]
        pieces[p_id] = merged
        for i in range(len(merged)):
            owner[(merged[i], merged[(i + 1) % len(merged)])] = p_id
    return [tuple(pc) for pc in pieces.values()]


def _hull_indices(vertices: FloatArray) -> tuple[int, ...]:
    from graspcore._hull import convex_hull

    return tuple(int(i) for i in convex_hull(vertices))


def decompose(contour: Contour, tol: float = DEFAULT_TOL) -> Decomposition:
    """Convex pieces of the contour's polyline (see the module docstring)."""
    verts = outline_polyline(contour, tol)
    pieces = merge_convex(verts, triangulate(verts))
    return Decomposition(vertices=verts, pieces=tuple(pieces), hull=_hull_indices(verts))
