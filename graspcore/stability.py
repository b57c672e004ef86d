"""Static and dynamic stability of grasps (MATH.md, "Stability").

Dynamic: fingers joined by a spring, potential P = |r1 - r2|² / 2; at an equilibrium a minimum
of P is stable, a saddle conditionally stable, a maximum unstable. Static: the safe range of
each finger at friction μ with the other finger fixed, found by root-finding of S = μ along
the axis (not from the linearisation, which is reported beside it).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from graspcore.contour import Contour
from graspcore.grasp import Grasp, fields_at
from graspcore.roots import illinois

FloatArray = NDArray[np.float64]

DYNAMIC_CLASSES = ("stable", "conditional", "unstable")


def spring_hessian(contour: Contour, u1: float, u2: float) -> FloatArray:
    """Hessian of P = |r2 - r1|²/2 with respect to arc lengths (s1, s2), shape (2, 2).

    ``∂²P/∂s1² = 1 + κ1 D·n1``, ``∂²P/∂s2² = 1 - κ2 D·n2``, ``∂²P/∂s1∂s2 = -t1·t2`` with
    ``D = r2 - r1``.
    """
    return spring_hessians(contour, np.array([u1]), np.array([u2]))[0]


def spring_hessians(contour: Contour, u1: FloatArray, u2: FloatArray) -> FloatArray:
    """:func:`spring_hessian` for many pairs, shape (m, 2, 2)."""
    m = u1.size
    fr = contour.frame(np.concatenate([u1, u2]), with_s=False, with_dkappa=False)
    d = fr.r[m:] - fr.r[:m]
    out = np.empty((m, 2, 2))
    out[:, 0, 0] = 1.0 + fr.kappa[:m] * np.einsum("ij,ij->i", d, fr.n[:m])
    out[:, 1, 1] = 1.0 - fr.kappa[m:] * np.einsum("ij,ij->i", d, fr.n[m:])
    out[:, 0, 1] = out[:, 1, 0] = -np.einsum("ij,ij->i", fr.t[:m], fr.t[m:])
    return out


def dynamic_class(hessian: FloatArray) -> str:
    """'stable' (min of P), 'conditional' (saddle) or 'unstable' (max) from the Hessian."""
    eig = np.linalg.eigvalsh(hessian)
    if eig[0] > 0:
        return "stable"
    if eig[1] < 0:
        return "unstable"
    return "conditional"


def linear_safe_range(jacobian: FloatArray, mu: float) -> FloatArray:
    """First-order safe half-ranges ``μ / max(|J_1i|, |J_2i|)`` per finger, shape (2,)."""
    col = np.max(np.abs(jacobian), axis=0)
    with np.errstate(divide="ignore"):
        return np.where(col > 0, mu / col, np.inf)


def region_area(det_j: float, mu: float) -> float:
    """Area 4μ²/|det J| of the first-order region {S < μ} around a type 1 seed (arc length²)."""
    return float(4.0 * mu * mu / abs(det_j)) if det_j != 0 else float("inf")


def safe_interval(contour: Contour, u1: float, u2: float, mu: float) -> FloatArray:
    """Exact safe interval of each finger at friction ``mu`` with the other finger fixed.

    Returns
    -------
    (2, 2) array ``[[lo1, hi1], [lo2, hi2]]`` of arc-length offsets (lo <= 0 <= hi): finger i
    may move by δ in (lo_i, hi_i) and S stays below μ. Offsets are capped at L/2. NaN if the
    grasp itself needs friction ≥ μ.
    """
    return safe_intervals(contour, np.array([u1]), np.array([u2]), mu)[0]


# Offsets (fractions of L) scanned for the first S >= μ before refining: fine near 0.
_SCAN = np.geomspace(1e-6, 0.5, 96)


def safe_intervals(contour: Contour, u1: FloatArray, u2: FloatArray, mu: float) -> FloatArray:
    """Vectorised :func:`safe_interval` for ``m`` grasps; returns shape (m, 2, 2).

    Each (grasp, finger, side) scans geometric arc-length offsets for the first S >= μ, then
    refines the crossing in u by Illinois on ``atan(S) - atan(μ)`` (finite where S = inf).
    """
    total = contour.perimeter
    m = u1.size
    u0 = np.stack([u1, u2], axis=1)  # (m, 2)
    s0 = contour.s_of_u(u0.ravel()).reshape(m, 2)
    base = fields_at(contour, u1, u2).friction
    rows = 4 * m
    g_idx = np.repeat(np.arange(m), 4)
    finger = np.tile(np.array([0, 0, 1, 1]), m)
    sign = np.tile(np.array([-1.0, 1.0, -1.0, 1.0]), m)
    fixed_u = u0[g_idx, 1 - finger]  # the finger that stays put
    start_u = u0[g_idx, finger]
    target = np.arctan(mu)

    def excess(u_move: FloatArray, fixed: FloatArray, moving_finger: NDArray[np.intp]) -> FloatArray:
        a = np.where(moving_finger == 0, u_move, fixed)
        b = np.where(moving_finger == 0, fixed, u_move)
        return np.arctan(fields_at(contour, a, b).friction) - target

    q = _SCAN.size
    s_scan = s0[g_idx, finger][:, None] + sign[:, None] * (_SCAN[None, :] * total)
    u_scan = contour.u_of_s(s_scan.ravel()).reshape(rows, q)
    vals = excess(u_scan.ravel(), np.repeat(fixed_u, q), np.repeat(finger, q)).reshape(rows, q)
    over = vals >= 0
    found = over.any(axis=1)
    first = over.argmax(axis=1)
    r = np.arange(rows)
    hi_u = u_scan[r, first]
    lo_u = np.where(first > 0, u_scan[r, np.maximum(first - 1, 0)], start_u)
    # unwrap so that the bracket does not straddle u = 0
    hi_u = lo_u + np.remainder(hi_u - lo_u + 0.5, 1.0) - 0.5
    f_lo = np.where(first > 0, vals[r, np.maximum(first - 1, 0)], np.arctan(base[g_idx]) - target)
    f_hi = vals[r, first]
    root = illinois(lambda x: excess(x, fixed_u, finger), lo_u, hi_u, f_lo, f_hi, ftol=1e-15)
    s_root = contour.s_of_u(root)
    offset = np.remainder(sign * (s_root - s0[g_idx, finger]), total)
    offset = np.where(offset > 0.5 * total, 0.0, offset)  # a root behind the start is none
    result = np.where(found, offset, 0.5 * total)
    out = (sign * result).reshape(m, 2, 2)
    out[base >= mu] = np.nan
    return out


def stability_score(grasp: Grasp, interval: FloatArray) -> float:
    """Static stability used for ranking: the smaller finger safe half-range (arc length)."""
    half = np.minimum(-interval[:, 0], interval[:, 1])
    return float(np.min(half)) if np.all(np.isfinite(half)) else 0.0
