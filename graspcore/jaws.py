"""The parallel-jaw gripper's C-space: the anti-symmetry set on the convex hull.

Plates perpendicular to the closing direction ``e(θ) = (cos θ, sin θ)`` touch the contour at
its support points ``argmax e·r`` (finger 1, outward normal e) and ``argmin e·r`` (finger 2,
normal -e). One jaw angle θ ∈ [0, π) is one grasp; S(θ) is the friction that grasp needs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.grasp import fields_at


@dataclass(frozen=True, eq=False)
class JawProfile:
    """S and jaw opening against jaw angle.

    Attributes
    ----------
    theta : (m,) jaw angles in [0, π).
    width : (m,) jaw opening e·(r1 - r2).
    friction : (m,) S of the grasp at each angle.
    u : (m, 2) spline parameters of the two contacts.
    points : (m, 2, 2) contact points.
    """

    theta: FloatArray
    width: FloatArray
    friction: FloatArray
    u: FloatArray
    points: FloatArray

    def stability(self) -> list[tuple[float, str]]:
        """Squeeze stability at the local extrema of the opening: a minimum of the width is
        stable for closing jaws, a maximum unstable. Returns ``(theta, class)`` pairs."""
        w = self.width
        out = []
        for i in range(w.size):
            a, b, c = w[i - 1], w[i], w[(i + 1) % w.size]
            if b < a and b <= c:
                out.append((float(self.theta[i]), "stable"))
            elif b > a and b >= c:
                out.append((float(self.theta[i]), "unstable"))
        return out

    def type1_starts(self) -> FloatArray:
        """Contact parameters (m, 2) at the local minima of S(θ): starts for hull type 1 seeds."""
        f = self.friction
        is_min = (f <= np.roll(f, 1)) & (f <= np.roll(f, -1)) & np.isfinite(f)
        return self.u[is_min]


def jaw_profile(contour: Contour, m: int = 180) -> JawProfile:
    """Sample the parallel-jaw C-space at ``m`` jaw angles (see module docstring)."""
    theta = np.arange(m, dtype=np.float64) * (np.pi / m)
    e = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    if contour.is_piecewise:
        return _piecewise_profile(contour, theta, e)
    h, u_both, p_both = contour.support_points(np.concatenate([e, -e]))
    h_plus, h_minus = h[:m], h[m:]
    u_plus, u_minus = u_both[:m], u_both[m:]
    pf = fields_at(contour, u_plus, u_minus)
    pts = np.stack([p_both[:m], p_both[m:]], axis=1)
    return JawProfile(
        theta=theta,
        width=h_plus + h_minus,
        friction=pf.friction,
        u=np.stack([u_plus, u_minus], axis=1),
        points=pts,
    )


def exact_support(contour: Contour, directions: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Support function of a piecewise contour, exact: :meth:`Contour.support_points`.

    The support point of a direction ``e`` is a piece end (a vertex), the point ``c + r e`` of
    a convex arc whose range holds ``e``, or a root of ``e · r'(t)`` on a polynomial piece
    (docs/MATH.md, "Exact support and hull"): found through the contour's table of hull
    vertices and angle bins, so a direction costs O(log k) and not O(k) (40 ms -> 0.5 ms for
    1,442 directions at 1,600 edges). Ties (an edge flush with ``e``) resolve to one of the
    edge's vertices; :func:`_flush_contacts` then picks the contacts on the flush edges.

    Parameters
    ----------
    directions : (m, 2) unit vectors.

    Returns
    -------
    h : (m,) support values; u : (m,) a parameter of a support point; points : (m, 2).
    """
    return contour.support_points(np.atleast_2d(np.asarray(directions, dtype=np.float64)))


def _piecewise_profile(contour: Contour, theta: FloatArray, e: FloatArray) -> JawProfile:
    m = theta.size
    h, u_both, p_both = exact_support(contour, np.concatenate([e, -e]))
    r1, r2 = p_both[:m].copy(), p_both[m:].copy()
    _flush_contacts(contour, e, h[:m], h[m:], r1, r2)
    d = r2 - r1
    ell = np.hypot(d[:, 0], d[:, 1])
    # the plates push along ±e wherever they touch (a corner too): S = |tan ∠(e, chord)|
    with np.errstate(divide="ignore", invalid="ignore"):
        cross = np.abs(e[:, 0] * d[:, 1] - e[:, 1] * d[:, 0])
        dot = -(e[:, 0] * d[:, 0] + e[:, 1] * d[:, 1])
        friction = np.where((ell > 0) & (dot > 0), cross / dot, np.inf)
    return JawProfile(
        theta=theta,
        width=h[:m] + h[m:],
        friction=friction,
        u=np.stack([u_both[:m], u_both[m:]], axis=1),
        points=np.stack([r1, r2], axis=1),
    )


def _flush_contacts(
    contour: Contour, e: FloatArray, h1: FloatArray, h2: FloatArray, r1: FloatArray, r2: FloatArray
) -> None:
    """Where a plate lies flush on an edge the contact is any point of it: pick, in place, the
    two contacts whose chord is closest to the plates' normal (S = 0 where the flush edges
    overlap across the chord)."""
    from graspcore.families import path_of
    from graspcore.path import Line

    # a line's start as its stored floats (Line.start builds an array: 1 µs an edge)
    verts = np.array([s.p0 if type(s) is Line else s.start for s in path_of(contour).segments])
    tol = 1e-12 * contour.size
    perp = np.stack([-e[:, 1], e[:, 0]], axis=1)
    # (k, m) by broadcasting, not a BLAS product (whose threads spin for a product this thin)
    along = verts[:, 0, None] * e[None, :, 0] + verts[:, 1, None] * e[None, :, 1]
    on1 = along >= h1[None, :] - tol
    on2 = -along >= h2[None, :] - tol
    flush = np.flatnonzero((on1.sum(axis=0) > 1) | (on2.sum(axis=0) > 1))
    if flush.size == 0:
        return
    across = verts @ perp.T
    for i in flush:
        # one side may touch no vertex (an arc's point): its exact point alone, added below
        a1, b1 = across[on1[:, i], i].min(initial=np.inf), across[on1[:, i], i].max(initial=-np.inf)
        a2, b2 = across[on2[:, i], i].min(initial=np.inf), across[on2[:, i], i].max(initial=-np.inf)
        # the plates' own support set may be wider than the vertices there (an arc end): keep
        # the exact point unless a flush edge offers a better-aligned one
        x1_now, x2_now = float(r1[i] @ perp[i]), float(r2[i] @ perp[i])
        a1, b1 = min(a1, x1_now), max(b1, x1_now)
        a2, b2 = min(a2, x2_now), max(b2, x2_now)
        lo, hi = max(a1, a2), min(b1, b2)
        if lo <= hi:
            x1 = x2 = 0.5 * (lo + hi)
        elif b1 < a2:
            x1, x2 = b1, a2
        else:
            x1, x2 = a1, b2
        r1[i] = h1[i] * e[i] + x1 * perp[i]
        r2[i] = -h2[i] * e[i] + x2 * perp[i]


def _distinct_angles(theta: FloatArray, tol: float) -> FloatArray:
    """The angles (k,) in [0, π), sorted, without repeats within ``tol`` (modulo π); of a run of
    near-equal angles the first in ``theta`` is kept (callers list exact values first)."""
    if theta.size == 0:
        return theta
    order = np.argsort(theta, kind="stable")
    srt = theta[order]
    # runs of neighbours closer than tol, the last run joined to the first across θ = π
    new_run = np.concatenate([[True], np.diff(srt) > tol])
    run = np.cumsum(new_run) - 1
    if run[-1] > 0 and srt[0] + math.pi - srt[-1] <= tol:
        run[run == run[-1]] = 0
    keep: dict[int, int] = {}
    for r, i in zip(run.tolist(), order.tolist(), strict=True):
        if r not in keep or i < keep[r]:
            keep[r] = i
    return np.sort(theta[sorted(keep.values())])


_SQUEEZE_GRID = 720
_SQUEEZE_TOL = 1e-14  # rad: the refined extrema stop moving by more than this
_SQUEEZE_STEPS = 60


def _curved_extrema(support_pair: Callable[[FloatArray], tuple[FloatArray, FloatArray]]) -> FloatArray:
    """Angles in [0, π) of the local extrema of the opening w(θ) off the exact candidates.

    Every local extremum of w on 720 samples is bracketed by its two neighbouring samples and
    refined with the exact slope w'(θ) = (r₊ − r₋)·e⊥ (``support_pair``). Each step tries two
    points at once (one support evaluation): the secant zero of w' (fast at a smooth extremum)
    and the meeting point of the tangents of w at the bracket's ends (fast at a kink, where the
    support point jumps from one piece to another and w' from one sign to the other; support
    functions only have kinks at minima); the bracket keeps a sign change of w'. The angle of
    the best w evaluated (least for a minimum, largest for a maximum) is returned once it moves
    by less than 1e-14 rad. A bracket whose slope does not change sign (an extremum too shallow
    for the samples) is refined by golden section on w."""
    grid = np.arange(_SQUEEZE_GRID, dtype=np.float64) * (math.pi / _SQUEEZE_GRID)
    w, dw = support_pair(grid)
    prev, nxt = np.roll(w, 1), np.roll(w, -1)
    idx = np.flatnonzero(((w < prev) & (w <= nxt)) | ((w > prev) & (w >= nxt)))
    step = math.pi / _SQUEEZE_GRID
    a, b = grid[idx] - step, grid[idx] + step
    wa, wb = prev[idx], nxt[idx]
    da, db = np.roll(dw, 1)[idx], np.roll(dw, -1)[idx]  # w and w' are π-periodic
    sgn = np.where(w[idx] < prev[idx], 1.0, -1.0)  # +1 at a minimum, -1 at a maximum
    out = np.empty(idx.size)
    ok = (da * sgn < 0) & (db * sgn > 0)  # w' changes sign across the bracket, as it should
    sel = np.flatnonzero(ok)
    a, b, wa, wb, da, db, s = a[sel], b[sel], wa[sel], wb[sel], da[sel], db[sel], sgn[sel]
    best, w_best = grid[idx[sel]], w[idx[sel]]
    for _ in range(_SQUEEZE_STEPS):
        if sel.size == 0:
            break
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            c1 = b - db * (b - a) / (db - da)
            c2 = (wb - wa + da * a - db * b) / (da - db)
        mid = 0.5 * (a + b)
        c1 = np.where((c1 > a) & (c1 < b), c1, mid)
        c2 = np.where((c2 > a) & (c2 < b), c2, mid)
        wc, dc = support_pair(np.concatenate([c1, c2]))
        k = sel.size
        # the four points in order, and the first adjacent pair across which w' changes sign
        xs = np.stack([a, c1, c2, b], axis=1)
        ws = np.stack([wa, wc[:k], wc[k:], wb], axis=1)
        ds = np.stack([da, dc[:k], dc[k:], db], axis=1)
        order = np.argsort(xs, axis=1, kind="stable")
        xs, ws, ds = (np.take_along_axis(v, order, axis=1) for v in (xs, ws, ds))
        neg = ds * s[:, None] < 0
        j = np.minimum(np.sum(np.cumprod(neg, axis=1), axis=1), 3)  # first point with s·w' >= 0
        i = np.maximum(j - 1, 0)
        r = np.arange(k)
        a, b, wa, wb, da, db = xs[r, i], xs[r, j], ws[r, i], ws[r, j], ds[r, i], ds[r, j]
        pick = np.argmin(ws * s[:, None], axis=1)
        new_best, new_w = xs[r, pick], ws[r, pick]
        better = new_w * s < w_best * s
        moved = np.where(better, np.abs(new_best - best), 0.0)
        best, w_best = np.where(better, new_best, best), np.where(better, new_w, w_best)
        if np.all((moved <= _SQUEEZE_TOL) | (b - a <= _SQUEEZE_TOL)):
            break
    out[sel] = best
    # golden section on w where the slope gave no bracket
    rest = np.flatnonzero(~ok)
    if rest.size:
        g = 0.5 * (math.sqrt(5.0) - 1.0)
        ga, gb = grid[idx[rest]] - step, grid[idx[rest]] + step
        gs = sgn[rest]
        for _ in range(40):
            c, dd = gb - g * (gb - ga), ga + g * (gb - ga)
            wcd = support_pair(np.concatenate([c, dd]))[0]
            left = gs * wcd[: rest.size] < gs * wcd[rest.size :]
            gb, ga = np.where(left, dd, gb), np.where(left, ga, c)
        out[rest] = 0.5 * (ga + gb)
    return np.mod(out, math.pi)


def squeeze_orientations(contour: Contour) -> list[tuple[float, float, str]]:
    """Goldberg's squeeze function of a piecewise contour: the jaw angles θ in [0, π) where the
    opening w(θ) = h(e) + h(-e) has a local minimum ("stable": closing jaws turn the part
    there) or maximum ("unstable"), with the opening, as ``(theta, width, class)``.

    On a polygon w is piecewise sinusoidal: its minima lie where an edge is flush with a jaw
    (θ normal to an edge), its maxima where e is along a vertex-vertex chord; both candidate
    sets are evaluated exactly. Arcs and polynomial pieces add the zeros of the exact slope
    w'(θ) = (r₊ − r₋)·e⊥ bracketed on 720 samples (:func:`_curved_extrema`).
    """
    from graspcore.families import path_of
    from graspcore.path import Line

    segs = path_of(contour).segments
    cands: list[float] = []
    for s in segs:
        if isinstance(s, Line):
            t = (s.end - s.start) / s.length
            cands.append(math.atan2(-t[0], t[1]) % math.pi)  # the edge's normal direction
    verts = np.array([s.start for s in segs])
    # a vertex strictly inside the hull is no plate's contact for any θ: its chords are no
    # extrema (a hull of curve points lies inside the curve's own, so the test errs on keeping)
    hull = np.asarray(contour.hull_polygon)
    if hull.shape[0] >= 3:
        from graspcore._hull import _strictly_inside

        margin = 1e-12 * (contour.size + float(np.abs(hull).max()))
        verts = verts[~_strictly_inside(hull, verts, margin)]
    # every vertex-vertex chord's direction, pairs i < j in row-major order (as a double loop)
    i, j = np.triu_indices(len(verts), k=1)
    v = verts[j] - verts[i]
    cands.extend(np.mod(np.arctan2(v[:, 1], v[:, 0]), math.pi).tolist())

    def support_pair(th: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The opening w(θ) and its slope w'(θ) = (r₊ − r₋)·e⊥ (the support points' chord
        across the jaws: h'(e(θ)) = r₊·e'(θ) wherever the support point is unique)."""
        e = np.stack([np.cos(th), np.sin(th)], axis=1)
        h, _, pts = exact_support(contour, np.concatenate([e, -e]))
        d = pts[: th.size] - pts[th.size :]
        return h[: th.size] + h[th.size :], e[:, 0] * d[:, 1] - e[:, 1] * d[:, 0]

    def width(th: FloatArray) -> FloatArray:
        return support_pair(th)[0]

    if not all(isinstance(s, Line) for s in segs):
        cands.extend(_curved_extrema(support_pair).tolist())
    th = _distinct_angles(np.array(cands) % math.pi, 1e-7)
    # a minimum is a kink (first order in ε), a maximum smooth (second order): ε = 1e-4 shows both
    eps = 1e-4
    w0 = width(th)
    wl, wr = width(th - eps), width(th + eps)
    out = []
    for t, w, a, b in zip(th.tolist(), w0.tolist(), wl.tolist(), wr.tolist(), strict=True):
        tol = 1e-13 * max(w, 1e-300)
        if a > w + tol and b > w + tol:
            out.append((t, w, "stable"))
        elif a < w - tol and b < w - tol:
            out.append((t, w, "unstable"))
    return out
