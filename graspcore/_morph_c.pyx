# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Compiled seed systems on a blend of two B-spline contours (use through
:mod:`graspcore._morph_kernels`): the blended POLY row is evaluated by the kernels' one frame
evaluation, the grasp formulas are those of ``_geometry.pxd``."""

import numpy as np

from graspcore._geometry cimport Frame, Pair, feasible, field, friction, locate, pair_of, row_frame


cdef inline Frame frame_blend(const double[:, ::1] ca, const double[:, ::1] cb, double lam, double* row,
                              double u) noexcept nogil:
    """Frame at parameter u of the blend at λ; ``row`` is scratch for the blended piece."""
    cdef Py_ssize_t m = ca.shape[0], width = ca.shape[1], j, c
    cdef double t, w = 1.0 - lam
    locate(m, u, &j, &t)
    row[0] = 0.0  # POLY: only B-spline tables blend
    for c in range(1, width):
        row[c] = w * ca[j, c] + lam * cb[j, c]
    return row_frame(row, (width - 2) // 2, t, <double>m)


cdef inline void system_at(const double[:, ::1] ca, const double[:, ::1] cb, double* row, int fa, int fb, double u1,
                           double u2, double lam, double* f, double* g) noexcept nogil:
    cdef Frame f1 = frame_blend(ca, cb, lam, row, u1)
    cdef Frame f2 = frame_blend(ca, cb, lam, row, u2)
    cdef Pair p = pair_of(f1, f2)
    f[0] = field(fa, p, f1.kappa, f2.kappa)
    g[0] = field(fb, p, f1.kappa, f2.kappa)


def system_values(const double[:, ::1] ca, const double[:, ::1] cb, int fa, int fb, const double[:, ::1] pts):
    cdef Py_ssize_t m = pts.shape[0], i
    out_a = np.empty((m, 2))
    row_a = np.empty(ca.shape[1])
    cdef double[:, ::1] out = out_a
    cdef double[::1] row = row_a
    with nogil:
        for i in range(m):
            system_at(ca, cb, &row[0], fa, fb, pts[i, 0], pts[i, 1], pts[i, 2], &out[i, 0], &out[i, 1])
    return out_a


def system_jacobian(const double[:, ::1] ca, const double[:, ::1] cb, int fa, int fb, const double[:, ::1] pts,
                    double hu, double hl):
    cdef Py_ssize_t m = pts.shape[0], i
    val_a = np.empty((m, 2))
    jac_a = np.empty((m, 2, 3))
    row_a = np.empty(ca.shape[1])
    cdef double[:, ::1] val = val_a
    cdef double[:, :, ::1] jac = jac_a
    cdef double[::1] row = row_a
    cdef double p, q, lam, fp, gp, fm, gm
    with nogil:
        for i in range(m):
            p = pts[i, 0]
            q = pts[i, 1]
            lam = pts[i, 2]
            system_at(ca, cb, &row[0], fa, fb, p, q, lam, &val[i, 0], &val[i, 1])
            system_at(ca, cb, &row[0], fa, fb, p + hu, q, lam, &fp, &gp)
            system_at(ca, cb, &row[0], fa, fb, p - hu, q, lam, &fm, &gm)
            jac[i, 0, 0] = (fp - fm) / (2 * hu)
            jac[i, 1, 0] = (gp - gm) / (2 * hu)
            system_at(ca, cb, &row[0], fa, fb, p, q + hu, lam, &fp, &gp)
            system_at(ca, cb, &row[0], fa, fb, p, q - hu, lam, &fm, &gm)
            jac[i, 0, 1] = (fp - fm) / (2 * hu)
            jac[i, 1, 1] = (gp - gm) / (2 * hu)
            system_at(ca, cb, &row[0], fa, fb, p, q, lam + hl, &fp, &gp)
            system_at(ca, cb, &row[0], fa, fb, p, q, lam - hl, &fm, &gm)
            jac[i, 0, 2] = (fp - fm) / (2 * hl)
            jac[i, 1, 2] = (gp - gm) / (2 * hl)
    return val_a, jac_a


def friction_values(const double[:, ::1] ca, const double[:, ::1] cb, const double[:, ::1] pts):
    cdef Py_ssize_t m = pts.shape[0], i
    out_a = np.empty(m)
    row_a = np.empty(ca.shape[1])
    cdef double[::1] out = out_a
    cdef double[::1] row = row_a
    cdef Frame f1, f2
    with nogil:
        for i in range(m):
            f1 = frame_blend(ca, cb, pts[i, 2], &row[0], pts[i, 0])
            f2 = frame_blend(ca, cb, pts[i, 2], &row[0], pts[i, 1])
            out[i] = friction(pair_of(f1, f2))
    return out_a
