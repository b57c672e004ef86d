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
from libcpp.vector cimport vector

from graspcore._geometry cimport Frame, Table, frame_at, friction, make_table, pair_of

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
