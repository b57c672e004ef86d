"""Numpy references of the compiled kernels (:mod:`graspcore._kernels`), for the tests.

Each function computes what its kernel computes, vectorized in numpy from the table
evaluation of :func:`graspcore.pieces.evaluate` and the pair formulas of
:func:`graspcore.grasp.pair_fields`, written for clarity rather than speed. The kernel tests
hold every kernel to its reference.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from graspcore._kernels import SYSTEM_FIELDS, FieldId, SystemId
from graspcore._types import FloatArray, IntArray
from graspcore.pieces import evaluate


def frames(pieces: FloatArray, u: FloatArray) -> FloatArray:
    """(m, 6) rows rx, ry, tx, ty, κ, |dr/du| (``curve_frames``)."""
    r, r1, r2 = evaluate(pieces, u, order=2)
    sp = np.hypot(r1[:, 0], r1[:, 1])
    kappa = (r1[:, 0] * r2[:, 1] - r1[:, 1] * r2[:, 0]) / sp**3
    return np.column_stack([r, r1 / sp[:, None], kappa, sp])


def pair(f1: FloatArray, f2: FloatArray) -> dict[str, FloatArray]:
    """The grasp quantities of frame rows f1, f2 (m, >= 5), as in ``grasp.pair_fields``."""
    dx, dy = f2[:, 0] - f1[:, 0], f2[:, 1] - f1[:, 1]
    ell = np.hypot(dx, dy)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(ell > 0, 1.0 / ell, 0.0)
    dx, dy = dx * inv, dy * inv
    n1x, n1y, n2x, n2y = f1[:, 3], -f1[:, 2], f2[:, 3], -f2[:, 2]
    out = {
        "cb1": -(n1x * dx + n1y * dy),
        "sb1": -(n1x * dy - n1y * dx),
        "cb2": n2x * dx + n2y * dy,
        "sb2": n2x * dy - n2y * dx,
        "ell": ell,
        "a1": dx * f1[:, 3] - dy * f1[:, 2],
        "a2": dx * f2[:, 3] - dy * f2[:, 2],
        "cn": n1x * n2y - n1y * n2x,
        "k1": f1[:, 4],
        "k2": f2[:, 4],
    }
    return out


def field(fid: FieldId | int, p: dict[str, FloatArray]) -> FloatArray:
    """Field ``fid`` of :func:`pair` quantities."""
    fid = FieldId(fid)
    if fid == FieldId.SYMMETRY:
        return p["sb1"] * p["cb2"] + p["cb1"] * p["sb2"]
    if fid == FieldId.ANTI_SYMMETRY:
        return p["cn"]
    if fid == FieldId.CRITICAL:
        ell, k1, k2 = p["ell"], p["k1"], p["k2"]
        return -(k1 * k2 * ell * ell + ell * (p["a1"] * k2 - p["a2"] * k1))
    return p["sb1"] if fid == FieldId.SIN_B1 else p["sb2"]


def friction(p: dict[str, FloatArray]) -> FloatArray:
    """S, +inf where infeasible."""
    ok = (p["cb1"] > 0) & (p["cb2"] > 0) & (p["ell"] > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.maximum(np.abs(p["sb1"]) / p["cb1"], np.abs(p["sb2"]) / p["cb2"])
    return np.where(ok, s, np.inf)


def system_values(pieces: FloatArray, system: SystemId | int, u1: FloatArray, u2: FloatArray) -> FloatArray:
    """The two fields of a seed system at (u1, u2), (m, 2)."""
    p = pair(frames(pieces, u1), frames(pieces, u2))
    fa, fb = SYSTEM_FIELDS[SystemId(system)]
    return np.stack([field(fa, p), field(fb, p)], axis=1)


def system_jacobians(pieces: FloatArray, system: SystemId | int, u1: FloatArray, u2: FloatArray) -> FloatArray:
    """Central differences (h = 1e-7) of the system, (m, 2, 2)."""
    h = 1e-7
    d1 = (system_values(pieces, system, u1 + h, u2) - system_values(pieces, system, u1 - h, u2)) / (2 * h)
    d2 = (system_values(pieces, system, u1, u2 + h) - system_values(pieces, system, u1, u2 - h)) / (2 * h)
    return np.stack([d1, d2], axis=2)


def newton(pieces: FloatArray, system: SystemId | int, u1: FloatArray, u2: FloatArray, max_step: float,
           iterations: int) -> tuple[FloatArray, FloatArray, FloatArray]:  # fmt: skip
    """Newton with the same capped steps as the kernel (without the parent test)."""
    p, q = np.array(u1, dtype=np.float64), np.array(u2, dtype=np.float64)
    active = np.ones(p.size, dtype=bool)
    for _ in range(iterations):
        f = system_values(pieces, system, p, q)
        active &= np.max(np.abs(f), axis=1) >= 1e-14
        if not active.any():
            break
        jac = system_jacobians(pieces, system, p, q)
        with np.errstate(divide="ignore", invalid="ignore"):
            det = jac[:, 0, 0] * jac[:, 1, 1] - jac[:, 0, 1] * jac[:, 1, 0]
            active &= (det != 0) & np.isfinite(det)
            d1 = -(jac[:, 1, 1] * f[:, 0] - jac[:, 0, 1] * f[:, 1]) / det
            d2 = -(-jac[:, 1, 0] * f[:, 0] + jac[:, 0, 0] * f[:, 1]) / det
        norm = np.hypot(d1, d2)
        scale = np.where(norm > max_step, max_step / np.where(norm > 0, norm, 1.0), 1.0)
        p = np.where(active, p + d1 * scale, p)
        q = np.where(active, q + d2 * scale, q)
        active &= norm >= 1e-13
    res = np.max(np.abs(system_values(pieces, system, p, q)), axis=1)
    return np.mod(p, 1.0), np.mod(q, 1.0), res


def arc_length(pieces: FloatArray, u: FloatArray, points: int = 64) -> FloatArray:
    """s(u) by Gauss-Legendre over each whole piece before u and the part of u's piece."""
    m = pieces.shape[0]
    x, w = np.polynomial.legendre.leggauss(points)
    t = 0.5 * (x + 1.0)

    def length(start: FloatArray, width: FloatArray) -> FloatArray:
        uu = start[:, None] + width[:, None] * t[None, :]
        r1 = evaluate(pieces, uu.ravel(), order=1)[1]
        sp = np.hypot(r1[:, 0], r1[:, 1]).reshape(uu.shape)
        return 0.5 * width * (sp @ w)

    whole = np.concatenate([[0.0], np.cumsum(length(np.arange(m) / m, np.full(m, 1.0 / m)))])
    uu = np.mod(np.asarray(u, dtype=np.float64), 1.0)
    j = np.minimum((uu * m).astype(np.intp), m - 1)
    return whole[j] + length(j / m, uu - j / m)


def seed_cell_predictions(sin_b1: FloatArray, sin_b2: FloatArray, sym: FloatArray, anti: FloatArray,
                          crit: FloatArray, fric: FloatArray, band: int,
                          type2_s_max: float) -> set[tuple[int, int, int]]:  # fmt: skip
    """The (system, row, column) of every cell the kernel predicts a root in."""
    n = sym.shape[0]
    i = np.arange(n)[:, None]
    ahead = np.arange(band + 1, min(n // 2 + 2, n))[None, :]
    i, j = np.broadcast_arrays(i, (i + ahead) % n)
    i1, j1 = (i + 1) % n, (j + 1) % n

    def fit(f: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        a, b, c, d = f[i, j], f[i1, j], f[i, j1], f[i1, j1]
        return 0.25 * (a + b + c + d), 0.5 * (b + d - a - c), 0.5 * (c + d - a - b)

    corner = np.minimum(np.minimum(fric[i, j], fric[i1, j]), np.minimum(fric[i, j1], fric[i1, j1]))
    out: set[tuple[int, int, int]] = set()

    def roots(sid: int, f: FloatArray, g: FloatArray, ok: NDArray[np.bool_]) -> None:
        (f0, fx, fy), (g0, gx, gy) = fit(f), fit(g)
        det = fx * gy - fy * gx
        nx, ny = gy * f0 - fy * g0, -gx * f0 + fx * g0
        with np.errstate(divide="ignore", invalid="ignore"):
            x, y = 0.5 - nx / det, 0.5 - ny / det
            bound = 1.000001 * np.abs(det)
            hit = ok & (np.abs(nx) < bound) & (np.abs(ny) < bound) & (det != 0) & np.isfinite(det)
            hit &= (x > -0.5) & (x < 1.5) & (y > -0.5) & (y < 1.5)
        out.update((sid, int(a), int(b)) for a, b in zip(i[hit], j[hit], strict=True))

    feasible = corner < np.inf
    roots(0, sin_b1, sin_b2, feasible)
    roots(1, sym, crit, feasible & (corner <= type2_s_max))
    roots(2, anti, crit, feasible & (corner <= type2_s_max))
    return out


def distinct_pairs(type_id: IntArray, lo: FloatArray, hi: FloatArray, order: IntArray, tol: float) -> NDArray[np.bool_]:
    """The kernel's greedy dedupe, one pair at a time."""
    keep = np.zeros(lo.size, dtype=bool)
    kept: list[int] = []
    a, b = lo.tolist(), hi.tolist()

    def near(a: float, b: float) -> bool:
        d = abs(a - b) % 1.0
        return min(d, 1.0 - d) < tol

    for i in order.tolist():
        dup = any(
            type_id[k] == type_id[i]
            and ((near(a[i], a[k]) and near(b[i], b[k])) or (near(a[i], b[k]) and near(b[i], a[k])))
            for k in kept
        )
        if not dup:
            keep[i] = True
            kept.append(int(i))
    return keep


def refine_edge(pieces: FloatArray, fid: FieldId | int, moving_first: bool, fixed: FloatArray, a: float,
                b: float) -> float:  # fmt: skip
    """The field's root on [a, b] with the other finger at frame row ``fixed`` (5,), by bisection."""

    def f(u: float) -> float:
        moving = frames(pieces, np.array([u]))
        other = fixed[None, :]
        p = pair(moving, other) if moving_first else pair(other, moving)
        return float(field(fid, p)[0])

    lo, hi, flo = a, b, f(a)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        fm = f(mid)
        if (fm > 0) == (flo > 0):
            lo, flo = mid, fm
        else:
            hi = mid
        if hi - lo <= 1e-16:
            break
    return 0.5 * (lo + hi)


def refine_nearest(
    pieces: FloatArray, points: FloatArray, u0: FloatArray, step: float, iterations: int, group: int = 0
) -> FloatArray:
    """:func:`graspcore.contour.refine_nearest` as the numpy loop it was (``_nearest_c``'s
    reference): Newton on |r(u) − p|², every active block of rows stepping together."""
    u = u0.copy()
    g_size = group if group > 0 else max(1, u.size)
    active = np.arange(u.size)  # the rows of the blocks still stepping
    for _ in range(iterations):
        ua, pa = u[active], points[active]
        r, r1, r2 = evaluate(pieces, np.mod(ua, 1.0), order=2)
        diff = r - pa
        g = np.einsum("ij,ij->i", diff, r1)
        hess = np.einsum("ij,ij->i", r1, r1) + np.einsum("ij,ij->i", diff, r2)
        du = np.where(hess > 0, -g / np.where(hess > 0, hess, 1.0), 0.0)
        u0a = u0[active]
        u[active] = np.clip(ua + np.clip(du, -step, step), u0a - 2 * step, u0a + 2 * step)
        going = np.max(np.abs(du).reshape(-1, g_size), axis=1) >= 1e-15
        if not going.any():
            break
        active = active.reshape(-1, g_size)[going].ravel()
    return u
