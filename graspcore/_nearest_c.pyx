# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Compiled Newton's method on |r(u) - p|² (Cython): :func:`graspcore.contour.refine_nearest`.

The numpy loop it replaces evaluated the table (:func:`graspcore.pieces.evaluate`) once per
iteration on a few hundred points, mostly call overhead (the disc-finger reach checks call it
~10 times per part and per bisection round). Here every operation is the numpy one, in its
order: the table evaluation of ``pieces.evaluate`` (Horner from the table's last used
coefficient, the derivative accumulators scaled by d! m^d at the end; arcs with libm's cos and
sin, numpy's too), ``np.mod``, the two-term dot products, ``np.clip``'s NaN-propagating
min/max, and the stop rule per block of rows, so the result is the numpy loop's bit for bit
(the tests compare them). No FMA: setup.py compiles with ``-ffp-contract=off``.
"""

import numpy as np

cimport numpy as cnp
from libc.math cimport cos, fabs, floor, isnan, sin

from graspcore._geometry cimport np_mod

cnp.import_array()

ctypedef const double[:, ::1] table_t
ctypedef const double[::1] dvec_t


cdef inline double _np_max(double a, double b) noexcept nogil:
    # numpy's clip: _NPY_MAX(a, b) = isnan(a) ? a : (a > b ? a : b)
    if isnan(a):
        return a
    return a if a > b else b


cdef inline double _np_min(double a, double b) noexcept nogil:
    if isnan(a):
        return a
    return a if a < b else b


cdef int _used_terms(const double[:, ::1] pieces, Py_ssize_t nc) noexcept nogil:
    """``pieces._used_terms``: coefficients up to the last non-zero one of some POLY row (>= 1)."""
    cdef Py_ssize_t i, e, top = 0
    for i in range(pieces.shape[0]):
        if pieces[i, 0] != 0.0:  # not POLY
            continue
        for e in range(nc - 1, top - 1, -1):
            if pieces[i, 1 + e] != 0.0 or pieces[i, 1 + nc + e] != 0.0:
                top = e + 1
                break
    return top if top > 0 else 1


cdef inline void _derivs(const double[:, ::1] pieces, Py_ssize_t nc, int top, double um, Py_ssize_t m,
                         double s1, double s2, double* out) noexcept nogil:
    """r, r', r'' at u (already mod 1) as ``pieces.evaluate(pieces, u, 2)``: out[0:6]."""
    cdef double x = (um - floor(um)) * m
    cdef Py_ssize_t j, e
    if not x >= 0.0:  # NaN (numpy would fail to index): NaN out
        for e in range(6):
            out[e] = x
        return
    j = <Py_ssize_t>x
    if j > m - 1:
        j = m - 1
    cdef double t = x - j
    cdef double kind = pieces[j, 0]
    cdef double ax0, ay0, ax1, ay1, ax2, ay2, rad, dth, th, c, s, w, sc
    if kind == 0.0:  # POLY: Horner with derivative accumulators acc[d] = p^(d) / d!
        ax0 = pieces[j, top]
        ay0 = pieces[j, nc + top]
        ax1 = 0.0
        ay1 = 0.0
        ax2 = 0.0
        ay2 = 0.0
        for e in range(top - 2, -1, -1):
            ax2 = ax2 * t + ax1
            ay2 = ay2 * t + ay1
            ax1 = ax1 * t + ax0
            ay1 = ay1 * t + ay0
            ax0 = ax0 * t + pieces[j, 1 + e]
            ay0 = ay0 * t + pieces[j, 1 + nc + e]
        out[0] = ax0 * 1.0
        out[1] = ay0 * 1.0
        out[2] = ax1 * s1
        out[3] = ay1 * s1
        out[4] = ax2 * s2
        out[5] = ay2 * s2
    elif kind == 1.0:  # ARC
        rad = pieces[j, 3]
        dth = pieces[j, 5]
        th = pieces[j, 4] + t * dth
        c = cos(th)
        s = sin(th)
        w = dth * <double>m
        out[0] = pieces[j, 1] + rad * c
        out[1] = pieces[j, 2] + rad * s
        sc = rad * w
        out[2] = sc * -s
        out[3] = sc * c
        sc = rad * (w * w)
        out[4] = sc * -c
        out[5] = sc * -s


def refine_nearest(table_t pieces, const double[:, ::1] points, dvec_t u0, double step, int iterations,
                   Py_ssize_t group):
    """(k,) parameters: ``iterations`` Newton steps on |r(u) - p|² from ``u0`` (k,) towards
    ``points`` (k, 2), each step clipped to ``step`` and the result to ``u0 ± 2 step``; the rows
    of each block of ``group`` (0: all of them) stop together once the block's largest step is
    below 1e-15 (or NaN). The arithmetic of :func:`graspcore.contour.refine_nearest`'s numpy loop."""
    cdef Py_ssize_t k = u0.shape[0], m = pieces.shape[0], nc = (pieces.shape[1] - 2) // 2
    if points.shape[0] != k or points.shape[1] != 2:
        raise ValueError("points must be (k, 2) with k = len(u0)")
    out_a = np.array(u0, dtype=np.float64, copy=True)
    if k == 0:
        return out_a
    cdef double[::1] u = out_a
    cdef Py_ssize_t g_size = group if group > 0 else k
    if k % g_size != 0:
        raise ValueError("the number of rows must be a multiple of group")
    cdef int top = _used_terms(pieces, nc)
    # the scales d! m^d of pieces.evaluate (factorial(d) * float(m) ** d): exact for any table
    cdef double s1 = <double>m, s2 = 2.0 * (<double>m * <double>m)
    cdef double two_step = 2.0 * step
    cdef double d[6]
    cdef double dx, dy, g, hess, du, v, big, lo, hi
    cdef bint stop
    cdef Py_ssize_t bi, b0, i, it
    with nogil:
        for bi in range(k // g_size):
            b0 = bi * g_size
            for it in range(iterations):
                big = 0.0
                stop = False
                for i in range(b0, b0 + g_size):
                    _derivs(pieces, nc, top, np_mod(u[i], 1.0), m, s1, s2, d)
                    dx = d[0] - points[i, 0]
                    dy = d[1] - points[i, 1]
                    g = dx * d[2] + dy * d[3]
                    hess = (d[2] * d[2] + d[3] * d[3]) + (dx * d[4] + dy * d[5])
                    du = -g / hess if hess > 0 else 0.0
                    v = u[i] + _np_min(_np_max(du, -step), step)
                    lo = u0[i] - two_step
                    hi = u0[i] + two_step
                    u[i] = _np_min(_np_max(v, lo), hi)
                    if isnan(du):
                        stop = True  # np.max of the block is NaN: the block stops
                    elif fabs(du) > big:
                        big = fabs(du)
                if stop or not big >= 1e-15:
                    break
    return out_a
