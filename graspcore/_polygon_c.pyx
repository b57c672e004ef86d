# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
# distutils: language = c++
"""Compiled closed-form curve sets of a polygon (Cython, built at install).

Use it through :func:`graspcore.curves._polygon_sets`. The arithmetic is that of the numpy
version it replaced, operation for operation (IEEE, no FMA: setup.py's flags), so the segments
are bit for bit the same; the loop over the k² pairs of sides runs without the GIL.
"""

import numpy as np

cimport numpy as cnp
from libc.math cimport fabs, hypot, isfinite, NAN
from libcpp.vector cimport vector

cnp.import_array()


cdef inline double dmin(double a, double b) noexcept nogil:
    return b if b < a else a  # np.minimum without NaN


cdef inline double dmax(double a, double b) noexcept nogil:
    return b if b > a else a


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
    cdef Py_ssize_t m = first.shape[0], i, j, e, e0, e1, c, n
    cdef double dx, dy, a, b, c0, f10, f01, f11, lo, hi, li, lj, pr, best0, best1
    cdef double s1[4]
    cdef double s2[4]
    cdef double pj[4]
    cdef bint on[4]
    cdef double q00, q01, q10, q11, m0, m1, chx, chy
    cdef double d0, d1, g0, g1, sgn, slope, tb, lo_t, hi_t, bound, A0, A1, B0, B1
    cdef double worst = 0.0, ax, ay, bx, by, cx, cy, ell, cb1, sb1, cb2, sb2, f, t1x, t1y, t2x, t2y
    cdef int n_on
    cdef vector[Py_ssize_t] out_i, out_j
    cdef vector[double] out_p
    with nogil:
        for i in range(m):
            li = span[i]
            for j in range(i + 1, m):
                dx = nrm[j, 0] - nrm[i, 0]
                dy = nrm[j, 1] - nrm[i, 1]
                # f(σ1, σ2) = c0 + b σ2 - a σ1 = |n2 - n1| cross(p2 - p1, d): the pair's line
                # meets the block iff f changes sign over its corners
                a = t[i, 0] * dy - t[i, 1] * dx
                b = t[j, 0] * dy - t[j, 1] * dx
                c0 = (first[j, 0] - first[i, 0]) * dy - (first[j, 1] - first[i, 1]) * dx
                lj = span[j]
                f10 = c0 - a * li
                f01 = c0 + b * lj
                f11 = f10 + b * lj
                lo = dmin(dmin(c0, f10), dmin(f01, f11))
                hi = dmax(dmax(c0, f10), dmax(f01, f11))
                # n1 = n2 (d undefined): cos β1 = -cos β2, nowhere feasible
                if not (lo <= 0.0 and hi >= 0.0 and dx * dx + dy * dy > 1e-18):
                    continue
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
                    continue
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
                chx = first[j, 0] + m1 * t[j, 0] - first[i, 0] - m0 * t[i, 0]
                chy = first[j, 1] + m1 * t[j, 1] - first[i, 1] - m0 * t[i, 1]
                if not (chx * dx + chy * dy > 0.0 and dmax(fabs(q10 - q00), fabs(q11 - q01)) > tol):
                    continue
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
                    continue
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
                out_i.push_back(i)
                out_j.push_back(j)
                out_p.push_back(A0)
                out_p.push_back(A1)
                out_p.push_back(B0)
                out_p.push_back(B1)
                # |sin(α1 - α2)| at both ends, with the sides' own normals (n = (t_y, -t_x))
                t1x = t[i, 0]
                t1y = t[i, 1]
                t2x = t[j, 0]
                t2y = t[j, 1]
                for e in range(2):
                    ax = (A0 if e == 0 else B0) - edges[i]
                    bx = (A1 if e == 0 else B1) - edges[j]
                    cx = first[j, 0] - first[i, 0] + bx * t2x - ax * t1x
                    cy = first[j, 1] - first[i, 1] + bx * t2y - ax * t1y
                    ell = hypot(cx, cy)
                    if ell > 0:  # ℓ = 0 only at a shared vertex, inside the band
                        cb1 = -(t1y * cx - t1x * cy)
                        sb1 = -(t1y * cy + t1x * cx)
                        cb2 = t2y * cx - t2x * cy
                        sb2 = t2y * cy + t2x * cx
                        f = fabs(sb1 * cb2 + cb1 * sb2) / (ell * ell)
                        if f > worst:
                            worst = f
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
