"""Seeds of the thumb-and-pair μ* map, and their trace as the pair's spacing grows
(MATH.md, "Three fingers").

- **Families** (μ* = 0): the grasps in frictionless equilibrium. Off the bands they are the
  zero set of F(s1, s2) = det(N_0, N_A, N_B) (the three normal lines concurrent) where the
  weights of the equilibrium are positive; its crossings of the grid's edges are refined on the
  outline (Brent's method in the moving finger's s) and grouped into connected families on the
  torus; bands (all normals parallel, F ≡ 0) are the nodes with μ* = 0 there. Each family's
  representative is its most stable point: the largest smallest share min λ_i / Σ λ_i of the
  equilibrium (farthest from a finger letting go), among its refined points. On a polygon the
  families are exact instead (straight segments per cell and bands in closed form,
  :mod:`graspcore.three.polygon`), as are its minima: no grid is used there.
- **Minima** with μ* > 0: grid minima of μ* (not next to a family), refined by Nelder–Mead on
  the exact per-grasp μ*; a plateau of equal values (μ* set by the cones' span, MATH.md) is one
  seed. ``kind`` says which condition sets μ* there: "span" (the force directions only just
  span the plane) or "moment".
"""

from __future__ import annotations

import itertools
import math
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import brentq, minimize, minimize_scalar

from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.cspace import _torus_labels
from graspcore.errors import ContourError
from graspcore.three.grid import ThreeMap, check_grid, check_spacing, mu_star_at, three_map, thumb_pair_contacts
from graspcore.three.polygon import Faces, polygon_bands, polygon_curves, polygon_faces, polygon_minima

# |F| of a node below this (wrenches of order 1) is a band: all normals parallel.
BAND_F = 1e-12
# μ* at a refined point of F = 0 in frictionless equilibrium (rounding of the root in s).
MU_CURVE = 1e-8
# A smaller share of the equilibrium is a finger at rest (a weight 0 to rounding): no family.
MARGIN_MIN = 1e-9


@dataclass(frozen=True)
class ThreeSeed:
    """A seed of the three-finger map.

    Attributes
    ----------
    kind : "curve" or "band" (a μ* = 0 family, this its most stable point), "span" or
        "moment" (an isolated minimum or plateau with μ* > 0, by the condition that sets it).
    s : (s1, s2) the thumb's arc length and the pair's centre.
    mu_star : μ* there.
    margin : the smallest share min λ_i / Σ λ_i of the frictionless equilibrium (families;
        0 for minima).
    size : refined points of the family (1 for minima); on a polygon, a curve's straight
        segments (1 for a band).
    extent : on a polygon (exact, :mod:`graspcore.three.polygon`), a plateau minimum's or a
        band's vertices (s1, s2), sorted: the corners of the connected region where μ* keeps
        its least value, or of the band; a curve's ends and joints, in order along it (mod L;
        :class:`graspcore.three.polygon.PolygonCurve`); () for a point minimum and on a smooth
        outline.
    """

    kind: str
    s: tuple[float, float]
    mu_star: float
    margin: float
    size: int
    extent: tuple[tuple[float, float], ...] = ()

    def to_dict(self) -> dict[str, object]:
        return {"kind": self.kind, "s": list(self.s), "mu_star": self.mu_star, "margin": self.margin,
                "size": self.size, "extent": [list(p) for p in self.extent]}  # fmt: skip


def _frames(contour: Contour, s: FloatArray) -> tuple[FloatArray, FloatArray]:
    fr = contour.frame(contour.u_of_s(s), with_s=False, with_dkappa=False)
    return fr.r, fr.t


def _normal_wrenches(contour: Contour, r: FloatArray, t: FloatArray) -> FloatArray:
    """(m, 3) (ν, q × ν), q about the contour's centre over its size (one frame for all grasps)."""
    key = "three.wrench_frame"
    if key not in contour.memo:  # called per root-finding step: the centre once per contour
        contour.memo[key] = (contour.dense_points.mean(axis=0), contour.size)
    c, size = contour.memo[key]
    qx, qy = (r[:, 0] - c[0]) / size, (r[:, 1] - c[1]) / size
    return np.stack([-t[:, 1], t[:, 0], qx * t[:, 0] + qy * t[:, 1]], axis=1)


def concurrency(contour: Contour, s1: FloatArray, s2: FloatArray, spacing: float) -> FloatArray:
    """F = det(N_0, N_A, N_B) at grasps (m,): zero where the three normal lines meet."""
    p, t = thumb_pair_contacts(contour, s1, s2, spacing)
    w = _normal_wrenches(contour, p.reshape(-1, 2), t.reshape(-1, 2)).reshape(-1, 3, 3)
    return np.linalg.det(w)


def equilibrium_margin(contour: Contour, s1: float, s2: float, spacing: float) -> float:
    """min λ_i / Σ λ_i of the frictionless equilibrium Σ λ_i N_i = 0 (negative: none with
    positive weights). At a point of F = 0 the null vector is the last right singular vector."""
    p, t = thumb_pair_contacts(contour, np.array([s1]), np.array([s2]), spacing)
    w = _normal_wrenches(contour, p[0], t[0])
    lam = np.linalg.svd(w.T)[2][-1]
    lam = lam if lam.sum() >= 0 else -lam
    total = float(lam.sum())
    return float(lam.min() / total) if total > 0 else -1.0


def _span_bound(contour: Contour, s1: float, s2: float, spacing: float) -> float:
    """tan((g − π)/2), g the largest gap between the inward normals' angles (0 if g ≤ π)."""
    _, t = thumb_pair_contacts(contour, np.array([s1]), np.array([s2]), spacing)
    ang = np.sort(np.arctan2(t[0, :, 0], -t[0, :, 1]))
    gaps = np.diff(np.r_[ang, ang[0] + 2 * np.pi])
    g = float(gaps.max())
    return math.tan(0.5 * (g - math.pi)) if g > math.pi else 0.0


def _refine_band(contour: Contour, x0: tuple[float, float], d: float, h: float) -> tuple[float, float, float]:
    """The largest equilibrium share inside a band (Nelder–Mead on −margin, μ* = 0 kept)."""
    L = contour.perimeter

    def objective(x: FloatArray) -> float:
        a, b = float(x[0] % L), float(x[1] % L)
        if mu_star_at(contour, [a], [b], d)[0] != 0:
            return 1.0
        return -equilibrium_margin(contour, a, b, d)

    start = np.array(x0)
    simplex = np.array([start, start + np.array([h, 0.0]), start + np.array([0.0, h])])
    res = minimize(objective, start, method="Nelder-Mead",
                   options={"xatol": 1e-9 * L, "fatol": 1e-15, "initial_simplex": simplex, "maxiter": 300})  # fmt: skip
    if float(res.fun) < -equilibrium_margin(contour, x0[0], x0[1], d):
        return float(res.x[0] % L), float(res.x[1] % L), -float(res.fun)
    return x0[0], x0[1], equilibrium_margin(contour, x0[0], x0[1], d)


def _refine_curve(
    contour: Contour, x0: tuple[float, float], d: float, h: float, margin0: float
) -> tuple[float, float, float]:
    """The largest equilibrium share along a curve of F = 0 near x0: one finger's s as the
    parameter (the pair's centre, else the thumb), the other solved by Brent's method."""
    L = contour.perimeter
    best = (x0[0], x0[1], margin0)
    for moving in (0, 1):  # 0: solve the thumb's s1 for a given s2; 1: the pair's s2 for s1

        def point(x: float, moving: int = moving) -> tuple[float, float] | None:
            fixed = x0[moving]

            def fn(y: float) -> float:
                a, b = (y, x) if moving == 0 else (x, y)
                return float(concurrency(contour, np.array([a]), np.array([b]), d)[0])

            lo, hi = fixed - h, fixed + h
            if fn(lo) * fn(hi) >= 0:
                return None
            y = float(brentq(fn, lo, hi, xtol=1e-14 * L))  # type: ignore[arg-type]
            return (y % L, x % L) if moving == 0 else (x % L, y % L)

        def objective(x: float) -> float:
            pt = point(x)
            if pt is None or mu_star_at(contour, [pt[0]], [pt[1]], d)[0] > MU_CURVE:
                return 1.0
            return -equilibrium_margin(contour, pt[0], pt[1], d)

        centre = x0[1 - moving]
        if objective(centre) >= 1.0:
            continue
        res: Any = minimize_scalar(objective, bounds=(centre - 2 * h, centre + 2 * h), method="bounded",
                                   options={"xatol": 1e-12 * L})  # fmt: skip
        pt = point(float(res.x))
        if pt is not None and -float(res.fun) > best[2]:
            best = (pt[0], pt[1], -float(res.fun))
    return best


def _root_on_edge(fn: Any, lo: float, hi: float, xtol: float) -> float | None:
    """A zero of fn in [lo, hi] by Brent's method, None if none is bracketed. The grid's sign
    change need not survive recomputing the ends (a node on a vertex takes one side's frame,
    the neighbour's step from it may take the other): then the edge is sampled for a sign
    change; one that never changes sign has no zero there (the grid's was the normal's jump)."""
    if fn(lo) * fn(hi) < 0:
        return float(brentq(fn, lo, hi, xtol=xtol))  # type: ignore[arg-type]
    xs = np.linspace(lo, hi, 17)
    fs = [fn(float(x)) for x in xs]
    for k in range(16):
        if fs[k] == 0:
            return float(xs[k])
        if fs[k] * fs[k + 1] < 0:
            return float(brentq(fn, float(xs[k]), float(xs[k + 1]), xtol=xtol))  # type: ignore[arg-type]
    return float(hi) if fs[16] == 0 else None


def _families(contour: Contour, tm: ThreeMap) -> tuple[list[ThreeSeed], np.ndarray]:
    n, s, d, L = tm.n, tm.s, tm.spacing, tm.perimeter
    r0, t0 = _frames(contour, s)
    ra, ta = _frames(contour, s - 0.5 * d)
    rb, tb = _frames(contour, s + 0.5 * d)
    n0 = _normal_wrenches(contour, r0, t0)
    cab = np.cross(_normal_wrenches(contour, ra, ta), _normal_wrenches(contour, rb, tb))
    f = n0 @ cab.T  # (n, n) det(N_0(s1_i), N_A(s2_j), N_B(s2_j))
    mask = np.zeros((n, n), dtype=bool)
    nu0, nua, nub = (np.c_[-t[:, 1], t[:, 0]] for t in (t0, ta, tb))
    parallel_pair = np.abs(nua[:, 0] * nub[:, 1] - nua[:, 1] * nub[:, 0]) < BAND_F
    parallel_thumb = np.abs(nu0[:, None, 0] * nua[None, :, 1] - nu0[:, None, 1] * nua[None, :, 0]) < BAND_F
    band = (tm.mu_star == 0) & parallel_thumb & parallel_pair[None, :]  # all normals parallel
    mask |= tm.mu_star == 0
    points: list[tuple[int, int, float, float]] = []  # cell, s1, s2 of refined crossings
    for axis in (0, 1):
        g = np.roll(f, -1, axis=axis)
        cross = (f * g < 0) & (np.abs(f) >= BAND_F) & (np.abs(g) >= BAND_F)
        for i, j in zip(*np.nonzero(cross), strict=True):
            a0, b0 = float(s[i]), float(s[j])
            step = L / n
            if axis == 0:
                fn = lambda x, b0=b0: float(concurrency(contour, np.array([x]), np.array([b0]), d)[0])  # noqa: E731
                root = _root_on_edge(fn, a0, a0 + step, 1e-14 * L)
                if root is None:
                    continue
                x, pt = root, (root % L, float(b0))
            else:
                fn = lambda x, a0=a0: float(concurrency(contour, np.array([a0]), np.array([x]), d)[0])  # noqa: E731
                root = _root_on_edge(fn, b0, b0 + step, 1e-14 * L)
                if root is None:
                    continue
                x, pt = root, (float(a0), root % L)
            # a sign change across a corner (the normal jumps) is no zero; nor is one with a
            # negative weight: keep the points in frictionless equilibrium
            if abs(fn(x)) > 1e-9 * max(abs(f[i, j]), abs(g[i, j])):
                continue
            if mu_star_at(contour, [pt[0]], [pt[1]], d)[0] > MU_CURVE:
                continue
            if equilibrium_margin(contour, pt[0], pt[1], d) > MARGIN_MIN:
                points.append((int(i), int(j), pt[0], pt[1]))
                mask[i, j] = True
                mask[(i + 1) % n if axis == 0 else i, (j + 1) % n if axis == 1 else j] = True
    labels, k = _torus_labels(mask)
    seeds: list[ThreeSeed] = []
    for lab in range(1, k + 1):
        cand = [(a, b) for (i, j, a, b) in points if labels[i, j] == lab]
        in_band = band & (labels == lab)
        zero = (tm.mu_star == 0) & (labels == lab)  # nodes on the set itself (a symmetric grasp)
        cand += [(float(s[i]), float(s[j])) for i, j in zip(*np.nonzero(zero), strict=True)]
        if not cand:
            continue
        margins = [equilibrium_margin(contour, a, b, d) for a, b in cand]
        best = int(np.argmax(margins))
        a, b = cand[best]
        margin = margins[best]
        kind = "band" if in_band.any() else "curve"
        if kind == "curve" and margin <= MARGIN_MIN:
            # μ* = 0 nodes with a finger at rest and no crossing kept: a two-finger antipodal
            # grasp with the third finger idle (rectangle: the thumb in line with one pair
            # finger round a corner), no family in frictionless equilibrium. (A band's edge
            # |a − b| = d/2 is a band: its refinement moves inside.)
            continue
        if kind == "curve":  # along the curve F = 0 (bands: once merged, below)
            a, b, margin = _refine_curve(contour, (a, b), d, L / n, margin)
            if _all_parallel(contour, a, b, d):  # the curve ran into a band thinner than a cell
                kind = "band"
        mu = float(mu_star_at(contour, [a], [b], d)[0])
        seeds.append(ThreeSeed(kind=kind, s=(a, b), mu_star=mu, margin=margin, size=len(cand)))
    out = []
    for sd in _merge_bands(contour, seeds, d):
        if sd.kind == "band":  # the band is open in both directions: refine its most stable point
            sd = _refine_band_seed(contour, sd, d, L / n)
        out.append(sd)
    return out, mask


def _all_parallel(contour: Contour, s1: float, s2: float, d: float) -> bool:
    """All three normals parallel (or antiparallel): the grasp lies in a band, not on a curve."""
    _, t = thumb_pair_contacts(contour, np.array([s1]), np.array([s2]), d)
    t = t[0]
    return bool(np.all(np.abs(t[0, 0] * t[1:, 1] - t[0, 1] * t[1:, 0]) < BAND_F))


def _refine_band_seed(contour: Contour, sd: ThreeSeed, d: float, h: float) -> ThreeSeed:
    a, b, margin = _refine_band(contour, sd.s, d, h)
    return ThreeSeed(kind="band", s=(a, b), mu_star=sd.mu_star, margin=margin, size=sd.size)


def _merge_bands(contour: Contour, seeds: list[ThreeSeed], d: float) -> list[ThreeSeed]:
    """One band per triple of straight pieces: a band narrower than a cell shows on the grid
    as separate runs of nodes, which are one family."""
    out: list[ThreeSeed] = []
    by_pieces: dict[tuple[int, ...], int] = {}
    m = contour.n_pieces
    for sd in seeds:
        if sd.kind != "band":
            out.append(sd)
            continue
        u = contour.u_of_s(np.array([sd.s[0], sd.s[1] - 0.5 * d, sd.s[1] + 0.5 * d]))
        key = tuple(int(x) for x in np.minimum(np.floor(u * m), m - 1))
        if key not in by_pieces:
            by_pieces[key] = len(out)
            out.append(sd)
            continue
        k = by_pieces[key]
        keep = out[k] if out[k].margin >= sd.margin else sd
        out[k] = ThreeSeed(kind="band", s=keep.s, mu_star=keep.mu_star, margin=keep.margin, size=out[k].size + sd.size)
    return out


def _torus_gap(p: tuple[float, float], q: tuple[float, float], L: float) -> float:
    dx = (p[0] - q[0] + 0.5 * L) % L - 0.5 * L
    dy = (p[1] - q[1] + 0.5 * L) % L - 0.5 * L
    return math.hypot(dx, dy)


def span_bound_map(contour: Contour, tm: ThreeMap) -> FloatArray:
    """(n, n) the span bound tan((g − π)/2) of every cell (MATH.md): μ* is never below it."""
    s, d = tm.s, tm.spacing
    ang = [np.arctan2(t[:, 0], -t[:, 1]) for t in (_frames(contour, x)[1] for x in (s, s - 0.5 * d, s + 0.5 * d))]
    a = np.stack(np.broadcast_arrays(ang[0][:, None], ang[1][None, :], ang[2][None, :]), axis=-1)
    a = np.sort(a, axis=-1)
    gaps = np.concatenate([np.diff(a, axis=-1), (a[..., :1] + 2 * np.pi) - a[..., -1:]], axis=-1)
    g = gaps.max(axis=-1)
    return np.where(g > np.pi, np.tan(0.5 * (g - np.pi)), 0.0)


def _grow(mask: np.ndarray) -> np.ndarray:
    out = mask.copy()
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            out |= np.roll(np.roll(mask, di, axis=0), dj, axis=1)
    return out


def _minima(
    contour: Contour, tm: ThreeMap, near_family: np.ndarray, families: Sequence[ThreeSeed] = ()
) -> list[ThreeSeed]:
    mu = tm.mu_star
    n, L, d = tm.n, tm.perimeter, tm.spacing
    finite = np.isfinite(mu) & (mu > 0)
    grown = _grow(near_family)
    seeds: list[ThreeSeed] = []
    # plateaus where the cones only just span the plane: one seed each, if no neighbour is lower
    plateau = finite & (np.abs(mu - span_bound_map(contour, tm)) <= 1e-12 * mu) & ~grown
    labels, k = _torus_labels(plateau)
    for lab in range(1, k + 1):
        comp = labels == lab
        v = float(mu[comp].min())
        rim = _grow(comp) & ~comp
        if np.any(mu[rim] < v * (1 - 1e-9)):
            continue  # a terrace, not a minimum
        cells = np.argwhere(comp)
        i, j = cells[len(cells) // 2]
        seeds.append(ThreeSeed(kind="span", s=(float(tm.s[i]), float(tm.s[j])), mu_star=float(mu[i, j]),
                               margin=0.0, size=int(comp.sum())))  # fmt: skip
    lowest = np.ones_like(finite)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if di or dj:
                lowest &= mu <= np.roll(np.roll(mu, di, axis=0), dj, axis=1)
    labels, k = _torus_labels(lowest & finite & ~grown & ~_grow(plateau))

    def objective(x: FloatArray) -> float:
        v = float(mu_star_at(contour, [x[0] % L], [x[1] % L], d)[0])
        return v if math.isfinite(v) else 1e300

    for lab in range(1, k + 1):
        cells = np.argwhere(labels == lab)
        i, j = cells[len(cells) // 2]
        x0 = np.array([tm.s[i], tm.s[j]])
        h = 0.5 * L / n
        simplex = np.array([x0, x0 + np.array([h, 0.0]), x0 + np.array([0.0, h])])
        options = {"xatol": 1e-10 * L, "fatol": 1e-14, "initial_simplex": simplex, "maxiter": 400}
        res = minimize(objective, x0, method="Nelder-Mead", options=options)
        a, b = float(res.x[0] % L), float(res.x[1] % L)
        value = float(res.fun)
        if value >= 1e300 or value < 0:
            continue
        if value == 0:  # the descent reached a μ* = 0 curve shorter than a cell: a family
            margin = equilibrium_margin(contour, a, b, d)
            if margin <= MARGIN_MIN:
                continue
            if not _all_parallel(contour, a, b, d):
                a, b, margin = _refine_curve(contour, (a, b), d, h, margin)
            if _all_parallel(contour, a, b, d):  # no curve: it slid into a band (merged later)
                seeds.append(ThreeSeed(kind="band", s=(a, b), mu_star=0.0, margin=margin, size=1))
                continue
            if any(_torus_gap((a, b), sd.s, L) < 4 * h for sd in (*families, *seeds)):
                continue
            seeds.append(ThreeSeed(kind="curve", s=(a, b), mu_star=0.0, margin=margin, size=1))
            continue
        if any(_torus_gap((a, b), sd.s, L) < 1e-6 * L for sd in seeds):
            continue
        kind = "span" if abs(value - _span_bound(contour, a, b, d)) <= 1e-9 * max(1.0, value) else "moment"
        seeds.append(ThreeSeed(kind=kind, s=(a, b), mu_star=value, margin=0.0, size=1))
    return seeds


def _polygon_seeds(contour: Contour, faces: Faces, d: float) -> list[ThreeSeed]:
    """The exact minima with μ* > 0 of a polygon (:func:`polygon_minima`) as seeds."""
    key = ("three.polygon_minima", d)
    if key not in contour.memo:  # no grid in it: one computation serves every grid size
        contour.memo[key] = tuple(polygon_minima(contour, faces, d))
    out = []
    for m in contour.memo[key]:
        a, b = m.s
        kind = "span" if abs(m.mu_star - _span_bound(contour, a, b, d)) <= 1e-9 * m.mu_star else "moment"
        extent = m.vertices if m.plateau else ()
        out.append(ThreeSeed(kind=kind, s=(a, b), mu_star=m.mu_star, margin=0.0, size=1, extent=extent))
    return out


def _polygon_three_seeds(contour: Contour, faces: Faces, d: float) -> list[ThreeSeed]:
    """The seeds of a polygon, all exact (:mod:`graspcore.three.polygon`): the μ* = 0 curves
    (straight segments per cell, chained) and bands in closed form, then the minima with
    μ* > 0; none depends on a grid."""
    families = []
    for c in polygon_curves(faces, d):
        mu = float(mu_star_at(contour, [c.s[0]], [c.s[1]], d)[0])
        families.append(ThreeSeed(kind="curve", s=c.s, mu_star=mu, margin=c.margin, size=len(c.segments),
                                  extent=c.vertices))  # fmt: skip
    for b in polygon_bands(faces, d):
        mu = float(mu_star_at(contour, [b.s[0]], [b.s[1]], d)[0])
        families.append(ThreeSeed(kind="band", s=b.s, mu_star=mu, margin=b.margin, size=1, extent=b.vertices))
    minima = sorted(_polygon_seeds(contour, faces, d), key=lambda sd: sd.mu_star)
    return sorted(families, key=lambda sd: -sd.margin) + minima


def three_seeds(contour: Contour, spacing: float, n: int = 128, tm: ThreeMap | None = None) -> list[ThreeSeed]:
    """The seeds of the μ* map at spacing d: the μ* = 0 families (each by its most stable
    point), then the minima with μ* > 0 by increasing μ*; at d = 0 the two-finger seeds.

    On a smooth outline they are searched on the ``n × n`` grid (``tm``, its μ* map, if
    given); on a polygon (every piece straight) they are exact and neither ``n`` nor ``tm``
    is used (MATH.md, "Minima on a polygon")."""
    d = check_spacing(contour, spacing)
    n = check_grid(n)  # refused on a polygon too, where it is not used
    if d == 0:
        return two_finger_seeds(contour, n)
    faces = polygon_faces(contour)
    if faces is not None:  # a polygon: every seed exact, no grid (MATH.md, "Minima on a polygon")
        return _polygon_three_seeds(contour, faces, d)
    tm = tm if tm is not None else three_map(contour, d, n)
    families, mask = _families(contour, tm)
    # a smooth outline: grid minima refined by descent
    found = _minima(contour, tm, mask, families)
    new = [sd for sd in found if sd.mu_star == 0]
    # a descent that slid into a band joins that band (or, if the grid missed it, is refined)
    h = tm.perimeter / tm.n
    fresh = _merge_bands(contour, families + new, d)
    families = [_refine_band_seed(contour, sd, d, h) if sd.kind == "band" and any(sd is x for x in new) else sd
                for sd in fresh]  # fmt: skip
    minima = sorted((sd for sd in found if sd.mu_star > 0), key=lambda sd: sd.mu_star)
    return sorted(families, key=lambda sd: -sd.margin) + minima


def two_finger_seeds(contour: Contour, n: int = 128) -> list[ThreeSeed]:
    """The seeds at spacing 0: the pair is one finger, μ* = S, and the seeds are the two-finger
    minima (:func:`graspcore.analysis.analyze`), each both ways round (the thumb at s1 or at s2:
    different grasps for a thumb and pair). Kinds "type1", "type2s", "type2a"; margin 0 (the
    pair's share is not defined at d = 0)."""
    from graspcore.analysis import analyze

    out: list[ThreeSeed] = []
    for sd in analyze(contour, grid=max(int(n), 64)).minima():
        s1, s2 = (float(x) for x in sd.grasp.s)
        mu = 0.0 if sd.type == "1" else float(sd.grasp.friction)
        for a, b in ((s1, s2), (s2, s1)):
            out.append(ThreeSeed(kind=f"type{sd.type}", s=(a, b), mu_star=mu, margin=0.0, size=1))
    return out


@dataclass(frozen=True)
class SpacingTrace:
    """Seeds traced as the pair's spacing grows (a bifurcation diagram against d).

    Attributes
    ----------
    spacings : (k,) the spacings, increasing (the first may be 0: the two-finger seeds,
        :func:`two_finger_seeds`).
    seeds : per spacing, its seeds.
    branches : chains of (step, seed index): each seed linked to the seed of the next spacing
        nearest its predicted position there, within ``link`` (:func:`link_branches`); a
        branch that ends is a seed that vanished, one that starts a seed that appeared.
    link : the tolerance of the links (torus distance in (s1, s2)).
    ambiguous : the links, by their (step, seed index) at the later spacing, that had a rival
        within ``link``: another free seed of the same class near the prediction, or another
        branch's prediction near the seed; () when every link was the only candidate.
    """

    spacings: tuple[float, ...]
    seeds: tuple[tuple[ThreeSeed, ...], ...]
    branches: tuple[tuple[tuple[int, int], ...], ...]
    link: float = 0.0
    ambiguous: tuple[tuple[int, int], ...] = ()

    def to_dict(self) -> dict[str, object]:
        return {
            "spacings": list(self.spacings),
            "seeds": [[sd.to_dict() for sd in step] for step in self.seeds],
            "branches": [[list(x) for x in br] for br in self.branches],
            "link": self.link,
            "ambiguous": [list(x) for x in self.ambiguous],
        }


def _predicted(per: Sequence[Sequence[ThreeSeed]], spacings: Sequence[float], br: list[tuple[int, int]],
               d: float, L: float) -> tuple[float, float]:  # fmt: skip
    """Where the branch's seed should be at spacing d: its last position moved on by the
    d-derivative of the branch (the secant through its last two seeds, if both are of one kind
    at d > 0: a two-finger seed at d = 0 is another kind of point), else its last position."""
    (k1, i1) = br[-1]
    last = per[k1][i1]
    if len(br) < 2:
        return last.s
    (k0, i0) = br[-2]
    prev = per[k0][i0]
    if prev.kind != last.kind or spacings[k0] == 0.0:
        return last.s
    rate = (d - spacings[k1]) / (spacings[k1] - spacings[k0])
    return tuple(  # type: ignore[return-value]
        float((b + rate * ((b - a + 0.5 * L) % L - 0.5 * L)) % L) for a, b in zip(prev.s, last.s, strict=True)
    )


def link_branches(
    per: Sequence[Sequence[ThreeSeed]], spacings: Sequence[float], perimeter: float, link: float
) -> tuple[tuple[tuple[tuple[int, int], ...], ...], tuple[tuple[int, int], ...]]:
    """Link the seeds of consecutive spacings into branches (see :class:`SpacingTrace`).

    At each spacing every open branch predicts its seed (:func:`_predicted`); the pairs
    (branch, seed) of one class (μ* = 0 or not) closer than ``link`` are taken by increasing
    distance, each branch and seed once (so the result does not depend on the seeds' order).
    Returns the branches, sorted, and the ambiguous links (:class:`SpacingTrace`).
    """
    L = float(perimeter)
    open_branches: list[list[tuple[int, int]]] = [[(0, i)] for i in range(len(per[0]))] if per else []
    done: list[tuple[tuple[int, int], ...]] = []
    ambiguous: list[tuple[int, int]] = []
    for k in range(1, len(per)):
        step = per[k]
        pred = [_predicted(per, spacings, br, spacings[k], L) for br in open_branches]
        pairs = []
        for b, br in enumerate(open_branches):
            zero = per[br[-1][0]][br[-1][1]].mu_star == 0
            for idx, sd in enumerate(step):
                if (sd.mu_star == 0) == zero:
                    gap = _torus_gap(sd.s, pred[b], L)
                    if gap < link:
                        pairs.append((gap, b, idx))
        pairs.sort()
        by_branch: dict[int, int] = {}
        by_seed: dict[int, int] = {}
        for _, b, idx in pairs:
            if b not in by_branch and idx not in by_seed:
                by_branch[b], by_seed[idx] = idx, b
        # a rival: the link's branch or seed is in another pair within link too
        per_branch = Counter(b for _, b, _ in pairs)
        per_seed = Counter(idx for _, _, idx in pairs)
        ambiguous += [(k, idx) for b, idx in by_branch.items() if per_branch[b] > 1 or per_seed[idx] > 1]
        still: list[list[tuple[int, int]]] = []
        for b, br in enumerate(open_branches):
            if b in by_branch:
                br.append((k, by_branch[b]))
                still.append(br)
            else:
                done.append(tuple(br))
        still += [[(k, idx)] for idx in range(len(step)) if idx not in by_seed]
        open_branches = still
    done += [tuple(br) for br in open_branches]
    return tuple(sorted(done)), tuple(sorted(ambiguous))


def trace_spacing(
    contour: Contour, spacings: Sequence[float], n: int = 128, progress: Callable[[float], None] | None = None
) -> SpacingTrace:
    """Seeds at each spacing, linked into branches (see :class:`SpacingTrace`).

    Parameters
    ----------
    spacings : (k,) increasing spacings d (0 ≤ d < L/2).
    n : the grid of the seed search on a smooth outline (:func:`three_seeds`); the links'
        tolerance is 3 L / n (MATH.md, "Seeds of the map").
    progress : called with the fraction of the spacings done (0 < f ≤ 1, the last call 1.0)
        after each spacing's seeds, from the calling thread; None: no report.
    """
    ds = [check_spacing(contour, d) for d in spacings]
    n = check_grid(n)
    if any(b <= a for a, b in itertools.pairwise(ds)):
        raise ContourError("the spacings must increase")
    if progress is not None and not callable(progress):
        raise ContourError("progress must be a function of the fraction done, or None")
    L = contour.perimeter
    link = 3.0 * L / n
    found: list[tuple[ThreeSeed, ...]] = []
    for k, d in enumerate(ds):
        found.append(tuple(three_seeds(contour, d, n)))
        if progress is not None:
            progress((k + 1) / len(ds))
    per = tuple(found)
    branches, ambiguous = link_branches(per, ds, L, link)
    return SpacingTrace(spacings=tuple(ds), seeds=per, branches=branches, link=link, ambiguous=ambiguous)
