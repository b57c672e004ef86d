"""Convex hulls: of a planar point set (Andrew's monotone chain, compiled in ``_kernels_c``),
and the exact support function of a piece table (:func:`support_table`, :func:`support`).

The contour's hull is drawn on every frame of a drag; ``scipy.spatial.ConvexHull`` took
2.6 ms on the 2048 dense samples of a 64-point contour, this takes ~0.1 ms (the sort).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from graspcore import _kernels_c, _smooth_c
from graspcore._types import FloatArray


def convex_hull(points: ArrayLike) -> NDArray[np.intp]:
    """Indices of the convex hull's vertices of ``points`` (m, 2), counter-clockwise, starting
    at the lowest-leftmost point; points on a hull edge are not vertices.

    Parameters
    ----------
    points
        Finite coordinates, shape (m, 2), m >= 1.
    """
    p = np.ascontiguousarray(points, dtype=np.float64)
    order = np.lexsort((p[:, 1], p[:, 0]))
    return order[_kernels_c.hull_chain(np.ascontiguousarray(p[order]))]


# ---------------------------------------------------------------------------- exact support of a piece table
_BINS = 1024  # angular bins of the candidate lists (speed only: every bin lists a superset)
_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True, eq=False)
class SupportTable:
    """The pieces of a table that can carry a support point, prepared for :func:`support`.

    A support point ``argmax e·r`` of a direction ``e`` is a piece end, an interior point of a
    POLY piece where ``e·r'(t) = 0`` and the outward normal is ``e``, or the point ``c + R e``
    of a convex arc whose angular range holds ``e`` (a concave arc's interior never is: its
    outward normal there is ``-e``). A piece whose enclosure (a POLY piece's Bézier control
    polygon, an arc's circumscribed polygon) lies strictly inside the hull of the curve's
    samples carries none and is left out, and so are straight pieces (a flat edge along
    ``e⊥`` ties with its ends) and the piece ends strictly inside that hull.

    The kept ends are reduced to their own convex hull, whose vertex for ``e`` is found by
    binary search on its edges' normal angles; the kept pieces are listed in angular bins by
    the range of outward normals they can have (a POLY piece's from its hodograph's control
    points, an arc's exactly), so a direction meets only the few pieces of its bin.

    Attributes
    ----------
    m : pieces in the table (``u = (i + t) / m``).
    vert_p, vert_u : (v, 2), (v,) the hull of the kept piece ends, CCW, and their parameters.
    vert_ang : (v,) increasing normal angle of the edge from vertex i to i + 1 (rad).
    poly_index : (p,) the POLY pieces kept; poly_coef (p, n + 1, 2) their power coefficients
        of ``r(t)``, poly_dcoef (p, n, 2) those of ``r'(t)``.
    poly_bins : (_BINS + 1,) CSR offsets into poly_list (indices into the kept POLY pieces).
    arc_index : (a,) the convex arcs kept; arc_c (a, 2), arc_r, arc_th0, arc_dth (a,) theirs;
        arc_bins, arc_list likewise.
    """

    m: int
    vert_p: FloatArray
    vert_u: FloatArray
    vert_ang: FloatArray
    poly_index: NDArray[np.intp]
    poly_coef: FloatArray
    poly_dcoef: FloatArray
    poly_bins: NDArray[np.intp]
    poly_list: NDArray[np.intp]
    arc_index: NDArray[np.intp]
    arc_c: FloatArray
    arc_r: FloatArray
    arc_th0: FloatArray
    arc_dth: FloatArray
    arc_bins: NDArray[np.intp]
    arc_list: NDArray[np.intp]


def _angle_bins(lo: FloatArray, width: FloatArray) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """CSR lists of the intervals ``[lo, lo + width]`` (rad, width >= 2π: every bin) meeting
    each of :data:`_BINS` equal angular bins: offsets (_BINS + 1,) and interval indices."""
    # compiled (a counting sort: numpy's stable argsort of the bins, the same lists)
    return _smooth_c.angle_bins(
        np.ascontiguousarray(lo, dtype=np.float64), np.ascontiguousarray(width, dtype=np.float64), _BINS, 1e-9
    )


def _hodograph_normal_range(dbern: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Outward normal angles (p,) lo and widths (p,) covering every ``(t_y, -t_x)`` of POLY
    pieces whose hodograph control points are ``dbern`` (p, n, 2): the cone of those points
    turned by -90°; a cone of π or more (or a vanishing control point) covers every angle."""
    ang = np.arctan2(dbern[:, :, 1], dbern[:, :, 0])
    rel = np.mod(ang - ang[:, :1] + math.pi, _TWO_PI) - math.pi  # about the first point
    lo = ang[:, 0] + rel.min(axis=1) - 0.5 * math.pi
    width = rel.max(axis=1) - rel.min(axis=1)
    tiny = np.hypot(dbern[:, :, 0], dbern[:, :, 1]).min(axis=1) <= 1e-12 * np.abs(dbern).max(axis=(1, 2))
    full = (width >= math.pi - 1e-9) | tiny
    return lo, np.where(full, _TWO_PI, width)


def _strictly_inside(hull: FloatArray, q: FloatArray, margin: float) -> NDArray[np.bool_]:
    """Whether points ``q`` (k, 2) lie inside the convex CCW polygon ``hull`` (h, 2) by more than
    ``margin``: the sector of ``q`` seen from an interior point, found by binary search, names
    the one edge to test (O(k log h), not k × h)."""
    o = hull.mean(axis=0)
    ang = np.arctan2(hull[:, 1] - o[1], hull[:, 0] - o[0])
    q_ang = np.arctan2(q[:, 1] - o[1], q[:, 0] - o[0])
    # the sector search and the edge test compiled, after numpy's angles (the same floats)
    return _smooth_c.strictly_inside(np.ascontiguousarray(hull), ang, np.ascontiguousarray(q), q_ang, float(margin))


@lru_cache(maxsize=8)
def _bernstein_matrix(n: int) -> FloatArray:
    """``B`` (n + 1, n + 1): Bernstein coefficients ``b = B a`` of power coefficients ``a`` of degree n."""
    b = np.zeros((n + 1, n + 1))
    for j in range(n + 1):
        for i in range(j + 1):
            b[j, i] = math.comb(j, i) / math.comb(n, i)
    b.flags.writeable = False
    return b


def _arc_enclosure(c: FloatArray, r: FloatArray, th0: FloatArray, dth: FloatArray) -> FloatArray:
    """(a, 6, 2) polygons containing each arc (|dθ| ≤ 2π): its ends and the corners of the
    tangent polygon of four equal sub-arcs (each ≤ 90°, so the corners lie at r / cos(δ/2))."""
    delta = dth / 4.0
    mid = th0[:, None] + (np.arange(4)[None, :] + 0.5) * delta[:, None]
    rr = (r / np.cos(0.5 * delta))[:, None]
    corner = np.stack([c[:, 0:1] + rr * np.cos(mid), c[:, 1:2] + rr * np.sin(mid)], axis=2)
    ends = [np.stack([c[:, 0] + r * np.cos(t), c[:, 1] + r * np.sin(t)], axis=1)[:, None] for t in (th0, th0 + dth)]
    return np.concatenate([ends[0], corner, ends[1]], axis=1)


def support_table(pieces: FloatArray, samples: FloatArray) -> SupportTable:
    """Prepare the exact support of a piece table (see :class:`SupportTable`).

    Parameters
    ----------
    pieces : (m, W) piece table (:mod:`graspcore.pieces`).
    samples : (k, 2) points on the curve (their hull prunes pieces; any curve points will do,
        denser prunes more).
    """
    from graspcore import pieces as _pc

    tab = np.asarray(pieces, dtype=np.float64)
    m = tab.shape[0]
    start, _ = _pc.end_points(tab)
    nc = _pc.poly_terms(tab)
    kind = tab[:, _pc.KIND]
    # a polygon's hull is that of its vertices: its samples (32 an edge, 50,000 on 1,600
    # edges, most of the table's cost) lie on its edges and can only add round-off
    straight = (
        bool(np.all(kind == _pc.PieceKind.POLY))
        and not np.any(tab[:, 3 : 1 + nc])
        and not np.any(tab[:, 3 + nc : 1 + 2 * nc])
    )
    pts = start if straight else np.vstack([samples, start])
    hull = pts[convex_hull(pts)]
    hx, hy = hull[:, 0], hull[:, 1]  # per column: numpy's axis-0 reductions of (k, 2) are slow
    # a point is pruned only when it is inside by more than the rounding of the test
    size = math.hypot(float(hx.max() - hx.min()), float(hy.max() - hy.min()))
    margin = 1e-12 * (size + max(float(np.abs(hx).max()), float(np.abs(hy).max())))
    can_prune = hull.shape[0] >= 3
    keep_v = ~_strictly_inside(hull, start, margin) if can_prune else np.ones(m, dtype=np.bool_)
    vert_idx = np.flatnonzero(keep_v)
    if vert_idx.size == 0:  # every end inside (a flower of convex arcs): keep them all, it is harmless
        vert_idx = np.arange(m)
    vh = vert_idx[convex_hull(start[vert_idx])] if vert_idx.size >= 3 else vert_idx
    vp = start[vh]
    edge = np.roll(vp, -1, axis=0) - vp
    vang = np.arctan2(-edge[:, 0], edge[:, 1])  # outward normal (e_y, -e_x) of a CCW edge
    vang = vang[0] + np.mod(vang - vang[0], _TWO_PI)  # increasing around the hull (convex)

    poly = np.flatnonzero(kind == _pc.PieceKind.POLY)
    top = max(2, _pc._used_terms(tab))
    n = top - 1  # degree
    coef = np.stack([tab[poly, 1 : 1 + top], tab[poly, 1 + nc : 1 + nc + top]], axis=2)  # (p, n+1, 2)
    # a straight piece has no interior extreme point (a flat edge along e⊥ ties with its ends)
    bent = np.any(coef[:, 2:] != 0, axis=(1, 2))
    poly, coef = poly[bent], coef[bent]
    if poly.size and can_prune:
        ctrl = np.einsum("ji,pid->pjd", _bernstein_matrix(n), coef)
        inside = _strictly_inside(hull, ctrl.reshape(-1, 2), margin).reshape(poly.size, n + 1)
        live = ~np.all(inside, axis=1)
        poly, coef = poly[live], coef[live]
    dcoef = coef[:, 1:] * np.arange(1, n + 1)[None, :, None]
    dbern = np.einsum("ji,pid->pjd", _bernstein_matrix(n - 1), dcoef)
    poly_bins, poly_list = _angle_bins(*_hodograph_normal_range(dbern))

    arc = np.flatnonzero((kind == _pc.PieceKind.ARC) & (tab[:, _pc.ARC_DTHETA] > 0))
    ac = tab[arc][:, [_pc.ARC_CX, _pc.ARC_CY]]
    ar, a0, ad = (tab[arc, col] for col in (_pc.ARC_R, _pc.ARC_THETA0, _pc.ARC_DTHETA))
    if arc.size and can_prune:
        enc = _arc_enclosure(ac, ar, a0, ad)
        live = ~np.all(_strictly_inside(hull, enc.reshape(-1, 2), margin).reshape(arc.size, -1), axis=1)
        arc, ac, ar, a0, ad = arc[live], ac[live], ar[live], a0[live], ad[live]
    arc_bins, arc_list = _angle_bins(a0, ad)  # a convex arc's outward normal at θ is θ
    return SupportTable(
        m=m,
        vert_p=np.ascontiguousarray(vp),
        vert_u=vh / m,
        vert_ang=vang,
        poly_index=poly.astype(np.intp),
        poly_coef=np.ascontiguousarray(coef),
        poly_dcoef=np.ascontiguousarray(dcoef),
        poly_bins=poly_bins,
        poly_list=poly_list,
        arc_index=arc.astype(np.intp),
        arc_c=np.ascontiguousarray(ac),
        arc_r=ar,
        arc_th0=a0,
        arc_dth=ad,
        arc_bins=arc_bins,
        arc_list=arc_list,
    )


def _horner(c: FloatArray, t: FloatArray) -> FloatArray:
    """Values of polynomials with power coefficients ``c`` (k, q) at ``t`` (k, r), shape (k, r)."""
    out = np.repeat(c[:, -1:], t.shape[1], axis=1)
    for j in range(c.shape[1] - 2, -1, -1):
        out = out * t + c[:, j : j + 1]
    return out


def unit_roots(c: FloatArray) -> FloatArray:
    """Real roots in [0, 1] of polynomials with power coefficients ``c`` (k, q + 1), as (k, q)
    with NaN for missing ones; every root (a near-double one as its real part) is found.

    Degree ≤ 2 in closed form (the stable pair ``q / a``, ``c / q``), higher degrees as the
    eigenvalues of the companion matrices (grouped by their effective degree); then two
    Newton steps polish each root.
    """
    k, q1 = c.shape
    q = q1 - 1
    out = np.full((k, max(q, 1)), np.nan)
    scale = np.max(np.abs(c), axis=1)
    big = np.abs(c) > 1e-14 * scale[:, None]
    deg = np.where(big.any(axis=1), q - np.argmax(big[:, ::-1], axis=1), 0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        low = deg <= 2
        if np.any(low):
            cc = np.zeros((int(low.sum()), 3))
            cc[:, : min(3, q1)] = c[low, : min(3, q1)]
            quad = deg[low] == 2
            a2, b, c0 = np.where(quad, cc[:, 2], 0.0), cc[:, 1], cc[:, 0]
            disc = b * b - 4.0 * a2 * c0
            qq = -0.5 * (b + np.copysign(np.sqrt(np.maximum(disc, 0.0)), b))
            r1 = np.where(quad, qq / a2, np.where(deg[low] == 1, -c0 / b, np.nan))
            r2 = np.where(quad, c0 / qq, np.nan)
            # a discriminant negative by rounding: a double root, -b / 2a
            near = (disc < 0) & (-disc <= 1e-12 * (b * b + np.abs(4.0 * a2 * c0)))
            r1 = np.where(quad & near, -b / (2.0 * a2), r1)
            r2 = np.where(quad & (disc < 0), np.nan, r2)
            r1 = np.where(quad & (disc < 0) & ~near, np.nan, r1)
            out[low, 0] = r1
            if out.shape[1] > 1:
                out[low, 1] = r2
        for d in range(3, q + 1):
            sel = np.flatnonzero(deg == d)
            if sel.size == 0:
                continue
            lead = c[sel, d]
            comp = np.zeros((sel.size, d, d))
            comp[:, np.arange(d - 1), np.arange(1, d)] = 1.0
            comp[:, d - 1, :] = -c[sel, :d] / lead[:, None]
            ev = np.linalg.eigvals(comp)
            ok = np.abs(ev.imag) <= 1e-6 * (1.0 + np.abs(ev.real))
            out[sel, :d] = np.where(ok, ev.real, np.nan)
        dc = c[:, 1:] * np.arange(1, q1)[None, :] if q1 > 1 else np.zeros((k, 1))
        for _ in range(2):
            f, df = _horner(c, out), _horner(dc, out)
            step = np.where(np.abs(df) > 0, f / df, 0.0)
            out = np.where(np.abs(step) < 0.1, out - step, out)
        inside = (out >= -1e-12) & (out <= 1.0 + 1e-12)
    return np.where(inside, np.clip(out, 0.0, 1.0), np.nan)


def _bin_pairs(
    bins: NDArray[np.intp], lists: NDArray[np.intp], b: NDArray[np.intp]
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """(direction, item) pairs of every item listed in each direction's bin ``b`` (k,)."""
    count = bins[b + 1] - bins[b]
    di = np.repeat(np.arange(b.size), count)
    offs = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)
    return di, lists[np.repeat(bins[b], count) + offs]


def support(table: SupportTable, directions: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Exact support ``h(e) = max e·r`` of the curve of ``table``, a maximiser and the point.

    Parameters
    ----------
    table : from :func:`support_table`.
    directions : (k, 2) unit vectors ``e``.

    Returns
    -------
    h : (k,); u : (k,) global parameter of a support point; points : (k, 2) ``r(u)``.
    """
    e = np.ascontiguousarray(np.atleast_2d(np.asarray(directions, dtype=np.float64)))
    k = e.shape[0]
    ex, ey = e[:, 0], e[:, 1]
    phi = np.arctan2(ey, ex)
    # the piece ends: the hull vertex whose normal cone holds e (and its neighbours, for ties)
    nv = table.vert_p.shape[0]
    va = table.vert_ang
    j = np.searchsorted(va, va[0] + np.mod(phi - va[0], _TWO_PI)) % nv
    cand = np.stack([(j - 1) % nv, j, (j + 1) % nv], axis=1)
    hc = ex[:, None] * table.vert_p[cand, 0] + ey[:, None] * table.vert_p[cand, 1]
    pick = np.argmax(hc, axis=1)
    best = cand[np.arange(k), pick]
    h = hc[np.arange(k), pick]
    u = table.vert_u[best].copy()
    pts = table.vert_p[best].copy()
    b = np.floor(np.mod(phi, _TWO_PI) * (_BINS / _TWO_PI)).astype(np.intp) % _BINS
    if table.arc_index.size:
        di, aj = _bin_pairs(table.arc_bins, table.arc_list, b)
        rel = np.mod(phi[di] - table.arc_th0[aj], _TWO_PI)
        ok = rel <= table.arc_dth[aj]
        di, aj, rel = di[ok], aj[ok], rel[ok]
        val = ex[di] * table.arc_c[aj, 0] + ey[di] * table.arc_c[aj, 1] + table.arc_r[aj]
        top = np.full(k, -np.inf)
        np.maximum.at(top, di, val)
        win = np.flatnonzero((val == top[di]) & (val > h[di]))
        if win.size:
            dw, aw = di[win], aj[win]
            h[dw] = val[win]
            u[dw] = (table.arc_index[aw] + rel[win] / table.arc_dth[aw]) / table.m
            pts[dw] = table.arc_c[aw] + table.arc_r[aw, None] * e[dw]
    if table.poly_index.size:
        di, pj = _bin_pairs(table.poly_bins, table.poly_list, b)
        if di.size:
            dc = table.poly_dcoef[pj]  # (N, n, 2)
            fprime = ex[di, None] * dc[:, :, 0] + ey[di, None] * dc[:, :, 1]
            # e·r'(t) changes sign on (0, 1) only if its Bernstein coefficients do: most
            # pairs of a bin end here without a root solve
            t = unit_roots(fprime)  # (N, n - 1)
            has = np.isfinite(t)
            tt = np.where(has, t, 0.0)
            cx, cy = table.poly_coef[pj, :, 0], table.poly_coef[pj, :, 1]
            x, y = _horner(cx, tt), _horner(cy, tt)
            val = np.where(has, ex[di, None] * x + ey[di, None] * y, -np.inf)
            r = np.argmax(val, axis=1)
            ar = np.arange(di.size)
            vbest = val[ar, r]
            top = np.full(k, -np.inf)
            np.maximum.at(top, di, vbest)
            win = np.flatnonzero((vbest == top[di]) & (vbest > h[di]))
            if win.size:
                dw = di[win]
                h[dw] = vbest[win]
                u[dw] = (table.poly_index[pj[win]] + tt[win, r[win]]) / table.m
                pts[dw, 0] = x[win, r[win]]
                pts[dw, 1] = y[win, r[win]]
    return h, np.mod(u, 1.0), pts
