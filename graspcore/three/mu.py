"""μ*, the least friction that closes a three-finger planar grasp (MATH.md, "Three fingers").

Per grasp, in numpy: the reference of the compiled grid (:mod:`graspcore.three.grid`). Each
contact i has a point p_i, a unit tangent t_i (direction of increasing s) and the inward
normal ν_i = -n_i = (-t_y, t_x). With friction μ its cone is spanned by the edges ν_i ± μ t_i;
the grasp is in force closure when the origin is strictly inside the convex hull of the six
edge wrenches w = (f, q × f) (they positively span R³). Whether they do is read off the signs
of the 20 determinants D_abc(μ) = det(w_a, w_b, w_c), polynomials of degree ≤ 3 in μ; the
signs change only at their positive real roots, so μ* is one of those roots (or 0, or +inf),
found exactly by testing each interval between consecutive roots once.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

# one permutation sign for both (no cycle: the compiled module imports nothing of graspcore)
from graspcore._three_c import perm_sign
from graspcore._types import FloatArray
from graspcore.errors import ContourError

# Coefficients of the determinant polynomials below this (the wrenches are of order 1) are
# structural zeros: parallel normals, coincident contacts.
COEF_ZERO = 1e-13
# Contacts this close (relative to their spread), with tangents this close, are one contact.
SAME_CONTACT = 1e-12

N_EDGES = 6
TRIPLES: tuple[tuple[int, int, int], ...] = tuple(itertools.combinations(range(N_EDGES), 3))
PAIRS: tuple[tuple[int, int], ...] = tuple(itertools.combinations(range(N_EDGES), 2))


def _triple_index() -> dict[tuple[int, int, int], int]:
    return {t: i for i, t in enumerate(TRIPLES)}


def pair_table() -> tuple[NDArray[np.intp], NDArray[np.int8]]:
    """For each of the 15 edge pairs (a, b) and the 4 other edges k: the triple index of
    sorted(a, b, k) and the sign of the permutation, so that det(w_a, w_b, w_k) =
    sign · D_triple. Shapes (15, 4)."""
    index = _triple_index()
    tri = np.empty((len(PAIRS), 4), dtype=np.intp)
    sgn = np.empty((len(PAIRS), 4), dtype=np.int8)
    for p, (a, b) in enumerate(PAIRS):
        others = [k for k in range(N_EDGES) if k not in (a, b)]
        for j, k in enumerate(others):
            tri[p, j] = index[tuple(sorted((a, b, k)))]  # type: ignore[index]
            sgn[p, j] = perm_sign((a, b, k))
    return tri, sgn


PAIR_TRI, PAIR_SIGN = pair_table()


def _cross2(a: FloatArray, b: FloatArray) -> FloatArray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def contact_wrenches(points: ArrayLike, tangents: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Normal and tangential unit wrenches of k contacts.

    Parameters
    ----------
    points : (k, 2) contact points.
    tangents : (k, 2) tangents of the contour (counter-clockwise; normalised here).

    Returns
    -------
    normal, tangential : (k, 3) wrenches (ν, q × ν) and (t, q × t), q the point relative to the
        contacts' mean, divided by their spread (a linear change of the torque axis, which
        force closure does not see; it keeps the torques of order 1).
    """
    p = np.asarray(points, dtype=np.float64)
    t = np.asarray(tangents, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or t.shape != p.shape or not (np.isfinite(p).all() and np.isfinite(t).all()):
        raise ContourError("contacts need finite points and tangents of shape (k, 2)")
    norm = np.linalg.norm(t, axis=1, keepdims=True)
    if np.any(norm == 0):
        raise ContourError("a contact tangent is zero")
    t = t / norm
    q = p - p.mean(axis=0)
    spread = float(np.max(np.linalg.norm(q, axis=1)))
    q = q / spread if spread > 0 else q
    nu = np.stack([-t[:, 1], t[:, 0]], axis=1)
    return np.c_[nu, _cross2(q, nu)], np.c_[t, _cross2(q, t)]


def det_polynomials(normal: FloatArray, tangential: FloatArray) -> FloatArray:
    """Coefficients of D_abc(μ) = det(w_a, w_b, w_c) for the 20 triples of edges.

    Edge 2i is ν_i + μ t_i and edge 2i + 1 is ν_i - μ t_i (contact i of three). Returns
    (20, 4), coefficient of μ^k in column k; structural zeros (|c| < 1e-13) are exact zeros.
    """
    base = np.stack([normal, tangential], axis=1)  # (3, 2, 3): finger, N|T, wrench
    out = np.zeros((len(TRIPLES), 4))
    for ti, tri in enumerate(TRIPLES):
        for choice in itertools.product((0, 1), repeat=3):
            rows = []
            mult = 1.0
            for edge, x in zip(tri, choice, strict=True):
                rows.append(base[edge // 2, x])
                if x and edge % 2:
                    mult = -mult
            out[ti, sum(choice)] += mult * float(np.linalg.det(np.array(rows)))
    out[np.abs(out) < COEF_ZERO] = 0.0
    return out


def _skipped_pairs(points: FloatArray, tangents: FloatArray) -> NDArray[np.bool_]:
    """(15,) pairs of edges whose wrenches coincide identically (two fingers on one contact)."""
    p = np.asarray(points, dtype=np.float64)
    t = np.asarray(tangents, dtype=np.float64)
    t = t / np.linalg.norm(t, axis=1, keepdims=True)
    spread = max(float(np.max(np.linalg.norm(p - p.mean(axis=0), axis=1))), 1e-300)
    skip = np.zeros(len(PAIRS), dtype=bool)
    for k, (a, b) in enumerate(PAIRS):
        i, j = a // 2, b // 2
        if i != j and a % 2 == b % 2:
            same = np.linalg.norm(p[i] - p[j]) <= SAME_CONTACT * spread and np.linalg.norm(t[i] - t[j]) <= SAME_CONTACT
            skip[k] = bool(same)
    return skip


def closed_by_signs(values: FloatArray, skip: NDArray[np.bool_]) -> bool:
    """Force closure from the 20 triple determinants (their values or signs): every plane
    through two edge wrenches must have the others on both sides (see :func:`strictly_closed`)."""
    v = np.sign(values)[PAIR_TRI] * PAIR_SIGN
    both = (v > 0).any(axis=1) & (v < 0).any(axis=1)
    return bool(np.all(both | skip)) and not bool(skip.all())


def strictly_closed(wrenches: ArrayLike, rtol: float = 1e-13) -> bool:
    """Whether the origin is strictly inside the convex hull of ``wrenches`` (m, 3).

    The positive span of the wrenches is R³ unless a plane through the origin has them all on
    one closed side; if one has, so has a plane through two of them (an extreme ray of the
    dual cone), so the test runs over the pairs: the plane through w_a and w_b supports the
    set iff the determinants det(w_a, w_b, w_k) do not take both signs (parallel pairs span no
    plane and are passed over). A rank below 3 has every pair's plane supporting.
    """
    w = np.asarray(wrenches, dtype=np.float64)
    scale = float(np.max(np.abs(w))) if w.size else 0.0
    if w.shape[0] < 4 or scale == 0.0:
        return False
    w = w / scale
    m = w.shape[0]
    c = np.cross(w[:, None, :], w[None, :, :])
    det = np.einsum("abk,ck->abc", c, w)
    norm = np.linalg.norm(c, axis=2)
    tol = rtol * np.maximum(norm, 1.0)[:, :, None]
    both = (det > tol).any(axis=2) & (det < -tol).any(axis=2)
    real = norm > rtol
    iu = np.triu_indices(m, 1)
    return bool(real[iu].any() and np.all(both[iu] | ~real[iu]))


def _lowest_sign(coef: FloatArray) -> FloatArray:
    """Signs of the polynomials as μ → 0+ (their lowest non-zero coefficient)."""
    nz = coef != 0
    first = np.argmax(nz, axis=1)
    return np.where(nz.any(axis=1), np.sign(coef[np.arange(len(coef)), first]), 0.0)


def _highest_sign(coef: FloatArray) -> FloatArray:
    """Signs of the polynomials as μ → ∞ (their highest non-zero coefficient)."""
    return _lowest_sign(coef[:, ::-1])


def _positive_roots(coef: FloatArray) -> FloatArray:
    """Sorted positive real roots of the polynomials (rows: coefficients of μ^0..μ^3),
    polished by Newton steps."""
    roots: list[float] = []
    for row in coef:
        nz = np.nonzero(row)[0]
        if nz.size < 2:
            continue
        r = np.roots(row[: nz[-1] + 1][::-1])
        for z in r[np.abs(r.imag) <= 1e-9 * np.maximum(1.0, np.abs(r.real))].real:
            if z <= 0:
                continue
            for _ in range(3):  # Newton polish on the real axis
                f = np.polyval(row[::-1], z)
                df = np.polyval(np.polyder(row[::-1]), z)
                if df == 0:
                    break
                step = f / df
                if abs(step) > 1e-3 * z:
                    break
                z -= step
            if z > 0:
                roots.append(float(z))
    return np.unique(np.asarray(roots, dtype=np.float64))


@dataclass(frozen=True)
class ThreeContacts:
    """Wrench data of three contacts (thumb first), ready for μ*.

    Attributes
    ----------
    coef : (20, 4) the determinant polynomials (:func:`det_polynomials`).
    skip : (15,) edge pairs on one contact (a pair of spacing 0, or the thumb on a finger).
    """

    coef: FloatArray
    skip: NDArray[np.bool_]

    @classmethod
    def of(cls, points: ArrayLike, tangents: ArrayLike) -> ThreeContacts:
        p = np.asarray(points, dtype=np.float64)
        t = np.asarray(tangents, dtype=np.float64)
        if p.shape != (3, 2):
            raise ContourError("three contacts need points and tangents of shape (3, 2)")
        nw, tw = contact_wrenches(p, t)
        return cls(coef=det_polynomials(nw, tw), skip=_skipped_pairs(p, t))

    def closes_at(self, mu: float) -> bool:
        """Force closure with friction ``mu`` (0 ≤ μ ≤ ∞; 0 and ∞ mean their limits)."""
        if mu < 0 or math.isnan(mu):
            raise ContourError("friction must be a number >= 0")
        if mu == 0:
            return closed_by_signs(_lowest_sign(self.coef), self.skip)
        if math.isinf(mu):
            return closed_by_signs(_highest_sign(self.coef), self.skip)
        return closed_by_signs(self.coef @ mu ** np.arange(4), self.skip)

    def mu_star(self) -> float:
        """μ* = inf{μ : force closure}; 0.0 where the grasp is closed for every μ > 0
        (frictionless equilibrium), +inf where no finite μ closes it."""
        if not self.closes_at(math.inf):
            return math.inf
        if self.closes_at(0.0):
            return 0.0
        roots = _positive_roots(self.coef)
        # the sign vector is constant between consecutive roots: test each interval once
        for k, r in enumerate(roots):
            above = roots[k + 1] if k + 1 < roots.size else math.inf
            probe = 0.5 * (r + above) if math.isfinite(above) else 2.0 * r + 1.0
            if self.closes_at(probe):
                return float(r)
        return math.inf  # unreachable: closed at infinity means closed past the last root


def mu_star(points: ArrayLike, tangents: ArrayLike) -> float:
    """The least friction for force closure of three contacts (thumb, pair A, pair B).

    Parameters
    ----------
    points, tangents : (3, 2) contact points and contour tangents.

    Returns
    -------
    μ* : 0.0 in frictionless equilibrium (force closure for every μ > 0), +inf when no finite
        μ closes the grasp, else the root of a determinant polynomial where closure starts
        (exact to rounding).
    """
    return ThreeContacts.of(points, tangents).mu_star()
