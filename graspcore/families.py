"""Exact type 1 grasps of lines, arcs and corners: families and corner seeds.

A type 1 grasp (S = 0) is a double normal: finger A's outward normal is ``-d`` and finger B's
is ``d``, where ``d`` is the unit chord from A to B. On a piecewise contour
(:mod:`graspcore.path`) these are found in closed form wherever both contacts lie on lines,
circular arcs or convex corners:

- two antiparallel lines that overlap across the chord carry a *family*: a segment of
  double normals (S = 0 on a straight segment of C-space, det J = 0 along it);
- two concentric arcs carry a family along an arc of angles;
- any other pair (line-arc, non-concentric arcs, a corner with anything) gives isolated
  double normals: on the line through the arc centres, the perpendicular from a corner, or
  the chord between two corners;
- at a convex corner a point finger's contact normal may be any direction of the corner's
  normal cone (Nguyen 1988): a corner contact is a double normal when the chord direction
  lies strictly inside the cone (on its edge it is the end of the neighbouring piece's
  double normal, found there).

Corners facing polynomial (Bézier) pieces are solved as polynomial roots. Pairs of which one
contact is on a polynomial piece and none on a corner are left to the isolated-seed search,
which handles generic curves.
"""

from __future__ import annotations

import math
import threading
import weakref
from collections import OrderedDict
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from graspcore import _kernels
from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.curves import CurveSets, degenerate_blocks
from graspcore.errors import ContourError
from graspcore.grasp import frozen_from, frozen_instance
from graspcore.path import Arc, Bezier, Corner, Line, Path, Segment, dilate
from graspcore.seeds import Seed

__all__ = [
    "CornerSeed",
    "Family",
    "FamilySeed",
    "FingerOffset",
    "Type1Point",
    "disc_offset",
    "exact_type1",
    "is_convex",
    "is_exact_piece",
    "offset_of",
    "path_of",
    "piecewise_seeds",
]

_ANG_TOL = 1e-9  # radians: parallel normals, strict cone interiors
_POS_TOL = 1e-9  # fraction of the size: coincident points, concentric centres


@dataclass(frozen=True)
class Type1Point:
    """One isolated double normal.

    Attributes
    ----------
    u : (2,) global parameters of fingers A and B (u[0] < u[1] after ordering).
    points : (2, 2) the contacts.
    normals : (2, 2) the contact normals used (outward; a corner's lies in its cone).
    at_corner : (2,) whether each finger sits on a convex corner.
    pieces : (2,) the piece index of each finger (a corner's is the piece starting there).
    """

    u: FloatArray
    points: FloatArray
    normals: FloatArray
    at_corner: tuple[bool, bool]
    pieces: tuple[int, int]


@dataclass(frozen=True)
class Family:
    """A continuum of double normals between two pieces.

    Attributes
    ----------
    kind : ``"edges"`` (antiparallel lines: a segment) or ``"arcs"`` (concentric arcs).
    pieces : (2,) the two pieces (finger A's first).
    u_ends : (2, 2) the parameters ``[[uA, uB] at one end, [uA, uB] at the other]``.
    point_ends : (2, 2, 2) the contacts at the two ends.
    u_rep : (2,) the representative grasp: the chord nearest the centroid.
    """

    kind: str
    pieces: tuple[int, int]
    u_ends: FloatArray
    point_ends: FloatArray
    u_rep: FloatArray

    def contains(self, pa: FloatArray, pb: FloatArray, tol: float) -> bool:
        """Whether the grasp with contacts ``pa``, ``pb`` (either order) is one of the family's."""
        for p, q in ((pa, pb), (pb, pa)):
            if self.kind == "edges":
                # a chord of the family: p at some λ along A's end points and q at the same λ on B's
                a0, a1 = self.point_ends[0, 0], self.point_ends[1, 0]
                ab = a1 - a0
                lam = float((p - a0) @ ab) / float(ab @ ab)
                if -1e-9 <= lam <= 1 + 1e-9:
                    pa = a0 + lam * ab
                    qb = self.point_ends[0, 1] + lam * (self.point_ends[1, 1] - self.point_ends[0, 1])
                    if float(np.hypot(*(pa - p))) <= tol and float(np.hypot(*(qb - q))) <= tol:
                        return True
            else:
                a0, a1 = self.point_ends[0, 0], self.point_ends[1, 0]
                b0, b1 = self.point_ends[0, 1], self.point_ends[1, 1]
                if _near_arc_chord(p, q, a0, a1, b0, b1, tol):
                    return True
        return False


def is_exact_piece(seg: Segment) -> bool:
    """Lines and arcs: pieces whose double normals this module finds in closed form."""
    return isinstance(seg, (Line, Arc))


def _near_arc_chord(
    p: FloatArray, q: FloatArray, a0: FloatArray, a1: FloatArray, b0: FloatArray, b1: FloatArray, tol: float
) -> bool:
    # a concentric family's chords all pass through the common centre: test the angular range
    # by the cross products with the end chords (the range is below π for a simple contour)
    da0, da1, dp = b0 - a0, b1 - a1, q - p
    c = _line_intersection(a0, da0, a1, da1)
    if c is None:
        return False
    r_a = float(np.hypot(*(a0 - c)))
    r_b = float(np.hypot(*(b0 - c)))
    if abs(float(np.hypot(*(p - c))) - r_a) > tol or abs(float(np.hypot(*(q - c))) - r_b) > tol:
        return False
    # p must lie between a0 and a1 along the arc (the shorter way), and q be p's partner
    v0, v1, vp = a0 - c, a1 - c, p - c
    span = math.atan2(_cross(v0, v1), float(v0 @ v1))
    rel = math.atan2(_cross(v0, vp), float(v0 @ vp))
    if span < 0:
        span, rel = -span, -rel
    if not (-1e-9 <= rel <= span + 1e-9):
        return False
    return abs(_cross(dp / max(float(np.hypot(*dp)), 1e-300), vp / max(float(np.hypot(*vp)), 1e-300))) <= 1e-7


def _line_intersection(p: FloatArray, d: FloatArray, q: FloatArray, e: FloatArray) -> FloatArray | None:
    den = _cross(d, e)
    if abs(den) <= 1e-15 * max(float(np.hypot(*d)) * float(np.hypot(*e)), 1e-300):
        return None
    t = _cross(q - p, e) / den
    return p + t * d


def _cross(a: FloatArray, b: FloatArray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _unit(v: FloatArray) -> FloatArray:
    return v / math.hypot(v[0], v[1])


def _line_normal(s: Line) -> FloatArray:
    t = _unit(s.end - s.start)
    return np.array([t[1], -t[0]])


def _arc_t(s: Arc, p: FloatArray, size: float) -> float | None:
    """Local parameter of point ``p`` (on the arc's circle) within the arc, or None."""
    phi = math.atan2(p[1] - s.center[1], p[0] - s.center[0])
    rel = (phi - s.theta0) if s.dtheta > 0 else (s.theta0 - phi)
    rel = rel % (2 * math.pi)
    span = abs(s.dtheta)
    tol = _POS_TOL * size / s.radius
    if rel > span + tol and rel > 2 * math.pi - tol:
        rel -= 2 * math.pi
    if -tol <= rel <= span + tol:
        return min(max(rel / span, 0.0), 1.0)
    return None


def _arc_normal(s: Arc, p: FloatArray) -> FloatArray:
    radial = _unit(p - np.array(s.center))
    return radial if s.dtheta > 0 else -radial


def _line_t(s: Line, p: FloatArray, size: float) -> float | None:
    d = s.end - s.start
    t = float((p - s.start) @ d) / float(d @ d)
    tol = _POS_TOL * size / s.length
    if -tol <= t <= 1 + tol:
        return min(max(t, 0.0), 1.0)
    return None


def _in_cone(c: Corner, direction: FloatArray) -> bool:
    """Strictly inside the convex corner's normal cone (away from both edges)."""
    a_in = math.atan2(c.normal_in[1], c.normal_in[0])
    rel = (math.atan2(direction[1], direction[0]) - a_in) % (2 * math.pi)
    return _ANG_TOL < rel < c.turn - _ANG_TOL


def _double_normal(pa: FloatArray, na: FloatArray, pb: FloatArray, nb: FloatArray, size: float) -> bool:
    """Chord A -> B runs along -na and along nb (both normals are unit)."""
    v = pb - pa
    ell = math.hypot(v[0], v[1])
    if ell <= 1e3 * _POS_TOL * size:
        return False
    d = v / ell
    return float(d @ -na) > 1 - 1e-12 and float(d @ nb) > 1 - 1e-12


def exact_type1(path: Path) -> tuple[list[Family], list[Type1Point]]:
    """Every family and every isolated double normal that involves only lines, arcs and
    convex corners, or a convex corner and a polynomial piece.

    Parameters
    ----------
    path : the contour's exact path (``Path.from_pieces(contour.pieces)``); piece ``i`` of the
        table is segment ``i`` and covers ``u`` in ``[i/m, (i+1)/m)``.

    Returns
    -------
    families : each continuum once (finger A on the lower-indexed piece).
    points : isolated double normals, ``u[0] < u[1]``, none of them on a family.

    Notes
    -----
    A double normal's two normals are antiparallel, so only pieces and corners whose normal
    ranges hold antiparallel directions can pair: the compiled search
    (:func:`graspcore._kernels.antiparallel_pairs`) sweeps their ranges round the circle of
    angles and keeps the pairs that also pass the exact geometric conditions (the partner on
    a line's inward side, with its foot on the line; a corner pair's chord in both cones), in
    O(n log n + candidates); each candidate is then solved in closed form here.
    """
    segs = path.segments
    m = len(segs)
    corners = [c for c in path.corners if c.convex]
    el = _type1_elements(path, corners)
    ia, ib = _kernels.antiparallel_pairs(el, _SEARCH_SLACK * path.size)
    smooth = ib < m
    on_corner = (ia < m) & (ib >= m)
    both = ia >= m
    # the order of the all-pairs loops (which of two coincident points is kept depends on it)
    cp = np.lexsort((ia[on_corner], ib[on_corner]))
    families, points = _type1_of_pairs(
        path,
        corners,
        list(zip(ia[smooth].tolist(), ib[smooth].tolist(), strict=True)),
        list(zip((ib[on_corner][cp] - m).tolist(), ia[on_corner][cp].tolist(), strict=True)),
        list(zip((ia[both] - m).tolist(), (ib[both] - m).tolist(), strict=True)),
        el[:m],
    )
    tol = 1e3 * _POS_TOL * path.size
    kept = _dedupe(points, _POS_TOL * path.size)
    on_family = _on_families(path, families, np.array([p.points for p in kept]).reshape(-1, 2, 2), tol)
    return families, [p for p, dropped in zip(kept, on_family, strict=True) if not dropped]


# the candidate search's geometric slack (fraction of the size): far above the closed forms'
# tolerances (_POS_TOL), so that it never drops a pair they accept
_SEARCH_SLACK = 1e-6
_NORMAL_PAD = 1e-5  # radians added to each normal range: the closed forms accept 1.5e-6


def _type1_elements(path: Path, corners: list[Corner]) -> FloatArray:
    """The table of :func:`graspcore._kernels.antiparallel_pairs`: one row per piece, then one
    per convex corner: kind, the outward normal's angle range (start, width, pad), geometry."""
    segs = path.segments
    m = len(segs)
    el = np.zeros((m + len(corners), 8))
    el[:, 3] = _NORMAL_PAD
    size = path.size
    all_lines = path._all_lines
    lines = list(range(m)) if all_lines else [i for i, s in enumerate(segs) if isinstance(s, Line)]
    if lines:
        ends = np.array([(*segs[i].p0, *segs[i].p1) for i in lines])  # type: ignore[union-attr]
        # the outward normal (t_y, -t_x) of a counter-clockwise path, as an angle
        el[lines, 1] = np.arctan2(-(ends[:, 2] - ends[:, 0]), ends[:, 3] - ends[:, 1])
        el[lines, 4:8] = ends
    for i, s in enumerate(() if all_lines else segs):  # a polygon has no arc or Bézier row
        row = el[i]
        if isinstance(s, Arc):
            # the normal at angle θ is radial on a convex arc (dθ > 0), the reverse on a concave one
            row[0] = 1
            row[1] = s.theta0 if s.dtheta > 0 else s.theta0 + s.dtheta + math.pi
            row[2] = abs(s.dtheta)
            row[3] += 1e3 * _POS_TOL * size / s.radius  # _arc_t's tolerance, as an angle
            row[4], row[5], row[6] = s.center[0], s.center[1], s.radius
        elif isinstance(s, Bezier):
            row[0] = 2
            row[1], row[2] = s.tangent_range  # kept on the Bézier: a drag's unmoved spans are the same objects
            row[1] -= math.pi / 2  # the outward normal is the tangent turned clockwise
    if corners:
        ni = np.array([c.normal_in for c in corners])
        el[m:, 0] = 3
        el[m:, 1] = np.arctan2(ni[:, 1], ni[:, 0])
        el[m:, 2] = [c.turn for c in corners]
        el[m:, 4:6] = np.array([c.point for c in corners])
    return el


def _type1_of_pairs(
    path: Path,
    corners: list[Corner],
    smooth: list[tuple[int, int]],
    corner_piece: list[tuple[int, int]],
    corner_corner: list[tuple[int, int]],
    pieces_el: FloatArray | None = None,
) -> tuple[list[Family], list[Type1Point]]:
    """The families and the double normals (before de-duplication) of the given candidates:
    piece pairs ``(i, j)``, ``i <= j``; (corner, piece) pairs, corners as indices into
    ``corners``; corner pairs ``(k, l)``, k < l. Points come in the order of the lists (piece
    pairs, then corner by corner its pieces and the later corners): :func:`_dedupe` keeps the
    first of two coincident ones. ``pieces_el``: the pieces' rows of :func:`_type1_elements`
    if known (their lines' ends are read there).

    Line pairs, (corner, line) pairs and corner pairs, the bulk on polygons, are solved in the
    compiled kernels (``_polygon_c.line_families``, ``corner_line_points``, ``corner_pairs``:
    the closed forms of two antiparallel lines, of :func:`_corner_partners` on a line and of
    the cone tests below, operation for operation, so the floats are the same); pairs with an
    arc or a polynomial piece here, in Python."""
    from graspcore import _polygon_c

    segs = path.segments
    m = len(segs)
    size = path.size
    tol = _POS_TOL * size
    centroid = _centroid(path)
    all_lines = path._all_lines
    is_line = np.ones(m, dtype=bool) if all_lines else np.array([isinstance(s, Line) for s in segs], dtype=bool)
    ends = np.full((m, 4), np.nan)
    li = np.flatnonzero(is_line)
    if li.size and pieces_el is not None:
        ends[li] = pieces_el[li, 4:8]  # the lines' (p0, p1), as _type1_elements stored them
    elif li.size:
        ends[li] = np.array([(*segs[i].p0, *segs[i].p1) for i in li.tolist()])  # type: ignore[union-attr]
    # the families by their pair's position in `smooth` (a pair of concentric arcs may give two)
    fam_at: dict[int, list[Family]] = {}
    # points as (key, point), sorted by key at the end into the order of the loops they came
    # from: piece pairs, then corner k's pieces (k, 0, pair, root), then its later corners (k, 1, ...)
    recs: list[tuple[tuple[int, int, int, int], Any]] = []
    sm = np.array(smooth, dtype=np.intp).reshape(-1, 2)
    both_lines = is_line[sm[:, 0]] & is_line[sm[:, 1]]
    q_ll = np.flatnonzero(both_lines & (sm[:, 0] != sm[:, 1]))
    if q_ll.size:
        keep, t, pts = _polygon_c.line_families(
            ends, np.ascontiguousarray(sm[q_ll, 0]), np.ascontiguousarray(sm[q_ll, 1]), size,
            float(centroid[0]), float(centroid[1]),
        )  # fmt: skip
        q = q_ll[keep]
        ij = sm[q].astype(np.float64)[:, :, None]  # (k, finger, 1)
        u = (ij + t) / m  # (k, finger, [end 0, end 1, representative])
        u_ends = np.ascontiguousarray(u[:, :, :2].transpose(0, 2, 1))  # (k, end, finger)
        u_rep = np.ascontiguousarray(u[:, :, 2])
        for qq, i, j, ue, pe, ur in zip(
            q.tolist(), sm[q, 0].tolist(), sm[q, 1].tolist(), list(u_ends), list(pts), list(u_rep), strict=True
        ):
            fam_at[qq] = [
                frozen_from(Family, {"kind": "edges", "pieces": (i, j), "u_ends": ue, "point_ends": pe, "u_rep": ur})
            ]

    def add_point(key, ua: float, ub: float, pa, na, pb, nb, ca: bool, cb: bool, ia: int, ib: int) -> None:  # type: ignore[no-untyped-def]
        if ua > ub:
            ua, ub, pa, na, pb, nb, ca, cb, ia, ib = ub, ua, pb, nb, pa, na, cb, ca, ib, ia
        recs.append(
            (
                key,
                Type1Point(
                    u=np.array([ua, ub]),
                    points=np.array([pa, pb], dtype=np.float64),
                    normals=np.array([na, nb], dtype=np.float64),
                    at_corner=(ca, cb),
                    pieces=(ia, ib),
                ),
            )
        )

    # ---- smooth piece pairs (i <= j) with an arc or a polynomial piece
    for qq in np.flatnonzero(~both_lines).tolist():
        i, j = int(sm[qq, 0]), int(sm[qq, 1])
        a, b = segs[i], segs[j]
        key = (-1, 0, qq, 0)
        if isinstance(a, Arc) and isinstance(b, Arc):
            if math.hypot(a.center[0] - b.center[0], a.center[1] - b.center[1]) <= tol:
                fam_at[qq] = _arc_families(a, b, i, j, m, size, centroid)
            elif i != j:
                for pa, na, ta, pb, nb, tb in _arc_arc_points(a, b, size):
                    add_point(key, (i + ta) / m, (j + tb) / m, pa, na, pb, nb, False, False, i, j)
        elif isinstance(a, (Line, Arc)) and isinstance(b, (Line, Arc)):
            line, arc = (a, b) if isinstance(a, Line) else (b, a)
            il, ia = (i, j) if isinstance(a, Line) else (j, i)
            for pl, nl, tl, pc, nc, tc in _line_arc_points(line, arc, size):  # type: ignore[arg-type]
                add_point(key, (il + tl) / m, (ia + tc) / m, pl, nl, pc, nc, False, False, il, ia)
    families = [f for qq in sorted(fam_at) for f in fam_at[qq]]
    # ---- corners against smooth pieces and against corners, corner by corner
    cpt = np.array([c.point for c in corners], dtype=np.float64).reshape(-1, 2)
    cni = np.array([c.normal_in for c in corners], dtype=np.float64).reshape(-1, 2)
    turn = np.array([c.turn for c in corners], dtype=np.float64)
    cidx = np.array([c.index for c in corners], dtype=np.intp)
    cp = np.array(corner_piece, dtype=np.intp).reshape(-1, 2)
    on_line = is_line[cp[:, 1]]
    q_cl = np.flatnonzero(on_line)
    arrays: list[tuple[np.ndarray, ...]] = []  # compiled points: keys, u, points, normals, flags, pieces
    if q_cl.size:
        keep, geo = _polygon_c.corner_line_points(
            cpt, cni, turn, ends, np.ascontiguousarray(cp[q_cl, 0]), np.ascontiguousarray(cp[q_cl, 1]), size
        )
        q = q_cl[keep]
        k, j = cp[q, 0], cp[q, 1]
        ic = cidx[k]
        keys = np.column_stack([k, np.zeros_like(k), q, np.zeros_like(k)])
        u = np.column_stack([(j + geo[:, 6]) / m, ic / m])
        pts = np.stack([geo[:, 0:2], cpt[k]], axis=1)
        nrm = np.stack([geo[:, 2:4], geo[:, 4:6]], axis=1)
        flags = np.column_stack([np.zeros(k.size, dtype=bool), np.ones(k.size, dtype=bool)])
        arrays.append((keys, u, pts, nrm, flags, np.column_stack([j, ic])))
    for qq in np.flatnonzero(~on_line).tolist():
        kk, j = int(cp[qq, 0]), int(cp[qq, 1])
        c = corners[kk]
        for sub, (ps, ns, ts) in enumerate(_corner_partners(c, segs[j], size)):
            if math.hypot(*(c.point - ps)) <= 1e3 * tol:
                continue
            d = _unit(c.point - ps)  # chord from the smooth finger to the corner
            if _in_cone(c, d) and _double_normal(ps, ns, c.point, d, size):
                add_point((kk, 0, qq, sub), (j + ts) / m, c.index / m, ps, ns, c.point, d, False, True, j, c.index)
    cc = np.array(corner_corner, dtype=np.intp).reshape(-1, 2)
    if cc.shape[0]:
        keep, d = _polygon_c.corner_pairs(
            cpt, cni, turn, np.ascontiguousarray(cc[:, 0]), np.ascontiguousarray(cc[:, 1]), size
        )
        ka, kb = cc[keep, 0], cc[keep, 1]
        keys = np.column_stack([ka, np.ones_like(ka), keep, np.zeros_like(ka)])
        u = np.column_stack([cidx[ka] / m, cidx[kb] / m])
        flags = np.ones((ka.size, 2), dtype=bool)
        arrays.append((keys, u, np.stack([cpt[ka], cpt[kb]], axis=1), np.stack([-d, d], axis=1), flags,
                       np.column_stack([cidx[ka], cidx[kb]])))  # fmt: skip
    found = [p for _, p in recs]
    key_rows = [np.array([k for k, _ in recs], dtype=np.intp).reshape(-1, 4)]
    for keys, u, pts, nrm, flags, pcs in arrays:
        swap = u[:, 0] > u[:, 1]  # finger A first (add_point's order)
        u[swap] = u[swap, ::-1]
        pts[swap] = pts[swap, ::-1]
        nrm[swap] = nrm[swap, ::-1]
        flags[swap] = flags[swap, ::-1]
        pcs[swap] = pcs[swap, ::-1]
        key_rows.append(keys.astype(np.intp))
        for fl, pc, ur, pr, nr in zip(flags.tolist(), pcs.tolist(), list(u), list(pts), list(nrm), strict=True):
            fields = {"u": ur, "points": pr, "normals": nr, "at_corner": (fl[0], fl[1]), "pieces": (pc[0], pc[1])}
            found.append(frozen_from(Type1Point, fields))
    # sorted by key (stable: a pair's points keep their order), as the list of (key, point) was
    k = np.concatenate(key_rows)
    return families, [found[i] for i in np.lexsort((k[:, 3], k[:, 2], k[:, 1], k[:, 0])).tolist()]


def _on_families(path: Path, families: list[Family], pairs: FloatArray, tol: float) -> NDArray[np.bool_]:
    """Whether each grasp of contacts ``pairs`` (k, 2, 2) is one of a family's
    (:meth:`Family.contains` with ``tol``), tested only against the families whose boxes
    hold its first contact (either side): a sort and a binary search, not every pair."""
    k = pairs.shape[0]
    out = np.zeros(k, dtype=bool)
    if k == 0 or not families:
        return out
    from graspcore import _polygon_c

    is_edge = np.array([f.kind == "edges" for f in families], dtype=bool)
    ends = np.ascontiguousarray(np.array([f.point_ends for f in families], dtype=np.float64))
    # (F, 2 sides, [x0, y0, x1, y1]): an edge family's is its end contacts' box (_family_boxes)
    lo, hi = np.minimum(ends[:, 0], ends[:, 1]), np.maximum(ends[:, 0], ends[:, 1])  # (F, side, xy)
    boxes = np.concatenate([lo, hi], axis=2)
    for f in np.flatnonzero(~is_edge).tolist():
        boxes[f] = _family_boxes(path, families[f])
    flat = np.ascontiguousarray(pairs, dtype=np.float64)
    order = np.argsort(pairs[:, 0, 0], kind="stable")
    xs = pairs[order, 0, 0]
    for side in range(2):
        # the points whose first contact's x is within family f's box on this side, all at once
        lo = np.searchsorted(xs, boxes[:, side, 0] - tol, side="left")
        hi = np.searchsorted(xs, boxes[:, side, 2] + tol, side="right")
        count = hi - lo
        fam = np.repeat(np.arange(len(families)), count)
        first = np.repeat(lo - np.concatenate([[0], np.cumsum(count)[:-1]]), count)
        pt = order[first + np.arange(fam.size)]
        a, b = boxes[fam, side], boxes[fam, 1 - side]
        p, q = pairs[pt, 0], pairs[pt, 1]
        inside = (
            (p[:, 1] >= a[:, 1] - tol)
            & (p[:, 1] <= a[:, 3] + tol)
            & (q[:, 0] >= b[:, 0] - tol)
            & (q[:, 0] <= b[:, 2] + tol)
            & (q[:, 1] >= b[:, 1] - tol)
            & (q[:, 1] <= b[:, 3] + tol)
        )
        fi, gi = fam[inside], pt[inside]
        # edge families compiled (_polygon_c.edges_contain: Family.contains' arithmetic), arcs here
        edge = is_edge[fi]
        if np.any(edge):
            fe, ge = np.ascontiguousarray(fi[edge]), np.ascontiguousarray(gi[edge])
            hit = _polygon_c.edges_contain(ends, fe, flat, ge, tol)
            out[gi[edge][hit]] = True
        for f, g in zip(fi[~edge].tolist(), gi[~edge].tolist(), strict=True):
            if not out[g]:
                out[g] = families[f].contains(pairs[g, 0], pairs[g, 1], tol)
    return out


def _family_boxes(path: Path, f: Family) -> FloatArray:
    """(2, 4) boxes [x0, y0, x1, y1] holding every contact of finger A's and B's side of a
    family: the end contacts' box for parallel edges (the contacts run along segments); for
    concentric arcs that of the arc between the end contacts (the shorter way, as in
    :meth:`Family.contains`), with the circle's extreme points inside that arc."""
    out = np.empty((2, 4))
    for side in range(2):
        e = f.point_ends[:, side]
        xs, ys = [e[0, 0], e[1, 0]], [e[0, 1], e[1, 1]]
        if f.kind == "arcs":
            s = path.segments[f.pieces[side]]
            assert isinstance(s, Arc)
            c = np.array(s.center)
            v0, v1 = e[0] - c, e[1] - c
            a0 = math.atan2(v0[1], v0[0])
            span = math.atan2(_cross(v0, v1), float(v0 @ v1))
            lo, hi = (a0, a0 + span) if span >= 0 else (a0 + span, a0)
            for q in range(-4, 5):  # an axis direction inside the arc (with a margin): its extreme
                if lo - 1e-6 <= q * math.pi / 2 <= hi + 1e-6:
                    xs.append(c[0] + s.radius * math.cos(q * math.pi / 2))
                    ys.append(c[1] + s.radius * math.sin(q * math.pi / 2))
        out[side] = [min(xs), min(ys), max(xs), max(ys)]
    return out


def _centroid(path: Path) -> FloatArray:
    import shapely

    poly = shapely.Polygon(path.polyline())
    c = poly.centroid
    return np.array([c.x, c.y])


def _dedupe(points: list[Type1Point], tol: float) -> list[Type1Point]:
    """The points in order, each dropped if one already kept has the same contacts (either
    order) to ``1e3 tol`` in every coordinate (compiled: ``_polygon_c.dedupe_mask``, a sort
    and binary searches on the first contact's x, O(n log n) plus the near pairs)."""
    from graspcore import _polygon_c

    if not points:
        return []
    pts = np.ascontiguousarray(np.array([p.points for p in points], dtype=np.float64).reshape(-1, 2, 2))
    keep = _polygon_c.dedupe_mask(pts, 1e3 * tol).tolist()
    return [p for p, k in zip(points, keep, strict=True) if k]


def _arc_families(a: Arc, b: Arc, i: int, j: int, m: int, size: float, centroid: FloatArray) -> list[Family]:
    """Concentric arcs: chords through the common centre, on opposite or on the same side."""
    c = np.array(a.center)
    out = []
    for k in (1, 0):  # θb = θa + kπ
        if i == j and k == 0:
            continue
        # finger A at angle θ on a; B at θ + kπ on b; test the double normal at the range's middle
        lo_a, hi_a = sorted((a.theta0, a.theta0 + a.dtheta))
        lo_b, hi_b = sorted((b.theta0 + 0.0, b.theta0 + b.dtheta))
        lo_b, hi_b = lo_b - k * math.pi, hi_b - k * math.pi
        best: tuple[float, float] | None = None
        if i == j:
            # one arc facing itself: finger A in its first part, B half a turn further on
            if hi_a - lo_a - math.pi > 1e3 * _POS_TOL * size / a.radius:
                best = (lo_a, hi_a - math.pi)
        else:
            # b's interval shifted by multiples of 2π to overlap a's
            for shift in (-4, -2, 0, 2, 4):
                lo = max(lo_a, lo_b + shift * math.pi)
                hi = min(hi_a, hi_b + shift * math.pi)
                if hi - lo > 1e3 * _POS_TOL * size / max(a.radius, b.radius) and (
                    best is None or hi - lo > best[1] - best[0]
                ):
                    best = (lo, hi)
        if best is None:
            continue
        lo, hi = best
        mid = 0.5 * (lo + hi)
        e = np.array([math.cos(mid), math.sin(mid)])
        pa = c + a.radius * e
        pb = c + b.radius * (e if k == 0 else -e)
        if not _double_normal(pa, _arc_normal(a, pa), pb, _arc_normal(b, pb), size):
            continue

        def uu(theta: float, k: int = k) -> tuple[float, float, FloatArray, FloatArray]:
            ea = np.array([math.cos(theta), math.sin(theta)])
            p = c + a.radius * ea
            q = c + b.radius * (ea if k == 0 else -ea)
            ta = _arc_t(a, p, size)
            tb = _arc_t(b, q, size)
            return (0.0 if ta is None else ta), (0.0 if tb is None else tb), p, q

        ta0, tb0, p0, q0 = uu(lo)
        ta1, tb1, p1, q1 = uu(hi)
        g = centroid - c
        rep = math.atan2(g[1], g[0]) if math.hypot(*g) > 1e-12 * size else mid
        # the chord nearest the centroid: the angle in [lo, hi] closest to its direction
        cands = [x for x in (rep + 2 * n * math.pi for n in range(-3, 4)) if lo <= x <= hi]
        if k == 1:
            cands += [x for x in (rep + math.pi + 2 * n * math.pi for n in range(-3, 4)) if lo <= x <= hi]
        theta_r = cands[0] if cands else (lo if abs(_wrap(rep - lo)) < abs(_wrap(rep - hi)) else hi)
        tar, tbr, _, _ = uu(theta_r)
        eps = 1e-12
        tar, tbr = min(max(tar, eps), 1 - eps), min(max(tbr, eps), 1 - eps)
        out.append(
            Family(
                kind="arcs",
                pieces=(i, j),
                u_ends=np.array([[(i + ta0) / m, (j + tb0) / m], [(i + ta1) / m, (j + tb1) / m]]),
                point_ends=np.array([[p0, q0], [p1, q1]]),
                u_rep=np.array([(i + tar) / m, (j + tbr) / m]),
            )
        )
    return out


def _wrap(x: float) -> float:
    return math.remainder(x, 2 * math.pi)


def _arc_arc_points(a: Arc, b: Arc, size: float) -> list[tuple]:
    ca, cb = np.array(a.center), np.array(b.center)
    e = _unit(cb - ca)
    out = []
    for sa in (1.0, -1.0):
        for sb in (1.0, -1.0):
            pa, pb = ca + sa * a.radius * e, cb + sb * b.radius * e
            ta, tb = _arc_t(a, pa, size), _arc_t(b, pb, size)
            if ta is None or tb is None:
                continue
            na, nb = _arc_normal(a, pa), _arc_normal(b, pb)
            if _double_normal(pa, na, pb, nb, size):
                out.append((pa, na, ta, pb, nb, tb))
    return out


def _line_arc_points(line: Line, arc: Arc, size: float) -> list[tuple]:
    n = _line_normal(line)
    c = np.array(arc.center)
    out = []
    for sgn in (1.0, -1.0):
        pc = c + sgn * arc.radius * n
        tc = _arc_t(arc, pc, size)
        if tc is None:
            continue
        pl = pc - float((pc - line.start) @ n) * n
        tl = _line_t(line, pl, size)
        if tl is None:
            continue
        nc = _arc_normal(arc, pc)
        if _double_normal(pl, n, pc, nc, size):
            out.append((pl, n, tl, pc, nc, tc))
    return out


def _corner_partners(c: Corner, s: Segment, size: float) -> list[tuple[FloatArray, FloatArray, float]]:
    """Points of ``s`` whose normal passes through the corner: (point, outward normal, t)."""
    p = c.point
    out = []
    if isinstance(s, Line):
        n = _line_normal(s)
        foot = p - float((p - s.start) @ n) * n
        t = _line_t(s, foot, size)
        if t is not None:
            out.append((foot, n, t))
    elif isinstance(s, Arc):
        centre = np.array(s.center)
        v = p - centre
        if math.hypot(*v) > _POS_TOL * size:
            e = _unit(v)
            for sgn in (1.0, -1.0):
                q = centre + sgn * s.radius * e
                t = _arc_t(s, q, size)
                if t is not None:
                    out.append((q, _arc_normal(s, q), t))
    elif isinstance(s, Bezier):
        # (p - r(t)) . r'(t) = 0: a polynomial in t, solved for its real roots in [0, 1]
        coef = s.power
        k = coef.shape[0] - 1
        d = coef[1:] * np.arange(1, k + 1)[:, None]
        rel = -coef.copy()
        rel[0] += p
        poly = np.zeros(2 * k)
        for ax in range(2):
            poly += np.convolve(rel[:, ax], d[:, ax])[: 2 * k]
        roots = np.roots(poly[::-1]) if np.any(poly != 0) else np.array([])
        for r in roots:
            if abs(r.imag) > 1e-9 or not -1e-12 <= r.real <= 1 + 1e-12:
                continue
            t = float(min(max(r.real, 0.0), 1.0))
            q = s.point(t)[0]
            tan = s.tangent(t)[0]
            out.append((q, np.array([tan[1], -tan[0]]), t))
    return out


# ===================================================================== seeds on piecewise contours
@dataclass(frozen=True, eq=False)
class FamilySeed(Seed):
    """A family of type 1 grasps, reported once, with its representative grasp's fields.

    Attributes (beyond :class:`~graspcore.seeds.Seed`, which describes the representative)
    ----------
    extent : (2, 2) ``[[s1a, s2a], [s1b, s2b]]``: the arc lengths of the fingers at the
        family's two ends (finger 1 on the first piece).
    family_kind : ``"edges"`` (a segment of C-space) or ``"arcs"`` (concentric arcs).
    u_ends : (2, 2) ``[[u1a, u2a], [u1b, u2b]]``: the parameters at the two ends, rows as in
        ``extent``. Each finger's u (and s) is linear along the family (lines and arcs have
        constant speed on a piece): member λ in [0, 1] is ``(1 - λ) u_ends[0] + λ u_ends[1]``.
    reachable_extent : None (not judged for a gripper), or (k, 2, 2) the sub-extents of
        members a gripper can take, rows as in ``extent`` (k = 0: none); set by
        :func:`graspcore.gripper.best_reachable_member`, which also moves the representative to the best of them.
    """

    extent: FloatArray = field(default_factory=lambda: np.full((2, 2), np.nan))
    family_kind: str = "edges"
    u_ends: FloatArray = field(default_factory=lambda: np.full((2, 2), np.nan))
    reachable_extent: FloatArray | None = None

    @property
    def display_kind(self) -> str:
        return "family"

    def to_dict(self) -> dict[str, object]:
        rep = Seed.to_dict(self)
        rep.pop("type")
        rep.pop("kind")
        out: dict[str, object] = {
            "type": "1",
            "kind": "family",
            "family": self.family_kind,
            "extent": [[float(x) for x in row] for row in self.extent],
            **rep,
        }
        if self.reachable_extent is not None:
            out["reachable_extent"] = [[[float(x) for x in row] for row in e] for e in self.reachable_extent]
        return out


@dataclass(frozen=True, eq=False)
class CornerSeed(Seed):
    """A type 1 grasp with a finger on a convex corner (its normal chosen in the cone).

    Attributes (beyond :class:`~graspcore.seeds.Seed`)
    ----------
    at_corner : (2,) which fingers sit on a corner. Their curvature is infinite, so J, det J
        and the first-order region are not defined there (NaN, written as null).
    """

    at_corner: tuple[bool, bool] = (False, False)

    def to_dict(self) -> dict[str, object]:
        out = Seed.to_dict(self)
        for key in ("det_j", "S"):
            v = out[key]
            out[key] = float(v) if isinstance(v, float) and math.isfinite(v) else None  # type: ignore[arg-type]
        out["at_corner"] = list(self.at_corner)
        return out


def exact_seeds(
    contour: Contour, seeds: tuple[Seed, ...], notes: tuple[str, ...], mu_static: float
) -> tuple[tuple[Seed, ...], tuple[str, ...]]:
    """The analysis hook: :func:`piecewise_seeds` on a piecewise contour; on a convex B-spline
    every grasp is put on the hull (its boundary is its hull)."""
    if contour.is_piecewise:
        out, extra = piecewise_seeds(contour, seeds, mu_static)
        return out, notes + extra
    if seeds and is_convex(contour) and not all(sd.on_hull for sd in seeds):
        return tuple(replace(sd, on_hull=True) for sd in seeds), notes
    return seeds, notes


def polynomial_curvature(contour: Contour) -> float:
    """Largest |κ| on the contour's curved polynomial pieces (33 samples each; 0 if none)."""
    tab = np.asarray(contour.pieces)
    m = tab.shape[0]
    terms = (tab.shape[1] - 2) // 2
    curved = np.flatnonzero(
        (tab[:, 0] == 0)
        & (np.any(tab[:, 3 : 1 + terms] != 0, axis=1) | np.any(tab[:, 3 + terms : 1 + 2 * terms] != 0, axis=1))
    )
    if curved.size == 0:
        return 0.0
    t = np.linspace(0.0, 1.0, 33)[:-1] + 1.0 / 64
    u = ((curved[:, None] + t[None, :]) / m).ravel()
    return float(np.max(np.abs(contour.frame(u, with_s=False, with_dkappa=False).kappa)))


@dataclass(frozen=True, eq=False)
class FingerOffset:
    """A part's ρ-offset for disc fingers, and where the disc touches the part.

    The offset is the outer boundary of part ⊕ disc (:func:`graspcore.path.dilate`): a point
    finger on it is a disc of radius ρ touching the part. Offset piece ``k`` (row ``k`` of
    ``contour.pieces``) keeps the disc on the part's piece ``source_piece[k]``.

    Attributes
    ----------
    contour : the offset (m pieces), what the point-finger analysis runs on.
    part : the part's contour.
    rho : the disc radius ρ (metres, > 0); that asked for, but 1e-9 larger for a gap exactly 2ρ wide
        (:func:`graspcore.path.dilate`).
    source_piece : (m,) int, the part's piece (row of ``part.pieces``) the disc touches along
        offset piece ``k``; for a corner arc the piece that starts at the corner.
    at_corner : (m,) bool, offset piece ``k`` is an arc of radius ρ about a convex corner of the
        part: the disc touches the corner (its centre) alone.
    wedged : (m,) bool, offset piece ``k`` starts at a concave corner of the offset where the
        disc touches the part at two points, :meth:`wedge_contacts` (a concave corner of the
        part, or a notch, slot or mouth the disc bridges).
    """

    contour: Contour
    part: Contour
    rho: float
    source_piece: np.ndarray
    at_corner: np.ndarray
    wedged: np.ndarray

    def contact_points(self, u: FloatArray) -> FloatArray:
        """The contact points on the part (n, 2) of the discs centred at the offset's global
        parameters ``u`` (n,): ``c - ρ n(c)`` with ``n`` the offset's outward unit normal
        (exact on lines and arcs, within 1e-7 of the size on offsets of polynomial pieces);
        a centre on a corner arc touches the corner itself. At a wedged corner (``u = k/m``)
        this is the contact of piece ``k``; :meth:`wedge_contacts` gives both."""
        uu = np.mod(np.atleast_1d(np.asarray(u, dtype=np.float64)), 1.0)
        m = self.contour.n_pieces
        fr = self.contour.frame(uu, with_s=False, with_dkappa=False)
        out = fr.r - self.rho * fr.n
        k = np.minimum((uu * m).astype(np.intp), m - 1)
        corner = self.at_corner[k]
        if np.any(corner):
            tab = np.asarray(self.contour.pieces)
            out[corner] = tab[k[corner], 1:3]  # the arc's centre is the part's corner
        return out

    def wedge_contacts(self) -> tuple[np.ndarray, FloatArray]:
        """The wedged corners: their offset piece indices ``k`` (w,) and the two contacts
        (w, 2, 2), ``[k, 0]`` at the end of piece ``k - 1``, ``[k, 1]`` at the start of ``k``."""
        k = np.flatnonzero(self.wedged)
        m = self.contour.n_pieces
        u_in = (k - 1) % m + (1.0 - 1e-12)
        before = self.contact_points(np.mod(u_in, m) / m)
        after = self.contact_points(k / m)
        return k, np.stack([before, after], axis=1) if k.size else np.zeros((0, 2, 2))


def disc_offset(contour: Contour, rho: float) -> FingerOffset:
    """The ρ-offset of ``contour`` for disc fingers of radius ``rho`` (metres) with its contact
    map (:class:`FingerOffset`); it exists for every valid part (piecewise or B-spline).

    Raises
    ------
    ContourError
        If ``rho`` is not a finite number > 0 or more than 100 times the part's size.
    """
    rho = float(rho)
    if not (math.isfinite(rho) and rho > 0):
        raise ContourError(f"the finger radius must be a finite number > 0, got {rho!r}")
    found = contour.memo.get(("disc_offset", rho))
    if found is not None:
        return found
    off = dilate(path_of(contour), rho)
    result = FingerOffset(
        contour=off.path._offset_contour().with_contact_radius(off.rho),  # judged at c - ρ n
        part=contour,
        rho=off.rho,
        source_piece=off.source,
        at_corner=off.at_corner,
        wedged=off.wedged,
    )
    if result.contour.n_pieces != off.source.size:
        raise ContourError("internal: the offset contour has a different number of pieces than its path")
    # on the contours themselves (Contour.memo): the part keeps its offsets, the offset its map
    result.contour.memo["offset_of"] = result
    contour.memo[("disc_offset", rho)] = result
    return result


def offset_of(contour: Contour) -> FingerOffset | None:
    """The :class:`FingerOffset` whose ``contour`` is ``contour`` (built by :func:`disc_offset`
    or :func:`finger_offset` and still alive), else None (the contour is a part itself)."""
    return contour.memo.get("offset_of")


def finger_offset(contour: Contour, rho: float) -> Contour:
    """The contour a disc finger of radius ``rho`` (metres) sees: the ρ-offset, the outer
    boundary of part ⊕ disc (:func:`disc_offset`), the path of the disc's centre, carrying ρ
    as its :attr:`~graspcore.contour.Contour.contact_radius`, so that its analysis judges each
    grasp at the contacts p = c - ρ n on the part (MATH.md, "Disc fingers: S at the contact
    points"). ``rho = 0`` is the part itself; :func:`offset_of` maps the result back."""
    rho = float(rho)
    if not (math.isfinite(rho) and rho >= 0):
        raise ContourError(f"the finger radius must be a finite number >= 0, got {rho!r}")
    if rho == 0:
        return contour
    return disc_offset(contour, rho).contour


def degenerate_roots(contour: Contour) -> Callable[[str, FloatArray, FloatArray], np.ndarray] | None:
    """For a piecewise contour, the predicate marking the isolated-seed search's roots that the
    exact treatment replaces (type 1 on two lines/arcs) or that lie on continua (type 2 on two
    lines or one circle); None for a B-spline."""
    if not contour.is_piecewise:
        return None
    path = path_of(contour)
    segs = path.segments
    m = len(segs)
    exact = np.array([is_exact_piece(s) for s in segs])
    line = np.array([isinstance(s, Line) for s in segs])
    tol = 1e-6 * path.size
    # per piece, the circle of an arc (NaN elsewhere): two pieces are on one circle when both
    # are arcs whose centres and radii agree to tol (_same_circle), tested per root
    circ = np.full((m, 3), np.nan)
    for k, s in enumerate(segs):
        if isinstance(s, Arc):
            circ[k] = (s.center[0], s.center[1], s.radius)

    def exclude(typ: str, u1: FloatArray, u2: FloatArray) -> np.ndarray:
        i = np.minimum((np.mod(u1, 1.0) * m).astype(np.intp), m - 1)
        j = np.minimum((np.mod(u2, 1.0) * m).astype(np.intp), m - 1)
        if typ == "1":
            return exact[i] & exact[j]
        a, b = circ[i], circ[j]
        same_circle = (np.abs(a[:, 2] - b[:, 2]) <= tol) & (np.hypot(a[:, 0] - b[:, 0], a[:, 1] - b[:, 1]) <= tol)
        return (line[i] & line[j]) | same_circle

    return exclude


_PATHS: weakref.WeakKeyDictionary[Contour, Path] = weakref.WeakKeyDictionary()


def mask_degenerate_curves(contour: Contour, curves: CurveSets) -> CurveSets:
    """The curve sets with their points inside :func:`degenerate_blocks` removed (the
    polylines are split there) and the blocks listed in ``curves.degenerate``."""
    if curves.degenerate:
        return curves  # traced around the blocks already (graspcore.curves.curve_sets)
    blocks = degenerate_blocks(contour)
    if not blocks:
        return curves
    out: dict[str, Sequence[Any]] = {}
    for name in ("symmetry", "anti_symmetry", "critical"):
        mine = np.array([b[1:] for b in blocks if b[0] == name])
        polys = curves.by_name(name)
        if mine.size == 0:
            out[name] = polys
            continue
        kept: list[Any] = []
        for poly in polys:
            s1, s2 = poly[:, 0:1], poly[:, 1:2]
            inside = np.any(
                (s1 >= mine[None, :, 0])
                & (s1 <= mine[None, :, 1])
                & (s2 >= mine[None, :, 2])
                & (s2 <= mine[None, :, 3]),
                axis=1,
            )
            if not inside.any():
                kept.append(poly)
                continue
            # split into the runs outside the blocks
            edges = np.flatnonzero(np.diff(np.concatenate([[1], inside.astype(np.int8), [1]])))
            for a, b in zip(edges[::2], edges[1::2], strict=True):
                if b - a >= 2:
                    kept.append(poly[a:b])
        out[name] = tuple(kept)
    return CurveSets(
        symmetry=out["symmetry"],
        anti_symmetry=out["anti_symmetry"],
        critical=out["critical"],
        traced_residual=curves.traced_residual,
        degenerate=blocks,
    )


def path_of(contour: Contour) -> Path:
    """The segments of a contour's piece table (no validation: the contour is valid; cached)."""
    found = _PATHS.get(contour)
    if found is None:
        found = _PATHS[contour] = _path_of(contour)
    return found


def _path_of(contour: Contour) -> Path:
    tab = np.asarray(contour.pieces)
    terms = (tab.shape[1] - 2) // 2
    # every row's kind and degree from the whole table at once (a polygon of 1,600 sides in
    # 2 ms); lines get the same floats as a row loop (x1 = c0 + c1, the sum of two terms)
    arc = tab[:, 0] == 1.0
    nz = (tab[:, 1 : 1 + terms] != 0) | (tab[:, 1 + terms : 1 + 2 * terms] != 0)  # (m, terms)
    last = np.where(nz.any(axis=1), terms - 1 - np.argmax(nz[:, ::-1], axis=1), 1)
    deg = np.maximum(1, last)
    line = (~arc & (deg == 1)).tolist()
    x0, dx, y0, dy = (tab[:, c].tolist() for c in (1, 2, 1 + terms, 2 + terms))
    curved = np.flatnonzero(~arc & (deg > 1))
    beziers = dict(zip(curved.tolist(), _beziers_of_rows(tab, curved, deg[curved]), strict=True))
    segs: list[Segment] = []
    for k, is_line in enumerate(line):
        if is_line:
            segs.append(Line((x0[k], y0[k]), (x0[k] + dx[k], y0[k] + dy[k])))
        elif arc[k]:
            row = tab[k]
            segs.append(Arc((float(row[1]), float(row[2])), float(row[3]), float(row[4]), float(row[5])))
        else:
            segs.append(beziers[k])
    return Path(segments=tuple(segs))


def _beziers_of_rows(tab: FloatArray, rows: NDArray[np.intp], degrees: NDArray[np.intp]) -> list[Bezier]:
    """The Béziers of POLY rows ``rows`` of degrees ``degrees`` (>= 2), interned by the row's
    bytes: a drag moves one control point of a B-spline, and the other spans' Béziers come
    back as the same objects with their memoised tangents, lengths and offsets (a pure function
    of the row). One pass under the lock for the rows already known, then the new ones built."""
    from graspcore.path import _power_to_bezier_points

    terms = (tab.shape[1] - 2) // 2
    keys = [tab[k].tobytes() for k in rows.tolist()]
    with _BEZIERS_LOCK:
        known = [_BEZIERS.get(key) for key in keys]
        for key, b in zip(keys, known, strict=True):
            if b is not None:
                _BEZIERS.move_to_end(key)
    out: list[Bezier] = []
    built: list[tuple[bytes, Bezier]] = []
    for key, b, k, d in zip(keys, known, rows.tolist(), degrees.tolist(), strict=True):
        if b is None:
            row = tab[k]
            coef = np.column_stack([row[1 : 1 + terms], row[1 + terms : 1 + 2 * terms]])[: d + 1]
            b = Bezier(tuple(_power_to_bezier_points(coef)))
            built.append((key, b))
        out.append(b)
    if built:
        with _BEZIERS_LOCK:
            for key, b in built:
                _BEZIERS.setdefault(key, b)  # another thread's copy of the same row: either serves
            while len(_BEZIERS) > _BEZIERS_KEPT:
                _BEZIERS.popitem(last=False)
    return out


_BEZIERS: OrderedDict[bytes, Bezier] = OrderedDict()
_BEZIERS_KEPT = 4096  # about two drags of a 2,000-span spline
_BEZIERS_LOCK = threading.Lock()


def is_convex(contour: Contour) -> bool:
    """Whether the contour bounds a convex region: no concave corner and κ >= 0 everywhere
    (on the dense samples, to round-off)."""
    # the curvature test first: it reads the cached dense frames, the corners need a pass
    kappa = contour.dense_frames[:, 4]
    if not float(np.min(kappa)) >= -1e-9 * float(np.max(np.abs(kappa)) or 1.0):
        return False
    corners = contour.corners
    return not (len(corners) and float(np.min(corners.angle)) < 0)


def piecewise_seeds(
    contour: Contour, seeds: tuple[Seed, ...], mu_static: float
) -> tuple[tuple[Seed, ...], tuple[str, ...]]:
    """The isolated-seed search's output made exact on lines, arcs and corners.

    Type 1 points with both fingers on lines or arcs are replaced by the closed-form ones
    (:func:`exact_type1`): families once each, isolated double normals, and corner grasps;
    type 2 points with both fingers on lines, or on one circle, are dropped (there det J ≡ 0:
    α depends on the chord's direction only, or the circle is symmetric about every
    diameter, so every such point lies on a continuum of them); anything on a
    family is dropped. On a convex contour every grasp is on the hull. Re-ranked.
    """
    from graspcore.seeds import _rank_order

    path = path_of(contour)
    m = len(path.segments)
    exact = [is_exact_piece(s) for s in path.segments]
    lines = [isinstance(s, Line) for s in path.segments]
    families, points = exact_type1(path)
    tol = 1e-6 * path.size

    def piece(u: float) -> int:
        return min(math.floor((u % 1.0) * m), m - 1)

    kept: list[Seed] = []
    for sd in seeds:
        i, j = piece(float(sd.grasp.u[0])), piece(float(sd.grasp.u[1]))
        if sd.type == "1" and exact[i] and exact[j]:
            continue
        if sd.type != "1" and ((lines[i] and lines[j]) or _same_circle(path.segments[i], path.segments[j], tol)):
            continue
        kept.append(sd)
    # anything on a family is dropped (each seed tested against the families near it only)
    contacts = np.array([sd.grasp.points for sd in kept]).reshape(-1, 2, 2)
    kept = [sd for sd, on in zip(kept, _on_families(path, families, contacts, tol), strict=True) if not on]
    new: list[Seed] = []
    new.extend(_family_seeds(contour, families, mu_static))
    new.extend(_point_seeds(contour, points, mu_static))
    convex = is_convex(contour)
    if convex:
        kept = [replace(sd, on_hull=True) for sd in kept]
    notes = []
    if families:
        notes.append(
            f"{len(families)} families of type 1 grasps (parallel edges or concentric arcs), each reported once"
        )
    # ranked as rank_seeds does; the new seeds were built here and are seen by no one yet, so
    # their rank (and hull flag) is set in place, not by a copy of each (the kept ones are copied)
    out = kept + new
    ranked: list[Seed] = []
    for r, i in enumerate(_rank_order(out)):
        sd = out[i]
        if i < len(kept):
            ranked.append(frozen_instance(type(sd), **{**sd.__dict__, "rank": r}))
        else:
            sd.__dict__["rank"] = r
            if convex:
                sd.__dict__["on_hull"] = True
            ranked.append(sd)
    return tuple(ranked), tuple(notes)


def _same_circle(a: Segment, b: Segment, tol: float) -> bool:
    """Both arcs of one circle: there det J ≡ 0, every type 2 point lies on a continuum."""
    return (
        isinstance(a, Arc)
        and isinstance(b, Arc)
        and abs(a.radius - b.radius) <= tol
        and math.hypot(a.center[0] - b.center[0], a.center[1] - b.center[1]) <= tol
    )


def _family_seeds(contour: Contour, families: list[Family], mu: float) -> list[Seed]:
    if not families:
        return []
    from graspcore.seeds import _make_seeds

    found = [("1", float(f.u_rep[0]), float(f.u_rep[1]), 0.0) for f in families]
    ends = contour.s_of_u(np.array([f.u_ends for f in families]).ravel()).reshape(-1, 2, 2)
    # the representatives built as family seeds at once, in the families' order (each
    # family's seed is the one at its u_rep; the class and the fields a family adds given)
    extra: list[dict[str, object]] = [
        {"extent": ends[k], "family_kind": f.kind, "u_ends": f.u_ends.copy(), "reachable_extent": None}
        for k, f in enumerate(families)
    ]
    reps = _make_seeds(contour, found, mu, [False] * len(found), ranked=False, cls=FamilySeed, extra=extra)
    classes = _family_class(np.array([rep.spring_hessian for rep in reps], dtype=np.float64).reshape(-1, 2, 2))
    for rep, cl in zip(reps, classes, strict=True):
        rep.__dict__["stability"] = cl  # built just above, not yet seen by anyone
    return list(reps)


def _family_class(hessians: FloatArray) -> list[str]:
    """The class of family representatives from their spring Hessians (k, 2, 2): along the
    family P is constant (a zero eigenvalue), so the class is that of the other, transverse
    direction, whose eigenvalue is the trace."""
    return ["stable" if t > 0 else "unstable" for t in (hessians[:, 0, 0] + hessians[:, 1, 1]).tolist()]


def _as_family_seed(
    rep: Seed, extent: FloatArray, kind: str, u_ends: FloatArray, reachable: FloatArray | None,
    stability: str | None = None,
) -> FamilySeed:  # fmt: skip
    """The family seed whose representative is ``rep`` (a type 1 seed of the family);
    ``stability`` its class if known (:func:`_family_class`)."""
    fields = dict(rep.__dict__)  # every field of a frozen dataclass built by __init__ or frozen_instance
    fields["stability"] = _family_class(rep.spring_hessian[None])[0] if stability is None else stability
    return frozen_instance(
        FamilySeed, **fields, extent=extent, family_kind=kind, u_ends=u_ends, reachable_extent=reachable
    )


def _point_seeds(contour: Contour, points: list[Type1Point], mu: float) -> list[Seed]:
    from graspcore.grasp import Grasp
    from graspcore.seeds import _make_seeds

    smooth = [p for p in points if not any(p.at_corner)]
    corner = [p for p in points if any(p.at_corner)]
    out: list[Seed] = []
    if smooth:
        found = [("1", float(p.u[0]), float(p.u[1]), 0.0) for p in smooth]
        out.extend(_make_seeds(contour, found, mu, [True] * len(found)))
    if not corner:
        return out
    # every grasp's arrays as rows of one array each (the values the per-grasp loop made)
    n = len(corner)
    u_raw = np.array([p.u for p in corner], dtype=np.float64).reshape(n, 2)
    pts = np.array([p.points for p in corner], dtype=np.float64).reshape(n, 2, 2)
    nrm = np.array([p.normals for p in corner], dtype=np.float64).reshape(n, 2, 2)
    at_corner = [p.at_corner for p in corner]
    at = np.array(at_corner, dtype=bool).reshape(n, 2)
    intervals = _corner_safe_intervals(contour, corner, mu, (u_raw, pts, nrm, at))
    # the parameters, arc lengths, curvatures and hull flags of all corner grasps at once
    # (each row is evaluated on its own: the values of one call per grasp)
    u_all = np.mod(u_raw, 1.0)
    s_all = contour.s_of_u(u_all.ravel()).reshape(-1, 2)
    k_all = contour.frame(u_all.ravel(), with_s=False, with_dkappa=False).kappa.reshape(-1, 2)
    hull_all = contour.supports_at(pts.reshape(-1, 2), nrm.reshape(-1, 2)).reshape(-1, 2)
    d = pts[:, 1] - pts[:, 0]
    ell = np.hypot(d[:, 0], d[:, 1]).tolist()
    kappa = np.where(at, math.inf, k_all)
    classes = _corner_classes(d, nrm, at, kappa)
    hull = (hull_all[:, 0] & hull_all[:, 1]).tolist()
    alpha = np.zeros((n, 2))
    nan4 = np.full((n, 3, 2, 2), np.nan)  # jacobian, centres, spring Hessian
    rows = zip(list(u_all), list(s_all), list(pts), list(nrm), list(kappa), list(alpha), list(nan4), strict=True)
    for ci, (u, s, pt, nr, kap, al, nans) in enumerate(rows):
        grasp = frozen_from(
            Grasp,
            {
                "u": u,
                "s": s,
                "points": pt,
                "normals": nr,
                "kappa": kap,
                "length": ell[ci],
                "alpha": al,
                "friction": 0.0,
                "feasible": True,
                "jacobian": nans[0],
                "det_j": math.nan,
                "centres": nans[1],
            },
        )
        sd = frozen_from(
            CornerSeed,
            {
                "type": "1",
                "kind": "min",
                "grasp": grasp,
                "residual": 0.0,
                "stability": classes[ci],
                "on_hull": hull[ci],
                "safe_interval": intervals[ci],
                "mu_static": mu,
                "region_area": math.nan,
                "rank": 0,
                "spring_hessian": nans[2],
                "isolated": True,
                "at_corner": at_corner[ci],
            },
        )
        out.append(sd)
    return out


def _corner_classes(d: FloatArray, normals: FloatArray, at_corner: NDArray[np.bool_], kappa: FloatArray) -> list[str]:
    """The class of each corner grasp, from its chord ``d`` (n, 2) from finger A to B, its
    ``normals`` (n, 2, 2), ``at_corner`` (n, 2) and ``kappa`` (n, 2). Spring P = l²/2: moving
    a corner finger onto either edge shortens the chord at first order (a kink maximum); a
    smooth finger's direction is 1 ± κ D·n as in the smooth case. All directions shorten:
    unstable; all lengthen: stable; else conditional."""
    dn = d[:, 0, None] * normals[:, :, 0] + d[:, 1, None] * normals[:, :, 1]  # (n, 2)
    with np.errstate(invalid="ignore"):
        h = np.stack([1.0 + kappa[:, 0] * dn[:, 0], 1.0 - kappa[:, 1] * dn[:, 1]], axis=1)
    h = np.where(at_corner, -1.0, h)
    neg, pos = np.all(h < 0, axis=1).tolist(), np.all(h > 0, axis=1).tolist()
    return ["unstable" if a else "stable" if b else "conditional" for a, b in zip(neg, pos, strict=True)]


def _corner_safe_intervals(
    contour: Contour,
    points: list[Type1Point],
    mu: float,
    arrays: tuple[FloatArray, FloatArray, FloatArray, NDArray[np.bool_]] | None = None,
) -> FloatArray:
    """Exact safe intervals (n, 2, 2) of grasps with a corner finger, each finger moved with the
    other fixed: a fixed corner finger keeps α = 0 while the chord stays in its cone (else the
    angle to the cone), a moved finger has the normal of the piece it moves onto. Marched piece
    by piece to the first crossing of S = μ (:func:`graspcore.stability.safe_offsets`).
    ``arrays``: the points' u (n, 2), points and normals (n, 2, 2) and at_corner (n, 2) if
    the caller has them stacked."""
    from graspcore.stability import safe_offsets

    n = len(points)
    if n == 0:
        return np.zeros((0, 2, 2))
    m = contour.n_pieces
    # one problem per (grasp, moving finger, side), in that order
    if arrays is None:
        u = np.array([p.u for p in points], dtype=np.float64).reshape(n, 2)
        pts = np.array([p.points for p in points], dtype=np.float64).reshape(n, 2, 2)
        nrm = np.array([p.normals for p in points], dtype=np.float64).reshape(n, 2, 2)
        at = np.array([p.at_corner for p in points], dtype=bool).reshape(n, 2)
    else:
        u, pts, nrm, at = arrays
    g_idx = np.repeat(np.arange(n), 4)
    k_idx = np.tile(np.array([0, 0, 1, 1]), n)
    sign = np.tile(np.array([-1.0, 1.0, -1.0, 1.0]), n)
    start = np.mod(u[g_idx, k_idx], 1.0)
    fixed = pts[g_idx, 1 - k_idx]
    fixed_n = nrm[g_idx, 1 - k_idx]
    cone = np.zeros(g_idx.size)
    on = np.flatnonzero(at[g_idx, 1 - k_idx])
    if on.size:
        # the fixed finger's corner: the piece starting there (u m is an integer to round-off)
        at_piece = np.mod(np.rint(u[g_idx[on], 1 - k_idx[on]] * m).astype(np.intp), m)
        # the convex corners' cones as arrays, looked up by the piece index (the same floats)
        convex = [c for c in path_of(contour).corners if c.convex]
        where = np.full(m, -1, dtype=np.intp)
        where[[c.index for c in convex]] = np.arange(len(convex))
        row = where[at_piece]
        if np.any(row < 0):
            raise KeyError(int(at_piece[int(np.argmax(row < 0))]))  # not a convex corner (as the dict lookup was)
        fixed_n[on] = np.array([c.normal_in for c in convex], dtype=np.float64).reshape(-1, 2)[row]
        cone[on] = np.array([c.turn for c in convex], dtype=np.float64)[row]
    reach = safe_offsets(contour, start, sign, fixed, fixed_n, mu, fixed_cone=cone)
    out = np.zeros((n, 2, 2))
    out[g_idx, k_idx, (sign > 0).astype(int)] = sign * reach
    return out
