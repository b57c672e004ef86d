"""Grasp quality: the Ferrari–Canny ε and robustness (docs/MATH.md, "Grasp quality").

``epsilon`` takes ``n`` contacts (any n ≥ 1) and returns both Ferrari–Canny forms, exact in
the plane: the wrench sets are 3-D polytopes with a handful of vertices, and ε is the least
distance from the origin to the supporting planes through their vertex triples (no grid, no
sampled directions). ``torque_scale`` gives the ρ that makes torque commensurate with force,
the exact largest distance from the part's area centroid to its outline.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from graspcore import pieces as _pieces
from graspcore._hull import unit_roots
from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.errors import ContourError
from graspcore.physics.mass import contour_moments

if TYPE_CHECKING:
    from graspcore.analysis import Analysis
    from graspcore.grasp import Grasp


@dataclass(frozen=True)
class TorqueScale:
    """The torque scale of a part.

    Attributes
    ----------
    centroid : (2,) the area centroid c (contour frame, m).
    rho : ρ = max over the outline of |r − c| (m), exact over lines, arcs and polynomial pieces.
    farthest : (2,) a point of the outline at distance ρ from c.
    """

    centroid: FloatArray
    rho: float
    farthest: FloatArray


def torque_scale(contour: Contour) -> TorqueScale:
    """The area centroid and ρ, the largest distance from it to the outline, exactly.

    On a POLY piece of degree k, ``d/dt ½|r(t) − c|² = (r − c)·r'`` is a polynomial of degree
    2k − 1 whose roots in [0, 1] (:func:`graspcore._hull.unit_roots`) and the piece's ends are
    the candidates; on an ARC the farthest point of the full circle, ``a + R (a − c)/|a − c|``,
    if the sweep holds it, and the ends.

    Raises
    ------
    ContourError
        If the outline does not enclose a positive area.
    """
    c = contour_moments(contour).centroid
    tab = np.asarray(contour.pieces, dtype=np.float64)
    cand: list[FloatArray] = [_pieces.evaluate(tab, np.arange(tab.shape[0]) / tab.shape[0], 0)[0]]
    arc = tab[:, _pieces.KIND] == _pieces.PieceKind.ARC
    poly = tab[~arc]
    if poly.size:
        nc = _pieces.poly_terms(tab)
        cx, cy = poly[:, 1 : 1 + nc].copy(), poly[:, 1 + nc : 1 + 2 * nc].copy()
        cx[:, 0] -= c[0]
        cy[:, 0] -= c[1]
        e = np.arange(1, nc)
        dx, dy = cx[:, 1:] * e, cy[:, 1:] * e  # r'(t), nc - 1 terms
        prod = np.zeros((poly.shape[0], 2 * nc - 2))  # (r - c)·r', degree 2 nc - 3
        for i in range(nc):
            prod[:, i : i + nc - 1] += cx[:, i : i + 1] * dx + cy[:, i : i + 1] * dy
        roots = unit_roots(prod)  # (p, q) with NaN for none
        ok = np.isfinite(roots)
        t = roots[ok]
        rows = np.repeat(np.arange(poly.shape[0]), roots.shape[1])[ok.ravel()]
        pw = t[:, None] ** np.arange(nc)[None, :]
        pts = np.stack([np.sum(poly[rows, 1 : 1 + nc] * pw, 1), np.sum(poly[rows, 1 + nc : 1 + 2 * nc] * pw, 1)], 1)
        cand.append(pts)
    if np.any(arc):
        a = tab[arc]
        ctr = a[:, [_pieces.ARC_CX, _pieces.ARC_CY]]
        rad, th0, dth = a[:, _pieces.ARC_R], a[:, _pieces.ARC_THETA0], a[:, _pieces.ARC_DTHETA]
        away = ctr - c
        phi = np.arctan2(away[:, 1], away[:, 0])  # the farthest point's angle on the circle
        frac = np.mod((phi - th0) * np.sign(dth), 2 * np.pi) / np.maximum(np.abs(dth), 1e-300)
        inside = frac <= 1.0
        p = ctr + rad[:, None] * np.stack([np.cos(phi), np.sin(phi)], 1)
        cand.append(p[inside])
        th1 = th0 + dth
        cand.append(ctr + rad[:, None] * np.stack([np.cos(th1), np.sin(th1)], 1))
    allp = np.concatenate(cand, axis=0)
    d = np.hypot(allp[:, 0] - c[0], allp[:, 1] - c[1])
    i = int(np.argmax(d))
    return TorqueScale(centroid=c, rho=float(d[i]), farthest=allp[i].copy())


def edge_wrenches(contacts: ArrayLike, normals: ArrayLike, mu: float, centroid: ArrayLike, rho: float) -> FloatArray:
    """The friction cones' edge wrenches, unit normal force per contact.

    Parameters
    ----------
    contacts : (n, 2) contact points p_i (m).
    normals : (n, 2) inward unit normals n_i (into the part: the direction a finger pushes).
    mu : friction coefficient μ ≥ 0.
    centroid : (2,) the torque origin c.
    rho : the torque scale ρ > 0 (m).

    Returns
    -------
    (n, 2, 3) wrenches ``(f_x, f_y, τ/ρ)`` of ``f = n_i ± μ t_i`` (t_i = n_i rotated +90°,
    ``[:, 0]`` the + edge), τ = (p_i − c) × f (counter-clockwise positive).
    """
    p = np.asarray(contacts, dtype=np.float64).reshape(-1, 2)
    nrm = np.asarray(normals, dtype=np.float64).reshape(-1, 2)
    c = np.asarray(centroid, dtype=np.float64).reshape(2)
    _check(p, nrm, mu, rho)
    tan = np.stack([-nrm[:, 1], nrm[:, 0]], axis=1)
    f = np.stack([nrm + mu * tan, nrm - mu * tan], axis=1)  # (n, 2, 2)
    r = (p - c)[:, None, :]
    tau = r[..., 0] * f[..., 1] - r[..., 1] * f[..., 0]
    return np.concatenate([f, (tau / rho)[..., None]], axis=2)


def _check(p: FloatArray, nrm: FloatArray, mu: float, rho: float) -> None:
    if p.shape != nrm.shape or p.shape[0] < 1:
        raise ContourError(f"contacts {p.shape} and normals {nrm.shape} must both be (n, 2) with n >= 1")
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(nrm))):
        raise ContourError("the contacts and normals must be finite")
    if not np.allclose(np.hypot(nrm[:, 0], nrm[:, 1]), 1.0, atol=1e-9):
        raise ContourError("the contact normals must be unit vectors")
    if not (math.isfinite(mu) and mu >= 0):
        raise ContourError(f"the friction coefficient must be a finite number >= 0, got {mu!r}")
    if not (math.isfinite(rho) and rho > 0):
        raise ContourError(f"the torque scale rho must be a positive length, got {rho!r}")


def hull_inradius(points: ArrayLike, rtol: float = 1e-12) -> float:
    """Distance from the origin to the boundary of the convex hull of 3-D ``points`` (k, 3),
    0 if the origin is not strictly inside (or the hull is flat).

    Exact enumeration for the few points of a grasp's wrench set: every facet holds three
    affinely independent vertices, so the facet planes are among the planes through point
    triples that leave all points on one side; ε is the least offset ``b/|a|`` of those.
    """
    w = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    k = w.shape[0]
    if k < 4:
        return 0.0
    scale = float(np.max(np.abs(w)))
    if scale == 0:
        return 0.0
    # the points spanning only a plane (or less) leave no interior at all
    if np.linalg.svd(w - w.mean(0), compute_uv=False)[-1] <= 1e-12 * scale:
        return 0.0
    tri = np.array(list(itertools.combinations(range(k), 3)), dtype=np.intp)
    a, b, c = w[tri[:, 0]], w[tri[:, 1]], w[tri[:, 2]]
    nrm = np.cross(b - a, c - a)
    size = np.linalg.norm(nrm, axis=1)
    good = size > 1e-12 * scale * scale
    nrm, a = nrm[good] / size[good, None], a[good]
    off = np.einsum("ij,ij->i", nrm, a)  # the plane nrm·x = off
    side = w @ nrm.T - off[None, :]  # (k, planes): signed offsets of every point
    tol = rtol * scale
    upper = np.all(side <= tol, axis=0)  # supporting planes with the hull below them
    lower = np.all(side >= -tol, axis=0)  # ... and above them (the same plane, flipped)
    dist = np.concatenate([off[upper], -off[lower]])  # > 0 where the origin is inside
    if dist.size == 0:
        return 0.0
    eps = float(np.min(dist))
    return eps if eps > tol else 0.0


def epsilon(contacts: ArrayLike, normals: ArrayLike, mu: float, centroid: ArrayLike, rho: float) -> tuple[float, float]:
    """The Ferrari–Canny ε of a planar grasp of n contacts, in its L1 and L∞ forms.

    Parameters
    ----------
    contacts : (n, 2) contact points (m).
    normals : (n, 2) inward unit normals (into the part).
    mu : friction coefficient.
    centroid : (2,) torque origin (the part's area centroid).
    rho : torque scale (m); wrenches are ``(f_x, f_y, τ/ρ)``.

    Returns
    -------
    (eps_l1, eps_linf): the distance from the origin to the boundary of the convex hull of the
    2n edge wrenches (unit normal force each), and of the Minkowski sum of the n truncated cones
    ``conv{0, w_i+, w_i−}`` (normal force ≤ 1 per contact). Both are 0 outside force closure.
    """
    w = edge_wrenches(contacts, normals, mu, centroid, rho)
    n = w.shape[0]
    eps_l1 = hull_inradius(w.reshape(-1, 3))
    tri = np.concatenate([np.zeros((n, 1, 3)), w], axis=1)  # (n, 3, 3): 0, w+, w−
    sums = np.zeros((1, 3))
    for i in range(n):  # the Minkowski sum's vertices are among the sums of the summands' vertices
        sums = (sums[:, None, :] + tri[i][None, :, :]).reshape(-1, 3)
    eps_linf = hull_inradius(sums)
    return eps_l1, eps_linf


# ----------------------------------------------------------------- robustness: p_hold and ICR


def friction_at_s(contour: Contour, s1: ArrayLike, s2: ArrayLike) -> FloatArray:
    """S at arc lengths (s1, s2) (broadcast, any shape), evaluated on the curve; +inf where
    infeasible. On a disc-finger offset S is the contacts' (``Contour.contact_radius``)."""
    from graspcore.grasp import fields_at  # grasp imports contour only; here to keep the import light

    a, b = np.broadcast_arrays(np.asarray(s1, dtype=np.float64), np.asarray(s2, dtype=np.float64))
    u1, u2 = contour.u_of_s(a.ravel()), contour.u_of_s(b.ravel())
    s = np.asarray(fields_at(contour, u1, u2).friction, dtype=np.float64).reshape(a.shape)
    return np.asarray(np.where(np.isnan(s), np.inf, s), dtype=np.float64)  # no S (a degenerate pair): no hold


def _friction_outer(contour: Contour, s1: FloatArray, s2: FloatArray) -> FloatArray:
    """:func:`friction_at_s` of ``s1[g, i]`` against ``s2[g, j]``, shape (k, a, b), the same
    values bit for bit: u(s) once per placement and the frames once per placement
    (compiled), not once per pair."""
    from graspcore import _quality_c

    k = s1.shape[0]
    u1 = _u_of_s_distinct(contour, s1).reshape(k, -1)
    u2 = _u_of_s_distinct(contour, s2).reshape(k, -1)
    return np.asarray(_quality_c.friction_outer(contour.pieces, u1, u2), dtype=np.float64)


def _u_of_s_distinct(contour: Contour, s: FloatArray) -> FloatArray:
    """``contour.u_of_s(s.ravel())``, each distinct value solved once: p_hold's cells are a
    tensor grid, so the cells of a row (and the children of a split) repeat their nodes; u(s)
    is a Newton solve per value (the values are the same, each solved on its own)."""
    vals, inv = np.unique(s.ravel(), return_inverse=True)
    return contour.u_of_s(vals)[inv.ravel()]


_GL_N = 6
_GL_X, _GL_W = np.polynomial.legendre.leggauss(_GL_N)
_TRUNC = 6.0  # the Gaussian beyond 6σ holds 2e-9 of the mass


def _corner_offsets(contour: Contour, s: float, half: float) -> FloatArray:
    """Offsets δ in (−half, half) at which s + δ is a corner of the outline (S jumps there),
    every turn of the outline included (a finger's error may exceed the perimeter)."""
    cs = contour.s_of_u(np.asarray(contour.corners.u)) if len(contour.corners) else np.zeros(0)
    p = contour.perimeter
    d = np.mod(cs - s, p)
    turns = np.arange(-math.ceil(half / p) - 1, math.ceil(half / p) + 2)
    d = (d[:, None] + turns[None, :] * p).ravel()
    return np.sort(np.asarray(d[np.abs(d) < half], dtype=np.float64))


def p_hold(
    contour: Contour,
    s: ArrayLike,
    mu: float,
    sigma_s: float,
    sigma_mu: float,
    atol: float = 1e-7,
    max_level: int = 10,
) -> float:
    """P(the grasp holds) under placement error and uncertain friction.

    Each finger lands at s_i + δ_i with δ_i ~ N(0, σ_s²) independently (along the outline),
    and the friction is μ' ~ N(μ, σ_μ²); the grasp holds iff S(s + δ) < μ'. So

        p_hold = ∬ Φ((μ − S(s1 + δ1, s2 + δ2)) / σ_μ) φ_σs(δ1) φ_σs(δ2) dδ1 dδ2

    (the indicator of S < μ for σ_μ = 0; Φ = 0 where infeasible). Quadrature over ±6σ_s (or
    one turn of the outline with the wrapped normal density, when 6σ_s exceeds half of it) on
    the exact S: cells cut at the corners (where S jumps, so every jump lies on a cell edge),
    6×6 Gauss–Legendre per cell, a cell split in four while its children's sum differs from it
    by more than ``atol`` (the steep level set S = μ for small σ_μ; at most ``max_level``
    splits).

    Parameters
    ----------
    contour : the analysed contour (the offset for disc fingers).
    s : (2,) the grasp's arc lengths (m).
    mu : the nominal friction μ > 0.
    sigma_s : placement error σ_s ≥ 0 (m); S is periodic along the outline, so any σ_s works.
    sigma_mu : friction uncertainty σ_μ ≥ 0.

    Returns
    -------
    p_hold in [0, 1].
    """
    s0 = np.asarray(s, dtype=np.float64).reshape(1, 2)
    return float(p_hold_many(contour, s0, mu, sigma_s, sigma_mu, atol, max_level)[0])


def p_hold_many(
    contour: Contour,
    s: ArrayLike,
    mu: float,
    sigma_s: float,
    sigma_mu: float,
    atol: float = 1e-7,
    max_level: int = 10,
) -> FloatArray:
    """:func:`p_hold` of many grasps (k, 2) at once, shape (k,).

    Every grasp has its own cells and its own adaptive refinement, exactly as :func:`p_hold`
    alone (each cell's estimate and each split decision depend on that cell only, and each
    grasp's accepted cells are summed in the same order); S is evaluated on all the grasps'
    cells of a level in one call, so the per-call cost is shared.
    """
    from scipy.special import ndtr

    s0 = np.asarray(s, dtype=np.float64).reshape(-1, 2)
    _check_sigmas(contour, mu, sigma_s, sigma_mu)
    k = s0.shape[0]

    def hold(sv: FloatArray) -> FloatArray:
        with np.errstate(invalid="ignore"):
            if sigma_mu == 0:
                return (sv < mu).astype(np.float64)
            return np.where(np.isfinite(sv), ndtr((mu - sv) / sigma_mu), 0.0)

    if k == 0:
        return np.zeros(0)
    if sigma_s == 0:
        return np.asarray(hold(friction_at_s(contour, s0[:, 0], s0[:, 1])), dtype=np.float64)
    per = contour.perimeter
    # beyond half a perimeter the error wraps: one turn with the wrapped normal density
    half = min(_TRUNC * sigma_s, 0.5 * per)
    turns = np.arange(-math.ceil(_TRUNC * sigma_s / per) - 1, math.ceil(_TRUNC * sigma_s / per) + 2) * per

    def pdf(d: FloatArray) -> FloatArray:
        if half < 0.5 * per:
            return np.exp(-0.5 * (d / sigma_s) ** 2) / (sigma_s * math.sqrt(2 * math.pi))
        z = (d[..., None] + turns) / sigma_s
        return np.sum(np.exp(-0.5 * z * z), axis=-1) / (sigma_s * math.sqrt(2 * math.pi))

    cell_l, owner_l = [], []
    for g in range(k):
        edges = []
        for i in range(2):
            cut = _corner_offsets(contour, float(s0[g, i]), half)
            edges.append(np.unique(np.concatenate([[-half], cut, np.linspace(-half, half, 9)[1:-1], [half]])))
        lo1, lo2 = np.meshgrid(edges[0][:-1], edges[1][:-1], indexing="ij")
        hi1, hi2 = np.meshgrid(edges[0][1:], edges[1][1:], indexing="ij")
        cell_l.append(np.stack([lo1.ravel(), hi1.ravel(), lo2.ravel(), hi2.ravel()], axis=1))
        owner_l.append(np.full(lo1.size, g, dtype=np.intp))
    cells, owner = np.concatenate(cell_l), np.concatenate(owner_l)

    def integrate(c: FloatArray, who: NDArray[np.intp]) -> FloatArray:
        """6×6 Gauss–Legendre of hold·φφ on each cell (n, 4) of grasp ``who`` (n,)."""
        m1, h1 = 0.5 * (c[:, 0] + c[:, 1]), 0.5 * (c[:, 1] - c[:, 0])
        m2, h2 = 0.5 * (c[:, 2] + c[:, 3]), 0.5 * (c[:, 3] - c[:, 2])
        d1 = m1[:, None] + h1[:, None] * _GL_X[None, :]  # (n, 6)
        d2 = m2[:, None] + h2[:, None] * _GL_X[None, :]
        w1 = h1[:, None] * _GL_W * pdf(d1)
        w2 = h2[:, None] * _GL_W * pdf(d2)
        a, b = s0[who, 0][:, None, None], s0[who, 1][:, None, None]
        sv = _friction_outer(contour, a[:, :, 0] + d1, b[:, :, 0] + d2)  # (n, 6, 6)
        return np.einsum("ki,kj,kij->k", w1, w2, hold(sv))

    def children(c: FloatArray) -> FloatArray:
        m1, m2 = 0.5 * (c[:, 0] + c[:, 1]), 0.5 * (c[:, 2] + c[:, 3])
        return np.concatenate(
            [
                np.stack([c[:, 0], m1, c[:, 2], m2], 1),
                np.stack([m1, c[:, 1], c[:, 2], m2], 1),
                np.stack([c[:, 0], m1, m2, c[:, 3]], 1),
                np.stack([m1, c[:, 1], m2, c[:, 3]], 1),
            ]
        )

    total = np.zeros(k)
    coarse = integrate(cells, owner)
    for level in range(max_level + 1):
        kids = children(cells)
        each = integrate(kids, np.tile(owner, 4)).reshape(4, -1)
        fine = each.sum(axis=0)
        done = (np.abs(fine - coarse) <= atol) | (level == max_level)
        for g in np.unique(owner[done]):  # each grasp's accepted cells, in its own order
            total[g] += float(np.sum(fine[done & (owner == g)]))
        keep = ~done
        if not np.any(keep):
            break
        sel = np.flatnonzero(keep)
        cells = kids.reshape(4, -1, 4)[:, sel].reshape(-1, 4)
        coarse = each[:, sel].ravel()  # the kept children's own estimates: integrated just above
        owner = np.tile(owner[sel], 4)
    return np.asarray(np.clip(total, 0.0, 1.0), dtype=np.float64)


def _check_sigmas(contour: Contour, mu: float, sigma_s: float, sigma_mu: float) -> None:
    if not (math.isfinite(mu) and mu > 0):
        raise ContourError(f"the friction coefficient must be positive, got {mu!r}")
    if not (math.isfinite(sigma_s) and sigma_s >= 0):
        raise ContourError(f"the placement error sigma_s must be a length >= 0 (m), got {sigma_s!r}")
    if not (math.isfinite(sigma_mu) and sigma_mu >= 0):
        raise ContourError(f"the friction uncertainty sigma_mu must be >= 0, got {sigma_mu!r}")


_SIDE_SAMPLES = 96
_GOLDEN = 0.5 * (math.sqrt(5.0) - 1.0)
_GOLDEN_ROUNDS = 20
_COMPILED_GOLDEN = True  # False: the numpy rounds (_golden_side_max), for the tests


def _golden_side_max(s_pair: Callable[[FloatArray], FloatArray], lo: FloatArray, hi: FloatArray, best: float) -> float:
    """The golden-section rounds of :func:`_square_max` in numpy (the reference of the compiled
    ``_quality_c.golden_side_max``): ``s_pair(x)`` is S at the running offsets x (2k,), the
    brackets' two probes x1 then x2; the largest S seen, ``best`` included."""
    for _ in range(_GOLDEN_ROUNDS):
        x1, x2 = hi - _GOLDEN * (hi - lo), lo + _GOLDEN * (hi - lo)
        f = s_pair(np.concatenate([x1, x2]))
        f1, f2 = f[: x1.size], f[x1.size :]
        best = max(best, float(np.max(f)))
        up = f2 >= f1
        lo, hi = np.where(up, x1, lo), np.where(up, hi, x2)
    return best


def _square_max(contour: Contour, s0: FloatArray, h: float) -> float:
    """max S over the boundary of the square [s1 ± h] × [s2 ± h], refined on the curve, and
    over an interior lattice (which only an infeasible island could raise, MATH.md).

    Each side is sampled, cut at the corners of the outline (one-sided values on both sides of
    a jump), and the three best samples of each side are refined by a golden-section search
    between their neighbours (S along a side is smooth between corners); all four sides at once.
    """
    t = np.linspace(-h, h, _SIDE_SAMPLES)
    eps = 1e-12 * contour.perimeter
    fixed_l: list[FloatArray] = []
    run_l: list[FloatArray] = []
    side_l: list[NDArray[np.intp]] = []
    finger_l: list[NDArray[np.intp]] = []
    for i in range(2):  # the sides where finger i is fixed at s_i ± h and finger 1 - i runs
        cut = _corner_offsets(contour, float(s0[1 - i]), h)
        run = np.unique(np.concatenate([t, cut - eps, cut + eps]))
        run = run[np.abs(run) <= h]
        for sign in (-1.0, 1.0):
            fixed_l.append(np.full(run.shape, s0[i] + sign * h))
            run_l.append(run)
            side_l.append(np.full(run.shape, len(side_l), dtype=np.intp))
            finger_l.append(np.full(run.shape, i, dtype=np.intp))
    fixed, run = np.concatenate(fixed_l), np.concatenate(run_l)
    side, finger = np.concatenate(side_l), np.concatenate(finger_l)

    from graspcore import _kernels, _quality_c

    tab = contour.pieces
    arc, per = contour.arc_kernel_args, contour.perimeter

    def s_pair(u_fx: FloatArray, rn: FloatArray, base: FloatArray, first: NDArray[np.bool_]) -> FloatArray:
        # S of the fixed finger at parameter u_fx (its u(s) found once) and the running one at
        # base + rn (base = s0 of the running finger, first: finger 1 is the fixed one);
        # contour.u_of_s's arithmetic without its per-call checks (~20 calls per square)
        u_mv = _kernels.param_of_arc_length(arc, np.mod(base + rn, per))
        return np.asarray(
            _quality_c.friction_pairs(tab, np.where(first, u_fx, u_mv), np.where(first, u_mv, u_fx)), dtype=np.float64
        )

    u_fixed = contour.u_of_s(fixed)
    sv = s_pair(u_fixed, run, s0[1 - finger], finger == 0)
    if not np.all(np.isfinite(sv)):
        return math.inf
    best = float(np.max(sv))
    starts = np.cumsum([0] + [r.size for r in run_l])
    top = np.concatenate([starts[k] + np.argsort(sv[starts[k] : starts[k + 1]])[-3:] for k in range(4)])
    first, last = starts[side[top]], starts[side[top] + 1] - 1
    lo, hi = run[np.maximum(top - 1, first)], run[np.minimum(top + 1, last)]
    fg = finger[top]
    ufx2, fg2 = np.concatenate([u_fixed[top], u_fixed[top]]), np.concatenate([fg, fg])
    base2, first2 = s0[1 - fg2], fg2 == 0
    # 20 golden-section rounds (brackets 2h/95 wide shrink to 7e-5 of that: S's max to ~1e-10
    # relative), compiled: the loop of _golden_side_max's arithmetic, one u(s) call per round
    if not _COMPILED_GOLDEN:
        return _square_rest(contour, s0, h, _golden_side_max(lambda x: s_pair(ufx2, x, base2, first2), lo, hi, best))
    best = _quality_c.golden_side_max(
        tab, lambda s: _kernels.param_of_arc_length(arc, s), per, best, _GOLDEN, _GOLDEN_ROUNDS,
        np.ascontiguousarray(lo, dtype=np.float64), np.ascontiguousarray(hi, dtype=np.float64),
        np.ascontiguousarray(ufx2, dtype=np.float64), np.ascontiguousarray(base2, dtype=np.float64),
        np.ascontiguousarray(first2, dtype=np.uint8),
    )  # fmt: skip
    return _square_rest(contour, s0, h, best)


def _square_rest(contour: Contour, s0: FloatArray, h: float, best: float) -> float:
    """:func:`_square_max` from the sides' max ``best``: with the interior lattice's."""
    g = np.linspace(-h, h, 17)[1:-1]
    inner = _friction_outer(contour, (s0[0] + g)[None, :], (s0[1] + g)[None, :])
    return max(best, float(np.max(inner)))


def icr_halfwidth(contour: Contour, s: ArrayLike, mu: float, rtol: float = 1e-9) -> float:
    """Nguyen's independent contact regions as a square: the largest h with S < μ on all of
    [s1 ± h] × [s2 ± h] (each finger anywhere within h of its place, independently).

    Inside the feasible set and between corners S has no interior local maximum (MATH.md), so
    the square is inside iff S < μ on its boundary (with the one-sided values at the corner
    lines that cross it); that test is monotone in h, and h is its root by Brent's method.

    Parameters
    ----------
    contour : the analysed contour (the offset for disc fingers).
    s : (2,) the grasp's arc lengths (m).
    mu : the friction μ > 0.

    Returns
    -------
    h (m), 0 if S(s) ≥ μ; at most a quarter of the perimeter.
    """
    s0 = np.asarray(s, dtype=np.float64).reshape(2)
    _check_sigmas(contour, mu, 0.0, 0.0)
    if not float(friction_at_s(contour, s0[:1], s0[1:])[0]) < mu:
        return 0.0
    from scipy.optimize import brentq

    hi = 0.25 * contour.perimeter
    if _square_max(contour, s0, hi) < mu:
        return hi

    def excess(h: float) -> float:  # max S - μ over the square's boundary: increasing in h
        return min(_square_max(contour, s0, h), 1e6) - mu

    # Brent's bracketing method: bisection's guarantee where the excess jumps (a corner line
    # entering the square, S = ∞), the secant's speed where it is smooth; then the inside end
    root = brentq(excess, 0.0, hi, xtol=rtol * contour.perimeter, rtol=4 * np.finfo(float).eps, full_output=True)
    h = float(root[0])
    while h > 0 and excess(h) >= 0:
        h -= rtol * contour.perimeter
    return max(h, 0.0)


# ----------------------------------------------------------------- a grasp of an analysis

SIGMA_S = 1e-3
"""Default placement error σ_s per finger along the outline (m): 1 mm."""
SIGMA_MU = 0.01
"""Default friction uncertainty σ_μ."""


@dataclass(frozen=True)
class GraspQuality:
    """The quality figures of one grasp (docs/MATH.md, "Grasp quality").

    Attributes
    ----------
    epsilon_l1, epsilon_linf : Ferrari–Canny ε (:func:`epsilon`) at ``mu``; 0 without force closure.
    torque_scale : ρ (m) of the wrenches (f_x, f_y, τ/ρ), the part's (:func:`torque_scale`).
    normals : (2, 2) the contacts' inward unit normals, as used.
    p_hold : P(holds) under σ_s and σ_μ (:func:`p_hold`).
    icr_halfwidth : the independent contact regions' half-width (m) (:func:`icr_halfwidth`);
        None where it was not asked for (``grasp_quality(..., with_icr=False)``).
    mu, sigma_s, sigma_mu : the friction and the noise they were taken at.
    """

    epsilon_l1: float
    epsilon_linf: float
    torque_scale: float
    normals: FloatArray
    p_hold: float
    icr_halfwidth: float | None
    mu: float
    sigma_s: float
    sigma_mu: float

    def to_dict(self) -> dict[str, object]:
        """The JSON keys of a seed's quality (the noise is stated once per analysis)."""
        return {
            "epsilon_l1": self.epsilon_l1,
            "epsilon_linf": self.epsilon_linf,
            "torque_scale": self.torque_scale,
            "normals": self.normals.tolist(),
            "p_hold": self.p_hold,
            "icr_halfwidth": self.icr_halfwidth,
        }


def grasp_quality(
    analysis: Analysis,
    grasp: Grasp,
    mu: float,
    sigma_s: float = SIGMA_S,
    sigma_mu: float = SIGMA_MU,
    scale: TorqueScale | None = None,
    with_icr: bool = True,
    hold: float | None = None,
) -> GraspQuality:
    """The quality of ``grasp`` (one of ``analysis``' grasps, on its analysed contour) at ``mu``.

    Disc fingers: ε is taken at the contacts on the part (:meth:`Analysis.contacts`, the
    offset's normals are the part's there), ρ about the part's centroid; p_hold and the ICR
    move the disc centres along the offset, where S is the contacts' S. ``scale``: the part's
    torque scale when it is already known (one per part). ``with_icr=False`` skips the ICR
    half-width (the costliest figure, ~50 ms). ``hold``: the grasp's p_hold when it is
    already known (:func:`p_hold_many` of many grasps at once).
    """
    part = analysis.part if analysis.part is not None else analysis.contour
    ts = torque_scale(part) if scale is None else scale
    inward = -np.asarray(grasp.normals, dtype=np.float64)
    if grasp.feasible and grasp.friction < mu:
        e1, ei = epsilon(analysis.contacts(grasp), inward, mu, ts.centroid, ts.rho)
    else:
        e1, ei = 0.0, 0.0  # no force closure (S ≥ μ): the hull test agrees up to rounding
    s = np.asarray(grasp.s, dtype=np.float64)
    return GraspQuality(
        epsilon_l1=e1,
        epsilon_linf=ei,
        torque_scale=ts.rho,
        normals=inward,
        p_hold=p_hold(analysis.contour, s, mu, sigma_s, sigma_mu) if hold is None else float(hold),
        icr_halfwidth=icr_halfwidth(analysis.contour, s, mu) if with_icr else None,
        mu=float(mu),
        sigma_s=float(sigma_s),
        sigma_mu=float(sigma_mu),
    )


def seed_qualities(
    analysis: Analysis, mu: float, sigma_s: float = SIGMA_S, sigma_mu: float = SIGMA_MU
) -> tuple[GraspQuality, ...]:
    """:func:`grasp_quality` of every seed of ``analysis`` (its order), one torque scale."""
    part = analysis.part if analysis.part is not None else analysis.contour
    ts = torque_scale(part)
    return tuple(grasp_quality(analysis, sd.grasp, mu, sigma_s, sigma_mu, ts) for sd in analysis.seeds)


def epsilon_l1_pairs(contacts: ArrayLike, normals: ArrayLike, mu: float, centroid: ArrayLike, rho: float) -> FloatArray:
    """ε (L1) of many two-finger grasps at once, e.g. to shade a C-space map.

    For two contacts W₁ is the tetrahedron of the four edge wrenches: the origin is strictly
    inside iff it lies on the inner side of each face (the side of the opposite vertex), and
    ε is then the least distance to the four face planes; :func:`epsilon`'s value, vectorised.

    Parameters
    ----------
    contacts, normals : (m, 2, 2) contact points and inward unit normals per grasp.
    mu, centroid, rho : as for :func:`epsilon`.

    Returns
    -------
    (m,) ε L1, 0 where there is no force closure (or the tetrahedron is flat).
    """
    p = np.asarray(contacts, dtype=np.float64).reshape(-1, 2, 2)
    nrm = np.asarray(normals, dtype=np.float64).reshape(-1, 2, 2)
    c = np.asarray(centroid, dtype=np.float64).reshape(2)
    _check(p.reshape(-1, 2), nrm.reshape(-1, 2), mu, rho)
    tan = np.stack([-nrm[..., 1], nrm[..., 0]], axis=-1)
    f = np.stack([nrm + mu * tan, nrm - mu * tan], axis=2)  # (m, 2, 2 edges, 2)
    r = (p - c)[:, :, None, :]
    tau = r[..., 0] * f[..., 1] - r[..., 1] * f[..., 0]
    w = np.concatenate([f, (tau / rho)[..., None]], axis=-1).reshape(-1, 4, 3)  # (m, 4, 3)
    scale = np.max(np.abs(w), axis=(1, 2))
    eps = np.full(w.shape[0], np.inf)
    for k in range(4):  # the face opposite vertex k
        a, b, d = (w[:, i] for i in range(4) if i != k)
        n = np.cross(b - a, d - a)
        size = np.linalg.norm(n, axis=1)
        flat = size <= 1e-12 * scale * scale
        with np.errstate(divide="ignore", invalid="ignore"):
            n = n / size[:, None]
        off = np.einsum("ij,ij->i", n, a)  # face plane n·x = off
        opp = np.einsum("ij,ij->i", n, w[:, k]) - off  # the opposite vertex' side
        # the origin's signed distance towards the inside: -off·sign(opp)
        dist = np.where(flat, 0.0, -off * np.sign(opp))
        eps = np.minimum(eps, dist)
    tol = 1e-12 * scale
    return np.where(eps > tol, eps, 0.0)
