"""Compiled hot loops (numba): grid fields, curve refinement, Newton, cell predictions.

The formulas are those of :mod:`graspcore.grasp` (``pair_fields``), written per element.
Every kernel takes the contour as a piece table (:mod:`graspcore.pieces`, ``Contour.pieces``)
and evaluates it only through :func:`_piece_frame` / :func:`_piece_derivs` / :func:`_speed`:
the field, tracer and Newton kernels never see the kind of a piece.
``tests/graspcore/test_kernels.py`` holds the compiled and numpy implementations together.
Division follows numpy (inf or nan, never ZeroDivisionError).

Field ids: 0 symmetry sin(α1 - α2), 1 anti-symmetry n1 × n2, 2 critical l² det J, 3 sin β1,
4 sin β2. System ids: 0 type 1 (3, 4), 1 type 2s (0, 2), 2 type 2a (1, 2).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

FloatArray = NDArray[np.floating[Any]]

_GL_X, _GL_W = np.polynomial.legendre.leggauss(12)

SYSTEM_FIELDS = ((3, 4), (0, 2), (1, 2))


@njit(cache=True, inline="always", error_model="numpy")
def _locate(m: int, u: float) -> tuple[int, float]:
    """Piece index j and local parameter t in [0, 1] of u (taken mod 1) on m pieces."""
    x = (u - math.floor(u)) * m
    j = int(x)
    if j > m - 1:
        j = m - 1
    return j, x - j


@njit(cache=True, inline="always", error_model="numpy")
def _poly_derivs(tab: FloatArray, j: int, t: float, m: int) -> tuple[float, float, float, float, float, float]:
    """(x, y, x', y', x'', y'') in u of POLY row j at local t (Horner with derivatives)."""
    nc = (tab.shape[1] - 2) // 2
    x = tab[j, nc]
    y = tab[j, 2 * nc]
    x1 = y1 = x2 = y2 = 0.0
    for e in range(nc - 2, -1, -1):
        x2 = x2 * t + x1
        x1 = x1 * t + x
        x = x * t + tab[j, 1 + e]
        y2 = y2 * t + y1
        y1 = y1 * t + y
        y = y * t + tab[j, 1 + nc + e]
    mm = 2.0 * m * m
    return x, y, x1 * m, y1 * m, x2 * mm, y2 * mm


@njit(cache=True, inline="always", error_model="numpy")
def _piece_derivs(tab: FloatArray, j: int, t: float, m: int) -> tuple[float, float, float, float, float, float]:
    """(x, y, x', y', x'', y'') in u of row j of a piece table (any kind) at local t."""
    if tab[j, 0] == 1.0:  # ARC
        rad = tab[j, 3]
        w = tab[j, 5] * m  # dθ/du
        th = tab[j, 4] + t * tab[j, 5]
        c = math.cos(th)
        s = math.sin(th)
        return tab[j, 1] + rad * c, tab[j, 2] + rad * s, -rad * w * s, rad * w * c, -rad * w * w * c, -rad * w * w * s
    return _poly_derivs(tab, j, t, m)


@njit(cache=True, inline="always", error_model="numpy")
def _piece_frame(tab: FloatArray, j: int, t: float, m: int) -> tuple[float, float, float, float, float, float]:
    """(rx, ry, tx, ty, κ, |dr/du|) of row j at local t: the one frame evaluation of every
    kernel. Arcs in closed form (κ = ±1/r exactly), polynomials from their derivatives."""
    if tab[j, 0] == 1.0:  # ARC
        rad = tab[j, 3]
        dth = tab[j, 5]
        th = tab[j, 4] + t * dth
        c = math.cos(th)
        s = math.sin(th)
        sg = 1.0 if dth > 0 else -1.0
        return tab[j, 1] + rad * c, tab[j, 2] + rad * s, -sg * s, sg * c, sg / rad, m * rad * abs(dth)
    rx, ry, dx, dy, ddx, ddy = _poly_derivs(tab, j, t, m)
    sp = math.sqrt(dx * dx + dy * dy)
    kap = (dx * ddy - dy * ddx) / (sp * sp * sp)
    return rx, ry, dx / sp, dy / sp, kap, sp


@njit(cache=True, inline="always", error_model="numpy")
def _frame_and_speed(pieces: FloatArray, u: float) -> tuple[float, float, float, float, float, float]:
    """(rx, ry, tx, ty, κ, |dr/du|) at global parameter u."""
    m = pieces.shape[0]
    j, t = _locate(m, u)
    return _piece_frame(pieces, j, t, m)


@njit(cache=True, inline="always", error_model="numpy")
def _frame(pieces: FloatArray, u: float) -> tuple[float, float, float, float, float]:
    """(rx, ry, tx, ty, κ) at global parameter u."""
    rx, ry, tx, ty, kap, _ = _frame_and_speed(pieces, u)
    return rx, ry, tx, ty, kap


@njit(cache=True, inline="always", error_model="numpy")
def _speed(pieces: FloatArray, u: float) -> float:
    """|dr/du| at global parameter u (first derivatives only)."""
    m = pieces.shape[0]
    j, t = _locate(m, u)
    if pieces[j, 0] == 1.0:
        return m * pieces[j, 3] * abs(pieces[j, 5])
    nc = (pieces.shape[1] - 2) // 2
    x = pieces[j, nc]
    y = pieces[j, 2 * nc]
    x1 = y1 = 0.0
    for e in range(nc - 2, -1, -1):
        x1 = x1 * t + x
        x = x * t + pieces[j, 1 + e]
        y1 = y1 * t + y
        y = y * t + pieces[j, 1 + nc + e]
    return m * math.sqrt(x1 * x1 + y1 * y1)


@njit(cache=True, inline="always", error_model="numpy")
def _constant_speed(pieces: FloatArray, j: int) -> float:
    """|dr/du| of row j if it is constant along the piece (an arc or a line), else -1."""
    m = pieces.shape[0]
    if pieces[j, 0] == 1.0:
        return m * pieces[j, 3] * abs(pieces[j, 5])
    nc = (pieces.shape[1] - 2) // 2
    for e in range(2, nc):
        if pieces[j, 1 + e] != 0.0 or pieces[j, 1 + nc + e] != 0.0:
            return -1.0
    return m * math.sqrt(pieces[j, 2] * pieces[j, 2] + pieces[j, 2 + nc] * pieces[j, 2 + nc])


@njit(cache=True, inline="always", error_model="numpy")
def _pair(
    r1x: float, r1y: float, t1x: float, t1y: float, k1: float, r2x: float, r2y: float, t2x: float, t2y: float, k2: float
) -> tuple[float, float, float, float, float, float, float, float]:
    """(cos β1, sin β1, cos β2, sin β2, l, a1, a2, n1 × n2) as in ``grasp.pair_fields``."""
    dx = r2x - r1x
    dy = r2y - r1y
    ell = math.sqrt(dx * dx + dy * dy)
    inv = 1.0 / ell if ell > 0 else 0.0
    dx *= inv
    dy *= inv
    n1x, n1y = t1y, -t1x
    n2x, n2y = t2y, -t2x
    cb1 = -(n1x * dx + n1y * dy)
    sb1 = -(n1x * dy - n1y * dx)
    cb2 = n2x * dx + n2y * dy
    sb2 = n2x * dy - n2y * dx
    a1 = dx * t1y - dy * t1x
    a2 = dx * t2y - dy * t2x
    cn = n1x * n2y - n1y * n2x
    return cb1, sb1, cb2, sb2, ell, a1, a2, cn


@njit(cache=True, inline="always", error_model="numpy")
def _field(fid: int, cb1: float, sb1: float, cb2: float, sb2: float, ell: float, a1: float, a2: float, cn: float,
           k1: float, k2: float) -> float:  # fmt: skip
    if fid == 0:
        return sb1 * cb2 + cb1 * sb2
    if fid == 1:
        return cn
    if fid == 2:
        return -(k1 * k2 * ell * ell + ell * (a1 * k2 - a2 * k1))
    if fid == 3:
        return sb1
    return sb2


@njit(cache=True, inline="always", error_model="numpy")
def _feasible(cb1: float, cb2: float, ell: float) -> bool:
    """Both fingers push into the body and they are apart (``PairFields.feasible``)."""
    return cb1 > 0 and cb2 > 0 and ell > 0


@njit(cache=True, inline="always", error_model="numpy")
def _friction(cb1: float, sb1: float, cb2: float, sb2: float, ell: float) -> float:
    """S = max(|tan α1|, |tan α2|) of a pair, +inf where infeasible (``PairFields.friction``)."""
    if _feasible(cb1, cb2, ell):
        return max(abs(sb1) / cb1, abs(sb2) / cb2)
    return np.inf


@njit(cache=True, error_model="numpy")
def grid_fields(
    rx: FloatArray, ry: FloatArray, tx: FloatArray, ty: FloatArray, kap: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Grid fields from node frames (n,): friction, sym, anti, crit, cos β1, sin β1.

    Each is (n, n) with axis 0 = finger 1, written row by row (mirrored writes would thrash
    the cache); cos β2 and sin β2 are the transposes of cos β1 and sin β1 (finger swap).
    """
    n = rx.size
    fr = np.empty((n, n))
    sym = np.empty((n, n))
    anti = np.empty((n, n))
    crit = np.empty((n, n))
    cb1a = np.empty((n, n))
    sb1a = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            cb1, sb1, cb2, sb2, ell, a1, a2, cn = _pair(
                rx[i], ry[i], tx[i], ty[i], kap[i], rx[j], ry[j], tx[j], ty[j], kap[j]
            )
            fr[i, j] = _friction(cb1, sb1, cb2, sb2, ell)
            sym[i, j] = sb1 * cb2 + cb1 * sb2
            crit[i, j] = -(kap[i] * kap[j] * ell * ell + ell * (a1 * kap[j] - a2 * kap[i]))
            anti[i, j] = cn
            cb1a[i, j] = cb1
            sb1a[i, j] = sb1
    return fr, sym, anti, crit, cb1a, sb1a


@njit(cache=True, error_model="numpy")
def grid_friction(rx: FloatArray, ry: FloatArray, tx: FloatArray, ty: FloatArray, kap: FloatArray) -> FloatArray:
    """The friction grid of :func:`grid_fields` alone, (n, n), the same values bitwise."""
    n = rx.size
    fr = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            cb1, sb1, cb2, sb2, ell, _, _, _ = _pair(
                rx[i], ry[i], tx[i], ty[i], kap[i], rx[j], ry[j], tx[j], ty[j], kap[j]
            )
            fr[i, j] = _friction(cb1, sb1, cb2, sb2, ell)
    return fr


@njit(cache=True, inline="always", error_model="numpy")
def _field_moving(
    pieces: FloatArray, fid: int, first: bool, u: float,
    fx: float, fy: float, ftx: float, fty: float, fk: float,
) -> tuple[float, bool]:  # fmt: skip
    """Field with one finger at parameter u and the other at a known frame, and whether the
    grasp there is feasible (both fingers push into the body, l > 0)."""
    rx, ry, tx, ty, kap = _frame(pieces, u)
    if first:
        cb1, sb1, cb2, sb2, ell, a1, a2, cn = _pair(rx, ry, tx, ty, kap, fx, fy, ftx, fty, fk)
        value = _field(fid, cb1, sb1, cb2, sb2, ell, a1, a2, cn, kap, fk)
    else:
        cb1, sb1, cb2, sb2, ell, a1, a2, cn = _pair(fx, fy, ftx, fty, fk, rx, ry, tx, ty, kap)
        value = _field(fid, cb1, sb1, cb2, sb2, ell, a1, a2, cn, fk, kap)
    return value, _feasible(cb1, cb2, ell)


@njit(cache=True, inline="always", error_model="numpy")
def _falsi_point(a: float, b: float, fa: float, fb: float) -> float:
    """The secant point of the bracket (a, fa), (b, fb); its middle if that leaves it."""
    c = b - fb * (b - a) / (fb - fa)
    if not (min(a, b) <= c <= max(a, b)):
        c = 0.5 * (a + b)
    return c


@njit(cache=True, inline="always", error_model="numpy")
def _illinois_update(
    a: float, b: float, fa: float, fb: float, c: float, fc: float
) -> tuple[float, float, float, float]:
    """The bracket after evaluating f(c) = fc (b the newest end): the Illinois rule halves the
    stale end's value when the sign repeats."""
    if (fc > 0) == (fb > 0):
        fa *= 0.5
    else:
        a, fa = b, fb
    return a, c, fa, fc


@njit(cache=True, inline="always", error_model="numpy")
def _refine_on_edge(
    pieces: FloatArray, fid: int, first: bool, lo: float, hi: float, flo: float, fhi: float,
    fx: float, fy: float, ftx: float, fty: float, fk: float,
) -> tuple[float, float, bool]:  # fmt: skip
    """Illinois regula falsi for the field's zero between u = lo and u = hi, the other finger
    fixed at frame (fx, fy, ftx, fty, fk); returns (root u, |field| there, feasible there)."""
    x = lo if abs(flo) <= abs(fhi) else hi
    fxv = flo if abs(flo) <= abs(fhi) else fhi
    if flo != 0 and fhi != 0 and (flo > 0) != (fhi > 0):
        feas = False
        for _ in range(60):
            c = _falsi_point(lo, hi, flo, fhi)
            fc, feas = _field_moving(pieces, fid, first, c, fx, fy, ftx, fty, fk)
            x, fxv = c, fc
            lo, hi, flo, fhi = _illinois_update(lo, hi, flo, fhi, c, fc)
            if abs(fc) <= 1e-13 or abs(hi - lo) <= 1e-15:
                break
        return x, abs(fxv), feas
    _, feas = _field_moving(pieces, fid, first, x, fx, fy, ftx, fty, fk)
    return x, abs(fxv), feas


@njit(cache=True, inline="always", error_model="numpy")
def _cubic_root(
    fm: float, f0: float, f1: float, fp: float, um: float, u0: float, u1: float, up: float
) -> tuple[float, float]:
    """Guess for the root on a grid edge from the field at four consecutive nodes (equally
    spaced in arc length: t = -1, 0, 1, 2; f0, f1 of opposite signs): the root t* of the
    cubic through them, mapped to u by the cubic through the nodes' u, and the slope df/du
    there. (nan, nan) if Newton on the cubic leaves the edge."""
    d1, d2, d3 = f0 - fm, f1 - f0, fp - f1
    c2 = 0.5 * (d2 - d1)
    c3 = (0.5 * (d3 - d2) - c2) * (1.0 / 3.0)
    t = -f0 / d2
    for _ in range(3):
        # Newton form about the nodes -1, 0, 1: p = fm + (t+1) (d1 + t (c2 + (t-1) c3))
        p = fm + (t + 1.0) * (d1 + t * (c2 + (t - 1.0) * c3))
        dp = d1 + (2.0 * t + 1.0) * c2 + (3.0 * t * t - 1.0) * c3
        if dp == 0 or not math.isfinite(dp):
            return math.nan, math.nan
        t -= p / dp
        if not (0.0 <= t <= 1.0):
            return math.nan, math.nan
    dp = d1 + (2.0 * t + 1.0) * c2 + (3.0 * t * t - 1.0) * c3
    e1, e2, e3 = u0 - um, u1 - u0, up - u1
    b2 = 0.5 * (e2 - e1)
    b3 = (0.5 * (e3 - e2) - b2) * (1.0 / 3.0)
    u = um + (t + 1.0) * (e1 + t * (b2 + (t - 1.0) * b3))
    du = e1 + (2.0 * t + 1.0) * b2 + (3.0 * t * t - 1.0) * b3
    if du <= 0 or not (u0 <= u <= u1):
        return math.nan, math.nan
    return u, dp / du


@njit(cache=True, inline="always", error_model="numpy")
def _refine_from_guess(
    pieces: FloatArray, fid: int, first: bool, lo: float, hi: float, flo: float, fhi: float,
    guess: float, slope: float, fx: float, fy: float, ftx: float, fty: float, fk: float,
) -> tuple[float, float, bool]:  # fmt: skip
    """:func:`_refine_on_edge` started from a close guess with an approximate slope (the grid's
    cubic): Newton with that slope, then secant steps, typically 2-4 evaluations (8 at most,
    for fields that bend within a cell); a step that leaves the bracket, or no convergence,
    falls back to regula falsi on the bracket narrowed so far."""
    x = guess
    fxv, feas = _field_moving(pieces, fid, first, x, fx, fy, ftx, fty, fk)
    px, pf = x, fxv
    converged = abs(fxv) <= 1e-13
    step_slope = slope
    for _ in range(8):
        if converged:
            break
        if (fxv > 0) == (fhi > 0):  # narrow the bracket for the fallback
            hi, fhi = x, fxv
        else:
            lo, flo = x, fxv
        if step_slope == 0 or not math.isfinite(step_slope):
            break
        nx = x - fxv / step_slope
        if not (min(lo, hi) < nx < max(lo, hi)):
            break
        px, pf = x, fxv
        x = nx
        fxv, feas = _field_moving(pieces, fid, first, x, fx, fy, ftx, fty, fk)
        # a step of 1e-15 in u is a few ulps: the root is placed as well as doubles allow,
        # also where rounding noise keeps |f| above 1e-13 (tight bends make large terms)
        converged = abs(fxv) <= 1e-13 or abs(x - px) <= 1e-15
        step_slope = (fxv - pf) / (x - px) if x != px else 0.0
    if not converged:
        return _refine_on_edge(pieces, fid, first, lo, hi, flo, fhi, fx, fy, ftx, fty, fk)
    return x, abs(fxv), feas


@njit(cache=True, error_model="numpy")
def refine_edges(
    pieces: FloatArray,
    fid: int,
    moving_first: NDArray[np.bool_],
    fixed: FloatArray,
    a: FloatArray,
    b: FloatArray,
    fa: FloatArray,
    fb: FloatArray,
) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """Illinois regula falsi along grid edges.

    ``fixed`` is (m, 5): (rx, ry, tx, ty, κ) of the finger that stays on its grid node.
    Returns roots u (m,), |field| there and whether the grasp at the root is feasible.
    """
    m = a.size
    out = np.empty(m)
    res = np.empty(m)
    feas = np.empty(m, dtype=np.bool_)
    for i in range(m):
        out[i], res[i], feas[i] = _refine_on_edge(
            pieces, fid, moving_first[i], a[i], b[i], fa[i], fb[i],
            fixed[i, 0], fixed[i, 1], fixed[i, 2], fixed[i, 3], fixed[i, 4],
        )  # fmt: skip
    return out, res, feas


def _march_tables() -> tuple[NDArray[np.int8], NDArray[np.int8], NDArray[np.int8]]:
    """Marching-squares tables indexed by ``key = case | joined << 4`` and a cell side
    (0 bottom, 1 right, 2 top, 3 left).

    ``case`` has bit 0 for the node (i, j) above zero, bit 1 for (i, j+1), bit 2 for
    (i+1, j+1), bit 3 for (i+1, j); ``joined`` (saddles 5 and 10 only) says the segments
    cut off nodes (i, j+1) and (i+1, j). Returns the side a segment joins each side to, the
    segment (0 or 1) that holds each side, and the sides in the order the cell meets them
    (-1 where none).
    """
    partner = np.full((32, 4), -1, dtype=np.int8)
    segment = np.full((32, 4), -1, dtype=np.int8)
    order = np.full((32, 4), -1, dtype=np.int8)
    for key in range(32):
        case, joined = key & 15, key >> 4
        if case in (0, 15) or (joined and case not in (5, 10)):
            continue
        a, b, c, d = case & 1, (case >> 1) & 1, (case >> 2) & 1, (case >> 3) & 1
        if case in (5, 10):
            pairs = ((0, 1), (3, 2)) if joined else ((3, 0), (1, 2))
        else:
            sides = [s for s, crosses in enumerate((a != b, b != c, d != c, a != d)) if crosses]
            pairs = ((sides[0], sides[-1]),)
        for sg, (x, y) in enumerate(pairs):
            partner[key, x], partner[key, y] = y, x
            segment[key, x] = segment[key, y] = sg
        met = [s for pair in pairs for s in pair]
        order[key, : len(met)] = met
    return partner, segment, order


_MARCH_PARTNER, _MARCH_SEGMENT, _MARCH_ORDER = _march_tables()
_MARCH_USED = 32  # bits 5 and 6 of a cell's key: its segment 0 / 1 has been traced


@njit(cache=True, error_model="numpy")
def _cell_keys(z: FloatArray) -> tuple[NDArray[np.uint8], NDArray[np.int32], NDArray[np.int32]]:
    """Marching-squares key of every cell of the wrapped grid (see :func:`_march_tables`),
    and the rows and columns of the cells a line crosses, in row-major order."""
    n = z.shape[0]
    keys = np.empty((n, n), dtype=np.uint8)
    for i in range(n):
        i1 = i + 1 if i + 1 < n else 0
        # branch-free selects over the row (the last column wraps to column 0)
        for j in range(n - 1):
            keys[i, j] = (
                (1 if z[i, j] > 0 else 0) | (2 if z[i, j + 1] > 0 else 0)
                | (4 if z[i1, j + 1] > 0 else 0) | (8 if z[i1, j] > 0 else 0)
            )  # fmt: skip
        j = n - 1
        keys[i, j] = (
            (1 if z[i, j] > 0 else 0) | (2 if z[i, 0] > 0 else 0)
            | (4 if z[i1, 0] > 0 else 0) | (8 if z[i1, j] > 0 else 0)
        )  # fmt: skip
    count = 0
    for i in range(n):
        for j in range(n):
            if keys[i, j] != 0 and keys[i, j] != 15:
                count += 1
    rows = np.empty(count, dtype=np.int32)
    cols = np.empty(count, dtype=np.int32)
    count = 0
    for i in range(n):
        i1 = i + 1 if i + 1 < n else 0
        for j in range(n):
            case = keys[i, j]
            if case == 0 or case == 15:
                continue
            rows[count] = i
            cols[count] = j
            count += 1
            if case == 5 or case == 10:
                j1 = j + 1 if j + 1 < n else 0
                # a saddle is split by the sign of the cell mean
                centre_above = z[i, j] + z[i, j1] + z[i1, j1] + z[i1, j] > 0
                if centre_above == (case == 5):
                    keys[i, j] = case | 16
    return keys, rows, cols


# per side (bottom, right, top, left): the neighbouring cell's offset and the side it is
# entered by, whether the side is a vertical edge, and the fixed node's offset from (i, j)
_SIDE_DI = np.array([-1, 0, 1, 0])
_SIDE_DJ = np.array([0, 1, 0, -1])
_SIDE_OPPOSITE = np.array([2, 3, 0, 1])
_SIDE_VERTICAL = np.array([0, 1, 0, 1])
_SIDE_FIXED_OFFSET = np.array([0, 1, 1, 0])


@njit(cache=True, inline="always", error_model="numpy")
def _side_edge(n: int, i: int, j: int, side: int) -> tuple[bool, int, int, int]:
    """Grid edge on ``side`` of cell (i, j): (vertical, fixed node, lower moving node, edge id).

    Horizontal edges (i, j)-(i, j+1) (finger 1 fixed at row i, finger 2 moves) are numbered
    ``i n + j`` (i in 0..n); vertical ones (i, j)-(i+1, j) (finger 2 fixed at column j)
    ``(n + 1) n + i (n + 1) + j`` (j in 0..n). Table-driven (no branch on the side).
    """
    vert = _SIDE_VERTICAL[side]
    fi = i + (j - i) * vert + _SIDE_FIXED_OFFSET[side]
    lo = j + (i - j) * vert
    e = (1 - vert) * (fi * n + lo) + vert * ((n + 1) * n + lo * (n + 1) + fi)
    return vert == 1, fi, lo, e


@njit(cache=True, error_model="numpy")
def zero_set_lines(
    pieces: FloatArray,
    fid: int,
    z: FloatArray,
    feasible: NDArray[np.bool_],
    u_nodes: FloatArray,
    node_frame: FloatArray,
    band: float,
) -> tuple[NDArray[np.intp], NDArray[np.bool_], NDArray[np.intp], NDArray[np.intp], FloatArray, FloatArray,
           NDArray[np.bool_], NDArray[np.intp]]:  # fmt: skip
    """Marching squares for ``z = 0`` on the torus grid, chained into polylines, every vertex
    refined on its grid edge.

    The grid is ``z`` (n, n) padded by wrapping to (n + 1) × (n + 1) nodes, so lines end at
    the seams as contourpy's would. Saddle cells are split by the sign of the cell mean.
    Lines are followed from cell to cell: open ones from their seam ends first, then the
    closed ones, each from the first of its edges met in a row-major scan of the cells.
    Only vertices outside the diagonal band (``band`` cells) with a feasible edge end are
    refined; the others come back with ``keep`` False.

    Parameters
    ----------
    z, feasible : (n, n) field and feasibility at the node pairs (axis 0 = finger 1).
    u_nodes : (n,) spline parameters of the nodes.
    node_frame : (n, 5) (rx, ry, tx, ty, κ) at the nodes.

    Returns
    -------
    offsets : (p + 1,) start of each polyline in the vertex arrays (closed ones repeat
        their first vertex at the end).
    moving_first : (m,) the vertex lies on a column line (finger 1 moves along the edge).
    fixed_idx : (m,) node index (0..n) of the fixed finger.
    lo_idx : (m,) node index (0..n-1) at the lower end of the moving finger's bracket.
    u : (m,) refined parameter of the moving finger (in [u_lo, u_hi], possibly ≥ 1 on the
        seam).
    residual : (m,) |z| at the refined point.
    keep : (m,) refined and feasible.
    source : (m,) the vertex whose root this one shares (itself, or its mirror image across
        the diagonal): quantities of the moving finger need computing only where
        ``source == arange(m)``.
    """
    n = z.shape[0]
    n_h = (n + 1) * n  # horizontal edges come first in the edge numbering
    keys, cell_rows, cell_cols = _cell_keys(z)
    # a cell holds at most two segments (four ends); a closed line repeats its first vertex
    cap = 4 * cell_rows.size + 1
    moving_first = np.empty(cap, dtype=np.bool_)
    fixed_idx = np.empty(cap, dtype=np.intp)
    lo_idx = np.empty(cap, dtype=np.intp)
    edge = np.empty(cap, dtype=np.int32)
    offsets = [0]
    count = 0
    for sweep in range(2):
        for c_i in range(cell_rows.size):
            ci, cj = int(cell_rows[c_i]), int(cell_cols[c_i])
            if sweep == 0 and 0 < ci < n - 1 and 0 < cj < n - 1:
                continue  # open lines start in the cells along the seams
            key = keys[ci, cj] & 31
            all_used = 3 * _MARCH_USED if (key & 15) == 5 or (key & 15) == 10 else _MARCH_USED
            if keys[ci, cj] & all_used == all_used:
                continue  # every segment of the cell traced already (most cells in sweep 1)
            for q in range(4):
                side = int(_MARCH_ORDER[key, q])
                if side < 0:
                    break
                if sweep == 0:
                    # open lines start at the seams: the grid's outer edges
                    if not ((side == 0 and ci == 0) or (side == 2 and ci == n - 1) or (side == 3 and cj == 0)
                            or (side == 1 and cj == n - 1)):  # fmt: skip
                        continue
                elif (side == 0 and ci > 0) or (side == 3 and cj > 0):
                    continue  # met first in the cell below / to the left
                if keys[ci, cj] & (_MARCH_USED << _MARCH_SEGMENT[key, side]):
                    continue
                first, fi, lo, e0 = _side_edge(n, ci, cj, side)
                moving_first[count], fixed_idx[count], lo_idx[count], edge[count] = first, fi, lo, e0
                count += 1
                i, j, s = ci, cj, side
                while True:
                    kk = keys[i, j] & 31
                    keys[i, j] |= _MARCH_USED << _MARCH_SEGMENT[kk, s]
                    out = int(_MARCH_PARTNER[kk, s])
                    ni, nj, s_in = i + _SIDE_DI[out], j + _SIDE_DJ[out], _SIDE_OPPOSITE[out]
                    inside = 0 <= ni < n and 0 <= nj < n
                    first, fi, lo, e = _side_edge(n, i, j, out)
                    if inside and keys[ni, nj] & (_MARCH_USED << _MARCH_SEGMENT[keys[ni, nj] & 31, s_in]):
                        if e == e0:  # a closed line repeats its first vertex
                            moving_first[count], fixed_idx[count], lo_idx[count], edge[count] = first, fi, lo, e
                            count += 1
                        break
                    moving_first[count], fixed_idx[count], lo_idx[count], edge[count] = first, fi, lo, e
                    count += 1
                    if not inside:
                        break
                    i, j, s = ni, nj, s_in
                offsets.append(count)
    m = count
    moving_first = moving_first[:m].copy()
    fixed_idx = fixed_idx[:m].copy()
    lo_idx = lo_idx[:m].copy()
    u = np.empty(m)
    res = np.zeros(m)
    keep = np.zeros(m, dtype=np.bool_)
    source = np.arange(m)
    done = np.zeros(m, dtype=np.bool_)
    # edge -> its (last) vertex; entries for other edges are garbage, told apart by `edge`
    vertex_of_edge = np.empty(2 * n_h, dtype=np.int32)
    for v in range(m):
        vertex_of_edge[edge[v]] = v
    # The fields are exactly symmetric or antisymmetric under the finger swap (s1, s2) ->
    # (s2, s1), and regula falsi is invariant under f -> -f: the vertex on the mirror edge has
    # the very same root. So vertices above the diagonal are refined, those below copy theirs.
    below = np.empty(m, dtype=np.intp)  # the second sweep visits only these
    n_below = 0
    for sweep in range(2):
        for q in range(m if sweep == 0 else n_below):
            v = q if sweep == 0 else below[q]
            first = moving_first[v]
            fi = fixed_idx[v]
            lo = lo_idx[v]
            f = fi if fi < n else 0
            lo1 = lo + 1 if lo + 1 < n else 0
            if first:  # column fi fixed (finger 2), finger 1 moves
                zlo, zhi = float(z[lo, f]), float(z[lo1, f])
                flo, fhi = feasible[lo, f], feasible[lo1, f]
                mirror = fi * n + lo
            else:  # row fi fixed (finger 1), finger 2 moves
                zlo, zhi = float(z[f, lo]), float(z[f, lo1])
                flo, fhi = feasible[f, lo], feasible[f, lo1]
                mirror = n_h + lo * (n + 1) + fi
            t = zlo / (zlo - zhi) if zlo != zhi else 0.5
            above = (lo + t > fi) != first  # s2 > s1
            if sweep == 0:
                if not above:
                    below[n_below] = v
                    n_below += 1
                    continue
            else:
                w = vertex_of_edge[mirror]
                if 0 <= w < m and edge[w] == mirror and done[w]:
                    u[v], res[v], keep[v], source[v] = u[w], res[w], keep[w], source[w]
                    done[v] = True
                    continue
            done[v] = True
            u_lo = float(u_nodes[lo])
            u_hi = float(u_nodes[lo + 1] if lo + 1 < n else 1.0 + u_nodes[0])
            u[v] = u_lo if abs(zlo) <= abs(zhi) else u_hi
            gap = abs(lo + t - fi)
            if gap >= n:  # gap % n (exact: n <= gap < 2n), without the slow float modulo
                gap -= n
            gap = min(gap, n - gap)
            if not (flo or fhi) or gap <= band - 1.0:
                continue
            fx, fy = float(node_frame[f, 0]), float(node_frame[f, 1])
            ftx, fty, fk = float(node_frame[f, 2]), float(node_frame[f, 3]), float(node_frame[f, 4])
            guess = math.nan
            slope = math.nan
            if zlo != 0 and zhi != 0 and (zlo > 0) != (zhi > 0):
                # the grid's cubic through the edge and its two neighbours along the same line
                lm = lo - 1 if lo > 0 else n - 1
                lp = lo + 2 if lo + 2 < n else lo + 2 - n
                u_m = float(u_nodes[lm]) - (1.0 if lo == 0 else 0.0)
                u_p = float(u_nodes[lp]) + (1.0 if lo + 2 >= n else 0.0)
                if first:
                    zm, zp = float(z[lm, f]), float(z[lp, f])
                else:
                    zm, zp = float(z[f, lm]), float(z[f, lp])
                guess, slope = _cubic_root(zm, zlo, zhi, zp, u_m, u_lo, u_hi, u_p)
            if math.isfinite(guess):
                u[v], res[v], keep[v] = _refine_from_guess(
                    pieces, fid, first, u_lo, u_hi, zlo, zhi, guess, slope,
                    fx, fy, ftx, fty, fk,
                )  # fmt: skip
            else:
                u[v], res[v], keep[v] = _refine_on_edge(
                    pieces, fid, first, u_lo, u_hi, zlo, zhi,
                    fx, fy, ftx, fty, fk,
                )  # fmt: skip
    return (np.array(offsets, dtype=np.intp), moving_first, fixed_idx, lo_idx, u, res, keep, source)


@njit(cache=True, error_model="numpy")
def assemble_curve(
    offsets: NDArray[np.intp], moving_first: NDArray[np.bool_], fixed_idx: NDArray[np.intp], lo_idx: NDArray[np.intp],
    u_root: FloatArray, residual: FloatArray, keep: NDArray[np.bool_], source: NDArray[np.intp],
    s_nodes: FloatArray, perimeter: float, band: float,
    pieces: FloatArray, nq: int, cum: FloatArray, gl_x: FloatArray, gl_w: FloatArray,
) -> tuple[FloatArray, NDArray[np.intp], NDArray[np.intp], float]:  # fmt: skip
    """The output of :func:`zero_set_lines` as arc-length points and kept runs.

    Each kept root's arc length is computed once (mirror vertices share it; about half the
    roots are infeasible or unrefined, and their points are left undefined); a root at the
    top of a bracket on the seam keeps s = L, not 0. Vertices closer than ``band`` (arc length) to the
    diagonal are dropped. Returns points (m, 2) = (s1, s2), the start and end (exclusive) of
    every run of at least two kept vertices within a polyline, and the largest kept residual.
    """
    m = u_root.size
    n = s_nodes.size
    s_move = np.full(m, np.nan)
    for v in range(m):
        if source[v] == v and keep[v]:
            s_move[v] = _arc_length_one(pieces, nq, cum, gl_x, gl_w, u_root[v])
    points = np.empty((m, 2))
    kept = keep.copy()
    worst = 0.0
    for v in range(m):
        sm = s_move[source[v]]
        lo = lo_idx[v]
        if u_root[v] >= 1.0:
            sm = perimeter
        elif lo == n - 1 and sm < s_nodes[lo]:
            sm += perimeter
        fi = fixed_idx[v]
        sf = s_nodes[fi] if fi < n else perimeter
        s1, s2 = (sm, sf) if moving_first[v] else (sf, sm)
        gap = abs(s1 - s2)
        gap = min(gap, perimeter - gap)
        if gap <= band:
            kept[v] = False
        if kept[v] and residual[v] > worst:
            worst = residual[v]
        points[v, 0] = s1
        points[v, 1] = s2
    starts = []
    ends = []
    for line in range(offsets.size - 1):
        v = offsets[line]
        stop = offsets[line + 1]
        while v < stop:
            if not kept[v]:
                v += 1
                continue
            a = v
            while v < stop and kept[v]:
                v += 1
            if v - a >= 2:
                starts.append(a)
                ends.append(v)
    return points, np.array(starts, dtype=np.intp), np.array(ends, dtype=np.intp), worst


@njit(cache=True, inline="always", error_model="numpy")
def _two_fields(
    fa: int, fb: int, r1x: float, r1y: float, t1x: float, t1y: float, k1: float,
    r2x: float, r2y: float, t2x: float, t2y: float, k2: float,
) -> tuple[float, float]:  # fmt: skip
    cb1, sb1, cb2, sb2, ell, a1, a2, cn = _pair(r1x, r1y, t1x, t1y, k1, r2x, r2y, t2x, t2y, k2)
    return (
        _field(fa, cb1, sb1, cb2, sb2, ell, a1, a2, cn, k1, k2),
        _field(fb, cb1, sb1, cb2, sb2, ell, a1, a2, cn, k1, k2),
    )


@njit(cache=True, inline="always", error_model="numpy")
def _near_on_torus(p: float, q: float, a: float, b: float, tol: float) -> bool:
    """(p, q) within ``tol`` of (a, b) in each coordinate, mod 1 (``x - floor(x)`` is the
    exact ``x % 1`` of a non-negative x, without the slow float modulo)."""
    dp = abs(p - a)
    dp -= math.floor(dp)
    dq = abs(q - b)
    dq -= math.floor(dq)
    return min(dp, 1.0 - dp) < tol and min(dq, 1.0 - dq) < tol


@njit(cache=True, error_model="numpy")
def newton(
    pieces: FloatArray, system: int, u1: FloatArray, u2: FloatArray, max_step: float, iterations: int,
    parent1: FloatArray, parent2: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray]:  # fmt: skip
    """2-D Newton on a seed system (forward-difference Jacobian, capped steps).

    Each finger's frame is evaluated once per offset (centre, +h) and shared by both fields
    and all Jacobian entries: 4 spline evaluations per step. With h = 1.5e-8 ≈ √ε the
    Jacobian is good to ~1e-8, which leaves Newton quadratic down to the 1e-14 residuals.

    ``parent1``, ``parent2`` (m,) or empty: a known root per start; a start whose iterate comes
    within 1e-7 of its parent (closer than roots are told apart) is abandoned with residual
    inf, as it brings nothing new.
    """
    check_parent = parent1.size == u1.size
    fa = 3 if system == 0 else (0 if system == 1 else 1)
    fb = 4 if system == 0 else 2
    h = 1.5e-8
    m = u1.size
    x1 = u1.copy()
    x2 = u2.copy()
    res = np.empty(m)
    for i in range(m):
        p, q = x1[i], x2[i]
        # the fields at (p, q) are known when the loop stops on a small residual
        f0 = g0 = math.nan
        evaluated = False
        for _ in range(iterations):
            r1x, r1y, t1x, t1y, k1 = _frame(pieces, p)
            r2x, r2y, t2x, t2y, k2 = _frame(pieces, q)
            f0, g0 = _two_fields(fa, fb, r1x, r1y, t1x, t1y, k1, r2x, r2y, t2x, t2y, k2)
            evaluated = True
            if max(abs(f0), abs(g0)) < 1e-14:
                break
            px, py, ptx, pty, pk = _frame(pieces, p + h)
            fp, gp = _two_fields(fa, fb, px, py, ptx, pty, pk, r2x, r2y, t2x, t2y, k2)
            j11 = (fp - f0) / h
            j21 = (gp - g0) / h
            px, py, ptx, pty, pk = _frame(pieces, q + h)
            fp, gp = _two_fields(fa, fb, r1x, r1y, t1x, t1y, k1, px, py, ptx, pty, pk)
            j12 = (fp - f0) / h
            j22 = (gp - g0) / h
            det = j11 * j22 - j12 * j21
            if det == 0 or not math.isfinite(det):
                break
            d1 = -(j22 * f0 - j12 * g0) / det
            d2 = -(-j21 * f0 + j11 * g0) / det
            norm = math.sqrt(d1 * d1 + d2 * d2)
            if norm > max_step:
                d1 *= max_step / norm
                d2 *= max_step / norm
            p += d1
            q += d2
            evaluated = False
            if norm < 1e-13:
                break
            if check_parent and _near_on_torus(p, q, parent1[i], parent2[i], 1e-7):
                break
        if check_parent and _near_on_torus(p, q, parent1[i], parent2[i], 1e-7):
            x1[i] = p - math.floor(p)
            x2[i] = q - math.floor(q)
            res[i] = math.inf
            continue
        if not evaluated:
            r1x, r1y, t1x, t1y, k1 = _frame(pieces, p)
            r2x, r2y, t2x, t2y, k2 = _frame(pieces, q)
            f0, g0 = _two_fields(fa, fb, r1x, r1y, t1x, t1y, k1, r2x, r2y, t2x, t2y, k2)
        x1[i] = p - math.floor(p)
        x2[i] = q - math.floor(q)
        res[i] = max(abs(f0), abs(g0))
    return x1, x2, res


@njit(cache=True, error_model="numpy")
def system_jacobians(pieces: FloatArray, system: int, u1: FloatArray, u2: FloatArray) -> FloatArray:
    """Central-difference Jacobian (h = 1e-7 in u) of a seed system at each pair, (m, 2, 2):
    rows are the system's two fields, columns ∂/∂u1 and ∂/∂u2 (as in :func:`newton`)."""
    fa = 3 if system == 0 else (0 if system == 1 else 1)
    fb = 4 if system == 0 else 2
    h = 1e-7
    m = u1.size
    out = np.empty((m, 2, 2))
    for i in range(m):
        p, q = u1[i], u2[i]
        r1x, r1y, t1x, t1y, k1 = _frame(pieces, p)
        r2x, r2y, t2x, t2y, k2 = _frame(pieces, q)
        px, py, ptx, pty, pk = _frame(pieces, p + h)
        mx, my, mtx, mty, mk = _frame(pieces, p - h)
        fp, gp = _two_fields(fa, fb, px, py, ptx, pty, pk, r2x, r2y, t2x, t2y, k2)
        fm, gm = _two_fields(fa, fb, mx, my, mtx, mty, mk, r2x, r2y, t2x, t2y, k2)
        out[i, 0, 0] = (fp - fm) / (2 * h)
        out[i, 1, 0] = (gp - gm) / (2 * h)
        px, py, ptx, pty, pk = _frame(pieces, q + h)
        mx, my, mtx, mty, mk = _frame(pieces, q - h)
        fp, gp = _two_fields(fa, fb, r1x, r1y, t1x, t1y, k1, px, py, ptx, pty, pk)
        fm, gm = _two_fields(fa, fb, r1x, r1y, t1x, t1y, k1, mx, my, mtx, mty, mk)
        out[i, 0, 1] = (fp - fm) / (2 * h)
        out[i, 1, 1] = (gp - gm) / (2 * h)
    return out


@njit(cache=True, error_model="numpy")
def fold_partner_starts(
    pieces: FloatArray, system: int, u1: FloatArray, u2: FloatArray, step: float
) -> tuple[FloatArray, FloatArray, NDArray[np.intp]]:
    """Extra Newton starts near roots ``(u1, u2)`` (m,) of a seed system where a second, close
    root may hide; see ``seeds._fold_partner_starts`` for the model. Returns the starts
    (p1, p2) and the index of the root each comes from: the fold starts for the offsets in
    turn (each over all roots), then the knot mirrors in u1, in u2, and in both.
    """
    n = pieces.shape[0]
    m = u1.size
    fa = 3 if system == 0 else (0 if system == 1 else 1)
    fb = 4 if system == 0 else 2
    sing, null, left = svd_2x2(system_jacobians(pieces, system, u1, u2))  # σ_min's vectors
    hv = 1e-4
    t_star = np.empty(m)
    f = np.empty(3)  # the two fields at the root and at ±hv along v
    g = np.empty(3)
    for i in range(m):
        for q, t in enumerate((0.0, hv, -hv)):
            a = u1[i] + t * null[i, 0] if q > 0 else u1[i]
            b = u2[i] + t * null[i, 1] if q > 0 else u2[i]
            r1x, r1y, t1x, t1y, k1 = _frame(pieces, a)
            r2x, r2y, t2x, t2y, k2 = _frame(pieces, b)
            f[q], g[q] = _two_fields(fa, fb, r1x, r1y, t1x, t1y, k1, r2x, r2y, t2x, t2y, k2)
        # F(x + t v) ≈ t σ w + t²/2 F_vv along the null direction v
        curv = left[i, 0] * ((f[1] + f[2] - 2 * f[0]) / hv**2) + left[i, 1] * ((g[1] + g[2] - 2 * g[0]) / hv**2)
        ts = -2.0 * sing[i, 1] / curv if abs(curv) > 0 else np.inf
        t_star[i] = ts if abs(ts) < 4 * step else 0.0
    offsets = (-step, step, 0.0, 0.0, 0.0)
    multiples = (0.0, 0.0, 0.6, 1.0, 1.5)
    near1 = np.empty(m, dtype=np.bool_)
    near2 = np.empty(m, dtype=np.bool_)
    mirror1 = np.empty(m)
    mirror2 = np.empty(m)
    for i in range(m):
        k1 = round(u1[i] * n) / n  # the nearest joint between pieces
        k2 = round(u2[i] * n) / n
        near1[i] = abs(u1[i] - k1) < 2 * step
        near2[i] = abs(u2[i] - k2) < 2 * step
        mirror1[i] = 2 * k1 - u1[i] if near1[i] else u1[i]
        mirror2[i] = 2 * k2 - u2[i] if near2[i] else u2[i]
    cap = 5 * m + 3 * m
    p1 = np.empty(cap)
    p2 = np.empty(cap)
    parent = np.empty(cap, dtype=np.intp)
    count = 0
    for q in range(5):
        for i in range(m):
            t = offsets[q] + multiples[q] * t_star[i]
            if t != 0:
                p1[count], p2[count], parent[count] = u1[i] + t * null[i, 0], u2[i] + t * null[i, 1], i
                count += 1
    for which in range(3):
        for i in range(m):
            if which == 0 and near1[i]:
                p1[count], p2[count] = mirror1[i], u2[i]
            elif which == 1 and near2[i]:
                p1[count], p2[count] = u1[i], mirror2[i]
            elif which == 2 and near1[i] and near2[i]:
                p1[count], p2[count] = mirror1[i], mirror2[i]
            else:
                continue
            parent[count] = i
            count += 1
    return p1[:count].copy(), p2[:count].copy(), parent[:count].copy()


@njit(cache=True, error_model="numpy")
def svd_2x2(jac: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Singular values (σ_max, σ_min) and the singular vectors of σ_min (right v, left w, with
    J v = σ_min w) of each 2 × 2 matrix, shapes (m, 2) each.

    Closed form: v_max from the angle of JᵀJ's principal axis, σ_min = |det J| / σ_max (no
    cancellation), w ⟂ J v_max. Signs are arbitrary but consistent (J v = σ w).
    """
    m = jac.shape[0]
    sig = np.empty((m, 2))
    vmin = np.empty((m, 2))
    wmin = np.empty((m, 2))
    for i in range(m):
        a, b, c, d = jac[i, 0, 0], jac[i, 0, 1], jac[i, 1, 0], jac[i, 1, 1]
        # JᵀJ = [[p, q], [q, r]]
        p = a * a + c * c
        q = a * b + c * d
        r = b * b + d * d
        theta = 0.5 * math.atan2(2.0 * q, p - r)
        ct, st = math.cos(theta), math.sin(theta)
        # J v_max and its length σ_max
        jx, jy = a * ct + b * st, c * ct + d * st
        smax = math.sqrt(jx * jx + jy * jy)
        smin = abs(a * d - b * c) / smax if smax > 0 else 0.0
        vx, vy = -st, ct
        if smax > 0:
            wx, wy = -jy / smax, jx / smax  # ⟂ the left vector of σ_max
        else:
            wx, wy = 1.0, 0.0
        # orient w so that J v = σ_min w (J v is parallel to w)
        if (a * vx + b * vy) * wx + (c * vx + d * vy) * wy < 0:
            wx, wy = -wx, -wy
        sig[i, 0], sig[i, 1] = smax, smin
        vmin[i, 0], vmin[i, 1] = vx, vy
        wmin[i, 0], wmin[i, 1] = wx, wy
    return sig, vmin, wmin


@njit(cache=True, error_model="numpy")
def grasp_readouts(pieces: FloatArray, u1: FloatArray, u2: FloatArray) -> tuple[FloatArray, FloatArray]:
    """What ``grasp.evaluate_grasps`` reports, in one pass: per finger (m, 2, 7) rows
    (rx, ry, nx, ny, κ, cx, cy), c the osculating centre r - n / κ (NaN where κ = 0), and
    per grasp (m, 10) rows (l, α1, α2, S, feasible, J11, J12, J21, J22, det J), with the
    formulas of ``grasp.pair_fields`` and ``PairFields``."""
    m = u1.size
    fingers = np.empty((m, 2, 7))
    pairs = np.empty((m, 10))
    for i in range(m):
        r1x, r1y, t1x, t1y, k1 = _frame(pieces, u1[i])
        r2x, r2y, t2x, t2y, k2 = _frame(pieces, u2[i])
        cb1, sb1, cb2, sb2, ell, a1, a2, _ = _pair(r1x, r1y, t1x, t1y, k1, r2x, r2y, t2x, t2y, k2)
        for f, (rx, ry, tx, ty, kap) in enumerate(((r1x, r1y, t1x, t1y, k1), (r2x, r2y, t2x, t2y, k2))):
            nx, ny = ty, -tx
            fingers[i, f, 0] = rx
            fingers[i, f, 1] = ry
            fingers[i, f, 2] = nx
            fingers[i, f, 3] = ny
            fingers[i, f, 4] = kap
            fingers[i, f, 5] = rx - nx / kap if kap != 0 else math.nan
            fingers[i, f, 6] = ry - ny / kap if kap != 0 else math.nan
        feasible = _feasible(cb1, cb2, ell)
        j11 = -a1 / ell - k1
        j12 = a2 / ell
        j21 = a1 / ell
        j22 = -a2 / ell + k2
        pairs[i, 0] = ell
        pairs[i, 1] = math.atan2(sb1, cb1)
        pairs[i, 2] = -math.atan2(sb2, cb2)
        pairs[i, 3] = _friction(cb1, sb1, cb2, sb2, ell)
        pairs[i, 4] = 1.0 if feasible else 0.0
        pairs[i, 5] = j11
        pairs[i, 6] = j12
        pairs[i, 7] = j21
        pairs[i, 8] = j22
        pairs[i, 9] = j11 * j22 - j12 * j21
    return fingers, pairs


@njit(cache=True, error_model="numpy")
def pair_fields_at(pieces: FloatArray, u1: FloatArray, u2: FloatArray) -> FloatArray:
    """``grasp.pair_fields`` at parameter pairs: (11, m) rows cos β1, sin β1, cos β2, sin β2,
    l, a1, a2, κ1, κ2, n1 × n2, n1 · n2."""
    m = u1.size
    out = np.empty((11, m))
    for i in range(m):
        r1x, r1y, t1x, t1y, k1 = _frame(pieces, u1[i])
        r2x, r2y, t2x, t2y, k2 = _frame(pieces, u2[i])
        cb1, sb1, cb2, sb2, ell, a1, a2, cn = _pair(r1x, r1y, t1x, t1y, k1, r2x, r2y, t2x, t2y, k2)
        out[0, i] = cb1
        out[1, i] = sb1
        out[2, i] = cb2
        out[3, i] = sb2
        out[4, i] = ell
        out[5, i] = a1
        out[6, i] = a2
        out[7, i] = k1
        out[8, i] = k2
        out[9, i] = cn
        # n_i = (t_iy, -t_ix)
        out[10, i] = t1y * t2y + t1x * t2x
    return out


@njit(cache=True, inline="always", error_model="numpy")
def _bilinear(f: FloatArray, i: int, i1: int, j: int, j1: int) -> tuple[float, float, float]:
    """Mean and the two slopes of ``f`` over cell (i, j) (x along axis 0, y along axis 1)."""
    a, b, c, d = f[i, j], f[i1, j], f[i, j1], f[i1, j1]
    return 0.25 * (a + b + c + d), 0.5 * (b + d - a - c), 0.5 * (c + d - a - b)


@njit(cache=True, inline="always", error_model="numpy")
def _cell_root(f0: float, fx: float, fy: float, g0: float, gx: float, gy: float) -> tuple[float, float]:
    """Root of the linearised pair in cell units if it lies within one cell of the cell's
    middle, else (nan, nan) (also where the pair is singular).

    Most cells are far from a root: their offsets ``|num / det| >= 1`` are told by products
    alone (with a margin for rounding), and only the rest pay the two divisions.
    """
    det = fx * gy - fy * gx
    num_x = gy * f0 - fy * g0
    num_y = -gx * f0 + fx * g0
    bound = 1.000001 * abs(det)
    if not (abs(num_x) < bound and abs(num_y) < bound) or det == 0 or not math.isfinite(det):
        return math.nan, math.nan
    x, y = 0.5 - num_x / det, 0.5 - num_y / det
    if -0.5 < x < 1.5 and -0.5 < y < 1.5:
        return x, y
    return math.nan, math.nan


@njit(cache=True, error_model="numpy")
def seed_cell_predictions(
    sin_b1: FloatArray, sin_b2: FloatArray, sym: FloatArray, anti: FloatArray, crit: FloatArray,
    friction: FloatArray, band: int, type2_s_max: float,
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.intp], FloatArray, FloatArray]:  # fmt: skip
    """Cells whose linearised seed system has its root within one cell of them, for the
    three systems in one scan (type 1: sin β1, sin β2; 2s: symmetry, critical; 2a:
    anti-symmetry, critical), the critical fit shared.

    Only cells with finger 2 ahead of finger 1 by more than ``band`` and at most n/2 + 1
    cells (S is symmetric) and with a feasible corner (finite S); for the type 2 systems a
    corner must also have ``S <= type2_s_max``. Returns system ids (0, 1, 2), cell rows,
    columns and the predicted root in cell units (x along axis 0, y along axis 1).
    """
    n = sym.shape[0]
    systems = []
    rows = []
    cols = []
    xs = []
    ys = []
    for i in range(n):
        i1 = i + 1 if i + 1 < n else 0
        for ahead in range(band + 1, min(n // 2 + 2, n)):
            j = i + ahead
            if j >= n:
                j -= n
            j1 = j + 1 if j + 1 < n else 0
            corner_s = min(min(friction[i, j], friction[i1, j]), min(friction[i, j1], friction[i1, j1]))
            if not corner_s < np.inf:
                continue
            f0, fx, fy = _bilinear(sin_b1, i, i1, j, j1)
            g0, gx, gy = _bilinear(sin_b2, i, i1, j, j1)
            x, y = _cell_root(f0, fx, fy, g0, gx, gy)
            if x == x:
                systems.append(0)
                rows.append(i)
                cols.append(j)
                xs.append(x)
                ys.append(y)
            if not corner_s <= type2_s_max:
                continue
            c0, cx, cy = _bilinear(crit, i, i1, j, j1)
            for system in range(1, 3):
                if system == 1:
                    f0, fx, fy = _bilinear(sym, i, i1, j, j1)
                else:
                    f0, fx, fy = _bilinear(anti, i, i1, j, j1)
                x, y = _cell_root(f0, fx, fy, c0, cx, cy)
                if x == x:
                    systems.append(system)
                    rows.append(i)
                    cols.append(j)
                    xs.append(x)
                    ys.append(y)
    return (
        np.array(systems, dtype=np.intp), np.array(rows, dtype=np.intp), np.array(cols, dtype=np.intp),
        np.array(xs), np.array(ys),
    )  # fmt: skip


@njit(cache=True, error_model="numpy")
def support_newton(
    pieces: FloatArray, e: FloatArray, starts: FloatArray, du: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Newton on e · r'(u) = 0 from each start, kept within ``du`` of it (a maximum needs
    e · r'' < 0; elsewhere step by ``du`` uphill). ``e`` (m, 2), ``starts`` (m,); returns u and
    e · r(u), both (m,), and r(u) (m, 2)."""
    n_pieces = pieces.shape[0]
    m = starts.size
    u_out = np.empty(m)
    h_out = np.empty(m)
    p_out = np.empty((m, 2))
    for i in range(m):
        ex, ey = e[i, 0], e[i, 1]
        u = starts[i]
        for _ in range(30):
            j, t = _locate(n_pieces, u)
            _, _, a2, a3, a4, a5 = _piece_derivs(pieces, j, t, n_pieces)
            g = ex * a2 + ey * a3
            dg = ex * a4 + ey * a5
            step = -g / dg if dg < 0 else (du if g > 0 else (-du if g < 0 else 0.0))
            u_new = min(max(u + step, starts[i] - du), starts[i] + du)
            moved = abs(u_new - u)
            u = u_new
            if moved < 1e-15:
                break
        rx, ry, _, _, _ = _frame(pieces, u)
        u_out[i] = u
        h_out[i] = ex * rx + ey * ry
        p_out[i, 0] = rx
        p_out[i, 1] = ry
    return u_out, h_out, p_out


@njit(cache=True, error_model="numpy")
def distinct_pairs(type_id: NDArray[np.intp], lo: FloatArray, hi: FloatArray, order: NDArray[np.intp],
                   tol: float) -> NDArray[np.bool_]:  # fmt: skip
    """Which unordered pairs to keep: taken in ``order``, a pair is dropped if one already
    kept of its type matches it within ``tol`` on the unit torus, as (lo, hi) or swapped."""
    m = lo.size
    keep = np.zeros(m, dtype=np.bool_)
    kept = np.empty(m, dtype=np.intp)
    n_kept = 0
    for oi in range(m):
        i = order[oi]
        duplicate = False
        for q in range(n_kept):
            k = kept[q]
            if type_id[k] != type_id[i]:
                continue
            a, b, c, d = float(lo[i]), float(hi[i]), float(lo[k]), float(hi[k])
            if _near_on_torus(a, b, c, d, tol) or _near_on_torus(a, b, d, c, tol):
                duplicate = True
                break
        if not duplicate:
            keep[i] = True
            kept[n_kept] = i
            n_kept += 1
    return keep


@njit(cache=True, inline="always", error_model="numpy")
def _arc_length_one(
    pieces: FloatArray, nq: int, cum: FloatArray, gl_x: FloatArray, gl_w: FloatArray, u: float
) -> float:
    uu = u - math.floor(u)
    idx = int(uu * nq)
    if idx > nq - 1:
        idx = nq - 1
    start = idx / nq
    w = uu - start
    sp = _constant_speed(pieces, (idx * pieces.shape[0]) // nq)
    if sp >= 0:  # arcs and lines: exact
        return cum[idx] + sp * w
    acc = 0.0
    for g in range(gl_x.size):
        acc += gl_w[g] * _speed(pieces, start + 0.5 * w * (gl_x[g] + 1.0))
    return cum[idx] + 0.5 * w * acc


@njit(cache=True, error_model="numpy")
def subinterval_lengths(pieces: FloatArray, nq: int, gl_x: FloatArray, gl_w: FloatArray) -> FloatArray:
    """Arc length of each of ``nq`` equal sub-intervals of u in [0, 1] (``nq`` a multiple of
    the piece count): exact on arcs and lines, Gauss-Legendre elsewhere."""
    out = np.empty(nq)
    w = 1.0 / nq
    m = pieces.shape[0]
    for i in range(nq):
        start = i * w
        sp = _constant_speed(pieces, (i * m) // nq)
        if sp >= 0:
            out[i] = sp * w
            continue
        acc = 0.0
        for g in range(gl_x.size):
            acc += gl_w[g] * _speed(pieces, start + 0.5 * w * (gl_x[g] + 1.0))
        out[i] = 0.5 * w * acc
    return out


@njit(cache=True, error_model="numpy")
def curve_frames(pieces: FloatArray, u: FloatArray) -> FloatArray:
    """(m, 6) rows rx, ry, tx, ty, κ, |dr/du| at parameters u."""
    m = u.size
    out = np.empty((m, 6))
    for i in range(m):
        rx, ry, tx, ty, kap, sp = _frame_and_speed(pieces, u[i])
        out[i, 0] = rx
        out[i, 1] = ry
        out[i, 2] = tx
        out[i, 3] = ty
        out[i, 4] = kap
        out[i, 5] = sp
    return out


@njit(cache=True, error_model="numpy")
def arc_length(
    pieces: FloatArray, nq: int, cum: FloatArray, gl_x: FloatArray, gl_w: FloatArray, u: FloatArray
) -> FloatArray:
    """s(u) from the arc table (``nq`` equal sub-intervals in u, cumulative lengths ``cum``)."""
    m = u.size
    out = np.empty(m)
    for i in range(m):
        out[i] = _arc_length_one(pieces, nq, cum, gl_x, gl_w, u[i])
    return out


@njit(cache=True, error_model="numpy")
def param_of_arc_length(
    pieces: FloatArray, nq: int, cum: FloatArray, gl_x: FloatArray, gl_w: FloatArray, s: FloatArray
) -> FloatArray:
    """u(s) for s in [0, L): the arc table's linear guess, then Newton on s(u) - s per point
    (to |step| < 1e-15, at most 12 steps), u kept in [0, 1)."""
    m = s.size
    out = np.empty(m)
    top = np.nextafter(1.0, 0.0)
    for i in range(m):
        target = s[i]
        idx = np.searchsorted(cum, target, side="right") - 1
        if idx < 0:
            idx = 0
        if idx > nq - 1:
            idx = nq - 1
        span = cum[idx + 1] - cum[idx]
        u = (idx + ((target - cum[idx]) / span if span > 0 else 0.0)) / nq
        for _ in range(12):
            step = (_arc_length_one(pieces, nq, cum, gl_x, gl_w, u) - target) / _speed(pieces, u)
            u = min(max(u - step, 0.0), top)
            if abs(step) < 1e-15:
                break
        out[i] = u
    return out


@njit(cache=True, inline="always", error_model="numpy")
def _abs_alpha1(pieces: FloatArray, u1: float, u2: float) -> float:
    r1x, r1y, t1x, t1y, k1 = _frame(pieces, u1)
    r2x, r2y, t2x, t2y, k2 = _frame(pieces, u2)
    cb1, sb1, _, _, _, _, _, _ = _pair(r1x, r1y, t1x, t1y, k1, r2x, r2y, t2x, t2y, k2)
    return abs(math.atan2(sb1, cb1))


@njit(cache=True, inline="always", error_model="numpy")
def _field_and_gradient(pieces: FloatArray, fid: int, x: float, y: float, hd: float) -> tuple[float, float, float]:
    """Field ``fid`` at (x, y) and its central-difference gradient, each finger's frame
    evaluated once per offset (6 spline evaluations, not 10)."""
    r1x, r1y, t1x, t1y, k1 = _frame(pieces, x)
    r2x, r2y, t2x, t2y, k2 = _frame(pieces, y)
    f = _field_from(fid, r1x, r1y, t1x, t1y, k1, r2x, r2y, t2x, t2y, k2)
    px, py, ptx, pty, pk = _frame(pieces, x + hd)
    mx, my, mtx, mty, mk = _frame(pieces, x - hd)
    fx = (
        _field_from(fid, px, py, ptx, pty, pk, r2x, r2y, t2x, t2y, k2)
        - _field_from(fid, mx, my, mtx, mty, mk, r2x, r2y, t2x, t2y, k2)
    ) / (2 * hd)
    px, py, ptx, pty, pk = _frame(pieces, y + hd)
    mx, my, mtx, mty, mk = _frame(pieces, y - hd)
    fy = (
        _field_from(fid, r1x, r1y, t1x, t1y, k1, px, py, ptx, pty, pk)
        - _field_from(fid, r1x, r1y, t1x, t1y, k1, mx, my, mtx, mty, mk)
    ) / (2 * hd)
    return f, fx, fy


@njit(cache=True, inline="always", error_model="numpy")
def _field_from(
    fid: int, r1x: float, r1y: float, t1x: float, t1y: float, k1: float,
    r2x: float, r2y: float, t2x: float, t2y: float, k2: float,
) -> float:  # fmt: skip
    cb1, sb1, cb2, sb2, ell, a1, a2, cn = _pair(r1x, r1y, t1x, t1y, k1, r2x, r2y, t2x, t2y, k2)
    return _field(fid, cb1, sb1, cb2, sb2, ell, a1, a2, cn, k1, k2)


@njit(cache=True, error_model="numpy")
def ridge_second_difference(
    pieces: FloatArray, fid: int, u1: FloatArray, u2: FloatArray, steps: FloatArray
) -> FloatArray:
    """Second difference of |α1| along the ridge ``field fid = 0`` through each (u1, u2).

    Points ``±h`` along the ridge tangent are projected back onto the ridge (Newton along
    the field gradient, central differences); one row per point, one column per step h.
    """
    m = u1.size
    out = np.empty((m, steps.size))
    hd = 1e-7
    for i in range(m):
        p, q = u1[i], u2[i]
        _, gx, gy = _field_and_gradient(pieces, fid, p, q, hd)
        gn = math.sqrt(gx * gx + gy * gy)
        tx, ty = -gy / gn, gx / gn
        a0 = _abs_alpha1(pieces, p, q)
        for si in range(steps.size):
            total = -2.0 * a0
            for sgn in (1.0, -1.0):
                x = p + sgn * steps[si] * tx
                y = q + sgn * steps[si] * ty
                for _ in range(30):
                    f, fx, fy = _field_and_gradient(pieces, fid, x, y, hd)
                    if abs(f) < 1e-14:
                        break
                    g2 = fx * fx + fy * fy
                    if g2 == 0:
                        break
                    x -= f * fx / g2
                    y -= f * fy / g2
                total += _abs_alpha1(pieces, x, y)
            out[i, si] = total
    return out


@njit(cache=True, inline="always", error_model="numpy")
def _friction_moved(
    pieces: FloatArray, finger: int, x: float,
    ox: float, oy: float, otx: float, oty: float, ok: float,
) -> float:  # fmt: skip
    """S with finger ``finger`` at parameter x and the other one at the frame (ox, ..., ok)."""
    rx, ry, tx, ty, kap = _frame(pieces, x)
    if finger == 0:
        cb1, sb1, cb2, sb2, ell, _, _, _ = _pair(rx, ry, tx, ty, kap, ox, oy, otx, oty, ok)
    else:
        cb1, sb1, cb2, sb2, ell, _, _, _ = _pair(ox, oy, otx, oty, ok, rx, ry, tx, ty, kap)
    return _friction(cb1, sb1, cb2, sb2, ell)


_SCAN_STRIDE = 4


@njit(cache=True, inline="always", error_model="numpy")
def _reaches(f: float, mu: float, target: float) -> bool:
    """atan(S) - atan(μ) >= 0, without the atan away from μ (atan is monotone)."""
    if f >= mu:
        return True
    if f < mu * (1.0 - 1e-9):
        return False
    return math.atan(f) - target >= 0


@njit(cache=True, error_model="numpy")
def safe_roots(pieces: FloatArray, u1: FloatArray, u2: FloatArray, mu: float, scan: FloatArray) -> FloatArray:
    """For each grasp, finger and side: the first u where S reaches μ with the other finger fixed.

    Scans offsets ``scan`` (fractions of the parameter range, increasing) for the first
    S >= μ, then refines with Illinois on atan S - atan μ (finite where S = inf). Returns
    (m, 2, 2) parameters [[u1-, u1+], [u2-, u2+]]; NaN where S never reaches μ within the scan.
    """
    m = u1.size
    out = np.full((m, 2, 2), np.nan)
    target = math.atan(mu)
    for i in range(m):
        for finger in range(2):
            for side in range(2):
                sign = -1.0 if side == 0 else 1.0
                base = u1[i] if finger == 0 else u2[i]
                other = u2[i] if finger == 0 else u1[i]
                ox, oy, otx, oty, ok = _frame(pieces, other)  # the fixed finger, once
                lo = base
                s_lo = _friction_moved(pieces, finger, base, ox, oy, otx, oty, ok)
                hi = np.nan
                f_hi = 0.0
                # every 4th offset first; at the first that reaches μ, the three skipped
                # before it in order, so that the bracket is the first crossing on the scan
                # (unless S rises above μ and falls back between two coarse offsets)
                q_prev = -1
                q = min(_SCAN_STRIDE - 1, scan.size - 1)
                while q_prev < scan.size - 1:
                    x = base + sign * scan[q]
                    f = _friction_moved(pieces, finger, x, ox, oy, otx, oty, ok)
                    if _reaches(f, mu, target):
                        for qq in range(q_prev + 1, q + 1):
                            xx = base + sign * scan[qq]
                            ff = f if qq == q else _friction_moved(pieces, finger, xx, ox, oy, otx, oty, ok)
                            if _reaches(ff, mu, target):
                                hi, f_hi = xx, math.atan(ff) - target
                                break
                            lo, s_lo = xx, ff
                        break
                    lo, s_lo = x, f
                    q_prev = q
                    q = min(q + _SCAN_STRIDE, scan.size - 1)
                if math.isnan(hi):
                    continue
                a, b, fa, fb = lo, hi, math.atan(s_lo) - target, f_hi
                x = b
                for _ in range(60):
                    if fb == fa:
                        break
                    c = _falsi_point(a, b, fa, fb)
                    f = _friction_moved(pieces, finger, c, ox, oy, otx, oty, ok)
                    fc = math.atan(f) - target
                    x = c
                    a, b, fa, fb = _illinois_update(a, b, fa, fb, c, fc)
                    if abs(fc) <= 1e-15 or abs(b - a) <= 1e-16:
                        break
                out[i, finger, side] = x
    return out
