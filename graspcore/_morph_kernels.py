"""Compiled evaluation of the seed systems on a blend of two contours (numba).

The blend's piece table is ``(1 - λ) pieces_A + λ pieces_B`` (the curve is linear in its
control points, so in its POLY coefficients), blended per evaluation inside
:func:`_frame_blend` and evaluated by the kernels' own frame evaluation; the grasp formulas are
those of :mod:`graspcore._kernels` (``_pair``, ``_field``), so the signs are the library's.
``ca``, ``cb`` are :attr:`graspcore.contour.Contour.pieces` of two B-spline contours with the
same count and degree. Points are rows ``(u1, u2, λ)``; field
ids as in :mod:`graspcore._kernels`.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from graspcore._kernels import _field, _locate, _pair, _piece_frame

FloatArray = NDArray[np.float64]


@njit(cache=True, inline="always", error_model="numpy")
def _frame_blend(
    ca: FloatArray, cb: FloatArray, lam: float, row: FloatArray, u: float
) -> tuple[float, float, float, float, float]:
    """(rx, ry, tx, ty, kappa) at parameter u of the blend at λ; ``row`` (1, W) is scratch
    for the blended piece, evaluated by the kernels' one frame evaluation."""
    m = ca.shape[0]
    j, t = _locate(m, u)
    w = 1.0 - lam
    row[0, 0] = 0.0  # POLY: only B-spline tables blend
    for c in range(1, ca.shape[1]):
        row[0, c] = w * ca[j, c] + lam * cb[j, c]
    rx, ry, tx, ty, kap, _ = _piece_frame(row, 0, t, m)
    return rx, ry, tx, ty, kap


@njit(cache=True, inline="always", error_model="numpy")
def _system_at(
    ca: FloatArray, cb: FloatArray, row: FloatArray, fa: int, fb: int, u1: float, u2: float, lam: float
) -> tuple[float, float]:
    r1x, r1y, t1x, t1y, k1 = _frame_blend(ca, cb, lam, row, u1)
    r2x, r2y, t2x, t2y, k2 = _frame_blend(ca, cb, lam, row, u2)
    cb1, sb1, cb2, sb2, ell, a1, a2, cn = _pair(r1x, r1y, t1x, t1y, k1, r2x, r2y, t2x, t2y, k2)
    return (
        _field(fa, cb1, sb1, cb2, sb2, ell, a1, a2, cn, k1, k2),
        _field(fb, cb1, sb1, cb2, sb2, ell, a1, a2, cn, k1, k2),
    )


@njit(cache=True, error_model="numpy")
def system_values(ca: FloatArray, cb: FloatArray, fa: int, fb: int, pts: FloatArray) -> FloatArray:
    """The two fields of a seed system at points (m, 3), shape (m, 2)."""
    m = pts.shape[0]
    row = np.empty((1, ca.shape[1]))
    out = np.empty((m, 2))
    for i in range(m):
        f, g = _system_at(ca, cb, row, fa, fb, pts[i, 0], pts[i, 1], pts[i, 2])
        out[i, 0] = f
        out[i, 1] = g
    return out


@njit(cache=True, error_model="numpy")
def system_jacobian(
    ca: FloatArray, cb: FloatArray, fa: int, fb: int, pts: FloatArray, hu: float, hl: float
) -> tuple[FloatArray, FloatArray]:
    """Fields (m, 2) and the central-difference Jacobian (m, 2, 3) in (u1, u2, λ) at points."""
    m = pts.shape[0]
    row = np.empty((1, ca.shape[1]))
    val = np.empty((m, 2))
    jac = np.empty((m, 2, 3))
    for i in range(m):
        p, q, lam = pts[i, 0], pts[i, 1], pts[i, 2]
        f, g = _system_at(ca, cb, row, fa, fb, p, q, lam)
        val[i, 0] = f
        val[i, 1] = g
        fp, gp = _system_at(ca, cb, row, fa, fb, p + hu, q, lam)
        fm, gm = _system_at(ca, cb, row, fa, fb, p - hu, q, lam)
        jac[i, 0, 0] = (fp - fm) / (2 * hu)
        jac[i, 1, 0] = (gp - gm) / (2 * hu)
        fp, gp = _system_at(ca, cb, row, fa, fb, p, q + hu, lam)
        fm, gm = _system_at(ca, cb, row, fa, fb, p, q - hu, lam)
        jac[i, 0, 1] = (fp - fm) / (2 * hu)
        jac[i, 1, 1] = (gp - gm) / (2 * hu)
        fp, gp = _system_at(ca, cb, row, fa, fb, p, q, lam + hl)
        fm, gm = _system_at(ca, cb, row, fa, fb, p, q, lam - hl)
        jac[i, 0, 2] = (fp - fm) / (2 * hl)
        jac[i, 1, 2] = (gp - gm) / (2 * hl)
    return val, jac


@njit(cache=True, error_model="numpy")
def friction_values(ca: FloatArray, cb: FloatArray, pts: FloatArray) -> FloatArray:
    """S at points (m, 3) (+inf where infeasible), shape (m,)."""
    m = pts.shape[0]
    row = np.empty((1, ca.shape[1]))
    out = np.empty(m)
    for i in range(m):
        r1x, r1y, t1x, t1y, k1 = _frame_blend(ca, cb, pts[i, 2], row, pts[i, 0])
        r2x, r2y, t2x, t2y, k2 = _frame_blend(ca, cb, pts[i, 2], row, pts[i, 1])
        cb1, sb1, cb2, sb2, ell, _, _, _ = _pair(r1x, r1y, t1x, t1y, k1, r2x, r2y, t2x, t2y, k2)
        if cb1 > 0 and cb2 > 0 and ell > 0:
            out[i] = max(abs(sb1) / cb1, abs(sb2) / cb2)
        else:
            out[i] = np.inf
    return out
