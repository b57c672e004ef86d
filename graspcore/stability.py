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

FloatArray = NDArray[np.float64]

DYNAMIC_CLASSES = ("stable", "conditional", "unstable")


def spring_hessian(contour: Contour, u1: float, u2: float) -> FloatArray:
    """Hessian of P = |r2 - r1|²/2 with respect to arc lengths (s1, s2), shape (2, 2).

    ``∂²P/∂s1² = 1 + κ1 D·n1``, ``∂²P/∂s2² = 1 - κ2 D·n2``, ``∂²P/∂s1∂s2 = -t1·t2`` with
    ``D = r2 - r1``.
    """
    fr = contour.frame(np.array([u1, u2]), with_s=False)
    d = fr.r[1] - fr.r[0]
    h11 = 1.0 + fr.kappa[0] * float(d @ fr.n[0])
    h22 = 1.0 - fr.kappa[1] * float(d @ fr.n[1])
    h12 = -float(fr.t[0] @ fr.t[1])
    return np.array([[h11, h12], [h12, h22]])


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


# Offsets (fractions of L) scanned for the first S >= μ before bisection: fine near 0.
_SCAN = np.concatenate([np.geomspace(1e-6, 0.5, 120)])


def safe_intervals(contour: Contour, u1: FloatArray, u2: FloatArray, mu: float) -> FloatArray:
    """Vectorised :func:`safe_interval` for ``m`` grasps; returns shape (m, 2, 2)."""
    total = contour.perimeter
    m = u1.size
    s0 = contour.s_of_u(np.concatenate([u1, u2])).reshape(2, m).T  # (m, 2)
    base = fields_at(contour, u1, u2).friction
    # search directions: (grasp, finger, side) flattened
    g_idx = np.repeat(np.arange(m), 4)
    finger = np.tile(np.array([0, 0, 1, 1]), m)
    sign = np.tile(np.array([-1.0, 1.0, -1.0, 1.0]), m)

    def friction_at(offset: FloatArray, rows: NDArray[np.intp]) -> FloatArray:
        # offset: (k, q) arc-length moves for search rows ``rows``
        q = offset.shape[1]
        s = np.repeat(s0[g_idx[rows]][:, None, :], q, axis=1)  # (k, q, 2)
        f = finger[rows]
        s[np.arange(rows.size), :, f] += sign[rows][:, None] * offset
        u = contour.u_of_s(s.reshape(-1)).reshape(-1, 2)
        return fields_at(contour, u[:, 0], u[:, 1]).friction.reshape(rows.size, q)

    rows = np.arange(4 * m)
    scan = _SCAN[None, :] * total * np.ones((rows.size, 1))
    vals = friction_at(scan, rows)
    over = vals >= mu
    first = np.where(over.any(axis=1), over.argmax(axis=1), -1)
    hi = np.where(first >= 0, _SCAN[np.maximum(first, 0)] * total, 0.5 * total)
    lo = np.where(first > 0, _SCAN[np.maximum(first - 1, 0)] * total, 0.0)
    found = first >= 0
    todo = np.flatnonzero(found)
    lo_t, hi_t = lo[todo], hi[todo]
    for _ in range(60):
        if todo.size == 0:
            break
        mid = 0.5 * (lo_t + hi_t)
        bad = friction_at(mid[:, None], todo)[:, 0] >= mu
        hi_t = np.where(bad, mid, hi_t)
        lo_t = np.where(bad, lo_t, mid)
        if np.max(hi_t - lo_t) <= 1e-13 * total:
            break
    result = np.where(found, 0.0, 0.5 * total)
    result[todo] = lo_t
    out = (sign * result).reshape(m, 2, 2)
    out[base >= mu] = np.nan
    return out


def stability_score(grasp: Grasp, interval: FloatArray) -> float:
    """Static stability used for ranking: the smaller finger safe half-range (arc length)."""
    half = np.minimum(-interval[:, 0], interval[:, 1])
    return float(np.min(half)) if np.all(np.isfinite(half)) else 0.0
