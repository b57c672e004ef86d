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
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from graspcore import pieces as _pieces
from graspcore._hull import unit_roots
from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.errors import ContourError
from graspcore.physics.mass import contour_moments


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


def epsilon(
    contacts: ArrayLike, normals: ArrayLike, mu: float, centroid: ArrayLike, rho: float
) -> tuple[float, float]:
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
