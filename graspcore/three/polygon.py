"""Exact minima of μ* > 0, bands and curves of μ* = 0 on a polygon (MATH.md, "Three fingers",
"Minima on a polygon"); this docstring is on the minima, :func:`polygon_bands` and
:func:`polygon_curves` on the μ* = 0 set.

On a contour of straight pieces the torus (s1, s2) splits into *cells*: rectangles between the
vertices' arc lengths (thumb, axis 0) and between the vertices ± d/2 (pair centre, axis 1), in
which the thumb and each pair finger stay on one face. There the three normals are fixed and
each contact point is affine in its arc length, so every triple determinant
D_abc(μ; s1, s2) = det(w_a, w_b, w_c) is a polynomial of degree ≤ 3 in μ and *affine* in
(s1, s2) (expand along the torque column: only it depends on the points, each row's torque on
its own contact). So at a given μ its zero set is a straight line, and μ*, which is one of the
roots of the D, has straight level lines on each piece where one D sets it. A local minimum of
μ* on the closed cell is therefore at one of finitely many *candidate* points:

- a corner of the cell;
- on an edge of the cell, a point where two D vanish at one μ (a kink of μ* along the edge):
  a root of α_a β_b − α_b β_a, degree ≤ 6, with D = α(μ) + β(μ) t along the edge;
- inside, a point where three D vanish at one μ (three level lines through one point): a root
  of the 3 × 3 determinant of their coefficients in (1, s1, s2), degree ≤ 9;
- a plateau, where μ* is set by a D that does not depend on the positions (its coefficients of
  s1 and s2 vanish with it: the span bound, two pair fingers on one face with parallel
  edges): its region is bounded by the other D's lines at that μ, its vertices are again
  points where two of them (or one and an edge) vanish, which the same enumeration finds
  (the plateau's D makes every determinant with it vanish there).

μ* is evaluated exactly at every candidate with the cell's frames (the compiled per-grasp μ*);
candidates with equal μ* that touch (one point, or the ends of a segment inside one cell along
which μ* keeps that value, tested exactly: each D is affine along it) are one set, a plateau
(reported once with its vertices and a point inside) or a point; the set is a minimum unless a
grasp round one of its points, at 1e-8 L and 1e-6 L in 48 directions (the contour's own
frames, so across the cell's edges too), has a lower μ* (a terrace). Nothing here depends on a
grid.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from graspcore import _three_c
from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.three.grid import mu_star_at

# relative to the perimeter: radii of the rings of grasps a minimum must not undercut
RING_RADII = (1e-8, 1e-6)
RING_DIRECTIONS = 48
# candidates this close (relative to L) are one point, and their μ* one value to this (at a
# point where several determinants share a root μ* is computed to ~√ε only)
SAME_POINT = 1e-7
SAME_POINT_VALUE = 1e-6
# the thumb this close (relative to L) to a pair finger: two fingers at one point, no pose
APART = 1e-6
# μ* values this close (relative) are equal: one plateau, or one minimum found twice
SAME_VALUE = 1e-9
# a ring grasp below the candidate's μ* by more than this (relative) undercuts it
UNDERCUT = 1e-11
# μ* below this is the frictionless set (the families of three_seeds), not a minimum
MU_ZERO = 1e-8

_TRIPLES = tuple(itertools.combinations(range(6), 3))
_PAIRS = tuple(itertools.combinations(range(20), 2))
_TRIPLES20 = np.array(tuple(itertools.combinations(range(20), 3)), dtype=np.intp)


def _det_table() -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.intp], FloatArray]:
    """For each of the 20 edge triples and its 8 choices of N or T per row: the (finger,
    N|T) rows, the power of μ and the sign (edge 2i is N_i + μ T_i, edge 2i + 1 is N_i − μ T_i)."""
    fingers, kinds, power, sign = [], [], [], []
    for tri in _TRIPLES:
        for choice in itertools.product((0, 1), repeat=3):
            fingers.append([e // 2 for e in tri])
            kinds.append(list(choice))
            power.append(sum(choice))
            sign.append(math.prod(-1.0 if (x and e % 2) else 1.0 for e, x in zip(tri, choice, strict=True)))
    return (np.array(fingers).reshape(20, 8, 3), np.array(kinds).reshape(20, 8, 3),
            np.array(power).reshape(20, 8), np.array(sign).reshape(20, 8))  # fmt: skip


_FING, _KIND, _POW, _SIGN = _det_table()


def _det_coefficients(points: FloatArray, tangents: FloatArray) -> FloatArray:
    """D_abc(μ) for k grasps: (k, 20, 4), μ^0..μ^3. Points (k, 3, 2) in a fixed frame (the
    torques are not recentred per grasp, so the coefficients stay affine in the positions)."""
    t = tangents
    nu = np.stack([-t[..., 1], t[..., 0]], axis=-1)
    cross = lambda q, f: q[..., 0] * f[..., 1] - q[..., 1] * f[..., 0]  # noqa: E731
    base = np.stack([np.concatenate([nu, cross(points, nu)[..., None]], axis=-1),
                     np.concatenate([t, cross(points, t)[..., None]], axis=-1)], axis=2)  # fmt: skip
    # base: (k, 3 fingers, 2 N|T, 3); gather (k, 20, 8, 3 rows, 3)
    rows = base[:, _FING, _KIND]
    dets = np.linalg.det(rows) * _SIGN
    out = np.zeros((points.shape[0], 20, 4))
    for p in range(4):
        out[:, :, p] = np.where(p == _POW, dets, 0.0).sum(axis=2)
    return out


def _pmul(a: FloatArray, b: FloatArray) -> FloatArray:
    """Products of polynomials along the last axis (coefficients of μ^0, μ^1, ...)."""
    out = np.zeros((*np.broadcast_shapes(a.shape[:-1], b.shape[:-1]), a.shape[-1] + b.shape[-1] - 1))
    for i in range(a.shape[-1]):
        out[..., i : i + b.shape[-1]] += a[..., i : i + 1] * b
    return out


def _positive_roots(coef: FloatArray) -> tuple[NDArray[np.intp], FloatArray]:
    """Positive real roots of the polynomials (rows, μ^0 first): (row index, root), each
    polished by Newton steps. Coefficients below 1e-12 of a row's largest are zeros."""
    scale = np.abs(coef).max(axis=1)
    keep = scale > 0
    c = np.where(np.abs(coef) <= 1e-12 * scale[:, None], 0.0, coef)
    nz = c != 0
    deg = np.where(nz.any(axis=1), coef.shape[1] - 1 - np.argmax(nz[:, ::-1], axis=1), 0)
    rows_out, roots_out = [], []
    for k in range(1, coef.shape[1]):
        idx = np.flatnonzero(keep & (deg == k))
        if idx.size == 0:
            continue
        cc = c[idx, : k + 1] / c[idx, k : k + 1]  # monic
        comp = np.zeros((idx.size, k, k))
        comp[:, 0, :] = -cc[:, k - 1 :: -1][:, :k]
        if k > 1:
            comp[:, np.arange(1, k), np.arange(k - 1)] = 1.0
        ev = np.linalg.eigvals(comp)
        real = (np.abs(ev.imag) <= 1e-7 * np.maximum(1.0, np.abs(ev.real))) & (ev.real > 0)
        r, j = np.nonzero(real)
        z = ev.real[r, j]
        poly = cc[r]
        for _ in range(3):  # Newton on the real axis
            f = np.zeros_like(z)
            df = np.zeros_like(z)
            for m in range(k, -1, -1):
                df = df * z + f
                f = f * z + poly[:, m]
            step = np.where(df != 0, f / np.where(df != 0, df, 1.0), 0.0)
            step = np.where(np.abs(step) <= 1e-3 * z, step, 0.0)
            z = z - step
        rows_out.append(idx[r])
        roots_out.append(z)
    if not rows_out:
        return np.zeros(0, dtype=np.intp), np.zeros(0)
    return np.concatenate(rows_out), np.concatenate(roots_out)


def _peval(coef: FloatArray, mu: FloatArray | float) -> FloatArray:
    """Polynomials (..., p) at μ (broadcast over the leading axes)."""
    out = np.zeros(np.broadcast_shapes(coef.shape[:-1], np.shape(mu)))
    for m in range(coef.shape[-1] - 1, -1, -1):
        out = out * mu + coef[..., m]
    return out


# a cell: s1 from, to; s2 from, to; the faces of the thumb, finger A and finger B
Cell = tuple[float, float, float, float, int, int, int]


@dataclass(frozen=True)
class Faces:
    """The straight faces of a polygonal contour: face k from arc length ``s[k]`` to
    ``s[k + 1]`` (mod L), starting at ``start[k]`` with unit tangent ``tangent[k]``."""

    s: FloatArray
    start: FloatArray
    tangent: FloatArray
    perimeter: float

    def locate(self, s: FloatArray) -> NDArray[np.intp]:
        return np.clip(np.searchsorted(self.s, np.mod(s, self.perimeter), side="right") - 1, 0, self.s.size - 1)

    def frames(self, s: FloatArray, face: NDArray[np.intp]) -> tuple[FloatArray, FloatArray]:
        """Points and tangents at arc lengths ``s`` taken on the given faces (their lines
        continued: a cell's frame up to and on its edges)."""
        ds = s - self.s[face]
        ds = np.where(ds < -0.5 * self.perimeter, ds + self.perimeter, ds)
        ds = np.where(ds > 0.5 * self.perimeter, ds - self.perimeter, ds)
        return self.start[face] + ds[..., None] * self.tangent[face], self.tangent[face]


def polygon_faces(contour: Contour) -> Faces | None:
    """The faces of a contour made only of straight pieces, else None."""
    from graspcore.curves import _all_lines

    if not (contour.is_piecewise and _all_lines(contour)):
        return None
    m = contour.n_pieces
    u = np.arange(m) / m
    s = contour.s_of_u(u)
    pts = contour.point(u)
    nxt = np.roll(pts, -1, axis=0)
    t = (nxt - pts) / np.linalg.norm(nxt - pts, axis=1, keepdims=True)
    return Faces(s=s, start=pts, tangent=t, perimeter=contour.perimeter)


@dataclass(frozen=True)
class PolygonMinimum:
    """One minimum of μ* > 0: a point or a plateau (vertices its corner points)."""

    s: tuple[float, float]
    mu_star: float
    vertices: tuple[tuple[float, float], ...]
    plateau: bool


def _cells(faces: Faces, d: float) -> list[Cell]:
    """The cells (s1 from, to; s2 from, to; thumb, A, B faces)."""
    L = faces.perimeter
    b1 = np.r_[faces.s, L]
    b2 = np.unique(np.mod(np.r_[faces.s + 0.5 * d, faces.s - 0.5 * d], L))
    b2 = np.r_[b2, b2[0] + L]
    out = []
    for i in range(b1.size - 1):
        for j in range(b2.size - 1):
            lo, hi = float(b2[j]), float(b2[j + 1])
            if hi - lo <= 1e-12 * L:
                continue
            mid = 0.5 * (lo + hi)
            fa, fb = faces.locate(np.array([mid - 0.5 * d, mid + 0.5 * d]))
            out.append((float(b1[i]), float(b1[i + 1]), lo, hi, i, int(fa), int(fb)))
    return out


def _cell_candidates(faces: Faces, cell: Cell, d: float,
                     scale: tuple[FloatArray, float]) -> FloatArray:  # fmt: skip
    """Candidate points (t1, t2) in [0, 1]² of one cell (see the module docstring)."""
    centre, size = scale
    corner = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    p, t = _cell_frames(faces, cell, d, corner)
    coef = _det_coefficients((p - centre) / size, t)  # (3, 20, 4)
    c = np.stack([coef[0], coef[1] - coef[0], coef[2] - coef[0]], axis=-1)  # (20, 4 powers, 3 basis)
    pts = [np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])]
    pa, pb = np.array(_PAIRS).T
    for axis in (0, 1):  # edges: t_axis fixed at 0 or 1, the other one runs
        run = 1 - axis
        for e in (0.0, 1.0):
            alpha = c[:, :, 0] + e * c[:, :, 1 + axis]
            beta = c[:, :, 1 + run]
            poly = _pmul(alpha[pa], beta[pb]) - _pmul(alpha[pb], beta[pa])
            rows, mu = _positive_roots(poly)
            if mu.size == 0:
                continue
            ba, bb = _peval(beta[pa[rows]], mu), _peval(beta[pb[rows]], mu)
            use_a = np.abs(ba) >= np.abs(bb)
            num = np.where(use_a, _peval(alpha[pa[rows]], mu), _peval(alpha[pb[rows]], mu))
            den = np.where(use_a, ba, bb)
            ok = np.abs(den) > 1e-12 * (np.abs(num) + 1e-300)
            tt = -num[ok] / den[ok]
            tt = tt[(tt >= -1e-9) & (tt <= 1 + 1e-9)]
            xy = np.empty((tt.size, 2))
            xy[:, axis] = e
            xy[:, run] = np.clip(tt, 0.0, 1.0)
            pts.append(xy)
    # inside: three level lines through one point
    tr = _TRIPLES20
    r0, r1, r2 = c[tr[:, 0]], c[tr[:, 1]], c[tr[:, 2]]  # (1140, 4, 3)
    m = lambda x, y: _pmul(x, y)  # noqa: E731

    def minor(u: FloatArray, v: FloatArray, i: int, j: int) -> FloatArray:
        return m(u[:, :, i], v[:, :, j]) - m(u[:, :, j], v[:, :, i])

    det = (m(r0[:, :, 0], minor(r1, r2, 1, 2)) - m(r0[:, :, 1], minor(r1, r2, 0, 2))
           + m(r0[:, :, 2], minor(r1, r2, 0, 1)))  # fmt: skip
    rows, mu = _positive_roots(det)
    if mu.size:
        vals = _peval(np.moveaxis(c[tr[rows]], 2, 3), mu[:, None, None])  # (k, 3 rows, 3 basis)
        best = np.zeros((mu.size, 2))
        bestdet = np.zeros(mu.size)
        for u, v in ((0, 1), (0, 2), (1, 2)):
            a = vals[:, [u, v], 1:]
            dd = a[:, 0, 0] * a[:, 1, 1] - a[:, 0, 1] * a[:, 1, 0]
            rhs = -vals[:, [u, v], 0]
            sol = np.stack([rhs[:, 0] * a[:, 1, 1] - rhs[:, 1] * a[:, 0, 1],
                            a[:, 0, 0] * rhs[:, 1] - a[:, 1, 0] * rhs[:, 0]], axis=1)  # fmt: skip
            better = np.abs(dd) > np.abs(bestdet)
            best = np.where(better[:, None], sol / np.where(dd != 0, dd, 1.0)[:, None], best)
            bestdet = np.where(better, dd, bestdet)
        norm = np.abs(vals[:, :, 1:]).max(axis=(1, 2)) ** 2
        ok = (np.abs(bestdet) > 1e-12 * norm) & np.all((best > 1e-9) & (best < 1 - 1e-9), axis=1)
        pts.append(best[ok])
    out = np.concatenate(pts)
    return np.unique(np.round(out, 12), axis=0).astype(np.float64)


def _cell_frames(faces: Faces, cell: Cell, d: float,
                 tt: FloatArray) -> tuple[FloatArray, FloatArray]:  # fmt: skip
    """(k, 3, 2) points and tangents at cell coordinates tt (k, 2), on the cell's faces."""
    a0, a1, b0, b1, f0, fa, fb = cell
    s1 = a0 + tt[:, 0] * (a1 - a0)
    s2 = b0 + tt[:, 1] * (b1 - b0)
    s = np.stack([s1, s2 - 0.5 * d, s2 + 0.5 * d], axis=1)
    face = np.broadcast_to(np.array([f0, fa, fb]), s.shape)
    return faces.frames(s, face)


def polygon_minima(contour: Contour, faces: Faces, d: float) -> list[PolygonMinimum]:
    """The minima of μ* > 0 of the thumb and pair at spacing ``d`` on a polygon, exact (see
    the module docstring), by increasing μ*."""
    from scipy.spatial import cKDTree  # pyright: ignore[reportAttributeAccessIssue]

    L = faces.perimeter
    scale = (contour.dense_points.mean(axis=0), contour.size)
    cells = _cells(faces, d)
    cand_s, cand_v, cand_cell, cand_coef = [], [], [], []
    for k, cell in enumerate(cells):
        tt = _cell_candidates(faces, cell, d, scale)
        p, t = _cell_frames(faces, cell, d, tt)
        v = _three_c.mu_triples(np.ascontiguousarray(p), np.ascontiguousarray(t))
        keep = np.isfinite(v) & (v > MU_ZERO)
        # the thumb on a pair finger (two fingers at one point) is no gripper pose
        apart = np.minimum(*(np.linalg.norm(p[:, 0] - p[:, k], axis=1) for k in (1, 2)))
        keep &= apart > APART * L
        a0, a1, b0, b1 = cell[:4]
        cand_s.append(np.c_[a0 + tt[keep, 0] * (a1 - a0), b0 + tt[keep, 1] * (b1 - b0)])
        cand_v.append(v[keep])
        cand_cell.append(np.full(int(keep.sum()), k))
        cand_coef.append(_det_coefficients((p[keep] - scale[0]) / scale[1], t[keep]))
    s = np.concatenate(cand_s)
    v = np.concatenate(cand_v)
    which = np.concatenate(cand_cell)
    coef = np.concatenate(cand_coef)  # (k, 20, 4): the D at each candidate, with its cell's frames
    if v.size == 0:
        return []
    # the ring test: no grasp around the candidate below its μ*
    ang = np.arange(RING_DIRECTIONS) * (2 * np.pi / RING_DIRECTIONS) + 0.1
    ring = np.concatenate([r * L * np.c_[np.cos(ang), np.sin(ang)] for r in RING_RADII])
    pts = (s[:, None, :] + ring[None]).reshape(-1, 2) % L
    around = mu_star_at(contour, pts[:, 0], pts[:, 1], d).reshape(s.shape[0], -1)
    # equal values that touch are one set: one point (in two cells), or a segment of one cell
    # along which μ* keeps the value (a plateau's side or chord)
    parent = np.arange(v.size)

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = int(parent[x])
        return x

    def same(i: int, j: int) -> bool:
        return abs(v[i] - v[j]) <= SAME_VALUE * max(v[i], v[j])

    tree = cKDTree(s % L, boxsize=L)
    for i, j in tree.query_pairs(SAME_POINT * L):
        if abs(v[i] - v[j]) <= SAME_POINT_VALUE * max(v[i], v[j]):
            parent[find(i)] = find(j)
    for k in np.unique(which):
        idx = np.flatnonzero(which == k)
        idx = idx[np.argsort(v[idx])]
        start = 0
        while start < idx.size:
            stop = start + 1
            while stop < idx.size and same(idx[start], idx[stop]):
                stop += 1
            run = idx[start:stop]
            for a, b in itertools.combinations(run, 2):
                if find(a) != find(b) and _flat_between(coef[a], coef[b], float(v[a])):
                    parent[find(a)] = find(b)
            start = stop
    groups: dict[int, list[int]] = {}
    for i in range(v.size):
        groups.setdefault(find(i), []).append(i)
    out = []
    for idx in groups.values():
        value = float(v[idx].min())
        if not np.all(around[idx] >= value * (1 - UNDERCUT)):
            continue  # a terrace, or a slope: somewhere on its rim μ* is lower
        verts = _distinct([(float(s[i, 0]), float(s[i, 1])) for i in idx], L)
        plateau = len(verts) > 1
        rep = _inside(faces, cells, d, s, which, idx, value) if plateau else verts[0]
        out.append(PolygonMinimum(s=rep, mu_star=value, vertices=tuple(sorted(verts)), plateau=plateau))
    return sorted(out, key=lambda x: (x.mu_star, x.s))


def _distinct(points: list[tuple[float, float]], L: float) -> list[tuple[float, float]]:
    out: list[tuple[float, float]] = []
    for p in points:
        q = (round(p[0] % L, 12) % L, round(p[1] % L, 12) % L)
        if all(math.hypot(*(((a - b + 0.5 * L) % L) - 0.5 * L for a, b in zip(q, r, strict=True))) > SAME_POINT * L
               for r in out):  # fmt: skip
            out.append(q)
    return out


def _cell_mu(faces: Faces, cell: Cell, d: float, s: FloatArray) -> FloatArray:
    a0, a1, b0, b1 = cell[:4]
    tt = np.c_[(s[:, 0] - a0) / (a1 - a0), (s[:, 1] - b0) / (b1 - b0)]
    p, t = _cell_frames(faces, cell, d, tt)
    return _three_c.mu_triples(np.ascontiguousarray(p), np.ascontiguousarray(t))


def _flat_between(coef_p: FloatArray, coef_q: FloatArray, value: float) -> bool:
    """μ* keeps ``value`` along the segment between two candidates of one cell (a plateau's side
    or chord), exactly: each D is affine along it (``coef_p``, ``coef_q``: the (20, 4) D at its
    ends), so its sign pattern at a given μ changes only where some D vanishes; the grasp must
    close at μ = value (1 + 1e-9) and not at value (1 − 1e-9) between every two such points."""
    from graspcore.three.mu import closed_by_signs

    skip = np.zeros(15, dtype=bool)
    for mu, want in ((value * (1 + 1e-9), True), (value * (1 - 1e-9), False)):
        dp, dq = _peval(coef_p, mu), _peval(coef_q, mu)
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = np.where(dp != dq, dp / (dp - dq), -1.0)
        cuts = np.unique(np.r_[0.0, lam[(lam > 0) & (lam < 1)], 1.0])
        for m in 0.5 * (cuts[1:] + cuts[:-1]):
            if closed_by_signs((1 - m) * dp + m * dq, skip) != want:
                return False
    return True


def _inside(faces: Faces, cells: list[Cell], d: float,
            s: FloatArray, which: NDArray[np.intp], idx: list[int], value: float) -> tuple[float, float]:  # fmt: skip
    """A point inside a plateau: the centroid of its vertices in the cell that holds most."""
    L = faces.perimeter
    cell_ids, counts = np.unique(which[idx], return_counts=True)
    k = int(cell_ids[np.argmax(counts)])
    mine = s[[i for i in idx if which[i] == k]]
    ref = mine[0]
    c = ref + ((mine - ref + 0.5 * L) % L - 0.5 * L).mean(axis=0)
    if abs(float(_cell_mu(faces, cells[k], d, c[None])[0]) - value) <= SAME_VALUE * value:
        return (float(c[0] % L), float(c[1] % L))
    return (float(ref[0] % L), float(ref[1] % L))


@dataclass(frozen=True)
class PolygonBand:
    """A band of frictionless equilibrium on a polygon: the thumb on a face, both pair fingers
    on a face antiparallel to it, the thumb's normal line strictly between theirs."""

    s: tuple[float, float]
    margin: float
    vertices: tuple[tuple[float, float], ...]


def _clip(poly: list[tuple[float, float]], a: float, b: float, c: float) -> list[tuple[float, float]]:
    """The part of a convex polygon where a + b s1 + c s2 > 0 (Sutherland–Hodgman, one side)."""
    out: list[tuple[float, float]] = []
    for k, p in enumerate(poly):
        q = poly[(k + 1) % len(poly)]
        fp, fq = a + b * p[0] + c * p[1], a + b * q[0] + c * q[1]
        if fp > 0:
            out.append(p)
        if (fp > 0) != (fq > 0) and fp != fq:
            w = fp / (fp - fq)
            out.append((p[0] + w * (q[0] - p[0]), p[1] + w * (q[1] - p[1])))
    return out


def polygon_bands(faces: Faces, d: float) -> list[PolygonBand]:
    """The μ* = 0 bands of the thumb and pair at spacing ``d`` > 0 on a polygon, exactly.

    With the thumb on face i and the pair on face j antiparallel to it, all normals are
    parallel; with u the thumb's foot on face j measured from finger A (u = w(s1) − (s2 − d/2 −
    s_j), w affine in s1 with slope t_i · t_j = −1), the frictionless equilibrium is the lever
    λ_A : λ_B = (d − u) : u, λ_0 = λ_A + λ_B, positive iff 0 < u < d. Its shares are 1/2,
    (d − u)/2d, u/2d: the most stable points have u as near d/2 as the cell allows; the band's
    representative is the middle of that segment.
    """
    L = faces.perimeter
    m = faces.s.size
    ends = np.r_[faces.s[1:], L]
    out = []
    for i in range(m):
        for j in range(m):
            ti, tj = faces.tangent[i], faces.tangent[j]
            if abs(ti[0] * tj[1] - ti[1] * tj[0]) > 1e-12 or float(ti @ tj) > 0 or i == j:
                continue
            b_lo, b_hi = faces.s[j] + 0.5 * d, ends[j] - 0.5 * d
            if b_hi <= b_lo:
                continue  # the pair does not fit on the face
            a_lo, a_hi = float(faces.s[i]), float(ends[i])
            # u = alpha + beta s1 − s2
            beta = float(ti @ tj)
            alpha = float((faces.start[i] - faces.s[i] * ti - faces.start[j]) @ tj) + 0.5 * d + float(faces.s[j])
            rect = [(a_lo, b_lo), (a_hi, b_lo), (a_hi, b_hi), (a_lo, b_hi)]
            poly = _clip(_clip(rect, alpha, beta, -1.0), d - alpha, -beta, 1.0)
            if len(poly) < 3:
                continue
            us = [alpha + beta * p[0] - p[1] for p in rect]
            u_star = min(max(0.5 * d, max(min(us), 0.0)), min(max(us), d))
            # the segment u = u*: s2 = alpha − u* + beta s1 inside the cell
            lo, hi = a_lo, a_hi
            for bound, sign in ((b_lo, 1.0), (b_hi, -1.0)):  # sign (s2 − bound) ≥ 0
                # (alpha − u* + beta s1 − bound) sign ≥ 0  ⇔  beta sign s1 ≥ −(alpha − u* − bound) sign
                k, r = beta * sign, -(alpha - u_star - bound) * sign
                if k > 0:
                    lo = max(lo, r / k)
                elif k < 0:
                    hi = min(hi, r / k)
            s1 = 0.5 * (lo + hi)
            s2 = alpha - u_star + beta * s1
            margin = min(u_star, d - u_star) / (2 * d)
            verts = tuple(sorted(_distinct([(float(p[0]), float(p[1])) for p in poly], L)))
            out.append(PolygonBand(s=(float(s1 % L), float(s2 % L)), margin=float(margin), vertices=verts))
    return out


# a weight of the frictionless equilibrium this small (a share of the total) is a finger at
# rest: no family of three (seeds.MARGIN_MIN, repeated to keep this module free of seeds)
CURVE_MARGIN_MIN = 1e-9
# ends of two segments this close (relative to L) are one point: the curve goes on there
CURVE_JOIN = 1e-9
# a segment shorter than this (relative to L) is the zero line touching the cell at a corner
CURVE_SHORT = 1e-12


@dataclass(frozen=True)
class PolygonCurve:
    """A curve of frictionless equilibrium (μ* = 0, the three normal lines concurrent) on a
    polygon: straight segments, one per cell it crosses, chained where they meet.

    Attributes
    ----------
    s : (s1, s2) the representative: halfway along its longest run of segments of the largest
        share (each point of it as stable: the share is constant there).
    margin : the smallest share min λ_i / Σ λ_i there (constant along each segment).
    vertices : (k + 1, 2) arc lengths (mod L) of its ends and joints, in order along it (a
        closed curve repeats its first point last); if it branches, its segments' ends, sorted.
    segments : per segment, its two ends and its share; the first end mod L, the second
        unwrapped from it (it may lie past L or below 0), so the straight segment between them
        is the one on the torus.
    """

    s: tuple[float, float]
    margin: float
    vertices: tuple[tuple[float, float], ...]
    segments: tuple[tuple[tuple[float, float], tuple[float, float], float], ...]


def _cell_zero_segment(faces: Faces, cell: Cell, d: float) -> tuple[FloatArray, float] | None:
    """The segment of one cell where F = det(N_0, N_A, N_B) = 0 with positive weights: its
    ends (2, 2) in (s1, s2) and its share, or None (see :func:`polygon_curves`)."""
    a0, a1, b0, b1 = cell[:4]
    p, t = _cell_frames(faces, cell, d, np.array([[0.5, 0.5]]))
    p, t = p[0], t[0]
    nu = np.c_[-t[:, 1], t[:, 0]]
    cross = lambda u, v: float(u[0] * v[1] - u[1] * v[0])  # noqa: E731
    # the weights of the force balance Σ λ_i ν_i = 0, fixed in the cell (the normals are)
    lam = np.array([cross(nu[1], nu[2]), cross(nu[2], nu[0]), cross(nu[0], nu[1])])
    lam = -lam if lam.sum() < 0 else lam
    total = float(lam.sum())
    if total <= 0 or float(lam.min()) <= CURVE_MARGIN_MIN * total:
        return None  # a finger at rest (two normals parallel), or no positive balance
    lam = lam / total
    # F up to a positive factor: the net moment Σ λ_i (p_i − o) × ν_i of the balanced forces
    # (the same about every o); ∂/∂s_i of (p_i × ν_i) is t_i × ν_i = 1, so with x = s1 − s1c,
    # y = s2 − s2c from the cell's centre: G = g + λ_0 x + (λ_A + λ_B) y
    o = p.mean(axis=0)
    g = float(sum(lam[i] * cross(p[i] - o, nu[i]) for i in range(3)))
    l0, lp = float(lam[0]), float(lam[1] + lam[2])
    h1, h2 = 0.5 * (a1 - a0), 0.5 * (b1 - b0)
    # G = 0: y = −(g + l0 x) / lp, inside |x| ≤ h1, |y| ≤ h2 (l0, lp > 0: y falls as x grows)
    x_lo, x_hi = (-g - lp * h2) / l0, (-g + lp * h2) / l0  # y = h2 at x_lo, −h2 at x_hi
    ends = []
    for x, y_edge in ((x_lo, h2), (x_hi, -h2)):
        if -h1 <= x <= h1:
            ends.append((x, y_edge))
        else:
            xc = min(max(x, -h1), h1)
            ends.append((xc, -(g + l0 * xc) / lp))
    (xa, ya), (xb, yb) = ends
    if xb - xa <= CURVE_SHORT * faces.perimeter or not (abs(ya) <= h2 and abs(yb) <= h2):
        return None
    c1, c2 = 0.5 * (a0 + a1), 0.5 * (b0 + b1)
    return np.array([[c1 + xa, c2 + ya], [c1 + xb, c2 + yb]]), float(lam.min())


def polygon_curves(faces: Faces, d: float) -> list[PolygonCurve]:
    """The μ* = 0 curves of the thumb and pair at spacing ``d`` > 0 on a polygon, exactly.

    In a cell (fixed faces) the normals are fixed, so the weights of the force balance
    Σ λ_i ν_i = 0 are (ν_A × ν_B, ν_B × ν_0, ν_0 × ν_A) up to a factor, the same all over the
    cell; with all three positive, frictionless equilibrium is the moment balance, and the
    net moment Σ λ_i p_i × ν_i is affine in (s1, s2) with slopes λ_0 and λ_A + λ_B (each
    contact point moves along its face at unit speed): its zero set is a straight segment of
    negative slope, clipped to the cell, and the share min λ_i / Σ λ_i is constant along it.
    Segments whose ends meet (to 1e-9 L: a face continued past a collinear vertex, or the
    concurrency point on the vertex a finger crosses) are one curve. Nothing depends on a grid.
    """
    L = faces.perimeter
    segs: list[tuple[FloatArray, float]] = []
    for cell in _cells(faces, d):
        got = _cell_zero_segment(faces, cell, d)
        if got is not None:
            segs.append(got)
    if not segs:
        return []
    ends = np.concatenate([e for e, _ in segs]) % L  # (2k, 2): segment j's ends are 2j, 2j + 1
    # one node per distinct end (torus distance ≤ CURVE_JOIN L)
    node = np.full(ends.shape[0], -1)
    reps: list[FloatArray] = []
    for k in range(ends.shape[0]):
        for m, r in enumerate(reps):
            if np.hypot(*((ends[k] - r + 0.5 * L) % L - 0.5 * L)) <= CURVE_JOIN * L:
                node[k] = m
                break
        else:
            node[k] = len(reps)
            reps.append(ends[k])
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    n = len(reps)
    joined = coo_matrix((np.ones(len(segs)), (node[0::2], node[1::2])), shape=(n, n))
    label = connected_components(joined, directed=False)[1]
    groups: dict[int, list[int]] = {}
    for j in range(len(segs)):
        groups.setdefault(int(label[node[2 * j]]), []).append(j)
    out = []
    for members in groups.values():
        order = _chain(members, node)
        if order is None:  # a branch (never met on the test shapes): its best segment's middle
            verts = tuple(sorted(_pt(reps[k]) for k in {int(node[x]) for j in members for x in (2 * j, 2 * j + 1)}))
            best = max(members, key=lambda j: (segs[j][1], -j))
            rep = 0.5 * (segs[best][0][0] + segs[best][0][1])
        else:
            verts = (_pt(ends[2 * order[0][0] + (0 if order[0][1] else 1)]),)
            verts += tuple(_pt(ends[2 * j + (1 if fwd else 0)]) for j, fwd in order)
            rep = _middle_of_best(order, segs)
        margin = max(segs[j][1] for j in members)
        pieces = tuple((_pt(ends[2 * j]), _pt(ends[2 * j] + segs[j][0][1] - segs[j][0][0]), segs[j][1])
                       for j in members)  # fmt: skip
        out.append(PolygonCurve(s=_pt(rep % L), margin=margin, vertices=verts, segments=pieces))
    return sorted(out, key=lambda c: (-c.margin, c.s))


def _pt(x: FloatArray) -> tuple[float, float]:
    return (float(x[0]), float(x[1]))


def _chain(members: list[int], node: NDArray[np.intp]) -> list[tuple[int, bool]] | None:
    """The segments of a chain in order along it, from an end if it has one: (segment,
    forward: from its end 2j to 2j + 1); None if it branches (a node of three segments)."""
    adj: dict[int, list[int]] = {}
    for j in members:
        for x in (2 * j, 2 * j + 1):
            adj.setdefault(int(node[x]), []).append(j)
    if any(len(v) > 2 for v in adj.values()):
        return None
    at = min((k for k, v in adj.items() if len(v) == 1), default=min(adj))
    order: list[tuple[int, bool]] = []
    used: set[int] = set()
    while True:
        nxt = [j for j in adj[at] if j not in used]
        if not nxt:
            return order
        j = nxt[0]
        used.add(j)
        fwd = int(node[2 * j]) == at
        order.append((j, fwd))
        at = int(node[2 * j + 1]) if fwd else int(node[2 * j])


def _middle_of_best(order: list[tuple[int, bool]], segs: list[tuple[FloatArray, float]]) -> FloatArray:
    """The point halfway along the longest run of consecutive segments of the largest share
    (a curve continued past a collinear vertex keeps its share: its middle, not a piece's)."""
    top = max(segs[j][1] for j, _ in order)
    runs: list[list[tuple[int, bool]]] = [[]]
    for item in order:
        if segs[item[0]][1] >= top * (1 - 1e-12):
            runs[-1].append(item)
        elif runs[-1]:
            runs.append([])
    length = lambda run: sum(float(np.hypot(*(segs[j][0][1] - segs[j][0][0]))) for j, _ in run)  # noqa: E731
    run = max(runs, key=length)
    half = 0.5 * length(run)
    for j, fwd in run:
        a, b = segs[j][0] if fwd else segs[j][0][::-1]
        piece = float(np.hypot(*(b - a)))
        if half <= piece:
            return a + (b - a) * (half / piece)
        half -= piece
    a, b = segs[run[-1][0]][0] if run[-1][1] else segs[run[-1][0]][0][::-1]
    return b
