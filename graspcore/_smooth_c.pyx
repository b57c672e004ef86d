# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Compiled fixed-cost stages of the smooth (B-spline) analysis (issue 23): whole stages that
were hundreds of small numpy calls, in one pass each.

- :func:`support_poly`: the exact support function of a table of POLY pieces of degree ≤ 3
  (:func:`graspcore._hull.support`'s query, the same candidates and the same arithmetic, so
  the same floats);
- :func:`strictly_inside`, :func:`angle_bins`: the two loops of the support table's
  construction (``_hull.support_table``), after numpy's angles;
- :func:`split_intervals`: the bisection of the seed grid's intervals by tangent turn and
  log-curvature change (``analysis.seed_nodes``), every interval to its leaves in one pass;
- :func:`knot_side_starts`: the extra Newton starts across the knots (``seeds._knot_side_starts``);
- :func:`merge_cells`: the greedy merge of those leaves into the seed grid's cells.

Division and NaN follow IEEE (the build keeps ``-ffp-contract=off`` and no fast-math), as
numpy's elementwise operations do.
"""

import numpy as np

cimport numpy as cnp
from libcpp.vector cimport vector
from libc.math cimport INFINITY, NAN, atan2, copysign, fabs, floor, fmod, hypot, log, rint, sqrt

from graspcore._geometry cimport Frame, Table, frame_at, make_table, search_right, np_mod

cnp.import_array()

DEF TWO_PI = 6.283185307179586


cdef inline double clip01(double x) noexcept nogil:
    return 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)


cdef inline void unit_roots2(double c0, double c1, double c2, double* out) noexcept nogil:
    """``_hull.unit_roots`` of one polynomial c0 + c1 t + c2 t² (q = 2): its real roots in
    [0, 1] (NaN for missing ones), the closed form then two Newton polishing steps."""
    cdef double scale = fabs(c0), a2, b, cc, disc, qq, r1, r2, f, df, step, t
    cdef int deg, k, it
    cdef bint quad, near
    if fabs(c1) > scale:
        scale = fabs(c1)
    if fabs(c2) > scale:
        scale = fabs(c2)
    if fabs(c2) > 1e-14 * scale:
        deg = 2
    elif fabs(c1) > 1e-14 * scale:
        deg = 1
    else:
        deg = 0
    quad = deg == 2
    a2 = c2 if quad else 0.0
    b = c1
    cc = c0
    disc = b * b - 4.0 * a2 * cc
    qq = -0.5 * (b + copysign(sqrt(disc if disc > 0.0 else 0.0), b))
    if quad:
        r1 = qq / a2
        r2 = cc / qq
    else:
        r1 = -cc / b if deg == 1 else NAN
        r2 = NAN
    near = (disc < 0.0) and (-disc <= 1e-12 * (b * b + fabs(4.0 * a2 * cc)))
    if quad and near:
        r1 = -b / (2.0 * a2)
    if quad and disc < 0.0:
        r2 = NAN
        if not near:
            r1 = NAN
    out[0] = r1
    out[1] = r2
    for k in range(2):
        t = out[k]
        for it in range(2):
            f = (c2 * t + c1) * t + c0
            df = (2.0 * c2) * t + 1.0 * c1
            step = f / df if fabs(df) > 0.0 else 0.0
            if fabs(step) < 0.1:
                t = t - step
        out[k] = clip01(t) if (t >= -1e-12 and t <= 1.0 + 1e-12) else NAN


def support_poly(
    int m,
    const double[:, ::1] vert_p,
    const double[::1] vert_u,
    const double[::1] vert_ang,
    const Py_ssize_t[::1] poly_index,
    const double[:, :, ::1] poly_coef,
    const double[:, :, ::1] poly_dcoef,
    const Py_ssize_t[::1] poly_bins,
    const Py_ssize_t[::1] poly_list,
    const double[:, ::1] e,
    const double[::1] phi,
):
    """Support ``h(e)``, a maximiser ``u`` and its point of a support table without arcs whose
    POLY pieces have degree 2 or 3 (``poly_dcoef`` (p, n, 2), n ≤ 3).

    ``phi`` (k,) is ``arctan2(e_y, e_x)`` (from numpy, so that the bins and the hull vertex are
    the ones :func:`graspcore._hull.support` picks). Returns h (k,), u (k,) in [0, 1) and the
    points (k, 2).
    """
    cdef Py_ssize_t k = e.shape[0], nv = vert_p.shape[0], nb = poly_bins.shape[0] - 1
    cdef Py_ssize_t nd = poly_dcoef.shape[1], nc = poly_coef.shape[1]
    cdef Py_ssize_t i, j, lo, hi, mid, c, jj, best, q, pj, r, widx, b
    cdef int nbins = <int>nb
    cdef double ex, ey, x, hv, hb, va0, ph, d0, d1, d2, vb, tb, tw = 0.0, bx, by, xr = 0.0, yr = 0.0, top
    cdef double roots[2]
    cdef double tt[2]
    cdef double vals[2]
    cdef double xs[2]
    cdef double ys[2]
    h_a = np.empty(k)
    u_a = np.empty(k)
    p_a = np.empty((k, 2))
    cdef double[::1] h = h_a
    cdef double[::1] u = u_a
    cdef double[:, ::1] pts = p_a
    with nogil:
        va0 = vert_ang[0]
        for i in range(k):
            ex = e[i, 0]
            ey = e[i, 1]
            ph = phi[i]
            # the hull vertex whose normal cone holds e, and its neighbours (ties)
            x = va0 + np_mod(ph - va0, TWO_PI)
            lo = 0
            hi = nv
            while lo < hi:  # searchsorted, side "left"
                mid = (lo + hi) // 2
                if vert_ang[mid] < x:
                    lo = mid + 1
                else:
                    hi = mid
            j = lo % nv
            best = -1
            hb = 0.0
            for c in range(3):
                jj = (j - 1 + c + nv) % nv
                hv = ex * vert_p[jj, 0] + ey * vert_p[jj, 1]
                if best < 0 or hv > hb:
                    best = jj
                    hb = hv
            h[i] = hb
            u[i] = vert_u[best]
            pts[i, 0] = vert_p[best, 0]
            pts[i, 1] = vert_p[best, 1]
            if nb <= 0:
                continue
            # the POLY pieces of e's angular bin: the roots of e·r'(t), the best of each piece,
            # the last of the equal best over the pieces if it beats the vertex
            b = <Py_ssize_t>floor(np_mod(ph, TWO_PI) * (nbins / TWO_PI)) % nb
            top = -INFINITY
            widx = -1
            for q in range(poly_bins[b], poly_bins[b + 1]):
                pj = poly_list[q]
                d0 = ex * poly_dcoef[pj, 0, 0] + ey * poly_dcoef[pj, 0, 1]
                d1 = ex * poly_dcoef[pj, 1, 0] + ey * poly_dcoef[pj, 1, 1] if nd > 1 else 0.0
                d2 = ex * poly_dcoef[pj, 2, 0] + ey * poly_dcoef[pj, 2, 1] if nd > 2 else 0.0
                unit_roots2(d0, d1, d2, roots)
                for r in range(2):
                    if roots[r] == roots[r]:
                        tb = roots[r]
                        bx = poly_coef[pj, nc - 1, 0]
                        by = poly_coef[pj, nc - 1, 1]
                        for c in range(nc - 2, -1, -1):
                            bx = bx * tb + poly_coef[pj, c, 0]
                            by = by * tb + poly_coef[pj, c, 1]
                        vals[r] = ex * bx + ey * by
                        tt[r] = tb
                        xs[r] = bx
                        ys[r] = by
                    else:
                        vals[r] = -INFINITY
                        tt[r] = 0.0
                vb = vals[0]
                r = 0
                if vals[1] > vb:
                    vb = vals[1]
                    r = 1
                if vb >= top:
                    top = vb
                    widx = q
                    tw = tt[r]
                    xr = xs[r]
                    yr = ys[r]
            if widx >= 0 and top > h[i]:
                h[i] = top
                u[i] = (poly_index[poly_list[widx]] + tw) / m
                pts[i, 0] = xr
                pts[i, 1] = yr
        for i in range(k):
            u[i] = np_mod(u[i], 1.0)
    return h_a, u_a, p_a


# ---------------------------------------------------------------------------- support table helpers
def strictly_inside(const double[:, ::1] hull, const double[::1] ang, const double[:, ::1] q,
                    const double[::1] q_ang, double margin):
    """``_hull._strictly_inside`` after its angles: ``ang`` (h,) of the CCW hull's vertices and
    ``q_ang`` (k,) of the points ``q`` (k, 2), both ``arctan2`` about the same interior point
    (from numpy). The sector of each point (binary search), then its one edge's test. Returns
    (k,) bool."""
    cdef Py_ssize_t h = hull.shape[0], k = q.shape[0], i, first = 0, s, r0, r1
    cdef double a0, a, ex, ey
    out_a = np.empty(k, dtype=np.bool_)
    rel_a = np.empty(h)
    cdef cnp.npy_bool[::1] out = out_a
    cdef double[::1] rel = rel_a
    with nogil:
        for i in range(1, h):
            if ang[i] < ang[first]:
                first = i
        a0 = ang[first]
        for i in range(h):  # the angles from the lowest, increasing (the hull is convex)
            rel[i] = a0 + np_mod(ang[(i + first) % h] - a0, TWO_PI)
        for i in range(k):
            a = a0 + np_mod(q_ang[i] - a0, TWO_PI)
            s = search_right(&rel[0], h, a) - 1
            if s < 0:
                s = 0
            elif s > h - 1:
                s = h - 1
            r0 = (s + first) % h
            r1 = ((s + 1) % h + first) % h
            ex = hull[r1, 0] - hull[r0, 0]
            ey = hull[r1, 1] - hull[r0, 1]
            out[i] = ex * (q[i, 1] - hull[r0, 1]) - ey * (q[i, 0] - hull[r0, 0]) > margin * hypot(ex, ey)
    return out_a


def angle_bins(const double[::1] lo, const double[::1] width, Py_ssize_t bins, double slack):
    """``_hull._angle_bins``: CSR lists (offsets (bins + 1,), interval indices) of the
    intervals ``[lo, lo + width]`` meeting each of ``bins`` equal angular bins, each bin's
    intervals in increasing order (a counting sort: numpy's stable argsort of the bins)."""
    cdef Py_ssize_t n = lo.shape[0], i, o, c, b, total = 0
    cdef double step = TWO_PI / bins
    first_a = np.empty(n, dtype=np.intp)
    count_a = np.empty(n, dtype=np.intp)
    starts_a = np.zeros(bins + 1, dtype=np.intp)
    cdef Py_ssize_t[::1] first = first_a, count = count_a, starts = starts_a
    with nogil:
        for i in range(n):
            first[i] = <Py_ssize_t>floor(np_mod(lo[i] - slack, TWO_PI) / step)
            c = <Py_ssize_t>floor((width[i] + 2 * slack) / step) + 2
            count[i] = c if c < bins else bins
            total += count[i]
            for o in range(count[i]):
                b = (first[i] + o) % bins
                if b < 0:
                    b += bins
                starts[b + 1] += 1
        for b in range(bins):
            starts[b + 1] += starts[b]
    owner_a = np.empty(total, dtype=np.intp)
    fill_a = starts_a[:bins].copy()
    cdef Py_ssize_t[::1] owner = owner_a, fill = fill_a
    with nogil:
        for i in range(n):
            for o in range(count[i]):
                b = (first[i] + o) % bins
                if b < 0:
                    b += bins
                owner[fill[b]] = i
                fill[b] += 1
    return starts_a, owner_a


# ---------------------------------------------------------------------------- seed nodes
cdef inline void tangent_logk(Table tb, double u, double k_ref, double* tx, double* ty, double* lk) noexcept nogil:
    """Unit tangent and log(|κ| + k_ref) at u (``analysis._tangents_curvature``: u taken mod 1
    there and again by ``Contour.frame``)."""
    cdef Frame f = frame_at(tb, np_mod(np_mod(u, 1.0), 1.0))
    tx[0] = f.tx
    ty[0] = f.ty
    lk[0] = log(fabs(f.kappa) + k_ref)


cdef inline double tangent_angle(double ax, double ay, double bx, double by) noexcept nogil:
    """``analysis._angle``: the unsigned angle between two unit tangents."""
    return fabs(atan2(ax * by - ay * bx, ax * bx + ay * by))


cdef struct Span:
    double a, b, tax, tay, ka, tbx, tby, kb
    int level


def split_intervals(const double[:, ::1] pieces, const double[::1] pts, double k_ref, double split_turn,
                    double split_vary, int max_levels):
    """The leaves of ``analysis.seed_nodes``' bisection, sorted by their left end.

    The intervals ``[pts[i], pts[i + 1]]`` (the last to ``1 + pts[0]``) are halved while the
    tangent's turn through their midpoint exceeds ``split_turn`` or the change of
    log(|κ| + k_ref) exceeds ``split_vary`` (and they are longer than 1e-15), at most
    ``max_levels`` times (an interval still splitting then is dropped, as the level loop
    did). Depth first, so the leaves come out in order. Returns left (k,), turn (k,),
    vary (k,).
    """
    cdef Table tb = make_table(pieces)
    cdef Py_ssize_t n = pts.shape[0], i, top
    cdef double mx, my, km, mid, turn, vary
    cdef vector[Span] stack
    cdef vector[double] left, turns, varies
    cdef Span sp, child
    t0_a = np.empty((n, 3))
    cdef double[:, ::1] t0 = t0_a
    with nogil:
        for i in range(n):
            tangent_logk(tb, pts[i], k_ref, &t0[i, 0], &t0[i, 1], &t0[i, 2])
        for i in range(n - 1, -1, -1):  # a stack: the first interval on top
            sp.a = pts[i]
            sp.b = pts[i + 1] if i + 1 < n else 1.0 + pts[0]
            sp.tax = t0[i, 0]
            sp.tay = t0[i, 1]
            sp.ka = t0[i, 2]
            sp.tbx = t0[(i + 1) % n, 0]
            sp.tby = t0[(i + 1) % n, 1]
            sp.kb = t0[(i + 1) % n, 2]
            sp.level = 0
            stack.push_back(sp)
        while stack.size() > 0:
            sp = stack.back()
            stack.pop_back()
            if sp.level >= max_levels:
                continue
            mid = 0.5 * (sp.a + sp.b)
            tangent_logk(tb, mid, k_ref, &mx, &my, &km)
            turn = tangent_angle(sp.tax, sp.tay, mx, my) + tangent_angle(mx, my, sp.tbx, sp.tby)
            vary = fabs(km - sp.ka) + fabs(sp.kb - km)
            if (turn > split_turn or vary > split_vary) and sp.b - sp.a > 1e-15:
                child = sp  # the right half below the left one, so the left is taken first
                child.a = mid
                child.tax = mx
                child.tay = my
                child.ka = km
                child.level = sp.level + 1
                stack.push_back(child)
                child = sp
                child.b = mid
                child.tbx = mx
                child.tby = my
                child.kb = km
                child.level = sp.level + 1
                stack.push_back(child)
            else:
                left.push_back(sp.a)
                turns.push_back(turn)
                varies.push_back(vary)
    cdef Py_ssize_t k = left.size()
    l_a = np.empty(k)
    t_a = np.empty(k)
    v_a = np.empty(k)
    cdef double[::1] lv = l_a, tv = t_a, vv = v_a
    for i in range(k):
        lv[i] = left[i]
        tv[i] = turns[i]
        vv[i] = varies[i]
    return l_a, t_a, v_a


# ---------------------------------------------------------------------------- knot-side starts
cdef inline double torus_gap(double a, double b) noexcept nogil:
    cdef double d = np_mod(a - b, 1.0)
    return d if d < 1.0 - d else 1.0 - d


cdef inline bint knot_across(const double[::1] nodes, Py_ssize_t m, double u, double knot_side,
                             double* twin) noexcept nogil:
    """Whether the grid cell of u holds a knot j / m strictly inside, and the twin start on
    the knot's other side, ``knot_side`` from it (``seeds._knot_side_starts.across``)."""
    cdef Py_ssize_t nn = nodes.shape[0], cell
    cdef double uu = np_mod(u, 1.0), lo, hi, knot, side
    cell = search_right(&nodes[0], nn, uu) - 1
    if cell < 0:
        cell += nn
    lo = nodes[cell]
    hi = nodes[cell + 1] if cell + 1 < nn else 1.0 + nodes[0]
    if uu < lo:  # the last cell wraps past 1
        uu = uu + 1.0
    knot = rint(uu * m) / m
    side = -1.0 if uu >= knot else 1.0
    twin[0] = np_mod(knot + side * knot_side, 1.0)
    return knot > lo and knot < hi


def knot_side_starts(const double[::1] nodes, Py_ssize_t m, const double[::1] u1, const double[::1] u2,
                     const double[::1] r1, const double[::1] r2, const double[::1] res, double step,
                     double residual_tol, double knot_side):
    """``seeds._knot_side_starts`` in one pass: the twins (p1, p2) across the knots in the
    cells of the starts that escaped (same order: knot in u1, in u2, in both)."""
    cdef Py_ssize_t k = u1.shape[0], i, c = 0
    cdef double t1, t2
    cdef bint a, b
    flags_a = np.zeros(k, dtype=np.int8)
    tw_a = np.empty((k, 2))
    cdef cnp.int8_t[::1] flags = flags_a
    cdef double[:, ::1] tw = tw_a
    cdef Py_ssize_t n1 = 0, n2 = 0, nb = 0
    with nogil:
        for i in range(k):
            if not (res[i] >= residual_tol or torus_gap(u1[i], r1[i]) > step or torus_gap(u2[i], r2[i]) > step):
                continue
            a = knot_across(nodes, m, u1[i], knot_side, &tw[i, 0])
            b = knot_across(nodes, m, u2[i], knot_side, &tw[i, 1])
            flags[i] = (1 if a else 0) | (2 if b else 0)
            n1 += a
            n2 += b
            nb += a and b
    p1_a = np.empty(n1 + n2 + nb)
    p2_a = np.empty(n1 + n2 + nb)
    cdef double[::1] p1 = p1_a, p2 = p2_a
    with nogil:
        for i in range(k):
            if flags[i] & 1:
                p1[c] = tw[i, 0]
                p2[c] = u2[i]
                c += 1
        for i in range(k):
            if flags[i] & 2:
                p1[c] = u1[i]
                p2[c] = tw[i, 1]
                c += 1
        for i in range(k):
            if flags[i] == 3:
                p1[c] = tw[i, 0]
                p2[c] = tw[i, 1]
                c += 1
    return p1_a, p2_a


# ---------------------------------------------------------------------------- seed-grid cells
def merge_cells(const double[::1] turn, const double[::1] vary, const Py_ssize_t[::1] lo, const Py_ssize_t[::1] hi,
                double max_turn, double max_vary, cnp.npy_bool[::1] keep):
    """``analysis.seed_nodes``' greedy merge, in place: in each run ``lo[r] .. hi[r] - 1`` of
    fine intervals (a uniform cell over a limit), an interval that would take the current cell
    past either limit (its summed ``turn`` or ``vary``) starts a new one (``keep`` True there);
    the same sums in the same order as the Python loop it replaced, so the same cells."""
    cdef Py_ssize_t r, i
    cdef double acc_turn, acc_vary, t_i, v_i
    with nogil:
        for r in range(lo.shape[0]):
            acc_turn = 0.0
            acc_vary = 0.0
            for i in range(lo[r], hi[r]):
                t_i = turn[i]
                v_i = vary[i]
                if i > lo[r] and (acc_turn + t_i > max_turn or acc_vary + v_i > max_vary):
                    keep[i] = True
                    acc_turn = 0.0
                    acc_vary = 0.0
                acc_turn += t_i
                acc_vary += v_i
