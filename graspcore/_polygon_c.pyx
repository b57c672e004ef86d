# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
# distutils: language = c++
"""Compiled closed-form curve sets of a polygon (Cython, built at install).

Use it through :func:`graspcore.curves._polygon_sets`. The arithmetic is that of the numpy
version it replaced, operation for operation (IEEE, no FMA: setup.py's flags), so the segments
are bit for bit the same; the loop over the k² pairs of sides runs without the GIL.
"""

import numpy as np

cimport numpy as cnp

from graspcore._geometry cimport np_mod
from libc.math cimport fabs, hypot, isfinite, NAN
from libcpp.vector cimport vector

cnp.import_array()


cdef inline double dmin(double a, double b) noexcept nogil:
    return b if b < a else a  # np.minimum without NaN


cdef inline double dmax(double a, double b) noexcept nogil:
    return b if b > a else a


cdef inline bint sym_pair(const double* first, const double* t, const double* nrm, const double* span,
                          const double* edges, double perimeter, double band, double tol, Py_ssize_t i,
                          Py_ssize_t j, double* seg, double* worst) noexcept nogil:
    """The symmetry segment of the pair of sides i < j (the loop body of polygon_symmetry):
    False if none, else True with its ends ``seg = [A0, A1, B0, B1]`` (s1, s2 at each end) and
    ``worst`` raised to the largest |sin(α1 - α2)| at them. ``first``, ``t``, ``nrm``: (m, 2)
    row-major."""
    cdef Py_ssize_t e, e0, e1
    cdef double dx, dy, a, b, c0, f10, f01, f11, lo, hi, li = span[i], lj, best0 = 0.0, best1 = 0.0
    cdef double s1[4]
    cdef double s2[4]
    cdef double pj[4]
    cdef bint on[4]
    cdef double q00, q01, q10, q11, m0, m1, chx, chy
    cdef double d0, d1, g0, g1, sgn, slope, tb, lo_t, hi_t, bound, A0, A1, B0, B1
    cdef double ax, bx, cx, cy, ell, cb1, sb1, cb2, sb2, f, t1x, t1y, t2x, t2y
    cdef int n_on
    dx = nrm[2 * j] - nrm[2 * i]
    dy = nrm[2 * j + 1] - nrm[2 * i + 1]
    # f(σ1, σ2) = c0 + b σ2 - a σ1 = |n2 - n1| cross(p2 - p1, d): the pair's line
    # meets the block iff f changes sign over its corners
    a = t[2 * i] * dy - t[2 * i + 1] * dx
    b = t[2 * j] * dy - t[2 * j + 1] * dx
    c0 = (first[2 * j] - first[2 * i]) * dy - (first[2 * j + 1] - first[2 * i + 1]) * dx
    lj = span[j]
    f10 = c0 - a * li
    f01 = c0 + b * lj
    f11 = f10 + b * lj
    lo = dmin(dmin(c0, f10), dmin(f01, f11))
    hi = dmax(dmax(c0, f10), dmax(f01, f11))
    # n1 = n2 (d undefined): cos β1 = -cos β2, nowhere feasible
    if not (lo <= 0.0 and hi >= 0.0 and dx * dx + dy * dy > 1e-18):
        return False
    # the line's crossings with the block's four sides (σ1 = 0, ℓi; σ2 = 0, ℓj)
    s1[0] = 0.0 * a
    s1[1] = li
    s1[2] = c0 / a
    s1[3] = (c0 + b * lj) / a
    s2[0] = -c0 / b
    s2[1] = (a * li - c0) / b
    s2[2] = 0.0 * a
    s2[3] = lj
    n_on = 0
    for e in range(4):
        on[e] = (isfinite(s1[e]) and isfinite(s2[e]) and s1[e] >= -tol and s1[e] <= li + tol
                 and s2[e] >= -tol and s2[e] <= lj + tol)
        if not on[e]:
            s1[e] = 0.0
            s2[e] = 0.0
        s1[e] = dmin(dmax(s1[e], 0.0), li)  # np.clip (the sign of a zero aside)
        s2[e] = dmin(dmax(s2[e], 0.0), lj)
        pj[e] = b * s1[e] + a * s2[e] if on[e] else NAN  # along the line's direction (b, a)
        n_on += on[e]
    if n_on < 2:
        return False
    # np.nanargmin / nanargmax: the first of the extremes among the ends on the block
    e0 = -1
    e1 = -1
    for e in range(4):
        if not on[e]:
            continue
        if e0 < 0 or pj[e] < best0:
            e0 = e
            best0 = pj[e]
        if e1 < 0 or pj[e] > best1:
            e1 = e
            best1 = pj[e]
    q00 = s1[e0]
    q01 = s2[e0]
    q10 = s1[e1]
    q11 = s2[e1]
    # feasible: the chord at the midpoint points along d (its sign is constant along
    # the segment: two sides of a simple polygon meet at a shared vertex at most)
    m0 = 0.5 * (q00 + q10)
    m1 = 0.5 * (q01 + q11)
    chx = first[2 * j] + m1 * t[2 * j] - first[2 * i] - m0 * t[2 * i]
    chy = first[2 * j + 1] + m1 * t[2 * j + 1] - first[2 * i + 1] - m0 * t[2 * i + 1]
    if not (chx * dx + chy * dy > 0.0 and dmax(fabs(q10 - q00), fabs(q11 - q01)) > tol):
        return False
    q00 = q00 + edges[i]
    q10 = q10 + edges[i]
    q01 = q01 + edges[j]
    q11 = q11 + edges[j]
    # the torus gap min(|s1 - s2|, L - |s1 - s2|) > band (graspcore.curves._clip_band)
    d0 = q00 - q01
    d1 = q10 - q11
    sgn = 1.0 if d0 + d1 >= 0 else -1.0
    g0 = sgn * d0
    g1 = sgn * d1
    lo_t = 0.0
    hi_t = 1.0
    slope = g1 - g0
    tb = (band - g0) / slope
    if slope > 0:
        lo_t = dmax(lo_t, tb)
    if slope < 0:
        hi_t = dmin(hi_t, tb)
    if slope == 0 and g0 <= band:
        hi_t = -1.0
    bound = perimeter - band
    tb = (bound - g0) / slope
    if slope > 0:
        hi_t = dmin(hi_t, tb)
    if slope < 0:
        lo_t = dmax(lo_t, tb)
    if slope == 0 and g0 >= bound:
        hi_t = -1.0
    if not (hi_t - lo_t > 1e-12):
        return False
    A0 = q00 + lo_t * (q10 - q00)
    A1 = q01 + lo_t * (q11 - q01)
    B0 = q00 + hi_t * (q10 - q00)
    B1 = q01 + hi_t * (q11 - q01)
    if lo_t == 0.0:  # the unclipped ends exactly as they were
        A0 = q00
        A1 = q01
    if hi_t == 1.0:
        B0 = q10
        B1 = q11
    seg[0] = A0
    seg[1] = A1
    seg[2] = B0
    seg[3] = B1
    # |sin(α1 - α2)| at both ends, with the sides' own normals (n = (t_y, -t_x))
    t1x = t[2 * i]
    t1y = t[2 * i + 1]
    t2x = t[2 * j]
    t2y = t[2 * j + 1]
    for e in range(2):
        ax = (A0 if e == 0 else B0) - edges[i]
        bx = (A1 if e == 0 else B1) - edges[j]
        cx = first[2 * j] - first[2 * i] + bx * t2x - ax * t1x
        cy = first[2 * j + 1] - first[2 * i + 1] + bx * t2y - ax * t1y
        ell = hypot(cx, cy)
        if ell > 0:  # ℓ = 0 only at a shared vertex, inside the band
            cb1 = -(t1y * cx - t1x * cy)
            sb1 = -(t1y * cy + t1x * cx)
            cb2 = t2y * cx - t2x * cy
            sb2 = t2y * cy + t2x * cx
            f = fabs(sb1 * cb2 + cb1 * sb2) / (ell * ell)
            if f > worst[0]:
                worst[0] = f
    return True


def polygon_symmetry(const double[:, ::1] first, const double[:, ::1] t, const double[:, ::1] nrm,
                     const double[::1] span, const double[::1] edges, double perimeter, double band, double tol):
    """The symmetry set's segments of a polygon, one per pair of sides i < j at most.

    Parameters
    ----------
    first, t, nrm : (m, 2) each side's start, unit tangent and outward normal (t_y, -t_x).
    span : (m,) side lengths; edges : (m + 1,) arc length of each side's start (0 and L).
    perimeter : L; band : the tracer's diagonal band (arc length); tol : 1e-12 L.

    Returns
    -------
    gi, gj : (h,) the sides of finger 1 and finger 2, in lexicographic order, i < j.
    p : (h, 2, 2) each segment's two ends (s1, s2) in arc length, clipped to the block and
        outside the band.
    worst : max |sin(α1 - α2)| at the ends (with the sides' own normals).
    """
    cdef Py_ssize_t m = first.shape[0], i, j, e, c, n
    cdef double worst = 0.0
    cdef double seg[4]
    cdef vector[Py_ssize_t] out_i, out_j
    cdef vector[double] out_p
    with nogil:
        for i in range(m):
            for j in range(i + 1, m):
                if sym_pair(&first[0, 0], &t[0, 0], &nrm[0, 0], &span[0], &edges[0], perimeter, band, tol, i, j,
                            seg, &worst):
                    out_i.push_back(i)
                    out_j.push_back(j)
                    for e in range(4):
                        out_p.push_back(seg[e])
    n = out_i.size()
    gi = np.empty(n, dtype=np.intp)
    gj = np.empty(n, dtype=np.intp)
    p = np.empty((n, 2, 2), dtype=np.float64)
    cdef Py_ssize_t[::1] vi = gi, vj = gj
    cdef double[:, :, ::1] vp = p
    for c in range(n):
        vi[c] = out_i[c]
        vj[c] = out_j[c]
        vp[c, 0, 0] = out_p[4 * c]
        vp[c, 0, 1] = out_p[4 * c + 1]
        vp[c, 1, 0] = out_p[4 * c + 2]
        vp[c, 1, 1] = out_p[4 * c + 3]
    return gi, gj, p, worst


# ===================================================================== exact type 1 pairs
# The closed forms of graspcore.families (_line_family, _corner_partners on a line, the corner
# pair test) over arrays of candidate pairs, operation for operation as the Python they
# replace (a 2-vector dot product is x0 y0 + x1 y1; no FMA: setup.py's flags).

from libc.math cimport atan2, fmod, copysign, M_PI, fma, frexp, ldexp, sqrt, isinf, isnan

cdef double _POS_TOL = 1e-9
cdef double _ANG_TOL = 1e-9


cdef inline double pyhypot(double a, double b) noexcept nogil:
    """Python's math.hypot(a, b) bit for bit (CPython's vector_norm: scaled squares as exact
    double-length products, a compensated sum and one differential correction; libm's hypot
    differs from it in the last bit on about 0.5 % of random inputs)."""
    cdef double fa = fabs(a), fb = fabs(b), mx = 0.0, scale, csum = 1.0, frac1 = 0.0, frac2 = 0.0
    cdef double x, h, z, zz, y
    cdef int max_e, i
    if fa > mx:
        mx = fa
    if fb > mx:
        mx = fb
    if isinf(mx):
        return mx
    if isnan(fa) or isnan(fb):
        return NAN
    if mx == 0.0:
        return mx
    frexp(mx, &max_e)
    if max_e < -1023:  # subnormal: CPython rescales by DBL_MIN first
        return 2.2250738585072014e-308 * pyhypot(a / 2.2250738585072014e-308, b / 2.2250738585072014e-308)
    scale = ldexp(1.0, -max_e)
    for i in range(2):
        x = (a if i == 0 else b) * scale
        z = x * x  # dl_mul: the exact product
        zz = fma(x, x, -z)
        y = csum + z  # dl_fast_sum
        frac2 += (csum - y) + z
        csum = y
        frac1 += zz
    h = sqrt(csum - 1.0 + (frac1 + frac2))
    z = -h * h
    zz = fma(-h, h, -z)
    y = csum + z
    frac2 += (csum - y) + z
    csum = y
    frac1 += zz
    x = csum - 1.0 + (frac1 + frac2)
    h += x / (2.0 * h)
    return h / scale


def py_hypot(double a, double b):
    """pyhypot, for the tests (math.hypot bit for bit)."""
    return pyhypot(a, b)


cdef inline bint in_cone(double nix, double niy, double turn, double dx, double dy) noexcept nogil:
    """families._in_cone: strictly inside a convex corner's normal cone."""
    cdef double rel = np_mod(atan2(dy, dx) - atan2(niy, nix), 2 * M_PI)
    return _ANG_TOL < rel and rel < turn - _ANG_TOL


def line_families(const double[:, ::1] ends, const Py_ssize_t[::1] ia, const Py_ssize_t[::1] ib,
                  double size, double cx, double cy):
    """The families of candidate pairs of lines (families._line_family, vectorised).

    Parameters
    ----------
    ends : (m, 4) each piece's ``x0, y0, x1, y1`` (only the lines' rows are read).
    ia, ib : (n,) the pairs' lines, finger A's first (``ia != ib``).
    size : the path's size; cx, cy : the centroid (the representatives' reference).

    Returns
    -------
    keep : (k,) the pairs (indices into ``ia``) that carry a family, in order.
    t : (k, 2, 3) per family and finger: the local parameters at the two ends and of the
        representative, ``[[ta0, ta1, tar], [tb0, tb1, tbr]]``.
    pts : (k, 2, 2, 2) the contacts ``[end, finger, xy]`` at the two ends.
    """
    cdef Py_ssize_t n = ia.shape[0], q, i, j, c, k, e
    cdef double ax0, ay0, ax1, ay1, bx0, by0, bx1, by1, h, tx, ty, nax, nay, nbx, nby
    cdef double xa0, xa1, xb0, xb1, lo, hi, x_rep, ta0, tb0, ta1, tb1, tar, tbr, eps = 1e-12
    cdef double lim = 1e3 * _POS_TOL * size
    cdef vector[Py_ssize_t] out_k
    cdef vector[double] out_t
    with nogil:
        for q in range(n):
            i = ia[q]
            j = ib[q]
            ax0 = ends[i, 0]
            ay0 = ends[i, 1]
            ax1 = ends[i, 2]
            ay1 = ends[i, 3]
            bx0 = ends[j, 0]
            by0 = ends[j, 1]
            bx1 = ends[j, 2]
            by1 = ends[j, 3]
            h = pyhypot(ax1 - ax0, ay1 - ay0)
            tx = (ax1 - ax0) / h
            ty = (ay1 - ay0) / h
            nax = ty
            nay = -tx
            h = pyhypot(bx1 - bx0, by1 - by0)
            nbx = (by1 - by0) / h
            nby = -((bx1 - bx0) / h)
            if nax * nbx + nay * nby > 0 or fabs(nax * nby - nay * nbx) > _ANG_TOL:
                continue
            h = (bx0 - ax0) * -nax + (by0 - ay0) * -nay  # b lies behind a's inward side
            if h <= lim:
                continue
            xa0 = ax0 * tx + ay0 * ty
            xa1 = ax1 * tx + ay1 * ty
            xb0 = bx1 * tx + by1 * ty
            xb1 = bx0 * tx + by0 * ty
            lo = xb0 if xb0 > xa0 else xa0  # Python's max(xa0, xb0) and min(xa1, xb1)
            hi = xb1 if xb1 < xa1 else xa1
            if hi - lo <= lim:
                continue
            x_rep = cx * tx + cy * ty
            x_rep = lo if lo > x_rep else x_rep
            x_rep = hi if hi < x_rep else x_rep
            ta0 = (lo - xa0) / (xa1 - xa0)
            tb0 = (xb1 - lo) / (xb1 - xb0)
            ta1 = (hi - xa0) / (xa1 - xa0)
            tb1 = (xb1 - hi) / (xb1 - xb0)
            tar = (x_rep - xa0) / (xa1 - xa0)
            tbr = (xb1 - x_rep) / (xb1 - xb0)
            tar = eps if eps > tar else tar
            tar = 1 - eps if 1 - eps < tar else tar
            tbr = eps if eps > tbr else tbr
            tbr = 1 - eps if 1 - eps < tbr else tbr
            out_k.push_back(q)
            out_t.push_back(ta0)
            out_t.push_back(ta1)
            out_t.push_back(tar)
            out_t.push_back(tb0)
            out_t.push_back(tb1)
            out_t.push_back(tbr)
    k = out_k.size()
    keep = np.empty(k, dtype=np.intp)
    t = np.empty((k, 2, 3), dtype=np.float64)
    pts = np.empty((k, 2, 2, 2), dtype=np.float64)
    cdef Py_ssize_t[::1] vk = keep
    cdef double[:, :, ::1] vt = t
    cdef double[:, :, :, ::1] vp = pts
    cdef double s
    for c in range(k):
        q = out_k[c]
        vk[c] = q
        for e in range(6):
            vt[c, e // 3, e % 3] = out_t[6 * c + e]
        # Line.point: start (1 - t) + end t
        for e in range(2):
            s = out_t[6 * c + e]
            i = ia[q]
            vp[c, e, 0, 0] = ends[i, 0] * (1.0 - s) + ends[i, 2] * s
            vp[c, e, 0, 1] = ends[i, 1] * (1.0 - s) + ends[i, 3] * s
            s = out_t[6 * c + 3 + e]
            j = ib[q]
            vp[c, e, 1, 0] = ends[j, 0] * (1.0 - s) + ends[j, 2] * s
            vp[c, e, 1, 1] = ends[j, 1] * (1.0 - s) + ends[j, 3] * s
    return keep, t, pts


def corner_line_points(const double[:, ::1] cpt, const double[:, ::1] cni, const double[::1] turn,
                       const double[:, ::1] ends, const Py_ssize_t[::1] ck, const Py_ssize_t[::1] pj,
                       double size):
    """The double normals of candidate (convex corner, line) pairs: the foot of the corner's
    perpendicular on the line (families._corner_partners), kept when the chord lies strictly
    in the cone and is a double normal (the loop of families._type1_of_pairs).

    Parameters
    ----------
    cpt, cni, turn : (K, 2), (K, 2), (K,) the corners' points, incoming normals and turns.
    ends : (m, 4) the pieces' ``x0, y0, x1, y1``; ck, pj : (n,) the pairs' corner and line.

    Returns
    -------
    keep : (k,) the pairs (indices into ``ck``) that give a double normal, in order.
    geo : (k, 7) the line's contact, its normal, the chord direction d and its local t:
        ``px, py, nx, ny, dx, dy, t``.
    """
    cdef Py_ssize_t n = ck.shape[0], q, i, j, c, k, e
    cdef double px, py, x0, y0, x1, y1, h, nx, ny, f, fx, fy, ddx, ddy, t, tol, vx, vy, ell, dx, dy
    cdef double lim = 1e3 * _POS_TOL * size
    cdef vector[Py_ssize_t] out_k
    cdef vector[double] out_g
    with nogil:
        for q in range(n):
            i = ck[q]
            j = pj[q]
            px = cpt[i, 0]
            py = cpt[i, 1]
            x0 = ends[j, 0]
            y0 = ends[j, 1]
            x1 = ends[j, 2]
            y1 = ends[j, 3]
            h = pyhypot(x1 - x0, y1 - y0)
            nx = (y1 - y0) / h
            ny = -((x1 - x0) / h)
            f = (px - x0) * nx + (py - y0) * ny
            fx = px - f * nx
            fy = py - f * ny
            ddx = x1 - x0  # _line_t
            ddy = y1 - y0
            t = ((fx - x0) * ddx + (fy - y0) * ddy) / (ddx * ddx + ddy * ddy)
            tol = _POS_TOL * size / pyhypot(x1 - x0, y1 - y0)
            if not (-tol <= t and t <= 1 + tol):
                continue
            t = dmin(dmax(t, 0.0), 1.0)
            vx = px - fx
            vy = py - fy
            ell = pyhypot(vx, vy)
            if ell <= 1e3 * (_POS_TOL * size):
                continue
            dx = vx / ell  # the chord from the line's finger to the corner
            dy = vy / ell
            if not in_cone(cni[i, 0], cni[i, 1], turn[i], dx, dy):
                continue
            # _double_normal(foot, n, corner, d): the same chord, unit again
            if ell <= lim:
                continue
            if not (dx * -nx + dy * -ny > 1 - 1e-12 and dx * dx + dy * dy > 1 - 1e-12):
                continue
            out_k.push_back(q)
            out_g.push_back(fx)
            out_g.push_back(fy)
            out_g.push_back(nx)
            out_g.push_back(ny)
            out_g.push_back(dx)
            out_g.push_back(dy)
            out_g.push_back(t)
    k = out_k.size()
    keep = np.empty(k, dtype=np.intp)
    geo = np.empty((k, 7), dtype=np.float64)
    cdef Py_ssize_t[::1] vk = keep
    cdef double[:, ::1] vg = geo
    for c in range(k):
        vk[c] = out_k[c]
        for e in range(7):
            vg[c, e] = out_g[7 * c + e]
    return keep, geo


def corner_pairs(const double[:, ::1] cpt, const double[:, ::1] cni, const double[::1] turn,
                 const Py_ssize_t[::1] ka, const Py_ssize_t[::1] kb, double size):
    """Which candidate corner pairs (ka, kb) are double normals: the chord d from a to b lies
    strictly in b's cone and -d in a's. Returns keep (k,) and d (k, 2)."""
    cdef Py_ssize_t n = ka.shape[0], q, a, b, c, k
    cdef double vx, vy, h, dx, dy, tol = _POS_TOL * size
    cdef vector[Py_ssize_t] out_k
    cdef vector[double] out_d
    with nogil:
        for q in range(n):
            a = ka[q]
            b = kb[q]
            vx = cpt[b, 0] - cpt[a, 0]
            vy = cpt[b, 1] - cpt[a, 1]
            h = pyhypot(vx, vy)
            if h <= tol:
                continue
            dx = vx / h
            dy = vy / h
            if in_cone(cni[a, 0], cni[a, 1], turn[a], -dx, -dy) and in_cone(cni[b, 0], cni[b, 1], turn[b], dx, dy):
                out_k.push_back(q)
                out_d.push_back(dx)
                out_d.push_back(dy)
    k = out_k.size()
    keep = np.empty(k, dtype=np.intp)
    d = np.empty((k, 2), dtype=np.float64)
    cdef Py_ssize_t[::1] vk = keep
    cdef double[:, ::1] vd = d
    for c in range(k):
        vk[c] = out_k[c]
        vd[c, 0] = out_d[2 * c]
        vd[c, 1] = out_d[2 * c + 1]
    return keep, d


from libc.math cimport floor
from libcpp.algorithm cimport sort as cpp_sort
from libcpp.utility cimport pair


def dedupe_mask(const double[:, :, ::1] pts, double h):
    """families._dedupe: which points (n, 2, 2) are kept, in order, each dropped if one kept
    before it has the same contacts, either order, to ``h`` in every coordinate (max |Δ| <= h).

    Every kept point before ``p`` within ``h`` of it has its first contact's x within ``h`` of
    one of ``p``'s two x: a binary search in the points sorted by that x finds them (as the
    buckets of width h did), so the cost is O(n log n) plus the near pairs."""
    cdef Py_ssize_t n = pts.shape[0], a, lo, hi, mid, r, q, side
    cdef double x, d0, d1
    cdef vector[pair[double, Py_ssize_t]] order
    keep = np.zeros(n, dtype=np.bool_)
    cdef cnp.npy_bool[::1] kept = keep
    cdef bint dup
    with nogil:
        order.reserve(n)
        for a in range(n):
            order.push_back(pair[double, Py_ssize_t](pts[a, 0, 0], a))
        cpp_sort(order.begin(), order.end())
        for a in range(n):
            dup = False
            for side in range(2):
                x = pts[a, side, 0]
                lo = 0  # the first of the sorted points with x0 >= x - h
                hi = n
                while lo < hi:
                    mid = (lo + hi) // 2
                    if order[mid].first < x - h:
                        lo = mid + 1
                    else:
                        hi = mid
                r = lo
                while r < n and order[r].first <= x + h and not dup:
                    q = order[r].second
                    r += 1
                    if not kept[q]:
                        continue
                    if (fabs(pts[a, 0, 0] - pts[q, 0, 0]) <= h and fabs(pts[a, 0, 1] - pts[q, 0, 1]) <= h
                            and fabs(pts[a, 1, 0] - pts[q, 1, 0]) <= h and fabs(pts[a, 1, 1] - pts[q, 1, 1]) <= h):
                        dup = True
                    elif (fabs(pts[a, 1, 0] - pts[q, 0, 0]) <= h and fabs(pts[a, 1, 1] - pts[q, 0, 1]) <= h
                            and fabs(pts[a, 0, 0] - pts[q, 1, 0]) <= h and fabs(pts[a, 0, 1] - pts[q, 1, 1]) <= h):
                        dup = True
                if dup:
                    break
            kept[a] = not dup
    return keep


def edges_contain(const double[:, :, :, ::1] ends, const Py_ssize_t[::1] fam, const double[:, :, ::1] pairs,
                  const Py_ssize_t[::1] pt, double tol):
    """families.Family.contains of edge families, per candidate (family ``fam[c]``, grasp
    ``pt[c]``): the grasp's contacts (either order) are a chord of the family to ``tol``.

    ``ends`` : (F, 2, 2, 2) the families' ``point_ends`` [end, finger, xy]; ``pairs`` : (k, 2, 2)
    the grasps' contacts. Returns (n,) bool."""
    cdef Py_ssize_t n = fam.shape[0], c, f, g, o
    cdef double a0x, a0y, abx, aby, px, py, qx, qy, lam, ex, ey
    out = np.zeros(n, dtype=np.bool_)
    cdef cnp.npy_bool[::1] res = out
    with nogil:
        for c in range(n):
            f = fam[c]
            g = pt[c]
            a0x = ends[f, 0, 0, 0]
            a0y = ends[f, 0, 0, 1]
            abx = ends[f, 1, 0, 0] - a0x
            aby = ends[f, 1, 0, 1] - a0y
            for o in range(2):
                px = pairs[g, o, 0]
                py = pairs[g, o, 1]
                qx = pairs[g, 1 - o, 0]
                qy = pairs[g, 1 - o, 1]
                lam = ((px - a0x) * abx + (py - a0y) * aby) / (abx * abx + aby * aby)
                if not (-1e-9 <= lam and lam <= 1 + 1e-9):
                    continue
                if hypot(a0x + lam * abx - px, a0y + lam * aby - py) > tol:
                    continue
                ex = ends[f, 0, 1, 0] + lam * (ends[f, 1, 1, 0] - ends[f, 0, 1, 0])
                ey = ends[f, 0, 1, 1] + lam * (ends[f, 1, 1, 1] - ends[f, 0, 1, 1])
                if hypot(ex - qx, ey - qy) <= tol:
                    res[c] = True
                    break
    return out


# ===================================================================== symmetry set, final layout
# polygon_symmetry's segments written straight into the layout graspcore.curves._polygon_sets
# stores (row chunks of pairs, each chunk's segments then their mirrors s1 <-> s2), in one
# array grown in place (ndarray.resize: realloc, which moves big blocks by remapping pages,
# not copying), so the k² pairs' output is written once instead of three times; sym_pair writes
# a segment's ends in place (a pair without one leaves its slot to the next).

cdef void block_mask(Py_ssize_t i, Py_ssize_t m, const double* fx, const double* fy, const double* tx,
                     const double* ty, const double* nx, const double* ny, const double* sp,
                     unsigned char* ok) noexcept nogil:
    """ok[j] for j > i: the first test of sym_pair (the pair's line of symmetric chords meets
    the block and n1 != n2), the same floats, in a branch-free loop the compiler vectorises;
    sym_pair runs on the pairs that pass only (on a star polygon 3 % of them)."""
    cdef Py_ssize_t j
    cdef double dx, dy, a, b, c0, f10, f01, f11, lo, hi, li = sp[i]
    for j in range(i + 1, m):
        dx = nx[j] - nx[i]
        dy = ny[j] - ny[i]
        a = tx[i] * dy - ty[i] * dx
        b = tx[j] * dy - ty[j] * dx
        c0 = (fx[j] - fx[i]) * dy - (fy[j] - fy[i]) * dx
        f10 = c0 - a * li
        f01 = c0 + b * sp[j]
        f11 = f10 + b * sp[j]
        lo = dmin(dmin(c0, f10), dmin(f01, f11))
        hi = dmax(dmax(c0, f10), dmax(f01, f11))
        ok[j] = (lo <= 0.0) & (hi >= 0.0) & (dx * dx + dy * dy > 1e-18)


def polygon_symmetry_points(const double[:, ::1] first, const double[:, ::1] t, const double[:, ::1] nrm,
                            const double[::1] span, const double[::1] edges, double perimeter, double band,
                            double tol, Py_ssize_t chunk):
    """:func:`polygon_symmetry`'s segments and their mirrors as one (N, 2) array of points.

    ``chunk`` rows of pairs (i in [c chunk, (c + 1) chunk)) at a time: their segments
    ``(A0, A1), (B0, B1)`` in lexicographic order, then the same segments mirrored,
    ``(A1, A0), (B1, B0)``. Returns ``(points, worst)``: points (4h, 2), each segment its two
    consecutive points; worst as :func:`polygon_symmetry`."""
    cdef Py_ssize_t m = first.shape[0], i, j, r0, r1, c, size = 0, cap, nseg, base
    cdef double worst = 0.0
    if chunk < 1:
        raise ValueError("polygon_symmetry_points: chunk must be at least 1")
    # the sides' coordinates one array each, for block_mask's vectorised loop
    cdef const double[::1] sx = np.ascontiguousarray(first[:, 0]), sy = np.ascontiguousarray(first[:, 1])
    cdef const double[::1] stx = np.ascontiguousarray(t[:, 0]), sty = np.ascontiguousarray(t[:, 1])
    cdef const double[::1] snx = np.ascontiguousarray(nrm[:, 0]), sny = np.ascontiguousarray(nrm[:, 1])
    cdef unsigned char[::1] ok = np.zeros(m + 1, dtype=np.uint8)
    cap = 1 << 16
    arr = np.empty(cap, dtype=np.float64)
    cdef double* out = <double*> cnp.PyArray_DATA(arr)
    r0 = 0
    while r0 < m:
        r1 = r0 + chunk if r0 + chunk < m else m
        with nogil:
            nseg = 0
            for i in range(r0, r1):
                block_mask(i, m, &sx[0], &sy[0], &stx[0], &sty[0], &snx[0], &sny[0], &span[0], &ok[0])
                for j in range(i + 1, m):
                    if not ok[j]:
                        continue
                    if size + 4 * nseg + 4 > cap:  # doubled (resize zero-fills: O(output) in all)
                        with gil:
                            cap *= 2
                            arr.resize(cap, refcheck=False)
                            out = <double*> cnp.PyArray_DATA(arr)
                    if sym_pair(&first[0, 0], &t[0, 0], &nrm[0, 0], &span[0], &edges[0], perimeter, band, tol,
                                i, j, &out[size + 4 * nseg], &worst):
                        nseg += 1
            if size + 8 * nseg > cap:  # room for the mirrors
                with gil:
                    while size + 8 * nseg > cap:
                        cap *= 2
                    arr.resize(cap, refcheck=False)
                    out = <double*> cnp.PyArray_DATA(arr)
            base = size
            size += 4 * nseg
            for c in range(nseg):
                out[size + 4 * c] = out[base + 4 * c + 1]
                out[size + 4 * c + 1] = out[base + 4 * c]
                out[size + 4 * c + 2] = out[base + 4 * c + 3]
                out[size + 4 * c + 3] = out[base + 4 * c + 2]
            size += 4 * nseg
        r0 = r1
    arr.resize(size, refcheck=False)
    return arr.reshape(-1, 2), worst
