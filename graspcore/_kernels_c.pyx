# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
# distutils: language = c++
"""Compiled hot loops (Cython, built at install): grid fields, curve tracing and refinement,
Newton, cell predictions, arc length, support, safe ranges.

Use them through :mod:`graspcore._kernels` (named ids and results, the documentation of each
kernel). Every kernel evaluates the contour only through the piece table helpers of
``_geometry.pxd`` and runs its loops without the GIL.
"""

import numpy as np

cimport numpy as cnp
from libc.math cimport atan, atan2, cos, fabs, floor, isfinite, nextafter, rint, sin, sqrt, INFINITY, NAN
from libcpp.vector cimport vector

from graspcore._geometry cimport (
    Derivs, Frame, Pair, Table, constant_speed, critical, derivs_at, feasible, field, field_of, frame_at,
    friction, locate, make_table, pair_of, search_right, set_contact, speed_at, symmetry, system_fields,
)

cnp.import_array()

ctypedef const double[:, ::1] table_t
ctypedef const double[::1] dvec_t


cdef inline double dmin(double a, double b) noexcept nogil:
    return b if b < a else a  # Python min(a, b)


cdef inline double dmax(double a, double b) noexcept nogil:
    return b if b > a else a  # Python max(a, b)


cdef inline Frame frame_from(double rx, double ry, double tx, double ty, double k, double rad) noexcept nogil:
    """A frame from its values; ``rad`` the contact radius (0: point fingers)."""
    cdef Frame f
    f.rx = rx
    f.ry = ry
    f.tx = tx
    f.ty = ty
    f.kappa = k
    f.speed = NAN
    f.px = rx
    f.py = ry
    f.lam = 1.0
    set_contact(&f, rad)
    return f


# ---------------------------------------------------------------------------- grid fields
cdef extern from *:
    # no aliasing between the grids and the node rows: lets the compiler vectorize the rows
    ctypedef double* dptr "double * __restrict__"
    ctypedef const double* cdptr "const double * __restrict__"


cdef inline void grid_row(Py_ssize_t n, Py_ssize_t i, cdptr rx, cdptr ry, cdptr tx, cdptr ty, cdptr kap, dptr fr,
                          dptr sym, dptr anti, dptr crit, dptr cb1, dptr sb1, double rad) noexcept nogil:
    """Row i of the grids (finger 1 at node i, finger 2 at every node)."""
    cdef Frame fi = frame_from(rx[i], ry[i], tx[i], ty[i], kap[i], rad), fj
    cdef Pair p
    cdef Py_ssize_t j
    for j in range(n):
        fj = frame_from(rx[j], ry[j], tx[j], ty[j], kap[j], rad)
        p = pair_of(fi, fj)
        fr[j] = friction(p)
        sym[j] = symmetry(p)
        crit[j] = critical(p, fi.kappa, fj.kappa)
        anti[j] = p.cn
        cb1[j] = p.cb1
        sb1[j] = p.sb1


cdef inline void friction_row(Py_ssize_t n, Py_ssize_t i, cdptr rx, cdptr ry, cdptr tx, cdptr ty, cdptr kap,
                              dptr fr, double rad) noexcept nogil:
    cdef Frame fi = frame_from(rx[i], ry[i], tx[i], ty[i], kap[i], rad), fj
    cdef Py_ssize_t j
    for j in range(n):
        fj = frame_from(rx[j], ry[j], tx[j], ty[j], kap[j], rad)
        fr[j] = friction(pair_of(fi, fj))


def grid_fields(dvec_t rx, dvec_t ry, dvec_t tx, dvec_t ty, dvec_t kap, double rad=0.0):
    cdef Py_ssize_t n = rx.shape[0], i
    fr_a = np.empty((n, n))
    # the five grids the curves and seeds read (and drop after the analysis) in one block: one
    # allocation, not five. glibc gives back the top of its heap once more than twice its mmap
    # threshold is free there, and that threshold only rises to the size of the largest mapped
    # block freed: five freed 512 KiB grids (256 x 256) went back to the kernel after every
    # analysis and were faulted in afresh by the next (~800 page faults, ~2 ms), where one freed
    # 2.5 MiB block raises the threshold past them (analyze also raises it once per process:
    # analysis._raise_heap_threshold). S stays apart: the result keeps it, and a block would
    # keep the other five alive with it.
    rest = np.empty((5, n, n))
    sym_a, anti_a, crit_a, cb1_a, sb1_a = rest[0], rest[1], rest[2], rest[3], rest[4]
    cdef double[:, ::1] fr = fr_a, sym = sym_a, anti = anti_a, crit = crit_a, cb1 = cb1_a, sb1 = sb1_a
    if n == 0:
        return fr_a, sym_a, anti_a, crit_a, cb1_a, sb1_a
    with nogil:
        for i in range(n):
            grid_row(n, i, &rx[0], &ry[0], &tx[0], &ty[0], &kap[0], &fr[i, 0], &sym[i, 0], &anti[i, 0],
                     &crit[i, 0], &cb1[i, 0], &sb1[i, 0], rad)
    return fr_a, sym_a, anti_a, crit_a, cb1_a, sb1_a


def grid_friction(dvec_t rx, dvec_t ry, dvec_t tx, dvec_t ty, dvec_t kap, double rad=0.0):
    cdef Py_ssize_t n = rx.shape[0], i
    fr_a = np.empty((n, n))
    cdef double[:, ::1] fr = fr_a
    if n == 0:
        return fr_a
    with nogil:
        for i in range(n):
            friction_row(n, i, &rx[0], &ry[0], &tx[0], &ty[0], &kap[0], &fr[i, 0], rad)
    return fr_a


# ---------------------------------------------------------------------------- 1-D root refinement
cdef struct Root:
    double u, residual
    bint feasible


cdef inline double field_moving(Table tb, int fid, bint first, double u, Frame fixed, bint* feas) noexcept nogil:
    """Field with one finger at parameter u and the other at a known frame; sets whether the
    grasp there is feasible."""
    cdef Frame f = frame_at(tb, u)
    cdef Pair p
    cdef double value
    if first:
        p = pair_of(f, fixed)
        value = field(fid, p, f.kappa, fixed.kappa)
    else:
        p = pair_of(fixed, f)
        value = field(fid, p, fixed.kappa, f.kappa)
    feas[0] = feasible(p)
    return value


cdef inline double falsi_point(double a, double b, double fa, double fb) noexcept nogil:
    """The secant point of the bracket; its middle if that leaves it."""
    cdef double c = b - fb * (b - a) / (fb - fa)
    if not (dmin(a, b) <= c <= dmax(a, b)):
        c = 0.5 * (a + b)
    return c


cdef inline void illinois_update(double* a, double* b, double* fa, double* fb, double c, double fc) noexcept nogil:
    """The bracket after f(c) = fc (b the newest end): the Illinois rule halves the stale end's
    value when the sign repeats."""
    if (fc > 0) == (fb[0] > 0):
        fa[0] *= 0.5
    else:
        a[0] = b[0]
        fa[0] = fb[0]
    b[0] = c
    fb[0] = fc


cdef Root refine_on_edge(Table tb, int fid, bint first, double lo, double hi, double flo, double fhi,
                         Frame fixed) noexcept nogil:
    """Illinois regula falsi for the field's zero between u = lo and u = hi."""
    cdef Root r
    cdef double x = lo if fabs(flo) <= fabs(fhi) else hi
    cdef double fxv = flo if fabs(flo) <= fabs(fhi) else fhi
    cdef bint feas = False
    cdef double c, fc
    cdef int it
    if flo != 0 and fhi != 0 and (flo > 0) != (fhi > 0):
        for it in range(60):
            c = falsi_point(lo, hi, flo, fhi)
            fc = field_moving(tb, fid, first, c, fixed, &feas)
            x = c
            fxv = fc
            illinois_update(&lo, &hi, &flo, &fhi, c, fc)
            if fabs(fc) <= 1e-13 or fabs(hi - lo) <= 1e-15:
                break
        r.u = x
        r.residual = fabs(fxv)
        r.feasible = feas
        return r
    field_moving(tb, fid, first, x, fixed, &feas)
    r.u = x
    r.residual = fabs(fxv)
    r.feasible = feas
    return r


cdef inline void cubic_root(double fm, double f0, double f1, double fp, double um, double u0, double u1, double up,
                            double* u_out, double* slope_out) noexcept nogil:
    """Guess for the root on a grid edge from the field at four consecutive nodes (t = -1, 0,
    1, 2; f0, f1 of opposite signs): the root of the cubic through them, mapped to u by the
    cubic through the nodes' u, and df/du there; nan if Newton on the cubic leaves the edge."""
    cdef double d1 = f0 - fm, d2 = f1 - f0, d3 = fp - f1
    cdef double c2 = 0.5 * (d2 - d1)
    cdef double c3 = (0.5 * (d3 - d2) - c2) * (1.0 / 3.0)
    cdef double t = -f0 / d2, p, dp
    cdef int it
    u_out[0] = NAN
    slope_out[0] = NAN
    for it in range(3):
        # Newton form about the nodes -1, 0, 1: p = fm + (t+1) (d1 + t (c2 + (t-1) c3))
        p = fm + (t + 1.0) * (d1 + t * (c2 + (t - 1.0) * c3))
        dp = d1 + (2.0 * t + 1.0) * c2 + (3.0 * t * t - 1.0) * c3
        if dp == 0 or not isfinite(dp):
            return
        t -= p / dp
        if not (0.0 <= t <= 1.0):
            return
    dp = d1 + (2.0 * t + 1.0) * c2 + (3.0 * t * t - 1.0) * c3
    cdef double e1 = u0 - um, e2 = u1 - u0, e3 = up - u1
    cdef double b2 = 0.5 * (e2 - e1)
    cdef double b3 = (0.5 * (e3 - e2) - b2) * (1.0 / 3.0)
    cdef double u = um + (t + 1.0) * (e1 + t * (b2 + (t - 1.0) * b3))
    cdef double du = e1 + (2.0 * t + 1.0) * b2 + (3.0 * t * t - 1.0) * b3
    if du <= 0 or not (u0 <= u <= u1):
        return
    u_out[0] = u
    slope_out[0] = dp / du


cdef Root refine_from_guess(Table tb, int fid, bint first, double lo, double hi, double flo, double fhi,
                            double guess, double slope, Frame fixed) noexcept nogil:
    """:func:`refine_on_edge` from a close guess with an approximate slope: Newton with that
    slope, then secant steps (8 at most); a step that leaves the bracket, or no convergence,
    falls back to regula falsi on the bracket narrowed so far."""
    cdef Root r
    cdef bint feas = False
    cdef double x = guess
    cdef double fxv = field_moving(tb, fid, first, x, fixed, &feas)
    cdef double px = x, pf = fxv, nx
    cdef bint converged = fabs(fxv) <= 1e-13
    cdef double step_slope = slope
    cdef int it
    for it in range(8):
        if converged:
            break
        if (fxv > 0) == (fhi > 0):  # narrow the bracket for the fallback
            hi = x
            fhi = fxv
        else:
            lo = x
            flo = fxv
        if step_slope == 0 or not isfinite(step_slope):
            break
        nx = x - fxv / step_slope
        if not (dmin(lo, hi) < nx < dmax(lo, hi)):
            break
        px = x
        pf = fxv
        x = nx
        fxv = field_moving(tb, fid, first, x, fixed, &feas)
        # a step of 1e-15 in u is a few ulps: the root is placed as well as doubles allow
        converged = fabs(fxv) <= 1e-13 or fabs(x - px) <= 1e-15
        step_slope = (fxv - pf) / (x - px) if x != px else 0.0
    if not converged:
        return refine_on_edge(tb, fid, first, lo, hi, flo, fhi, fixed)
    r.u = x
    r.residual = fabs(fxv)
    r.feasible = feas
    return r


def refine_edges(table_t pieces, int fid, const cnp.npy_bool[::1] moving_first, const double[:, ::1] fixed,
                 dvec_t a, dvec_t b, dvec_t fa, dvec_t fb):
    cdef Table tb = make_table(pieces)
    cdef Py_ssize_t m = a.shape[0], i
    out_a = np.empty(m)
    res_a = np.empty(m)
    feas_a = np.empty(m, dtype=np.bool_)
    cdef double[::1] out = out_a, res = res_a
    cdef cnp.npy_bool[::1] feas = feas_a
    cdef Root r
    with nogil:
        for i in range(m):
            r = refine_on_edge(tb, fid, moving_first[i], a[i], b[i], fa[i], fb[i],
                               frame_from(fixed[i, 0], fixed[i, 1], fixed[i, 2], fixed[i, 3], fixed[i, 4], tb.rad))
            out[i] = r.u
            res[i] = r.residual
            feas[i] = r.feasible
    return out_a, res_a, feas_a


# ---------------------------------------------------------------------------- marching squares
def cell_keys(const double[:, ::1] z, const cnp.npy_bool[:, ::1] hole):
    """Marching-squares key of every cell (see ``_kernels._march_tables``), and the rows and
    columns of the crossed cells in row-major order. Cells marked in ``hole`` ((n, n), or
    (0, 0) for none) get key 0: nothing is traced there."""
    cdef Py_ssize_t n = z.shape[0], i, j, i1, j1, count = 0
    cdef bint has_hole = hole.shape[0] > 0
    keys_a = np.empty((n, n), dtype=np.uint8)
    above_a = np.empty((n, n), dtype=np.uint8)
    cdef cnp.uint8_t[:, ::1] keys = keys_a, above = above_a
    cdef cnp.uint8_t case, k
    cdef bint centre_above
    with nogil:
        # each node's sign once (z > 0: NaN is not above), then the keys from four of them,
        # in branch-free rows the compiler vectorizes (the wrapped last column apart)
        for i in range(n):
            for j in range(n):
                above[i, j] = 1 if z[i, j] > 0 else 0
        for i in range(n):
            i1 = i + 1 if i + 1 < n else 0
            for j in range(n - 1):
                keys[i, j] = above[i, j] | (above[i, j + 1] << 1) | (above[i1, j + 1] << 2) | (above[i1, j] << 3)
            j = n - 1
            keys[i, j] = above[i, j] | (above[i, 0] << 1) | (above[i1, 0] << 2) | (above[i1, j] << 3)
            if has_hole:
                for j in range(n):
                    if hole[i, j]:
                        keys[i, j] = 0
            for j in range(n):
                k = keys[i, j]
                count += (k != 0) & (k != 15)
    rows_a = np.empty(count, dtype=np.int32)
    cols_a = np.empty(count, dtype=np.int32)
    cdef cnp.int32_t[::1] rows = rows_a, cols = cols_a
    count = 0
    with nogil:
        for i in range(n):
            i1 = i + 1 if i + 1 < n else 0
            for j in range(n):
                case = keys[i, j]
                if case == 0 or case == 15:
                    continue
                rows[count] = <cnp.int32_t>i
                cols[count] = <cnp.int32_t>j
                count += 1
                if case == 5 or case == 10:
                    j1 = j + 1 if j + 1 < n else 0
                    # a saddle is split by the sign of the cell mean
                    centre_above = z[i, j] + z[i, j1] + z[i1, j1] + z[i1, j] > 0
                    if centre_above == (case == 5):
                        keys[i, j] = case | 16
    return keys_a, rows_a, cols_a


# per side (bottom, right, top, left): the neighbouring cell's offset and the side it is
# entered by, whether the side is a vertical edge, and the fixed node's offset from (i, j)
cdef Py_ssize_t SIDE_DI[4]
cdef Py_ssize_t SIDE_DJ[4]
cdef int SIDE_OPPOSITE[4]
cdef int SIDE_VERTICAL[4]
cdef int SIDE_FIXED_OFFSET[4]
SIDE_DI[:] = [-1, 0, 1, 0]
SIDE_DJ[:] = [0, 1, 0, -1]
SIDE_OPPOSITE[:] = [2, 3, 0, 1]
SIDE_VERTICAL[:] = [0, 1, 0, 1]
SIDE_FIXED_OFFSET[:] = [0, 1, 1, 0]
cdef enum:
    MARCH_USED = 32  # bits 5 and 6 of a cell's key: its segment 0 / 1 has been traced


cdef inline void side_edge(Py_ssize_t n, Py_ssize_t i, Py_ssize_t j, int side, bint* vertical, Py_ssize_t* fixed,
                           Py_ssize_t* lo, Py_ssize_t* edge) noexcept nogil:
    """Grid edge on ``side`` of cell (i, j): horizontal edges (finger 1 fixed at row i) are
    numbered ``i n + j``, vertical ones ``(n + 1) n + i (n + 1) + j``."""
    cdef Py_ssize_t vert = SIDE_VERTICAL[side]
    cdef Py_ssize_t fi = i + (j - i) * vert + SIDE_FIXED_OFFSET[side]
    cdef Py_ssize_t l = j + (i - j) * vert
    vertical[0] = vert == 1
    fixed[0] = fi
    lo[0] = l
    edge[0] = (1 - vert) * (fi * n + l) + vert * ((n + 1) * n + l * (n + 1) + fi)


cdef struct Vertex:
    bint first
    Py_ssize_t fixed, lo, edge


cdef inline bint blocked(const cnp.npy_bool[:, ::1] hole, bint has_hole, Py_ssize_t n, Py_ssize_t i,
                         Py_ssize_t j) noexcept nogil:
    """Whether a line leaving into cell (i, j) ends there: off the grid (a seam) or a hole."""
    if i < 0 or i >= n or j < 0 or j >= n:
        return True
    return has_hole and hole[i, j]


def trace_lines(const double[:, ::1] z, const cnp.int8_t[:, ::1] partner, const cnp.int8_t[:, ::1] segment,
                const cnp.int8_t[:, ::1] order, const cnp.npy_bool[:, ::1] hole):
    """Marching squares for z = 0 on the wrapped grid, chained into polylines (unrefined).

    ``hole`` ((n, n) cells, or (0, 0) for none): cells where nothing is traced; lines end on
    their sides as they do at the seams. Returns offsets (p + 1,), moving_first, fixed_idx,
    lo_idx and edge id (m,) of every vertex.
    """
    cdef Py_ssize_t n = z.shape[0]
    cdef bint has_hole = hole.shape[0] > 0
    keys_a, rows_a, cols_a = cell_keys(z, hole)
    cdef cnp.uint8_t[:, ::1] keys = keys_a
    cdef cnp.int32_t[::1] cell_rows = rows_a, cell_cols = cols_a
    cdef vector[Vertex] verts
    cdef vector[Py_ssize_t] offsets
    cdef Vertex v
    cdef Py_ssize_t sweep, c_i, ci, cj, i, j, ni, nj, e0, q
    cdef int key, kk, side, s, out, s_in, all_used
    cdef bint inside
    offsets.push_back(0)
    with nogil:
        for sweep in range(2):
            for c_i in range(cell_rows.shape[0]):
                ci = cell_rows[c_i]
                cj = cell_cols[c_i]
                if sweep == 0 and 0 < ci < n - 1 and 0 < cj < n - 1 and not (
                        has_hole and (hole[ci - 1, cj] or hole[ci + 1, cj] or hole[ci, cj - 1] or hole[ci, cj + 1])):
                    continue  # open lines start in the cells along the seams and the holes
                key = keys[ci, cj] & 31
                all_used = 3 * MARCH_USED if (key & 15) == 5 or (key & 15) == 10 else MARCH_USED
                if keys[ci, cj] & all_used == all_used:
                    continue  # every segment of the cell traced already
                for q in range(4):
                    side = order[key, q]
                    if side < 0:
                        break
                    if sweep == 0:
                        # open lines start at the seams (the grid's outer edges) and at holes
                        if not blocked(hole, has_hole, n, ci + SIDE_DI[side], cj + SIDE_DJ[side]):
                            continue
                    elif (side == 0 and ci > 0) or (side == 3 and cj > 0):
                        continue  # met first in the cell below / to the left
                    if keys[ci, cj] & (MARCH_USED << segment[key, side]):
                        continue
                    side_edge(n, ci, cj, side, &v.first, &v.fixed, &v.lo, &v.edge)
                    e0 = v.edge
                    verts.push_back(v)
                    i = ci
                    j = cj
                    s = side
                    while True:
                        kk = keys[i, j] & 31
                        keys[i, j] |= MARCH_USED << segment[kk, s]
                        out = partner[kk, s]
                        ni = i + SIDE_DI[out]
                        nj = j + SIDE_DJ[out]
                        s_in = SIDE_OPPOSITE[out]
                        inside = not blocked(hole, has_hole, n, ni, nj)
                        side_edge(n, i, j, out, &v.first, &v.fixed, &v.lo, &v.edge)
                        if inside and keys[ni, nj] & (MARCH_USED << segment[keys[ni, nj] & 31, s_in]):
                            if v.edge == e0:  # a closed line repeats its first vertex
                                verts.push_back(v)
                            break
                        verts.push_back(v)
                        if not inside:
                            break
                        i = ni
                        j = nj
                        s = s_in
                    offsets.push_back(verts.size())
    cdef Py_ssize_t m = verts.size(), k
    off_a = np.empty(offsets.size(), dtype=np.intp)
    first_a = np.empty(m, dtype=np.bool_)
    fixed_a = np.empty(m, dtype=np.intp)
    lo_a = np.empty(m, dtype=np.intp)
    edge_a = np.empty(m, dtype=np.intp)
    cdef Py_ssize_t[::1] off = off_a, fixed = fixed_a, lo = lo_a, edge = edge_a
    cdef cnp.npy_bool[::1] first = first_a
    for k in range(<Py_ssize_t>offsets.size()):
        off[k] = offsets[k]
    for k in range(m):
        first[k] = verts[k].first
        fixed[k] = verts[k].fixed
        lo[k] = verts[k].lo
        edge[k] = verts[k].edge
    return off_a, first_a, fixed_a, lo_a, edge_a


def refine_lines(table_t pieces, int fid, const double[:, ::1] z, const cnp.npy_bool[:, ::1] feasible_grid,
                 dvec_t u_nodes, const double[:, ::1] node_frame, double band,
                 const cnp.npy_bool[::1] moving_first, const Py_ssize_t[::1] fixed_idx, const Py_ssize_t[::1] lo_idx,
                 const Py_ssize_t[::1] edge):
    """Refine every traced vertex on its grid edge; returns u, residual, keep, source (m,)."""
    cdef Table tb = make_table(pieces)
    cdef Py_ssize_t n = z.shape[0], n_h = (n + 1) * n, m = moving_first.shape[0]
    u_a = np.empty(m)
    res_a = np.zeros(m)
    keep_a = np.zeros(m, dtype=np.bool_)
    source_a = np.arange(m, dtype=np.intp)
    done_a = np.zeros(m, dtype=np.bool_)
    vertex_of_edge_a = np.empty(2 * n_h, dtype=np.intp)
    below_a = np.empty(m, dtype=np.intp)
    cdef double[::1] u = u_a, res = res_a
    cdef cnp.npy_bool[::1] keep = keep_a, done = done_a
    cdef Py_ssize_t[::1] source = source_a, vertex_of_edge = vertex_of_edge_a, below = below_a
    cdef Py_ssize_t v, w, q, fi, lo, f, lo1, mirror, lm, lp, n_below = 0, sweep
    cdef bint first, flo, fhi, above
    cdef double zlo, zhi, t, u_lo, u_hi, gap, guess, slope, u_m, u_p, zm, zp
    cdef Root r
    cdef Frame fixed
    with nogil:
        # edge -> its (last) vertex; entries for other edges are garbage, told apart by `edge`
        for v in range(m):
            vertex_of_edge[edge[v]] = v
        # The fields are exactly symmetric or antisymmetric under the finger swap, and regula
        # falsi is invariant under f -> -f: the vertex on the mirror edge has the very same
        # root. So vertices above the diagonal are refined, those below copy theirs.
        for sweep in range(2):
            for q in range(m if sweep == 0 else n_below):
                v = q if sweep == 0 else below[q]
                first = moving_first[v]
                fi = fixed_idx[v]
                lo = lo_idx[v]
                f = fi if fi < n else 0
                lo1 = lo + 1 if lo + 1 < n else 0
                if first:  # column fi fixed (finger 2), finger 1 moves
                    zlo = z[lo, f]
                    zhi = z[lo1, f]
                    flo = feasible_grid[lo, f]
                    fhi = feasible_grid[lo1, f]
                    mirror = fi * n + lo
                else:  # row fi fixed (finger 1), finger 2 moves
                    zlo = z[f, lo]
                    zhi = z[f, lo1]
                    flo = feasible_grid[f, lo]
                    fhi = feasible_grid[f, lo1]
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
                        u[v] = u[w]
                        res[v] = res[w]
                        keep[v] = keep[w]
                        source[v] = source[w]
                        done[v] = True
                        continue
                done[v] = True
                u_lo = u_nodes[lo]
                u_hi = u_nodes[lo + 1] if lo + 1 < n else 1.0 + u_nodes[0]
                u[v] = u_lo if fabs(zlo) <= fabs(zhi) else u_hi
                gap = fabs(lo + t - fi)
                if gap >= n:  # gap % n (exact: n <= gap < 2n)
                    gap -= n
                gap = dmin(gap, n - gap)
                if not (flo or fhi) or gap <= band - 1.0:
                    continue
                fixed = frame_from(node_frame[f, 0], node_frame[f, 1], node_frame[f, 2], node_frame[f, 3],
                                   node_frame[f, 4], tb.rad)
                guess = NAN
                slope = NAN
                if zlo != 0 and zhi != 0 and (zlo > 0) != (zhi > 0):
                    # the grid's cubic through the edge and its two neighbours along the line
                    lm = lo - 1 if lo > 0 else n - 1
                    lp = lo + 2 if lo + 2 < n else lo + 2 - n
                    u_m = u_nodes[lm] - (1.0 if lo == 0 else 0.0)
                    u_p = u_nodes[lp] + (1.0 if lo + 2 >= n else 0.0)
                    if first:
                        zm = z[lm, f]
                        zp = z[lp, f]
                    else:
                        zm = z[f, lm]
                        zp = z[f, lp]
                    cubic_root(zm, zlo, zhi, zp, u_m, u_lo, u_hi, u_p, &guess, &slope)
                if isfinite(guess):
                    r = refine_from_guess(tb, fid, first, u_lo, u_hi, zlo, zhi, guess, slope, fixed)
                else:
                    r = refine_on_edge(tb, fid, first, u_lo, u_hi, zlo, zhi, fixed)
                u[v] = r.u
                res[v] = r.residual
                keep[v] = r.feasible
    return u_a, res_a, keep_a, source_a


cdef double arc_length_one(Table tb, Py_ssize_t nq, const double* cum, const double* gl_x, const double* gl_w,
                           Py_ssize_t ng, double u) noexcept nogil:
    cdef double uu = u - floor(u)
    cdef Py_ssize_t idx = <Py_ssize_t>(uu * nq), g
    if idx > nq - 1:
        idx = nq - 1
    cdef double start = idx / <double>nq
    cdef double w = uu - start
    cdef double sp = constant_speed(tb, (idx * tb.m) // nq)
    if sp >= 0:  # arcs and lines: exact
        return cum[idx] + sp * w
    cdef double acc = 0.0
    for g in range(ng):
        acc += gl_w[g] * speed_at(tb, start + 0.5 * w * (gl_x[g] + 1.0))
    return cum[idx] + 0.5 * w * acc


def assemble_curve(const Py_ssize_t[::1] offsets, const cnp.npy_bool[::1] moving_first,
                   const Py_ssize_t[::1] fixed_idx, const Py_ssize_t[::1] lo_idx, dvec_t u_root, dvec_t residual,
                   const cnp.npy_bool[::1] keep, const Py_ssize_t[::1] source, dvec_t s_nodes, double perimeter,
                   double band, table_t pieces, Py_ssize_t nq, dvec_t cum, dvec_t gl_x, dvec_t gl_w):
    cdef Table tb = make_table(pieces)
    cdef Py_ssize_t m = u_root.shape[0], n = s_nodes.shape[0], v, lo, fi, line, stop, a
    s_move_a = np.full(m, np.nan)
    points_a = np.empty((m, 2))
    kept_a = np.array(keep, dtype=np.bool_)
    cdef double[::1] s_move = s_move_a
    cdef double[:, ::1] points = points_a
    cdef cnp.npy_bool[::1] kept = kept_a
    cdef double worst = 0.0, sm, sf, s1, s2, gap
    cdef vector[Py_ssize_t] starts, ends
    with nogil:
        for v in range(m):
            if source[v] == v and keep[v]:
                s_move[v] = arc_length_one(tb, nq, &cum[0], &gl_x[0], &gl_w[0], gl_x.shape[0], u_root[v])
        for v in range(m):
            sm = s_move[source[v]]
            lo = lo_idx[v]
            if u_root[v] >= 1.0:
                sm = perimeter
            elif lo == n - 1 and sm < s_nodes[lo]:
                sm += perimeter
            fi = fixed_idx[v]
            sf = s_nodes[fi] if fi < n else perimeter
            if moving_first[v]:
                s1 = sm
                s2 = sf
            else:
                s1 = sf
                s2 = sm
            gap = fabs(s1 - s2)
            gap = dmin(gap, perimeter - gap)
            if gap <= band:
                kept[v] = False
            if kept[v] and residual[v] > worst:
                worst = residual[v]
            points[v, 0] = s1
            points[v, 1] = s2
        for line in range(offsets.shape[0] - 1):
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
                    starts.push_back(a)
                    ends.push_back(v)
    return points_a, np.array(starts, dtype=np.intp), np.array(ends, dtype=np.intp), worst


# ---------------------------------------------------------------------------- Newton and seeds
cdef inline void two_fields(int fa, int fb, Frame f1, Frame f2, double* a, double* b) noexcept nogil:
    cdef Pair p = pair_of(f1, f2)
    a[0] = field(fa, p, f1.kappa, f2.kappa)
    b[0] = field(fb, p, f1.kappa, f2.kappa)


cdef inline bint near_on_torus(double p, double q, double a, double b, double tol) noexcept nogil:
    """(p, q) within ``tol`` of (a, b) in each coordinate, mod 1."""
    cdef double dp = fabs(p - a)
    dp -= floor(dp)
    cdef double dq = fabs(q - b)
    dq -= floor(dq)
    return dmin(dp, 1.0 - dp) < tol and dmin(dq, 1.0 - dq) < tol


def newton(table_t pieces, int system, dvec_t u1, dvec_t u2, double max_step, int iterations, dvec_t parent1,
           dvec_t parent2):
    cdef Table tb = make_table(pieces)
    cdef bint check_parent = parent1.shape[0] == u1.shape[0]
    cdef int fa, fb
    system_fields(system, &fa, &fb)
    cdef double h = 1.5e-8
    cdef Py_ssize_t m = u1.shape[0], i
    x1_a = np.array(u1, dtype=np.float64)
    x2_a = np.array(u2, dtype=np.float64)
    res_a = np.empty(m)
    cdef double[::1] x1 = x1_a, x2 = x2_a, res = res_a
    cdef double p, q, f0, g0, fp, gp, j11, j12, j21, j22, det, d1, d2, norm
    cdef bint evaluated
    cdef Frame f1, f2, fpf
    cdef int it
    with nogil:
        for i in range(m):
            p = x1[i]
            q = x2[i]
            # the fields at (p, q) are known when the loop stops on a small residual
            f0 = NAN
            g0 = NAN
            evaluated = False
            for it in range(iterations):
                f1 = frame_at(tb, p)
                f2 = frame_at(tb, q)
                two_fields(fa, fb, f1, f2, &f0, &g0)
                evaluated = True
                if dmax(fabs(f0), fabs(g0)) < 1e-14:
                    break
                fpf = frame_at(tb, p + h)
                two_fields(fa, fb, fpf, f2, &fp, &gp)
                j11 = (fp - f0) / h
                j21 = (gp - g0) / h
                fpf = frame_at(tb, q + h)
                two_fields(fa, fb, f1, fpf, &fp, &gp)
                j12 = (fp - f0) / h
                j22 = (gp - g0) / h
                det = j11 * j22 - j12 * j21
                if det == 0 or not isfinite(det):
                    break
                d1 = -(j22 * f0 - j12 * g0) / det
                d2 = -(-j21 * f0 + j11 * g0) / det
                norm = sqrt(d1 * d1 + d2 * d2)
                if norm > max_step:
                    d1 *= max_step / norm
                    d2 *= max_step / norm
                p += d1
                q += d2
                evaluated = False
                if norm < 1e-13:
                    break
                if check_parent and near_on_torus(p, q, parent1[i], parent2[i], 1e-7):
                    break
            if check_parent and near_on_torus(p, q, parent1[i], parent2[i], 1e-7):
                x1[i] = p - floor(p)
                x2[i] = q - floor(q)
                res[i] = INFINITY
                continue
            if not evaluated:
                two_fields(fa, fb, frame_at(tb, p), frame_at(tb, q), &f0, &g0)
            x1[i] = p - floor(p)
            x2[i] = q - floor(q)
            res[i] = dmax(fabs(f0), fabs(g0))
    return x1_a, x2_a, res_a


cdef void system_jacobians_into(Table tb, int system, dvec_t u1, dvec_t u2, double[:, :, ::1] out) noexcept nogil:
    cdef int fa, fb
    system_fields(system, &fa, &fb)
    cdef double h = 1e-7, fp, gp, fm, gm
    cdef Py_ssize_t i
    cdef Frame f1, f2
    for i in range(u1.shape[0]):
        f1 = frame_at(tb, u1[i])
        f2 = frame_at(tb, u2[i])
        two_fields(fa, fb, frame_at(tb, u1[i] + h), f2, &fp, &gp)
        two_fields(fa, fb, frame_at(tb, u1[i] - h), f2, &fm, &gm)
        out[i, 0, 0] = (fp - fm) / (2 * h)
        out[i, 1, 0] = (gp - gm) / (2 * h)
        two_fields(fa, fb, f1, frame_at(tb, u2[i] + h), &fp, &gp)
        two_fields(fa, fb, f1, frame_at(tb, u2[i] - h), &fm, &gm)
        out[i, 0, 1] = (fp - fm) / (2 * h)
        out[i, 1, 1] = (gp - gm) / (2 * h)


def system_jacobians(table_t pieces, int system, dvec_t u1, dvec_t u2):
    out_a = np.empty((u1.shape[0], 2, 2))
    cdef double[:, :, ::1] out = out_a
    cdef Table tb = make_table(pieces)
    with nogil:
        system_jacobians_into(tb, system, u1, u2, out)
    return out_a


cdef void svd_into(const double[:, :, ::1] jac, double[:, ::1] sig, double[:, ::1] vmin,
                   double[:, ::1] wmin) noexcept nogil:
    cdef Py_ssize_t i
    cdef double a, b, c, d, p, q, r, theta, ct, st, jx, jy, smax, smin, vx, vy, wx, wy
    for i in range(jac.shape[0]):
        a = jac[i, 0, 0]
        b = jac[i, 0, 1]
        c = jac[i, 1, 0]
        d = jac[i, 1, 1]
        # JᵀJ = [[p, q], [q, r]]
        p = a * a + c * c
        q = a * b + c * d
        r = b * b + d * d
        theta = 0.5 * atan2(2.0 * q, p - r)
        ct = cos(theta)
        st = sin(theta)
        # J v_max and its length σ_max
        jx = a * ct + b * st
        jy = c * ct + d * st
        smax = sqrt(jx * jx + jy * jy)
        smin = fabs(a * d - b * c) / smax if smax > 0 else 0.0
        vx = -st
        vy = ct
        if smax > 0:
            wx = -jy / smax  # ⟂ the left vector of σ_max
            wy = jx / smax
        else:
            wx = 1.0
            wy = 0.0
        # orient w so that J v = σ_min w
        if (a * vx + b * vy) * wx + (c * vx + d * vy) * wy < 0:
            wx = -wx
            wy = -wy
        sig[i, 0] = smax
        sig[i, 1] = smin
        vmin[i, 0] = vx
        vmin[i, 1] = vy
        wmin[i, 0] = wx
        wmin[i, 1] = wy


def svd_2x2(const double[:, :, ::1] jac):
    cdef Py_ssize_t m = jac.shape[0]
    sig_a = np.empty((m, 2))
    v_a = np.empty((m, 2))
    w_a = np.empty((m, 2))
    cdef double[:, ::1] sig = sig_a, vmin = v_a, wmin = w_a
    with nogil:
        svd_into(jac, sig, vmin, wmin)
    return sig_a, v_a, w_a


def fold_partner_starts(table_t pieces, int system, dvec_t u1, dvec_t u2, double step):
    cdef Table tb = make_table(pieces)
    cdef Py_ssize_t n = tb.m, m = u1.shape[0], i, q, which, count = 0
    cdef int fa, fb
    system_fields(system, &fa, &fb)
    jac_a = np.empty((m, 2, 2))
    sing_a = np.empty((m, 2))
    null_a = np.empty((m, 2))
    left_a = np.empty((m, 2))
    t_star_a = np.empty(m)
    near1_a = np.empty(m, dtype=np.bool_)
    near2_a = np.empty(m, dtype=np.bool_)
    mirror1_a = np.empty(m)
    mirror2_a = np.empty(m)
    cdef Py_ssize_t cap = 8 * m
    p1_a = np.empty(cap)
    p2_a = np.empty(cap)
    parent_a = np.empty(cap, dtype=np.intp)
    cdef double[:, :, ::1] jac = jac_a
    cdef double[:, ::1] sing = sing_a, null = null_a, left = left_a
    cdef double[::1] t_star = t_star_a, mirror1 = mirror1_a, mirror2 = mirror2_a, p1 = p1_a, p2 = p2_a
    cdef cnp.npy_bool[::1] near1 = near1_a, near2 = near2_a
    cdef Py_ssize_t[::1] parent = parent_a
    cdef double hv = 1e-4, curv, ts, t, a, b, k1, k2
    cdef double f[3]
    cdef double g[3]
    cdef double offsets[5]
    cdef double multiples[5]
    cdef double probe[3]
    offsets[:] = [-step, step, 0.0, 0.0, 0.0]
    multiples[:] = [0.0, 0.0, 0.6, 1.0, 1.5]
    probe[:] = [0.0, hv, -hv]
    with nogil:
        system_jacobians_into(tb, system, u1, u2, jac)
        svd_into(jac, sing, null, left)  # σ_min's vectors
        for i in range(m):
            for q in range(3):
                t = probe[q]
                a = u1[i] + t * null[i, 0] if q > 0 else u1[i]
                b = u2[i] + t * null[i, 1] if q > 0 else u2[i]
                two_fields(fa, fb, frame_at(tb, a), frame_at(tb, b), &f[q], &g[q])
            # F(x + t v) ≈ t σ w + t²/2 F_vv along the null direction v
            curv = left[i, 0] * ((f[1] + f[2] - 2 * f[0]) / (hv * hv)) + left[i, 1] * (
                (g[1] + g[2] - 2 * g[0]) / (hv * hv))
            ts = -2.0 * sing[i, 1] / curv if fabs(curv) > 0 else INFINITY
            t_star[i] = ts if fabs(ts) < 4 * step else 0.0
        for i in range(m):
            k1 = rint(u1[i] * n) / n  # the nearest joint between pieces (ties to even, as round)
            k2 = rint(u2[i] * n) / n
            near1[i] = fabs(u1[i] - k1) < 2 * step
            near2[i] = fabs(u2[i] - k2) < 2 * step
            mirror1[i] = 2 * k1 - u1[i] if near1[i] else u1[i]
            mirror2[i] = 2 * k2 - u2[i] if near2[i] else u2[i]
        for q in range(5):
            for i in range(m):
                t = offsets[q] + multiples[q] * t_star[i]
                if t != 0:
                    p1[count] = u1[i] + t * null[i, 0]
                    p2[count] = u2[i] + t * null[i, 1]
                    parent[count] = i
                    count += 1
        for which in range(3):
            for i in range(m):
                if which == 0 and near1[i]:
                    p1[count] = mirror1[i]
                    p2[count] = u2[i]
                elif which == 1 and near2[i]:
                    p1[count] = u1[i]
                    p2[count] = mirror2[i]
                elif which == 2 and near1[i] and near2[i]:
                    p1[count] = mirror1[i]
                    p2[count] = mirror2[i]
                else:
                    continue
                parent[count] = i
                count += 1
    return p1_a[:count].copy(), p2_a[:count].copy(), parent_a[:count].copy()


def grasp_readouts(table_t pieces, dvec_t u1, dvec_t u2):
    cdef Table tb = make_table(pieces)
    cdef Py_ssize_t m = u1.shape[0], i, k
    fingers_a = np.empty((m, 2, 7))
    pairs_a = np.empty((m, 10))
    cdef double[:, :, ::1] fingers = fingers_a
    cdef double[:, ::1] pairs = pairs_a
    cdef Frame fr[2]
    cdef Pair p
    cdef double nx, ny, kap, j11, j12, j21, j22
    with nogil:
        for i in range(m):
            fr[0] = frame_at(tb, u1[i])
            fr[1] = frame_at(tb, u2[i])
            p = pair_of(fr[0], fr[1])
            for k in range(2):
                nx = fr[k].ty
                ny = -fr[k].tx
                kap = fr[k].kappa
                fingers[i, k, 0] = fr[k].rx
                fingers[i, k, 1] = fr[k].ry
                fingers[i, k, 2] = nx
                fingers[i, k, 3] = ny
                fingers[i, k, 4] = kap
                fingers[i, k, 5] = fr[k].rx - nx / kap if kap != 0 else NAN
                fingers[i, k, 6] = fr[k].ry - ny / kap if kap != 0 else NAN
            j11 = -p.a1 / p.ell - fr[0].kappa
            j12 = p.a2 / p.ell
            j21 = p.a1 / p.ell
            j22 = -p.a2 / p.ell + fr[1].kappa
            pairs[i, 0] = p.ell
            pairs[i, 1] = atan2(p.sb1, p.cb1)
            pairs[i, 2] = -atan2(p.sb2, p.cb2)
            pairs[i, 3] = friction(p)
            pairs[i, 4] = 1.0 if feasible(p) else 0.0
            pairs[i, 5] = j11
            pairs[i, 6] = j12
            pairs[i, 7] = j21
            pairs[i, 8] = j22
            pairs[i, 9] = j11 * j22 - j12 * j21
    return fingers_a, pairs_a


def pair_fields_at(table_t pieces, dvec_t u1, dvec_t u2):
    cdef Table tb = make_table(pieces)
    cdef Py_ssize_t m = u1.shape[0], i
    out_a = np.empty((11, m))
    cdef double[:, ::1] out = out_a
    cdef Frame f1, f2
    cdef Pair p
    with nogil:
        for i in range(m):
            f1 = frame_at(tb, u1[i])
            f2 = frame_at(tb, u2[i])
            p = pair_of(f1, f2)
            out[0, i] = p.cb1
            out[1, i] = p.sb1
            out[2, i] = p.cb2
            out[3, i] = p.sb2
            out[4, i] = p.ell
            out[5, i] = p.a1
            out[6, i] = p.a2
            out[7, i] = f1.kappa
            out[8, i] = f2.kappa
            out[9, i] = p.cn
            out[10, i] = f1.ty * f2.ty + f1.tx * f2.tx  # n_i = (t_iy, -t_ix)
    return out_a


cdef inline void bilinear(const double[:, :] f, Py_ssize_t i, Py_ssize_t i1, Py_ssize_t j, Py_ssize_t j1,
                          double* m0, double* mx, double* my) noexcept nogil:
    """Mean and the two slopes of ``f`` over cell (i, j) (x along axis 0, y along axis 1)."""
    cdef double a = f[i, j], b = f[i1, j], c = f[i, j1], d = f[i1, j1]
    m0[0] = 0.25 * (a + b + c + d)
    mx[0] = 0.5 * (b + d - a - c)
    my[0] = 0.5 * (c + d - a - b)


cdef inline bint cell_root(double f0, double fx, double fy, double g0, double gx, double gy, double* x,
                           double* y) noexcept nogil:
    """Root of the linearised pair in cell units if within one cell of the cell's middle."""
    cdef double det = fx * gy - fy * gx
    cdef double num_x = gy * f0 - fy * g0
    cdef double num_y = -gx * f0 + fx * g0
    cdef double bound = 1.000001 * fabs(det)
    if not (fabs(num_x) < bound and fabs(num_y) < bound) or det == 0 or not isfinite(det):
        return False
    x[0] = 0.5 - num_x / det
    y[0] = 0.5 - num_y / det
    return -0.5 < x[0] < 1.5 and -0.5 < y[0] < 1.5


def seed_cell_predictions(const double[:, :] sin_b1, const double[:, :] sin_b2, const double[:, :] sym,
                          const double[:, :] anti, const double[:, :] crit, const double[:, :] friction_grid,
                          Py_ssize_t band, double type2_s_max):
    cdef Py_ssize_t n = sym.shape[0], i, i1, j, j1, ahead, stop
    cdef int system
    cdef double corner_s, f0, fx, fy, g0, gx, gy, c0, cx, cy, x, y
    cdef vector[Py_ssize_t] systems, rows, cols
    cdef vector[double] xs, ys
    stop = n // 2 + 2 if n // 2 + 2 < n else n
    with nogil:
        for i in range(n):
            i1 = i + 1 if i + 1 < n else 0
            for ahead in range(band + 1, stop):
                j = i + ahead
                if j >= n:
                    j -= n
                j1 = j + 1 if j + 1 < n else 0
                corner_s = dmin(dmin(friction_grid[i, j], friction_grid[i1, j]),
                                dmin(friction_grid[i, j1], friction_grid[i1, j1]))
                if not corner_s < INFINITY:
                    continue
                bilinear(sin_b1, i, i1, j, j1, &f0, &fx, &fy)
                bilinear(sin_b2, i, i1, j, j1, &g0, &gx, &gy)
                if cell_root(f0, fx, fy, g0, gx, gy, &x, &y):
                    systems.push_back(0)
                    rows.push_back(i)
                    cols.push_back(j)
                    xs.push_back(x)
                    ys.push_back(y)
                if not corner_s <= type2_s_max:
                    continue
                bilinear(crit, i, i1, j, j1, &c0, &cx, &cy)
                for system in range(1, 3):
                    if system == 1:
                        bilinear(sym, i, i1, j, j1, &f0, &fx, &fy)
                    else:
                        bilinear(anti, i, i1, j, j1, &f0, &fx, &fy)
                    if cell_root(f0, fx, fy, c0, cx, cy, &x, &y):
                        systems.push_back(system)
                        rows.push_back(i)
                        cols.push_back(j)
                        xs.push_back(x)
                        ys.push_back(y)
    return (np.array(systems, dtype=np.intp), np.array(rows, dtype=np.intp), np.array(cols, dtype=np.intp),
            np.array(xs, dtype=np.float64), np.array(ys, dtype=np.float64))


def support_newton(table_t pieces, const double[:, ::1] e, dvec_t starts, double du):
    cdef Table tb = make_table(pieces)
    cdef Py_ssize_t m = starts.shape[0], i
    u_a = np.empty(m)
    h_a = np.empty(m)
    p_a = np.empty((m, 2))
    cdef double[::1] u_out = u_a, h_out = h_a
    cdef double[:, ::1] p_out = p_a
    cdef double ex, ey, u, g, dg, step, u_new, moved
    cdef Derivs d
    cdef Frame f
    cdef int it
    with nogil:
        for i in range(m):
            ex = e[i, 0]
            ey = e[i, 1]
            u = starts[i]
            for it in range(30):
                d = derivs_at(tb, u)
                g = ex * d.x1 + ey * d.y1
                dg = ex * d.x2 + ey * d.y2
                step = -g / dg if dg < 0 else (du if g > 0 else (-du if g < 0 else 0.0))
                u_new = dmin(dmax(u + step, starts[i] - du), starts[i] + du)
                moved = fabs(u_new - u)
                u = u_new
                if moved < 1e-15:
                    break
            f = frame_at(tb, u)
            u_out[i] = u
            h_out[i] = ex * f.rx + ey * f.ry
            p_out[i, 0] = f.rx
            p_out[i, 1] = f.ry
    return u_a, h_a, p_a


def distinct_pairs(const Py_ssize_t[::1] type_id, dvec_t lo, dvec_t hi, const Py_ssize_t[::1] order, double tol):
    cdef Py_ssize_t m = lo.shape[0], oi, i, q, k, n_kept = 0
    keep_a = np.zeros(m, dtype=np.bool_)
    kept_a = np.empty(m, dtype=np.intp)
    cdef cnp.npy_bool[::1] keep = keep_a
    cdef Py_ssize_t[::1] kept = kept_a
    cdef bint duplicate
    cdef double a, b, c, d
    with nogil:
        for oi in range(m):
            i = order[oi]
            duplicate = False
            for q in range(n_kept):
                k = kept[q]
                if type_id[k] != type_id[i]:
                    continue
                a = lo[i]
                b = hi[i]
                c = lo[k]
                d = hi[k]
                if near_on_torus(a, b, c, d, tol) or near_on_torus(a, b, d, c, tol):
                    duplicate = True
                    break
            if not duplicate:
                keep[i] = True
                kept[n_kept] = i
                n_kept += 1
    return keep_a


# ---------------------------------------------------------------------------- curve evaluation
def subinterval_lengths(table_t pieces, Py_ssize_t nq, dvec_t gl_x, dvec_t gl_w):
    cdef Table tb = make_table(pieces)
    out_a = np.empty(nq)
    cdef double[::1] out = out_a
    cdef double w = 1.0 / nq, start, sp, acc
    cdef Py_ssize_t i, g
    with nogil:
        for i in range(nq):
            start = i * w
            sp = constant_speed(tb, (i * tb.m) // nq)
            if sp >= 0:
                out[i] = sp * w
                continue
            acc = 0.0
            for g in range(gl_x.shape[0]):
                acc += gl_w[g] * speed_at(tb, start + 0.5 * w * (gl_x[g] + 1.0))
            out[i] = 0.5 * w * acc
    return out_a


def curve_frames(table_t pieces, dvec_t u):
    cdef Table tb = make_table(pieces)
    cdef Py_ssize_t m = u.shape[0], i
    out_a = np.empty((m, 6))
    cdef double[:, ::1] out = out_a
    cdef Frame f
    with nogil:
        for i in range(m):
            f = frame_at(tb, u[i])
            out[i, 0] = f.rx
            out[i, 1] = f.ry
            out[i, 2] = f.tx
            out[i, 3] = f.ty
            out[i, 4] = f.kappa
            out[i, 5] = f.speed
    return out_a


def arc_length(table_t pieces, Py_ssize_t nq, dvec_t cum, dvec_t gl_x, dvec_t gl_w, dvec_t u):
    cdef Table tb = make_table(pieces)
    cdef Py_ssize_t m = u.shape[0], i
    out_a = np.empty(m)
    cdef double[::1] out = out_a
    with nogil:
        for i in range(m):
            out[i] = arc_length_one(tb, nq, &cum[0], &gl_x[0], &gl_w[0], gl_x.shape[0], u[i])
    return out_a


def param_of_arc_length(table_t pieces, Py_ssize_t nq, dvec_t cum, dvec_t gl_x, dvec_t gl_w, dvec_t s):
    cdef Table tb = make_table(pieces)
    cdef Py_ssize_t m = s.shape[0], i, idx, ncum = cum.shape[0]
    out_a = np.empty(m)
    cdef double[::1] out = out_a
    cdef double top = nextafter(1.0, 0.0), target, span, u, step
    cdef int it
    with nogil:
        for i in range(m):
            target = s[i]
            idx = search_right(&cum[0], ncum, target) - 1
            if idx < 0:
                idx = 0
            if idx > nq - 1:
                idx = nq - 1
            span = cum[idx + 1] - cum[idx]
            u = (idx + ((target - cum[idx]) / span if span > 0 else 0.0)) / nq
            for it in range(12):
                step = (arc_length_one(tb, nq, &cum[0], &gl_x[0], &gl_w[0], gl_x.shape[0], u) - target) / speed_at(
                    tb, u)
                u = dmin(dmax(u - step, 0.0), top)
                if fabs(step) < 1e-15:
                    break
            out[i] = u
    return out_a


# ---------------------------------------------------------------------------- stability
cdef inline double abs_alpha1(Table tb, double u1, double u2) noexcept nogil:
    cdef Pair p = pair_of(frame_at(tb, u1), frame_at(tb, u2))
    return fabs(atan2(p.sb1, p.cb1))


cdef inline double field_and_gradient(Table tb, int fid, double x, double y, double hd, double* gx,
                                      double* gy) noexcept nogil:
    """Field at (x, y) and its central-difference gradient, each finger's frame evaluated once
    per offset (6 evaluations, not 10)."""
    cdef Frame f1 = frame_at(tb, x), f2 = frame_at(tb, y)
    cdef double f = field_of(fid, f1, f2)
    gx[0] = (field_of(fid, frame_at(tb, x + hd), f2) - field_of(fid, frame_at(tb, x - hd), f2)) / (2 * hd)
    gy[0] = (field_of(fid, f1, frame_at(tb, y + hd)) - field_of(fid, f1, frame_at(tb, y - hd))) / (2 * hd)
    return f


def ridge_second_difference(table_t pieces, int fid, dvec_t u1, dvec_t u2, dvec_t steps):
    cdef Table tb = make_table(pieces)
    cdef Py_ssize_t m = u1.shape[0], i, si, k
    out_a = np.empty((m, steps.shape[0]))
    cdef double[:, ::1] out = out_a
    cdef double hd = 1e-7, p, q, gx, gy, gn, tx, ty, a0, total, sgn, x, y, f, fx, fy, g2
    cdef int it
    with nogil:
        for i in range(m):
            p = u1[i]
            q = u2[i]
            field_and_gradient(tb, fid, p, q, hd, &gx, &gy)
            gn = sqrt(gx * gx + gy * gy)
            tx = -gy / gn
            ty = gx / gn
            a0 = abs_alpha1(tb, p, q)
            for si in range(steps.shape[0]):
                total = -2.0 * a0
                for k in range(2):
                    sgn = 1.0 if k == 0 else -1.0
                    x = p + sgn * steps[si] * tx
                    y = q + sgn * steps[si] * ty
                    for it in range(30):
                        f = field_and_gradient(tb, fid, x, y, hd, &fx, &fy)
                        if fabs(f) < 1e-14:
                            break
                        g2 = fx * fx + fy * fy
                        if g2 == 0:
                            break
                        x -= f * fx / g2
                        y -= f * fy / g2
                    total += abs_alpha1(tb, x, y)
                out[i, si] = total
    return out_a


cdef inline double friction_moved(Table tb, int finger, double x, Frame other) noexcept nogil:
    """S with finger ``finger`` at parameter x and the other one at a known frame."""
    cdef Frame f = frame_at(tb, x)
    if finger == 0:
        return friction(pair_of(f, other))
    return friction(pair_of(other, f))


cdef enum:
    SCAN_STRIDE = 4


cdef inline bint reaches(double f, double mu, double target) noexcept nogil:
    """atan(S) - atan(μ) >= 0, without the atan away from μ (atan is monotone)."""
    if f >= mu:
        return True
    if f < mu * (1.0 - 1e-9):
        return False
    return atan(f) - target >= 0


def safe_roots(table_t pieces, dvec_t u1, dvec_t u2, double mu, dvec_t scan):
    cdef Table tb = make_table(pieces)
    cdef Py_ssize_t m = u1.shape[0], ns = scan.shape[0], i, q, q_prev, qq
    out_a = np.full((m, 2, 2), np.nan)
    cdef double[:, :, ::1] out = out_a
    cdef double target = atan(mu), sign, base, other, lo, s_lo, hi, f_hi, x, f, xx, ff, a, b, fa, fb, c, fc
    cdef int finger, side, it
    cdef Frame of
    with nogil:
        for i in range(m):
            for finger in range(2):
                for side in range(2):
                    sign = -1.0 if side == 0 else 1.0
                    base = u1[i] if finger == 0 else u2[i]
                    other = u2[i] if finger == 0 else u1[i]
                    of = frame_at(tb, other)  # the fixed finger, once
                    lo = base
                    s_lo = friction_moved(tb, finger, base, of)
                    hi = NAN
                    f_hi = 0.0
                    # every 4th offset first; at the first that reaches μ, the three skipped
                    # before it in order, so that the bracket is the first crossing on the scan
                    q_prev = -1
                    q = SCAN_STRIDE - 1 if SCAN_STRIDE - 1 < ns - 1 else ns - 1
                    while q_prev < ns - 1:
                        x = base + sign * scan[q]
                        f = friction_moved(tb, finger, x, of)
                        if reaches(f, mu, target):
                            for qq in range(q_prev + 1, q + 1):
                                xx = base + sign * scan[qq]
                                ff = f if qq == q else friction_moved(tb, finger, xx, of)
                                if reaches(ff, mu, target):
                                    hi = xx
                                    f_hi = atan(ff) - target
                                    break
                                lo = xx
                                s_lo = ff
                            break
                        lo = x
                        s_lo = f
                        q_prev = q
                        q = q + SCAN_STRIDE if q + SCAN_STRIDE < ns - 1 else ns - 1
                    if hi != hi:
                        continue
                    a = lo
                    b = hi
                    fa = atan(s_lo) - target
                    fb = f_hi
                    x = b
                    for it in range(60):
                        if fb == fa:
                            break
                        c = falsi_point(a, b, fa, fb)
                        f = friction_moved(tb, finger, c, of)
                        fc = atan(f) - target
                        x = c
                        illinois_update(&a, &b, &fa, &fb, c, fc)
                        if fabs(fc) <= 1e-15 or fabs(b - a) <= 1e-16:
                            break
                    out[i, finger, side] = x
    return out_a


# ---------------------------------------------------------------------------- convex hull
def hull_chain(const double[:, ::1] p):
    """Andrew's monotone chain over points sorted by (x, y): hull vertex indices, CCW."""
    cdef Py_ssize_t n = p.shape[0], i, k = 0, lower, a, b
    out_a = np.empty(2 * n, dtype=np.intp)
    cdef Py_ssize_t[::1] out = out_a
    with nogil:
        for i in range(n):
            while k >= 2:
                a = out[k - 2]
                b = out[k - 1]
                if (p[b, 0] - p[a, 0]) * (p[i, 1] - p[a, 1]) - (p[b, 1] - p[a, 1]) * (p[i, 0] - p[a, 0]) > 0.0:
                    break
                k -= 1
            out[k] = i
            k += 1
        lower = k + 1
        for i in range(n - 2, -1, -1):
            while k >= lower:
                a = out[k - 2]
                b = out[k - 1]
                if (p[b, 0] - p[a, 0]) * (p[i, 1] - p[a, 1]) - (p[b, 1] - p[a, 1]) * (p[i, 0] - p[a, 0]) > 0.0:
                    break
                k -= 1
            out[k] = i
            k += 1
    return out_a[: max(k - 1, 1)]


# ---------------------------------------------------------------------------- labelling
cdef inline Py_ssize_t find_root(Py_ssize_t* parent, Py_ssize_t x) noexcept nogil:
    while parent[x] != x:
        parent[x] = parent[parent[x]]
        x = parent[x]
    return x


def label_components(const cnp.npy_bool[:, ::1] mask):
    """4-connected components of ``mask`` (n, k) without wrapping: labels (int32, 0 outside)
    numbered 1.. in the raster order of each component's first cell, and their count (the
    numbering of ``scipy.ndimage.label`` with its default structure)."""
    cdef Py_ssize_t rows = mask.shape[0], cols = mask.shape[1], i, j, a, b, ra, rb, k = 0, nxt = 0
    labels_a = np.zeros((rows, cols), dtype=np.int32)
    cdef cnp.int32_t[:, ::1] labels = labels_a
    cdef vector[Py_ssize_t] parent
    cdef vector[Py_ssize_t] final
    parent.push_back(0)
    with nogil:
        for i in range(rows):
            for j in range(cols):
                if not mask[i, j]:
                    continue
                a = labels[i - 1, j] if i > 0 else 0
                b = labels[i, j - 1] if j > 0 else 0
                if a == 0 and b == 0:
                    nxt += 1
                    parent.push_back(nxt)
                    labels[i, j] = <cnp.int32_t>nxt
                elif a == 0 or b == 0 or a == b:
                    labels[i, j] = <cnp.int32_t>(a if a != 0 else b)
                else:
                    ra = find_root(&parent[0], a)
                    rb = find_root(&parent[0], b)
                    if ra < rb:
                        parent[rb] = ra
                    elif rb < ra:
                        parent[ra] = rb
                    labels[i, j] = <cnp.int32_t>a
        # provisional labels are created in raster order and every root is its class's
        # smallest label, so numbering the roots in increasing order is ndimage's numbering
        final.resize(nxt + 1)
        final[0] = 0
        for a in range(1, nxt + 1):
            ra = find_root(&parent[0], a)
            if ra == a:
                k += 1
                final[a] = k
            else:
                final[a] = final[ra]
        for i in range(rows):
            for j in range(cols):
                if labels[i, j]:
                    labels[i, j] = <cnp.int32_t>final[labels[i, j]]
    return labels_a, k


# ---------------------------------------------------------------------------- type 1 pair search
cdef enum:
    EL_LINE = 0
    EL_ARC = 1
    EL_POLY = 2
    EL_CORNER = 3

cdef double TWO_PI = 6.283185307179586
cdef double PI = 3.141592653589793


cdef inline bint angle_in(double phi, double lo, double width, double pad) noexcept nogil:
    """Direction angle ``phi`` within the arc [lo - pad, lo + width + pad] of the circle."""
    cdef double rel = phi - lo
    rel -= TWO_PI * floor(rel / TWO_PI)  # in [0, 2π)
    return rel <= width + pad or rel >= TWO_PI - pad


cdef inline double line_inward(const double[:, ::1] el, Py_ssize_t a, double px, double py, double* along) noexcept nogil:
    """Height of point p on the inward side of line a (outward normal (t_y, -t_x)), and its
    abscissa along the line from the start (``along``)."""
    cdef double sx = el[a, 4], sy = el[a, 5], dx = el[a, 6] - sx, dy = el[a, 7] - sy
    cdef double ln = sqrt(dx * dx + dy * dy)
    cdef double tx = dx / ln, ty = dy / ln
    along[0] = (px - sx) * tx + (py - sy) * ty
    return -((px - sx) * ty - (py - sy) * tx)


cdef inline double line_length(const double[:, ::1] el, Py_ssize_t a) noexcept nogil:
    cdef double dx = el[a, 6] - el[a, 4], dy = el[a, 7] - el[a, 5]
    return sqrt(dx * dx + dy * dy)


cdef bint pair_may_hold(const double[:, ::1] el, Py_ssize_t a, Py_ssize_t b, double slack) noexcept nogil:
    """Whether elements a and b (normal ranges already antiparallel) can carry a type 1 grasp
    that :func:`graspcore.families.exact_type1` solves: the kinds it pairs, and the exact
    geometric conditions, relaxed by ``slack`` (a double normal's partner lies on the inward
    side of a line, its foot within the line; a corner pair's chord lies in both cones)."""
    cdef int ka = <int>el[a, 0], kb = <int>el[b, 0]
    cdef Py_ssize_t t
    cdef double s0, s1, h0, h1, ln, dx, dy, phi
    if ka > kb:
        t = a
        a = b
        b = t
        ka, kb = kb, ka
    if a == b:
        return ka == EL_ARC  # an arc of more than a half turn faces itself
    if ka == EL_POLY or (kb == EL_POLY and ka != EL_CORNER and kb != EL_CORNER):
        return kb == EL_CORNER  # a polynomial piece is paired with corners only
    if ka == EL_LINE:
        ln = line_length(el, a)
        if kb == EL_LINE:
            h0 = line_inward(el, a, el[b, 4], el[b, 5], &s0)
            h1 = line_inward(el, a, el[b, 6], el[b, 7], &s1)
            if dmax(h0, h1) <= 0.0 or dmax(s0, s1) < -slack or dmin(s0, s1) > ln + slack:
                return False
            h0 = line_inward(el, b, el[a, 4], el[a, 5], &s0)
            h1 = line_inward(el, b, el[a, 6], el[a, 7], &s1)
            return dmax(h0, h1) > 0.0
        if kb == EL_ARC:
            h0 = line_inward(el, a, el[b, 4], el[b, 5], &s0)
            return h0 + el[b, 6] > 0.0 and -slack <= s0 <= ln + slack
        if kb == EL_CORNER:
            h0 = line_inward(el, a, el[b, 4], el[b, 5], &s0)
            return h0 > 0.0 and -slack <= s0 <= ln + slack
        return False
    if ka == EL_CORNER:  # and kb: two corners, the chord inside both cones
        dx = el[b, 4] - el[a, 4]
        dy = el[b, 5] - el[a, 5]
        if dx == 0.0 and dy == 0.0:
            return False
        phi = atan2(dy, dx)
        return angle_in(phi + PI, el[a, 1], el[a, 2], el[a, 3]) and angle_in(phi, el[b, 1], el[b, 2], el[b, 3])
    return True  # arc-arc, arc-corner, polynomial-corner: the normal ranges only


def antiparallel_pairs(const double[:, ::1] el, double slack):
    """Pairs of elements whose normal ranges hold antiparallel directions (see the front)."""
    cdef Py_ssize_t k = el.shape[0], i, j, e, c, q, n_ev, nr = 0, nb = 0, last, p, n
    lo = np.asarray(el[:, 1]) - np.asarray(el[:, 3])
    length = np.asarray(el[:, 2]) + 2.0 * np.asarray(el[:, 3])
    full_a = np.flatnonzero(length >= TWO_PI).astype(np.intp)
    part = np.flatnonzero(length < TWO_PI).astype(np.intp)
    s_red = np.mod(lo[part], TWO_PI)
    s_blue = np.mod(lo[part] + PI, TWO_PI)
    ln = length[part]
    # events: red [s, s + L] per element, blue [s' + 2πq, s' + L + 2πq] for q = -1, 0, 1
    p = part.shape[0]
    coord = np.concatenate([s_red, s_red + ln] + [s_blue + TWO_PI * q + x for q in (-1, 0, 1) for x in (0.0, ln)])
    is_end = np.concatenate([np.zeros(p), np.ones(p)] + [np.zeros(p) if x == 0 else np.ones(p) for q in (-1, 0, 1) for x in (0, 1)])
    # event id: red i -> i (0..p-1), blue copy -> p + 3 * i + q (q in 0..2)
    ids = np.concatenate([np.arange(p), np.arange(p)] + [p + 3 * np.arange(p) + q for q in range(3) for _ in range(2)])
    order = np.lexsort((is_end, coord)).astype(np.intp)
    ids_a = ids.astype(np.intp)
    end_a = is_end.astype(np.intp)
    cdef const Py_ssize_t[::1] ev = order, eid = ids_a, eend = end_a, partv = part, fullv = full_a
    red_a = np.empty(max(p, 1), dtype=np.intp)
    blue_a = np.empty(max(3 * p, 1), dtype=np.intp)
    pos_a = np.empty(max(4 * p, 1), dtype=np.intp)
    cdef Py_ssize_t[::1] red = red_a, blue = blue_a, pos = pos_a
    cdef vector[Py_ssize_t] out_a, out_b
    n_ev = order.shape[0]
    with nogil:
        for e in range(n_ev):
            q = eid[ev[e]]
            if eend[ev[e]]:
                if q < p:  # remove red q
                    last = red[nr - 1]
                    red[pos[q]] = last
                    pos[last] = pos[q]
                    nr -= 1
                else:
                    last = blue[nb - 1]
                    blue[pos[q]] = last
                    pos[last] = pos[q]
                    nb -= 1
                continue
            if q < p:
                i = partv[q]
                for c in range(nb):
                    j = partv[(blue[c] - p) // 3]
                    if i <= j and pair_may_hold(el, i, j, slack):
                        out_a.push_back(i)
                        out_b.push_back(j)
                red[nr] = q
                pos[q] = nr
                nr += 1
            else:
                j = partv[(q - p) // 3]
                for c in range(nr):
                    i = partv[red[c]]
                    if i <= j and pair_may_hold(el, i, j, slack):
                        out_a.push_back(i)
                        out_b.push_back(j)
                blue[nb] = q
                pos[q] = nb
                nb += 1
        for c in range(fullv.shape[0]):  # a full circle of normals faces everything
            i = fullv[c]
            for j in range(k):
                if pair_may_hold(el, i, j, slack):
                    out_a.push_back(i if i <= j else j)
                    out_b.push_back(j if i <= j else i)
    n = out_a.size()
    pa = np.empty(n, dtype=np.intp)
    pb = np.empty(n, dtype=np.intp)
    cdef Py_ssize_t[::1] va = pa, vb = pb
    for q in range(n):
        va[q] = out_a[q]
        vb[q] = out_b[q]
    # a long range meets two copies of another: once each, in lexicographic order
    key = np.unique(pa.astype(np.int64) * k + pb)
    return (key // k).astype(np.intp), (key % k).astype(np.intp)
