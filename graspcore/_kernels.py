"""Compiled hot loops (numba): grid fields, curve refinement, Newton, cell predictions.

The formulas are those of :mod:`graspcore.grasp` (``pair_fields``), written per element so
that the spline is evaluated inline; ``tests/graspcore/test_kernels.py`` holds the two
implementations together. Division follows numpy (inf or nan, never ZeroDivisionError).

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
def _segment(n: int, u: float) -> tuple[int, float]:
    """Segment index j and local parameter t in [0, 1] of u (taken mod 1) on n segments."""
    x = (u - math.floor(u)) * n
    j = int(x)
    if j > n - 1:
        j = n - 1
    return j, x - j


@njit(cache=True, inline="always", error_model="numpy")
def _frame(coef: FloatArray, n: int, k: int, u: float) -> tuple[float, float, float, float, float]:
    """(rx, ry, tx, ty, kappa) at parameter u; ``coef`` is (k+1, n, 6) per power."""
    j, t = _segment(n, u)
    a0 = coef[k, j, 0]
    a1 = coef[k, j, 1]
    a2 = coef[k, j, 2]
    a3 = coef[k, j, 3]
    a4 = coef[k, j, 4]
    a5 = coef[k, j, 5]
    for e in range(k - 1, -1, -1):
        a0 = a0 * t + coef[e, j, 0]
        a1 = a1 * t + coef[e, j, 1]
        a2 = a2 * t + coef[e, j, 2]
        a3 = a3 * t + coef[e, j, 3]
        a4 = a4 * t + coef[e, j, 4]
        a5 = a5 * t + coef[e, j, 5]
    sp = math.sqrt(a2 * a2 + a3 * a3)
    kap = (a2 * a5 - a3 * a4) / (sp * sp * sp)
    return a0, a1, a2 / sp, a3 / sp, kap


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
def _field_at(coef: FloatArray, n: int, k: int, fid: int, u1: float, u2: float) -> float:
    r1x, r1y, t1x, t1y, k1 = _frame(coef, n, k, u1)
    r2x, r2y, t2x, t2y, k2 = _frame(coef, n, k, u2)
    cb1, sb1, cb2, sb2, ell, a1, a2, cn = _pair(r1x, r1y, t1x, t1y, k1, r2x, r2y, t2x, t2y, k2)
    return _field(fid, cb1, sb1, cb2, sb2, ell, a1, a2, cn, k1, k2)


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
            if cb1 > 0 and cb2 > 0 and ell > 0:
                fr[i, j] = max(abs(sb1) / cb1, abs(sb2) / cb2)
            else:
                fr[i, j] = np.inf
            sym[i, j] = sb1 * cb2 + cb1 * sb2
            crit[i, j] = -(kap[i] * kap[j] * ell * ell + ell * (a1 * kap[j] - a2 * kap[i]))
            anti[i, j] = cn
            cb1a[i, j] = cb1
            sb1a[i, j] = sb1
    return fr, sym, anti, crit, cb1a, sb1a


@njit(cache=True, inline="always", error_model="numpy")
def _field_moving(
    coef: FloatArray, n: int, k: int, fid: int, first: bool, u: float,
    fx: float, fy: float, ftx: float, fty: float, fk: float,
) -> float:  # fmt: skip
    """Field with one finger at parameter u and the other at a known frame."""
    rx, ry, tx, ty, kap = _frame(coef, n, k, u)
    if first:
        cb1, sb1, cb2, sb2, ell, a1, a2, cn = _pair(rx, ry, tx, ty, kap, fx, fy, ftx, fty, fk)
        return _field(fid, cb1, sb1, cb2, sb2, ell, a1, a2, cn, kap, fk)
    cb1, sb1, cb2, sb2, ell, a1, a2, cn = _pair(fx, fy, ftx, fty, fk, rx, ry, tx, ty, kap)
    return _field(fid, cb1, sb1, cb2, sb2, ell, a1, a2, cn, fk, kap)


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
    coef: FloatArray, n: int, k: int, fid: int, first: bool, lo: float, hi: float, flo: float, fhi: float,
    fx: float, fy: float, ftx: float, fty: float, fk: float,
) -> tuple[float, float, bool]:  # fmt: skip
    """Illinois regula falsi for the field's zero between u = lo and u = hi, the other finger
    fixed at frame (fx, fy, ftx, fty, fk); returns (root u, |field| there, feasible there)."""
    x = lo if abs(flo) <= abs(fhi) else hi
    fxv = flo if abs(flo) <= abs(fhi) else fhi
    if flo != 0 and fhi != 0 and (flo > 0) != (fhi > 0):
        for _ in range(60):
            c = _falsi_point(lo, hi, flo, fhi)
            fc = _field_moving(coef, n, k, fid, first, c, fx, fy, ftx, fty, fk)
            x, fxv = c, fc
            lo, hi, flo, fhi = _illinois_update(lo, hi, flo, fhi, c, fc)
            if abs(fc) <= 1e-13 or abs(hi - lo) <= 1e-15:
                break
    rx, ry, tx, ty, kap = _frame(coef, n, k, x)
    if first:
        cb1, _, cb2, _, ell, _, _, _ = _pair(rx, ry, tx, ty, kap, fx, fy, ftx, fty, fk)
    else:
        cb1, _, cb2, _, ell, _, _, _ = _pair(fx, fy, ftx, fty, fk, rx, ry, tx, ty, kap)
    return x, abs(fxv), cb1 > 0 and cb2 > 0 and ell > 0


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
    coef: FloatArray, n: int, k: int, fid: int, first: bool, lo: float, hi: float, flo: float, fhi: float,
    guess: float, slope: float, fx: float, fy: float, ftx: float, fty: float, fk: float,
) -> tuple[float, float, bool]:  # fmt: skip
    """:func:`_refine_on_edge` started from a close guess with an approximate slope (the grid's
    cubic): Newton with that slope, then secant steps, typically 2-4 evaluations (8 at most,
    for fields that bend within a cell); a step that leaves the bracket, or no convergence,
    falls back to regula falsi on the bracket narrowed so far."""
    x = guess
    fxv = _field_moving(coef, n, k, fid, first, x, fx, fy, ftx, fty, fk)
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
        fxv = _field_moving(coef, n, k, fid, first, x, fx, fy, ftx, fty, fk)
        # a step of 1e-15 in u is a few ulps: the root is placed as well as doubles allow,
        # also where rounding noise keeps |f| above 1e-13 (tight bends make large terms)
        converged = abs(fxv) <= 1e-13 or abs(x - px) <= 1e-15
        step_slope = (fxv - pf) / (x - px) if x != px else 0.0
    if not converged:
        return _refine_on_edge(coef, n, k, fid, first, lo, hi, flo, fhi, fx, fy, ftx, fty, fk)
    rx, ry, tx, ty, kap = _frame(coef, n, k, x)
    if first:
        cb1, _, cb2, _, ell, _, _, _ = _pair(rx, ry, tx, ty, kap, fx, fy, ftx, fty, fk)
    else:
        cb1, _, cb2, _, ell, _, _, _ = _pair(fx, fy, ftx, fty, fk, rx, ry, tx, ty, kap)
    return x, abs(fxv), cb1 > 0 and cb2 > 0 and ell > 0


@njit(cache=True, error_model="numpy")
def refine_edges(
    coef: FloatArray,
    n: int,
    k: int,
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
            coef, n, k, fid, moving_first[i], a[i], b[i], fa[i], fb[i],
            fixed[i, 0], fixed[i, 1], fixed[i, 2], fixed[i, 3], fixed[i, 4],
        )  # fmt: skip
    return out, res, feas


@njit(cache=True, error_model="numpy")
def zero_set_lines(
    coef: FloatArray,
    n_ctrl: int,
    k: int,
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
    n_h = (n + 1) * n  # horizontal edges (i, j)-(i, j+1): i in 0..n, j in 0..n-1
    n_e = n_h + n * (n + 1)  # then vertical edges (i, j)-(i+1, j): i in 0..n-1, j in 0..n
    # links between crossing edges (at most two each: one per adjacent cell); only the
    # crossing edges are ever touched, so neither array is initialised in full
    nb = np.empty((n_e, 2), dtype=np.int32)
    deg = np.zeros(n_e, dtype=np.uint8)
    crossing = np.empty(n_e, dtype=np.int32)
    n_cross = 0
    for i in range(n):
        i1 = (i + 1) % n
        for j in range(n):
            j1 = (j + 1) % n
            za, zb, zc, zd = z[i, j], z[i, j1], z[i1, j1], z[i1, j]
            ca = 1 if za > 0 else 0
            cb = 2 if zb > 0 else 0
            cc = 4 if zc > 0 else 0
            cd = 8 if zd > 0 else 0
            case = ca + cb + cc + cd
            if case == 0 or case == 15:
                continue
            e_b = i * n + j
            e_t = (i + 1) * n + j
            e_l = n_h + i * (n + 1) + j
            e_r = n_h + i * (n + 1) + j + 1
            if case == 5 or case == 10:
                centre_above = za + zb + zc + zd > 0
                # a and c joined through the centre: the lines cut off b and d, else a and c
                joined = centre_above == (ca == 1)
                pairs = ((e_b, e_r), (e_l, e_t)) if joined else ((e_l, e_b), (e_r, e_t))
            else:
                # exactly two edges cross: the first and last of (bottom, right, top, left)
                first_e = -1
                last_e = -1
                for e, crosses in (
                    (e_b, (ca == 0) != (cb == 0)),
                    (e_r, (cb == 0) != (cc == 0)),
                    (e_t, (cd == 0) != (cc == 0)),
                    (e_l, (ca == 0) != (cd == 0)),
                ):
                    if crosses:
                        if first_e < 0:
                            first_e = e
                        last_e = e
                pairs = ((first_e, last_e), (-1, -1))
            for p in pairs:
                e1, e2 = p
                if e1 < 0:
                    continue
                for x, y in ((e1, e2), (e2, e1)):
                    if deg[x] == 0:
                        crossing[n_cross] = x
                        n_cross += 1
                    nb[x, deg[x]] = y
                    deg[x] += 1
    # chain: open lines from their ends first, then the closed ones
    order = np.empty(n_cross + n_cross // 2 + 1, dtype=np.intp)
    offsets = [0]
    visited = np.zeros(n_e, dtype=np.bool_)
    count = 0
    for sweep in range(2):
        for c_i in range(n_cross):
            e0 = crossing[c_i]
            if visited[e0] or (sweep == 0 and deg[e0] != 1):
                continue
            prev = -1
            cur = e0
            while True:
                order[count] = cur
                count += 1
                visited[cur] = True
                if nb[cur, 0] != prev:
                    nxt = int(nb[cur, 0])
                elif deg[cur] == 2:
                    nxt = int(nb[cur, 1])
                else:
                    break
                if visited[nxt]:
                    if nxt == e0:
                        order[count] = e0
                        count += 1
                    break
                prev = cur
                cur = nxt
            offsets.append(count)
    m = count
    moving_first = np.empty(m, dtype=np.bool_)
    fixed_idx = np.empty(m, dtype=np.intp)
    lo_idx = np.empty(m, dtype=np.intp)
    u = np.empty(m)
    res = np.zeros(m)
    keep = np.zeros(m, dtype=np.bool_)
    source = np.arange(m)
    done = np.zeros(m, dtype=np.bool_)
    vertex_of_edge = np.empty(n_e, dtype=np.int32)
    for v in range(m):
        vertex_of_edge[order[v]] = v
    # The fields are exactly symmetric or antisymmetric under the finger swap (s1, s2) ->
    # (s2, s1), and regula falsi is invariant under f -> -f: the vertex on the mirror edge has
    # the very same root. So vertices above the diagonal are refined, those below copy theirs.
    for sweep in range(2):
        for v in range(m):
            e = order[v]
            if e < n_h:
                fi, lo = e // n, e % n  # row i fixed (finger 1), finger 2 moves
                first = False
                zlo, zhi = float(z[fi % n, lo]), float(z[fi % n, (lo + 1) % n])
                flo, fhi = feasible[fi % n, lo], feasible[fi % n, (lo + 1) % n]
                mirror = n_h + lo * (n + 1) + fi
            else:
                ev = e - n_h
                lo, fi = ev // (n + 1), ev % (n + 1)  # column j fixed (finger 2), finger 1 moves
                first = True
                zlo, zhi = float(z[lo, fi % n]), float(z[(lo + 1) % n, fi % n])
                flo, fhi = feasible[lo, fi % n], feasible[(lo + 1) % n, fi % n]
                mirror = fi * n + lo
            t = zlo / (zlo - zhi) if zlo != zhi else 0.5
            above = (lo + t > fi) != first  # s2 > s1
            if sweep == 0:
                if not above:
                    continue
            else:
                if above:
                    continue
                if visited[mirror]:
                    w = vertex_of_edge[mirror]
                    if done[w]:
                        u[v], res[v], keep[v], source[v] = u[w], res[w], keep[w], source[w]
                        moving_first[v], fixed_idx[v], lo_idx[v] = first, fi, lo
                        done[v] = True
                        continue
            moving_first[v] = first
            fixed_idx[v] = fi
            lo_idx[v] = lo
            done[v] = True
            u_lo = float(u_nodes[lo])
            u_hi = float(u_nodes[lo + 1] if lo + 1 < n else 1.0 + u_nodes[0])
            u[v] = u_lo if abs(zlo) <= abs(zhi) else u_hi
            gap = abs(lo + t - fi) % n
            gap = min(gap, n - gap)
            if not (flo or fhi) or gap <= band - 1.0:
                continue
            f = fi % n
            fx, fy = float(node_frame[f, 0]), float(node_frame[f, 1])
            ftx, fty, fk = float(node_frame[f, 2]), float(node_frame[f, 3]), float(node_frame[f, 4])
            guess = math.nan
            slope = math.nan
            if zlo != 0 and zhi != 0 and (zlo > 0) != (zhi > 0):
                # the grid's cubic through the edge and its two neighbours along the same line
                lm = (lo - 1) % n
                lp = (lo + 2) % n
                u_m = float(u_nodes[lm]) - (1.0 if lo == 0 else 0.0)
                u_p = float(u_nodes[lp]) + (1.0 if lo + 2 >= n else 0.0)
                if first:
                    zm, zp = float(z[lm, f]), float(z[lp, f])
                else:
                    zm, zp = float(z[f, lm]), float(z[f, lp])
                guess, slope = _cubic_root(zm, zlo, zhi, zp, u_m, u_lo, u_hi, u_p)
            if math.isfinite(guess):
                u[v], res[v], keep[v] = _refine_from_guess(
                    coef, n_ctrl, k, fid, first, u_lo, u_hi, zlo, zhi, guess, slope,
                    fx, fy, ftx, fty, fk,
                )  # fmt: skip
            else:
                u[v], res[v], keep[v] = _refine_on_edge(
                    coef, n_ctrl, k, fid, first, u_lo, u_hi, zlo, zhi,
                    fx, fy, ftx, fty, fk,
                )  # fmt: skip
    return (np.array(offsets, dtype=np.intp), moving_first, fixed_idx, lo_idx, u, res, keep, source)


@njit(cache=True, error_model="numpy")
def assemble_curve(
    offsets: NDArray[np.intp], moving_first: NDArray[np.bool_], fixed_idx: NDArray[np.intp], lo_idx: NDArray[np.intp],
    u_root: FloatArray, residual: FloatArray, keep: NDArray[np.bool_], source: NDArray[np.intp],
    s_nodes: FloatArray, perimeter: float, band: float,
    coef: FloatArray, n_ctrl: int, k: int, nq: int, cum: FloatArray, gl_x: FloatArray, gl_w: FloatArray,
) -> tuple[FloatArray, NDArray[np.intp], NDArray[np.intp], float]:  # fmt: skip
    """The output of :func:`zero_set_lines` as arc-length points and kept runs.

    Each root's arc length is computed once (mirror vertices share it); a root at the top of a
    bracket on the seam keeps s = L, not 0. Vertices closer than ``band`` (arc length) to the
    diagonal are dropped. Returns points (m, 2) = (s1, s2), the start and end (exclusive) of
    every run of at least two kept vertices within a polyline, and the largest kept residual.
    """
    m = u_root.size
    n = s_nodes.size
    s_move = np.empty(m)
    for v in range(m):
        if source[v] == v:
            s_move[v] = _arc_length_one(coef, n_ctrl, k, nq, cum, gl_x, gl_w, u_root[v])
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


@njit(cache=True, error_model="numpy")
def newton(
    coef: FloatArray, n: int, k: int, system: int, u1: FloatArray, u2: FloatArray, max_step: float, iterations: int,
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
        for _ in range(iterations):
            r1x, r1y, t1x, t1y, k1 = _frame(coef, n, k, p)
            r2x, r2y, t2x, t2y, k2 = _frame(coef, n, k, q)
            f0, g0 = _two_fields(fa, fb, r1x, r1y, t1x, t1y, k1, r2x, r2y, t2x, t2y, k2)
            if max(abs(f0), abs(g0)) < 1e-14:
                break
            px, py, ptx, pty, pk = _frame(coef, n, k, p + h)
            fp, gp = _two_fields(fa, fb, px, py, ptx, pty, pk, r2x, r2y, t2x, t2y, k2)
            j11 = (fp - f0) / h
            j21 = (gp - g0) / h
            px, py, ptx, pty, pk = _frame(coef, n, k, q + h)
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
            if norm < 1e-13:
                break
            if check_parent:
                dp = abs(p - parent1[i]) % 1.0
                dq = abs(q - parent2[i]) % 1.0
                if min(dp, 1.0 - dp) < 1e-7 and min(dq, 1.0 - dq) < 1e-7:
                    break
        if check_parent:
            dp = abs(p - parent1[i]) % 1.0
            dq = abs(q - parent2[i]) % 1.0
            if min(dp, 1.0 - dp) < 1e-7 and min(dq, 1.0 - dq) < 1e-7:
                x1[i] = p - math.floor(p)
                x2[i] = q - math.floor(q)
                res[i] = math.inf
                continue
        r1x, r1y, t1x, t1y, k1 = _frame(coef, n, k, p)
        r2x, r2y, t2x, t2y, k2 = _frame(coef, n, k, q)
        f0, g0 = _two_fields(fa, fb, r1x, r1y, t1x, t1y, k1, r2x, r2y, t2x, t2y, k2)
        x1[i] = p - math.floor(p)
        x2[i] = q - math.floor(q)
        res[i] = max(abs(f0), abs(g0))
    return x1, x2, res


@njit(cache=True, error_model="numpy")
def system_jacobians(coef: FloatArray, n: int, k: int, system: int, u1: FloatArray, u2: FloatArray) -> FloatArray:
    """Central-difference Jacobian (h = 1e-7 in u) of a seed system at each pair, (m, 2, 2):
    rows are the system's two fields, columns ∂/∂u1 and ∂/∂u2 (as in :func:`newton`)."""
    fa = 3 if system == 0 else (0 if system == 1 else 1)
    fb = 4 if system == 0 else 2
    h = 1e-7
    m = u1.size
    out = np.empty((m, 2, 2))
    for i in range(m):
        p, q = u1[i], u2[i]
        r1x, r1y, t1x, t1y, k1 = _frame(coef, n, k, p)
        r2x, r2y, t2x, t2y, k2 = _frame(coef, n, k, q)
        px, py, ptx, pty, pk = _frame(coef, n, k, p + h)
        mx, my, mtx, mty, mk = _frame(coef, n, k, p - h)
        fp, gp = _two_fields(fa, fb, px, py, ptx, pty, pk, r2x, r2y, t2x, t2y, k2)
        fm, gm = _two_fields(fa, fb, mx, my, mtx, mty, mk, r2x, r2y, t2x, t2y, k2)
        out[i, 0, 0] = (fp - fm) / (2 * h)
        out[i, 1, 0] = (gp - gm) / (2 * h)
        px, py, ptx, pty, pk = _frame(coef, n, k, q + h)
        mx, my, mtx, mty, mk = _frame(coef, n, k, q - h)
        fp, gp = _two_fields(fa, fb, r1x, r1y, t1x, t1y, k1, px, py, ptx, pty, pk)
        fm, gm = _two_fields(fa, fb, r1x, r1y, t1x, t1y, k1, mx, my, mtx, mty, mk)
        out[i, 0, 1] = (fp - fm) / (2 * h)
        out[i, 1, 1] = (gp - gm) / (2 * h)
    return out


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
def pair_fields_at(coef: FloatArray, n: int, k: int, u1: FloatArray, u2: FloatArray) -> FloatArray:
    """``grasp.pair_fields`` at parameter pairs: (11, m) rows cos β1, sin β1, cos β2, sin β2,
    l, a1, a2, κ1, κ2, n1 × n2, n1 · n2."""
    m = u1.size
    out = np.empty((11, m))
    for i in range(m):
        r1x, r1y, t1x, t1y, k1 = _frame(coef, n, k, u1[i])
        r2x, r2y, t2x, t2y, k2 = _frame(coef, n, k, u2[i])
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
    """Root of the linearised pair in cell units (nan, nan if singular)."""
    det = fx * gy - fy * gx
    if det == 0 or not math.isfinite(det):
        return math.nan, math.nan
    return 0.5 - (gy * f0 - fy * g0) / det, 0.5 - (-gx * f0 + fx * g0) / det


@njit(cache=True, error_model="numpy")
def seed_cell_predictions(
    sin_b1: FloatArray, sin_b2: FloatArray, sym: FloatArray, anti: FloatArray, crit: FloatArray,
    feasible: NDArray[np.bool_], band: int,
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.intp], FloatArray, FloatArray]:  # fmt: skip
    """Cells whose linearised seed system has its root within one cell of them, for the
    three systems in one scan (type 1: sin β1, sin β2; 2s: symmetry, critical; 2a:
    anti-symmetry, critical), the critical fit shared.

    Only cells with finger 2 ahead of finger 1 by more than ``band`` and at most n/2 + 1
    cells (S is symmetric) and with a feasible corner. Returns system ids (0, 1, 2), cell
    rows, columns and the predicted root in cell units (x along axis 0, y along axis 1).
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
            if not (feasible[i, j] or feasible[i1, j] or feasible[i, j1] or feasible[i1, j1]):
                continue
            c0, cx, cy = _bilinear(crit, i, i1, j, j1)
            for system in range(3):
                if system == 0:
                    f0, fx, fy = _bilinear(sin_b1, i, i1, j, j1)
                    g0, gx, gy = _bilinear(sin_b2, i, i1, j, j1)
                elif system == 1:
                    f0, fx, fy = _bilinear(sym, i, i1, j, j1)
                    g0, gx, gy = c0, cx, cy
                else:
                    f0, fx, fy = _bilinear(anti, i, i1, j, j1)
                    g0, gx, gy = c0, cx, cy
                x, y = _cell_root(f0, fx, fy, g0, gx, gy)
                if -0.5 < x < 1.5 and -0.5 < y < 1.5:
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
    coef: FloatArray, n: int, k: int, e: FloatArray, starts: FloatArray, du: float
) -> tuple[FloatArray, FloatArray]:
    """Newton on e · r'(u) = 0 from each start, kept within ``du`` of it (a maximum needs
    e · r'' < 0; elsewhere step by ``du`` uphill). ``e`` (m, 2), ``starts`` (m,); returns u and
    e · r(u), both (m,)."""
    m = starts.size
    u_out = np.empty(m)
    h_out = np.empty(m)
    for i in range(m):
        ex, ey = e[i, 0], e[i, 1]
        u = starts[i]
        for _ in range(30):
            j, t = _segment(n, u)
            a2, a3, a4, a5 = coef[k, j, 2], coef[k, j, 3], coef[k, j, 4], coef[k, j, 5]
            for p in range(k - 1, -1, -1):
                a2 = a2 * t + coef[p, j, 2]
                a3 = a3 * t + coef[p, j, 3]
                a4 = a4 * t + coef[p, j, 4]
                a5 = a5 * t + coef[p, j, 5]
            g = ex * a2 + ey * a3
            dg = ex * a4 + ey * a5
            step = -g / dg if dg < 0 else (du if g > 0 else (-du if g < 0 else 0.0))
            u_new = min(max(u + step, starts[i] - du), starts[i] + du)
            moved = abs(u_new - u)
            u = u_new
            if moved < 1e-15:
                break
        rx, ry, _, _, _ = _frame(coef, n, k, u)
        u_out[i] = u
        h_out[i] = ex * rx + ey * ry
    return u_out, h_out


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
            a = abs(lo[i] - lo[k]) % 1.0
            b = abs(hi[i] - hi[k]) % 1.0
            if min(a, 1.0 - a) < tol and min(b, 1.0 - b) < tol:
                duplicate = True
                break
            a = abs(lo[i] - hi[k]) % 1.0
            b = abs(hi[i] - lo[k]) % 1.0
            if min(a, 1.0 - a) < tol and min(b, 1.0 - b) < tol:
                duplicate = True
                break
        if not duplicate:
            keep[i] = True
            kept[n_kept] = i
            n_kept += 1
    return keep


@njit(cache=True, inline="always", error_model="numpy")
def _speed(coef: FloatArray, n: int, k: int, u: float) -> float:
    """|dr/du| at parameter u."""
    j, t = _segment(n, u)
    a2 = coef[k, j, 2]
    a3 = coef[k, j, 3]
    for e in range(k - 1, -1, -1):
        a2 = a2 * t + coef[e, j, 2]
        a3 = a3 * t + coef[e, j, 3]
    return math.sqrt(a2 * a2 + a3 * a3)


@njit(cache=True, inline="always", error_model="numpy")
def _arc_length_one(
    coef: FloatArray, n: int, k: int, nq: int, cum: FloatArray, gl_x: FloatArray, gl_w: FloatArray, u: float
) -> float:
    uu = u - math.floor(u)
    idx = int(uu * nq)
    if idx > nq - 1:
        idx = nq - 1
    start = idx / nq
    w = uu - start
    acc = 0.0
    for g in range(gl_x.size):
        acc += gl_w[g] * _speed(coef, n, k, start + 0.5 * w * (gl_x[g] + 1.0))
    return cum[idx] + 0.5 * w * acc


@njit(cache=True, error_model="numpy")
def subinterval_lengths(coef: FloatArray, n: int, k: int, nq: int, gl_x: FloatArray, gl_w: FloatArray) -> FloatArray:
    """Arc length of each of ``nq`` equal sub-intervals of u in [0, 1] (Gauss-Legendre)."""
    out = np.empty(nq)
    w = 1.0 / nq
    for i in range(nq):
        start = i * w
        acc = 0.0
        for g in range(gl_x.size):
            acc += gl_w[g] * _speed(coef, n, k, start + 0.5 * w * (gl_x[g] + 1.0))
        out[i] = 0.5 * w * acc
    return out


@njit(cache=True, error_model="numpy")
def curvature_and_speed(coef: FloatArray, n: int, k: int, u: FloatArray) -> tuple[FloatArray, FloatArray]:
    """κ(u) and |dr/du|, each (m,)."""
    m = u.size
    kappa = np.empty(m)
    speed = np.empty(m)
    for i in range(m):
        _, _, _, _, kappa[i] = _frame(coef, n, k, u[i])
        speed[i] = _speed(coef, n, k, u[i])
    return kappa, speed


@njit(cache=True, error_model="numpy")
def curve_frames(coef: FloatArray, n: int, k: int, u: FloatArray) -> FloatArray:
    """(m, 6) rows rx, ry, tx, ty, κ, |dr/du| at parameters u."""
    m = u.size
    out = np.empty((m, 6))
    for i in range(m):
        rx, ry, tx, ty, kap = _frame(coef, n, k, u[i])
        out[i, 0] = rx
        out[i, 1] = ry
        out[i, 2] = tx
        out[i, 3] = ty
        out[i, 4] = kap
        out[i, 5] = _speed(coef, n, k, u[i])
    return out


@njit(cache=True, error_model="numpy")
def arc_length(
    coef: FloatArray, n: int, k: int, nq: int, cum: FloatArray, gl_x: FloatArray, gl_w: FloatArray, u: FloatArray
) -> FloatArray:
    """s(u) from the arc table (``nq`` equal sub-intervals in u, cumulative lengths ``cum``)."""
    m = u.size
    out = np.empty(m)
    for i in range(m):
        out[i] = _arc_length_one(coef, n, k, nq, cum, gl_x, gl_w, u[i])
    return out


@njit(cache=True, error_model="numpy")
def param_of_arc_length(
    coef: FloatArray, n: int, k: int, nq: int, cum: FloatArray, gl_x: FloatArray, gl_w: FloatArray, s: FloatArray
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
            step = (_arc_length_one(coef, n, k, nq, cum, gl_x, gl_w, u) - target) / _speed(coef, n, k, u)
            u = min(max(u - step, 0.0), top)
            if abs(step) < 1e-15:
                break
        out[i] = u
    return out


@njit(cache=True, inline="always", error_model="numpy")
def _abs_alpha1(coef: FloatArray, n: int, k: int, u1: float, u2: float) -> float:
    r1x, r1y, t1x, t1y, k1 = _frame(coef, n, k, u1)
    r2x, r2y, t2x, t2y, k2 = _frame(coef, n, k, u2)
    cb1, sb1, _, _, _, _, _, _ = _pair(r1x, r1y, t1x, t1y, k1, r2x, r2y, t2x, t2y, k2)
    return abs(math.atan2(sb1, cb1))


@njit(cache=True, inline="always", error_model="numpy")
def _field_and_gradient(
    coef: FloatArray, n: int, k: int, fid: int, x: float, y: float, hd: float
) -> tuple[float, float, float]:
    """Field ``fid`` at (x, y) and its central-difference gradient, each finger's frame
    evaluated once per offset (6 spline evaluations, not 10)."""
    r1x, r1y, t1x, t1y, k1 = _frame(coef, n, k, x)
    r2x, r2y, t2x, t2y, k2 = _frame(coef, n, k, y)
    f = _field_from(fid, r1x, r1y, t1x, t1y, k1, r2x, r2y, t2x, t2y, k2)
    px, py, ptx, pty, pk = _frame(coef, n, k, x + hd)
    mx, my, mtx, mty, mk = _frame(coef, n, k, x - hd)
    fx = (
        _field_from(fid, px, py, ptx, pty, pk, r2x, r2y, t2x, t2y, k2)
        - _field_from(fid, mx, my, mtx, mty, mk, r2x, r2y, t2x, t2y, k2)
    ) / (2 * hd)
    px, py, ptx, pty, pk = _frame(coef, n, k, y + hd)
    mx, my, mtx, mty, mk = _frame(coef, n, k, y - hd)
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
    coef: FloatArray, n: int, k: int, fid: int, u1: FloatArray, u2: FloatArray, steps: FloatArray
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
        _, gx, gy = _field_and_gradient(coef, n, k, fid, p, q, hd)
        gn = math.sqrt(gx * gx + gy * gy)
        tx, ty = -gy / gn, gx / gn
        a0 = _abs_alpha1(coef, n, k, p, q)
        for si in range(steps.size):
            total = -2.0 * a0
            for sgn in (1.0, -1.0):
                x = p + sgn * steps[si] * tx
                y = q + sgn * steps[si] * ty
                for _ in range(30):
                    f, fx, fy = _field_and_gradient(coef, n, k, fid, x, y, hd)
                    if abs(f) < 1e-14:
                        break
                    g2 = fx * fx + fy * fy
                    if g2 == 0:
                        break
                    x -= f * fx / g2
                    y -= f * fy / g2
                total += _abs_alpha1(coef, n, k, x, y)
            out[i, si] = total
    return out


@njit(cache=True, inline="always", error_model="numpy")
def _friction_moved(
    coef: FloatArray, n: int, k: int, finger: int, x: float,
    ox: float, oy: float, otx: float, oty: float, ok: float,
) -> float:  # fmt: skip
    """S with finger ``finger`` at parameter x and the other one at the frame (ox, ..., ok)."""
    rx, ry, tx, ty, kap = _frame(coef, n, k, x)
    if finger == 0:
        cb1, sb1, cb2, sb2, ell, _, _, _ = _pair(rx, ry, tx, ty, kap, ox, oy, otx, oty, ok)
    else:
        cb1, sb1, cb2, sb2, ell, _, _, _ = _pair(ox, oy, otx, oty, ok, rx, ry, tx, ty, kap)
    if cb1 > 0 and cb2 > 0 and ell > 0:
        return max(abs(sb1) / cb1, abs(sb2) / cb2)
    return np.inf


@njit(cache=True, error_model="numpy")
def safe_roots(
    coef: FloatArray, n: int, k: int, u1: FloatArray, u2: FloatArray, mu: float, scan: FloatArray
) -> FloatArray:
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
                ox, oy, otx, oty, ok = _frame(coef, n, k, other)  # the fixed finger, once
                lo = base
                f_lo = math.atan(_friction_moved(coef, n, k, finger, base, ox, oy, otx, oty, ok)) - target
                hi = np.nan
                f_hi = 0.0
                for q in range(scan.size):
                    x = base + sign * scan[q]
                    f = _friction_moved(coef, n, k, finger, x, ox, oy, otx, oty, ok)
                    g = math.atan(f) - target
                    if g >= 0:
                        hi, f_hi = x, g
                        break
                    lo, f_lo = x, g
                if math.isnan(hi):
                    continue
                a, b, fa, fb = lo, hi, f_lo, f_hi
                x = b
                for _ in range(60):
                    if fb == fa:
                        break
                    c = _falsi_point(a, b, fa, fb)
                    f = _friction_moved(coef, n, k, finger, c, ox, oy, otx, oty, ok)
                    fc = math.atan(f) - target
                    x = c
                    a, b, fa, fb = _illinois_update(a, b, fa, fb, c, fc)
                    if abs(fc) <= 1e-15 or abs(b - a) <= 1e-16:
                        break
                out[i, finger, side] = x
    return out
