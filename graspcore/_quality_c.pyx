# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Compiled S of many finger placements for the quality figures (Cython): p_hold's quadrature
nodes and the ICR squares' sides (graspcore.quality).

S is ``friction(pair_of(frame_at(u1), frame_at(u2)))`` of ``_geometry.pxd``, the operations of
``_kernels.pair_fields_at`` followed by ``PairFields.friction``, so the values are those of
:func:`graspcore.quality.friction_at_s` bit for bit (+inf where infeasible). What is saved: the
frames of a finger's placements are evaluated once per placement, not once per pair, and only S
is written.
"""

import numpy as np

cimport numpy as cnp
from libc.math cimport isnan
from libcpp.vector cimport vector

from graspcore._geometry cimport Frame, Table, frame_at, friction, make_table, np_mod, pair_of

cnp.import_array()

ctypedef const double[:, ::1] table_t
ctypedef const double[:, ::1] dmat_t
ctypedef const double[::1] dvec_t


def friction_outer(table_t pieces, dmat_t u1, dmat_t u2):
    """S (k, a, b) of finger 1 at ``u1[g, i]`` against finger 2 at ``u2[g, j]``, per row g."""
    cdef Table tb = make_table(pieces)
    cdef Py_ssize_t k = u1.shape[0], a = u1.shape[1], b = u2.shape[1], g, i, j
    if u2.shape[0] != k:
        raise ValueError("u1 and u2 must have the same number of rows")
    out_a = np.empty((k, a, b))
    cdef double[:, :, ::1] out = out_a
    cdef vector[Frame] f2
    f2.resize(b)
    cdef Frame f1
    with nogil:
        for g in range(k):
            for j in range(b):
                f2[j] = frame_at(tb, u2[g, j])
            for i in range(a):
                f1 = frame_at(tb, u1[g, i])
                for j in range(b):
                    out[g, i, j] = friction(pair_of(f1, f2[j]))
    return out_a


def friction_pairs(table_t pieces, dvec_t u1, dvec_t u2):
    """S (m,) of the pairs (u1[i], u2[i])."""
    cdef Table tb = make_table(pieces)
    cdef Py_ssize_t m = u1.shape[0], i
    if u2.shape[0] != m:
        raise ValueError("u1 and u2 must have the same length")
    out_a = np.empty(m)
    cdef double[::1] out = out_a
    with nogil:
        for i in range(m):
            out[i] = friction(pair_of(frame_at(tb, u1[i]), frame_at(tb, u2[i])))
    return out_a


def golden_side_max(table_t pieces, object u_of_s, double per, double best, double golden, int rounds,
                    const double[::1] lo_in, const double[::1] hi_in, dvec_t u_fixed, dvec_t base,
                    const unsigned char[::1] first):
    """The golden-section refinement of ``graspcore.quality._square_max``: ``rounds`` steps on the
    brackets [lo, hi] (k,) of the running finger's offset, S at (fixed u_fixed, running
    u(base + x)) with finger 1 the fixed one where ``first``; returns the largest S seen, ``best``
    included. The numpy loop's arithmetic step for step (its ``max(best, np.max(f))`` skips a
    round with a NaN), with ``u_of_s`` (``param_of_arc_length`` of the arc table, called on
    ``np.mod(base + x, per)``) the one Python call per round."""
    cdef Table tb = make_table(pieces)
    cdef Py_ssize_t k = lo_in.shape[0], i
    lo_a = np.array(lo_in, dtype=np.float64)
    hi_a = np.array(hi_in, dtype=np.float64)
    x_a = np.empty(2 * k)
    s_a = np.empty(2 * k)
    f_a = np.empty(2 * k)
    cdef double[::1] lo = lo_a, hi = hi_a, x = x_a, s = s_a, f = f_a
    cdef const double[::1] um
    cdef double fmx, gap
    cdef bint nan
    cdef int it
    for it in range(rounds):
        for i in range(k):
            x[i] = hi[i] - golden * (hi[i] - lo[i])
            x[k + i] = lo[i] + golden * (hi[i] - lo[i])
        for i in range(2 * k):
            s[i] = np_mod(base[i] + x[i], per)
        um = u_of_s(s_a)
        with nogil:
            for i in range(2 * k):
                if first[i]:
                    f[i] = friction(pair_of(frame_at(tb, u_fixed[i]), frame_at(tb, um[i])))
                else:
                    f[i] = friction(pair_of(frame_at(tb, um[i]), frame_at(tb, u_fixed[i])))
            nan = False
            fmx = f[0]
            for i in range(2 * k):
                if isnan(f[i]):
                    nan = True
                elif f[i] > fmx:
                    fmx = f[i]
            if not nan and fmx > best:
                best = fmx
            for i in range(k):
                if f[k + i] >= f[i]:  # up: the maximum lies in [x1, hi]
                    lo[i] = x[i]
                else:
                    hi[i] = x[k + i]
    return best
