"""Static and dynamic stability of grasps (MATH.md, "Stability").

Dynamic: fingers joined by a spring, potential P = |r1 - r2|² / 2; at an equilibrium a minimum
of P is stable, a saddle conditionally stable, a maximum unstable. Static: the safe range of
each finger at friction μ with the other finger fixed, found by root-finding of S = μ along
the axis (not from the linearisation, which is reported beside it).
"""

from __future__ import annotations

import numpy as np

from graspcore import _kernels
from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.grasp import Grasp, fields_at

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
    return spring_hessians_at(
        np.stack([fr.r[:m], fr.r[m:]], axis=1), np.stack([fr.n[:m], fr.n[m:]], axis=1),
        np.stack([fr.kappa[:m], fr.kappa[m:]], axis=1),
    )  # fmt: skip


def spring_hessians_at(points: FloatArray, normals: FloatArray, kappa: FloatArray) -> FloatArray:
    """:func:`spring_hessian` from the fingers' points and outward normals (m, 2, 2) and
    curvatures (m, 2) (axis 1 = finger); shape (m, 2, 2)."""
    d = points[:, 1] - points[:, 0]
    n1, n2 = normals[:, 0], normals[:, 1]
    out = np.empty((points.shape[0], 2, 2))
    out[:, 0, 0] = 1.0 + kappa[:, 0] * np.einsum("ij,ij->i", d, n1)
    out[:, 1, 1] = 1.0 - kappa[:, 1] * np.einsum("ij,ij->i", d, n2)
    # t = n rotated +90°: t1 · t2 = n1 · n2
    out[:, 0, 1] = out[:, 1, 0] = -np.einsum("ij,ij->i", n1, n2)
    return out


def dynamic_class(hessian: FloatArray) -> str:
    """'stable' (min of P), 'conditional' (saddle) or 'unstable' (max) from the Hessian."""
    return dynamic_classes(hessian[None])[0]


def dynamic_classes(hessians: FloatArray) -> list[str]:
    """:func:`dynamic_class` for a stack of Hessians, shape (m, 2, 2)."""
    if hessians.shape[0] == 0:
        return []
    eig = np.linalg.eigvalsh(hessians)
    return ["stable" if e0 > 0 else ("unstable" if e1 < 0 else "conditional") for e0, e1 in eig.tolist()]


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


# Offsets in u scanned for the first S >= μ before refining: fine near 0, up to half the curve.
_SCAN = np.geomspace(1e-7, 0.5, 96)


def safe_intervals(contour: Contour, u1: FloatArray, u2: FloatArray, mu: float) -> FloatArray:
    """Vectorised :func:`safe_interval` for ``m`` grasps; returns shape (m, 2, 2).

    Each (grasp, finger, side) scans geometric offsets in u for the first S >= μ, then refines
    the crossing by Illinois on ``atan(S) - atan(μ)`` (compiled); the offsets are reported in
    arc length.
    """
    total = contour.perimeter
    m = u1.size
    if m == 0:
        return np.zeros((0, 2, 2))
    roots = _kernels.safe_roots(
        contour.pieces, np.ascontiguousarray(u1), np.ascontiguousarray(u2),
        float(mu), _SCAN,
    )  # fmt: skip
    u0 = np.stack([u1, u2], axis=1)
    s0 = contour.s_of_u(u0.ravel()).reshape(m, 2)
    found = np.isfinite(roots)
    s_root = contour.s_of_u(np.where(found, roots, 0.0).ravel()).reshape(m, 2, 2)
    sign = np.array([-1.0, 1.0])[None, None, :]
    offset = np.remainder(sign * (s_root - s0[:, :, None]), total)
    offset = np.where(found, np.minimum(offset, 0.5 * total), 0.5 * total)
    out = sign * offset
    base = fields_at(contour, u1, u2).friction
    out[base >= mu] = np.nan
    return out


def stability_score(grasp: Grasp, interval: FloatArray) -> float:
    """Static stability used for ranking: the smaller finger safe half-range (arc length)."""
    return float(stability_scores(interval[None])[0])


def stability_scores(intervals: FloatArray) -> FloatArray:
    """:func:`stability_score` for stacked safe intervals (m, 2, 2); 0 where any is not finite."""
    half = np.minimum(-intervals[:, :, 0], intervals[:, :, 1])
    finite = np.all(np.isfinite(half), axis=1)
    return np.where(finite, np.min(np.where(finite[:, None], half, 0.0), axis=1), 0.0)
