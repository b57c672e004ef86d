# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Compiled march of the exact safe offsets on a contour of polynomial pieces (Cython).

The same march as :func:`graspcore.stability.safe_offsets` (its numpy path stays the reference
and serves arcs and mixed contours; contours of lines only: :func:`march_lines`, at the end):
piece by piece from the start, 33 samples of the margin per piece,
the first bad sample's bracket refined by Illinois. One problem at a time, so a march stops at
its own first crossing instead of evaluating the pieces ahead that numpy's rounds look at; the
formulas (Horner, the margin's angles) are the numpy path's, operation for operation.
"""

import numpy as np

cimport numpy as cnp

from graspcore._geometry cimport np_mod
from libc.math cimport atan2, cos, fabs, fmod, hypot, isnan, M_PI, NAN, sin, tan

cnp.import_array()

ctypedef const double[:, ::1] table_t
ctypedef const double[::1] dvec_t

cdef int _CURVE_SAMPLES = 33  # stability._CURVE_SAMPLES
cdef double _TWO_PI = 2.0 * M_PI


cdef inline double nan_max(double a, double b) noexcept nogil:
    # np.maximum: NaN if either is
    if isnan(a) or isnan(b):
        return NAN
    return a if a >= b else b


cdef inline double nan_min(double a, double b) noexcept nogil:
    if isnan(a) or isnan(b):
        return NAN
    return a if a <= b else b


cdef inline double margin(table_t tab, Py_ssize_t k, double t, double qx, double qy, double nlo_angle,
                          double cone, double gamma) noexcept nogil:
    """stability._margin on the polynomial piece k at local t."""
    cdef Py_ssize_t terms = (tab.shape[1] - 2) // 2
    cdef Py_ssize_t j
    cdef double vx = tab[k, terms], dx = 0.0
    cdef double vy = tab[k, 2 * terms], dy = 0.0
    for j in range(terms - 2, -1, -1):
        dx = dx * t + vx
        vx = vx * t + tab[k, 1 + j]
    for j in range(terms - 2, -1, -1):
        dy = dy * t + vy
        vy = vy * t + tab[k, 1 + terms + j]
    cdef double h = hypot(dy, -dx)
    cdef double nx = dy / h, ny = -dx / h
    cdef double rad = tab[k, tab.shape[1] - 1]
    cdef double wx = (vx - rad * nx) - qx, wy = (vy - rad * ny) - qy
    cdef double a_m = fabs(atan2(nx * wy - ny * wx, nx * wx + ny * wy))
    cdef double rel = np_mod(atan2(-wy, -wx) - nlo_angle, _TWO_PI)
    cdef double a_f
    if rel <= cone:
        a_f = 0.0
    else:
        a_f = nan_min(rel - cone, _TWO_PI - rel)
    return gamma - nan_max(a_m, a_f)


def march_curves(table_t tab, const cnp.intp_t[::1] k0, dvec_t ta0, dvec_t tb0, const cnp.npy_bool[::1] fwd,
                 const cnp.npy_bool[::1] first0, dvec_t sign, dvec_t s0, dvec_t s_knot, double total,
                 const double[:, ::1] q, const double[:, ::1] n_lo, dvec_t cone, double gamma, Py_ssize_t max_pieces):
    """The first crossing of S = μ of each march on polynomial pieces only.

    Returns ``(hit_k, hit_t)``: the piece (-1 if none before half the outline) and the local
    parameter of the crossing (the end of the Illinois bracket where S >= μ)."""
    cdef Py_ssize_t n = k0.shape[0]
    cdef Py_ssize_t m = tab.shape[0]
    hit_k_arr = np.full(n, -1, dtype=np.intp)
    hit_t_arr = np.zeros(n)
    cdef cnp.intp_t[::1] hit_k = hit_k_arr
    cdef double[::1] hit_t = hit_t_arr
    cdef Py_ssize_t p, step, kk, j, it
    cdef double ta, tb, span, entry, dirn, s_entry, nlo_angle, qx, qy, cn, tau, tau_hi, h
    cdef double a, b, fa, fb, c, fc, lo_ab, hi_ab
    cdef bint first, found, is_fwd
    with nogil:
        for p in range(n):
            is_fwd = fwd[p]
            dirn = 1.0 if is_fwd else -1.0
            qx = q[p, 0]
            qy = q[p, 1]
            cn = cone[p]
            nlo_angle = atan2(n_lo[p, 1], n_lo[p, 0])
            found = False
            tau = 0.0
            tau_hi = 0.0
            kk = k0[p]
            entry = 0.0
            for step in range(max_pieces):
                if step == 0:
                    ta = ta0[p]
                    tb = tb0[p]
                    first = first0[p]
                else:
                    kk = (k0[p] + (step if is_fwd else -step)) % m
                    if kk < 0:
                        kk += m
                    ta = 0.0
                    tb = 1.0
                    first = False
                # half the outline: a piece whose entry is beyond it ends the march there
                s_entry = s_knot[kk] if is_fwd else s_knot[kk + 1]
                if not first and np_mod(sign[p] * (s_entry - s0[p]), total) >= 0.5 * total:
                    break
                span = tb - ta
                entry = ta if is_fwd else tb
                if not first and margin(tab, kk, entry, qx, qy, nlo_angle, cn, gamma) <= 0:
                    tau = 0.0
                    tau_hi = 0.0
                    found = True
                    break
                for j in range(1, _CURVE_SAMPLES):
                    tau_hi = span * (j / (_CURVE_SAMPLES - 1.0))
                    h = margin(tab, kk, entry + dirn * tau_hi, qx, qy, nlo_angle, cn, gamma)
                    if h <= 0:
                        tau = span * ((j - 1) / (_CURVE_SAMPLES - 1.0))
                        found = True
                        break
                if found:
                    break
            if not found:
                continue
            # Illinois on the margin to 1e-14 of the piece, then the end where S >= μ
            if tau_hi - tau > 1e-14:
                a = tau
                b = tau_hi
                fa = margin(tab, kk, entry + dirn * a, qx, qy, nlo_angle, cn, gamma)
                fb = margin(tab, kk, entry + dirn * b, qx, qy, nlo_angle, cn, gamma)
                for it in range(100):
                    c = b - fb * (b - a) / (fb - fa)
                    lo_ab = a if a <= b else b
                    hi_ab = b if a <= b else a
                    if not (c > lo_ab and c < hi_ab):
                        c = 0.5 * (a + b)
                    fc = margin(tab, kk, entry + dirn * c, qx, qy, nlo_angle, cn, gamma)
                    if (fc > 0) == (fb > 0):
                        fa = 0.5 * fa
                    else:
                        fa = fb
                        a = b
                    b = c
                    fb = fc
                    if fabs(b - a) <= 1e-14:
                        break
                tau_hi = b if fb <= 0 else a
            hit_k[p] = kk
            hit_t[p] = entry + dirn * tau_hi
    return hit_k_arr, hit_t_arr


# ===================================================================== marches on lines
# The numpy path of stability.safe_offsets on a contour of lines only (a polygon read as
# drawn), one problem at a time, stopping at its own crossing: the closed-form roots of
# stability._boundary_roots (_LINE), the margin of stability._margin with lines=True
# (p = c1 t + c0, d = c1 + 0.0), the same floats. The trigonometry that numpy evaluates per
# problem or once (the fixed finger's directions, cos/sin of ±γ) is passed in from numpy.

cdef inline double line_margin(table_t tab, Py_ssize_t k, double t, double qx, double qy, double nlo_angle,
                               double cone, double gamma) noexcept nogil:
    """stability._margin on the line k at local t (stability._piece_frames with lines=True)."""
    cdef Py_ssize_t terms = (tab.shape[1] - 2) // 2
    cdef double c1x = tab[k, 2], c1y = tab[k, 2 + terms]
    cdef double px = c1x * t + tab[k, 1], py = c1y * t + tab[k, 1 + terms]
    cdef double dx = c1x + 0.0, dy = c1y + 0.0
    cdef double h = hypot(dy, -dx)
    cdef double nx = dy / h, ny = -dx / h
    cdef double rad = tab[k, tab.shape[1] - 1]
    cdef double wx = (px - rad * nx) - qx, wy = (py - rad * ny) - qy
    cdef double a_m = fabs(atan2(nx * wy - ny * wx, nx * wx + ny * wy))
    cdef double rel = np_mod(atan2(-wy, -wx) - nlo_angle, _TWO_PI)
    cdef double a_f
    if rel <= cone:
        a_f = 0.0
    else:
        a_f = nan_min(rel - cone, _TWO_PI - rel)
    return gamma - nan_max(a_m, a_f)


# A piece on which S < μ certainly holds is walked past without its roots and margins. The
# margin is γ - max(a_m, a_f): a_m the angle between the moving finger's normal n and the chord
# w = p - q, a_f the angle of -w to the fixed finger's cone [n_lo, n_lo turned by the cone].
# Both are below γ - δ (δ = 1e-9 rad, far above the round-off of the products below) where
# w lies in the cone of half-angle γ - δ round n and -w in the fixed cone widened by γ - δ on
# either side; both cones are convex (widths below π) and w is linear along a line, so when
# both ends of the piece pass, every point between does, the margins the exact march would
# evaluate are all > 0 and it would walk on: the skip changes no decision.
cdef double _SAFE_DELTA = 1e-9


cdef inline bint line_surely_safe(table_t tab, Py_ssize_t k, double t, double qx, double qy, double tan_m,
                                  double lox, double loy, double hix, double hiy, bint fixed_ok) noexcept nogil:
    """Whether the margin of line k at local t is certainly > 0 (see above): ``tan_m`` is
    tan(γ - δ), ``lo``, ``hi`` the widened fixed cone's edges (unit), ``fixed_ok`` False when that
    cone is too wide to test this way."""
    cdef Py_ssize_t terms = (tab.shape[1] - 2) // 2
    cdef double c1x = tab[k, 2], c1y = tab[k, 2 + terms]
    cdef double px = c1x * t + tab[k, 1], py = c1y * t + tab[k, 1 + terms]
    cdef double h = hypot(c1y, -c1x)
    cdef double nx = c1y / h, ny = -c1x / h
    cdef double rad = tab[k, tab.shape[1] - 1]
    cdef double wx = (px - rad * nx) - qx, wy = (py - rad * ny) - qy
    cdef double dot = nx * wx + ny * wy, cr = nx * wy - ny * wx
    if not (fixed_ok and dot > 0 and cr * cr < tan_m * tan_m * dot * dot):
        return False
    # -w strictly inside the widened cone: counter-clockwise of lo, clockwise of hi
    return lox * (-wy) - loy * (-wx) > 0 and (-wx) * hiy - (-wy) * hix > 0


cdef inline double line_root(double ex, double ey, double a0x, double a0y, double a1x, double a1y,
                             double qx, double qy) noexcept nogil:
    """(a0 + t a1 − q) × e = 0 in t: −cross(e, a0 − q) / cross(e, a1), NaN where parallel."""
    cdef double den = ex * a1y - ey * a1x
    if den == 0:
        return NAN
    return -(ex * (a0y - qy) - ey * (a0x - qx)) / den


def march_lines(table_t tab, const cnp.intp_t[::1] k0, dvec_t ta0, dvec_t tb0, const cnp.npy_bool[::1] fwd,
                const cnp.npy_bool[::1] first0, dvec_t sign, dvec_t s0, dvec_t s_knot, double total,
                const double[:, ::1] q, const double[:, ::1] n_lo, dvec_t cone, const double[:, ::1] fixed_dirs,
                double cg, double sg, double cmg, double smg, double gamma, Py_ssize_t max_pieces):
    """The first crossing of S = μ of each march on a contour of lines only.

    ``fixed_dirs`` : (P, 4) per problem the fixed finger's two boundary directions, n_lo turned
    by −γ and n_hi by +γ (stability._boundary_roots), ``x, y, x, y``; ``cg, sg, cmg, smg`` :
    cos γ, sin γ, cos(−γ), sin(−γ) as numpy computes them. Returns ``(hit_k, hit_t)`` as
    :func:`march_curves` (exact: the crossing is a closed-form root or a joint)."""
    cdef Py_ssize_t n = k0.shape[0]
    cdef Py_ssize_t m = tab.shape[0]
    cdef Py_ssize_t terms = (tab.shape[1] - 2) // 2
    hit_k_arr = np.full(n, -1, dtype=np.intp)
    hit_t_arr = np.zeros(n)
    cdef cnp.intp_t[::1] hit_k = hit_k_arr
    cdef double[::1] hit_t = hit_t_arr
    cdef Py_ssize_t p, step, kk, j, e, r
    cdef double ta, tb, span, entry, dirn, s_entry, nlo_angle, qx, qy, cn, tau, h, tv, mid
    cdef double a0x, a0y, a1x, a1y, nmx, nmy, hh, rad
    cdef double g_m, tan_m, lox, loy, hix, hiy
    cdef double cuts[6]
    cdef double roots[4]
    cdef bint first, found, is_fwd, safe_ok
    with nogil:
        for p in range(n):
            is_fwd = fwd[p]
            dirn = 1.0 if is_fwd else -1.0
            qx = q[p, 0]
            qy = q[p, 1]
            cn = cone[p]
            nlo_angle = atan2(n_lo[p, 1], n_lo[p, 0])
            # the certain-safety test's constants (line_surely_safe): γ - δ, the widened cone
            g_m = gamma - _SAFE_DELTA
            safe_ok = g_m > 0 and cn + 2.0 * g_m < M_PI - 1e-6
            tan_m = tan(g_m) if safe_ok else 0.0
            lox = cos(nlo_angle - g_m)
            loy = sin(nlo_angle - g_m)
            hix = cos(nlo_angle + cn + g_m)
            hiy = sin(nlo_angle + cn + g_m)
            found = False
            tau = 0.0
            kk = k0[p]
            entry = 0.0
            for step in range(max_pieces):
                if step == 0:
                    ta = ta0[p]
                    tb = tb0[p]
                    first = first0[p]
                else:
                    kk = (k0[p] + (step if is_fwd else -step)) % m
                    if kk < 0:
                        kk += m
                    ta = 0.0
                    tb = 1.0
                    first = False
                s_entry = s_knot[kk] if is_fwd else s_knot[kk + 1]
                if not first and np_mod(sign[p] * (s_entry - s0[p]), total) >= 0.5 * total:
                    break
                span = tb - ta
                entry = ta if is_fwd else tb
                if (safe_ok and line_surely_safe(tab, kk, entry, qx, qy, tan_m, lox, loy, hix, hiy, safe_ok)
                        and line_surely_safe(tab, kk, entry + dirn * span, qx, qy, tan_m, lox, loy, hix, hiy, safe_ok)):
                    continue  # S < μ on the whole piece: the exact test below would walk on
                if not first and line_margin(tab, kk, entry, qx, qy, nlo_angle, cn, gamma) <= 0:
                    tau = 0.0
                    found = True
                    break
                # the four roots: the moving normal turned by ±γ, then the fixed directions
                a1x = tab[kk, 2]
                a1y = tab[kk, 2 + terms]
                hh = hypot(a1y, -a1x)
                nmx = a1y / hh
                nmy = -a1x / hh
                rad = tab[kk, tab.shape[1] - 1]
                a0x = tab[kk, 1] - rad * nmx
                a0y = tab[kk, 1 + terms] - rad * nmy
                roots[0] = line_root(cg * nmx - sg * nmy, sg * nmx + cg * nmy, a0x, a0y, a1x, a1y, qx, qy)
                roots[1] = line_root(cmg * nmx - smg * nmy, smg * nmx + cmg * nmy, a0x, a0y, a1x, a1y, qx, qy)
                roots[2] = line_root(fixed_dirs[p, 0], fixed_dirs[p, 1], a0x, a0y, a1x, a1y, qx, qy)
                roots[3] = line_root(fixed_dirs[p, 2], fixed_dirs[p, 3], a0x, a0y, a1x, a1y, qx, qy)
                # progress from the entry, outside (0, span) or NaN -> span; sorted (insertion)
                cuts[0] = 0.0
                for e in range(4):
                    tv = dirn * (roots[e] - entry)
                    if not (tv > 0 and tv < span):
                        tv = span
                    r = e + 1
                    while r > 1 and cuts[r - 1] > tv:
                        cuts[r] = cuts[r - 1]
                        r -= 1
                    cuts[r] = tv
                cuts[5] = span
                # the first non-empty interval whose middle has S >= μ starts the crossing
                for j in range(5):
                    if not (cuts[j + 1] > cuts[j]):
                        continue
                    mid = 0.5 * (cuts[j] + cuts[j + 1])
                    h = line_margin(tab, kk, entry + dirn * mid, qx, qy, nlo_angle, cn, gamma)
                    if h <= 0:
                        tau = cuts[j]
                        found = True
                        break
                if found:
                    break
            if not found:
                continue
            hit_k[p] = kk
            hit_t[p] = entry + dirn * tau
    return hit_k_arr, hit_t_arr
