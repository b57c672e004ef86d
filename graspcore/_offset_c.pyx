# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Compiled steps of the disc offset (Cython, built at install): the crossings of the candidate
curves that involve a polynomial piece, and which candidate pieces come nearer the part than ρ.

Use it through :func:`graspcore.path.dilate`. Segments arrive as rows of a float64 table
(:func:`graspcore.path._segment_table`): column 0 the kind (0 line, 1 arc, 2 polynomial), then

- line: x0, y0, x1, y1;
- arc: cx, cy, r, θ0, Δθ;
- polynomial: the number q of power-basis coefficients (2 to 6), then x's a0..a5 in columns
  2..7 and y's in columns 8..13 (``Bezier.power``).

The arithmetic is that of the numpy and Python code it replaced (:func:`graspcore.path._curve_crossings`,
:func:`graspcore.path._distance_to`), operation for operation (IEEE, no FMA: setup.py's flags),
so the crossings are the same floats and the pieces kept the same.
"""

import numpy as np

cimport numpy as cnp

from graspcore._geometry cimport np_mod
from libc.math cimport atan2, cos, fabs, floor, fmod, hypot, sin, INFINITY

cnp.import_array()

DEF GRID = 32  # chords per curve in the crossing search (path._curve_crossings' k)
DEF SAMPLES = 65  # samples per polynomial piece in the distance (path._distance_to_curves)
DEF TWO_PI = 6.283185307179586


cdef inline void point_at(const double* s, double t, double* x, double* y) noexcept nogil:
    """``Segment.point`` at one parameter: Line's p0 (1 - t) + p1 t, Arc's c + r (cos, sin),
    Bezier's Horner sum (path._horner2)."""
    cdef int kind = <int>s[0]
    cdef int q, n
    cdef double ax, ay, th
    if kind == 0:
        x[0] = s[1] * (1.0 - t) + s[3] * t
        y[0] = s[2] * (1.0 - t) + s[4] * t
    elif kind == 1:
        th = s[4] + t * s[5]
        x[0] = s[1] + s[3] * cos(th)
        y[0] = s[2] + s[3] * sin(th)
    else:
        n = <int>s[1]
        ax = s[2 + n - 1]
        ay = s[8 + n - 1]
        for q in range(n - 2, -1, -1):
            ax = ax * t + s[2 + q]
            ay = ay * t + s[8 + q]
        x[0] = ax
        y[0] = ay


cdef inline void evaluate(const double* s, double t, double* out) noexcept nogil:
    """path._evaluator: ``(x, y, dx/dt, dy/dt)`` at ``t``, the same operations."""
    cdef int kind = <int>s[0]
    cdef int q, n
    cdef double x, y, dx, dy, c, sn
    if kind == 0:
        out[0] = s[1] + t * (s[3] - s[1])
        out[1] = s[2] + t * (s[4] - s[2])
        out[2] = s[3] - s[1]
        out[3] = s[4] - s[2]
    elif kind == 1:
        c = cos(s[4] + t * s[5])
        sn = sin(s[4] + t * s[5])
        out[0] = s[1] + s[3] * c
        out[1] = s[2] + s[3] * sn
        out[2] = -s[3] * s[5] * sn
        out[3] = s[3] * s[5] * c
    else:
        n = <int>s[1]
        x = s[2 + n - 1]
        y = s[8 + n - 1]
        dx = 0.0
        dy = 0.0
        for q in range(n - 2, -1, -1):
            dx = dx * t + x
            dy = dy * t + y
            x = x * t + s[2 + q]
            y = y * t + s[8 + q]
        out[0] = x
        out[1] = y
        out[2] = dx
        out[3] = dy


cdef inline bint in01(double t) noexcept nogil:
    return -1e-10 <= t <= 1 + 1e-10


cdef inline double clamp01(double t) noexcept nogil:
    return 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)  # min(max(t, 0.0), 1.0)


cdef int pair_crossings(const double* a, const double* b, double size, double* out, int cap) noexcept nogil:
    """path._curve_crossings of one pair: up to ``cap`` crossings ``(ta, tb)`` into ``out``
    (2 cap), their number returned."""
    cdef double pax[GRID + 1]
    cdef double pay[GRID + 1]
    cdef double pbx[GRID + 1]
    cdef double pby[GRID + 1]
    cdef double ea[4]
    cdef double eb[4]
    cdef int i, j, it, r, found = 0
    cdef double t, d1x, d1y, d2x, d2y, wx, wy, den, s1, s2, m = 1e-6, near = 1e-9 * size
    cdef double ta, tb, fx, fy, det, sa, sb, big
    cdef bint skip, bad00, bad0k, badk0, badkk
    for i in range(GRID + 1):
        t = i / <double>GRID  # np.linspace(0, 1, 33): i / 32 exactly
        point_at(a, t, &pax[i], &pay[i])
        point_at(b, t, &pbx[i], &pby[i])
    # the chord pairs at an end the two share are skipped (a smooth join, not a crossing)
    bad00 = hypot(pax[0] - pbx[0], pay[0] - pby[0]) <= near
    bad0k = hypot(pax[0] - pbx[GRID], pay[0] - pby[GRID]) <= near
    badk0 = hypot(pax[GRID] - pbx[0], pay[GRID] - pby[0]) <= near
    badkk = hypot(pax[GRID] - pbx[GRID], pay[GRID] - pby[GRID]) <= near
    for i in range(GRID):
        d1x = pax[i + 1] - pax[i]
        d1y = pay[i + 1] - pay[i]
        for j in range(GRID):
            if (i == 0 and ((j == 0 and bad00) or (j == GRID - 1 and bad0k))) or (
                i == GRID - 1 and ((j == 0 and badk0) or (j == GRID - 1 and badkk))
            ):
                continue
            d2x = pbx[j + 1] - pbx[j]
            d2y = pby[j + 1] - pby[j]
            wx = pbx[j] - pax[i]
            wy = pby[j] - pay[i]
            den = d1x * d2y - d1y * d2x
            if den == 0:
                continue
            s1 = (wx * d2y - wy * d2x) / den
            s2 = (wx * d1y - wy * d1x) / den
            if not (s1 >= -m and s1 <= 1 + m and s2 >= -m and s2 <= 1 + m):
                continue
            ta = (i + s1) / GRID
            tb = (j + s2) / GRID
            skip = False
            for r in range(found):  # the neighbouring chord pair of a crossing found already
                if fabs(ta - out[2 * r]) < 1.5 / GRID and fabs(tb - out[2 * r + 1]) < 1.5 / GRID:
                    skip = True
                    break
            if skip:
                continue
            for it in range(30):  # Newton on a(ta) - b(tb) = 0
                evaluate(a, ta, ea)
                evaluate(b, tb, eb)
                fx = ea[0] - eb[0]
                fy = ea[1] - eb[1]
                det = -ea[2] * eb[3] + eb[2] * ea[3]
                if det == 0:
                    break
                sa = (-fx * -eb[3] - -eb[2] * -fy) / det
                sb = (ea[2] * -fy - ea[3] * -fx) / det
                ta = ta + sa
                tb = tb + sb
                big = fabs(sa)
                if fabs(sb) > big:  # Python's max(): the first unless the second is larger
                    big = fabs(sb)
                if big < 1e-15 or not (-0.5 < ta < 1.5 and -0.5 < tb < 1.5):
                    break
            if not (in01(ta) and in01(tb)):
                continue
            ta = clamp01(ta)
            tb = clamp01(tb)
            evaluate(a, ta, ea)
            evaluate(b, tb, eb)
            if hypot(ea[0] - eb[0], ea[1] - eb[1]) > 1e-10 * size:
                continue
            skip = False
            for r in range(found):
                if fabs(ta - out[2 * r]) < 1e-9 and fabs(tb - out[2 * r + 1]) < 1e-9:
                    skip = True
                    break
            if skip:
                continue
            if found < cap:
                out[2 * found] = ta
                out[2 * found + 1] = tb
                found += 1
    return found


def curve_crossings(const double[:, ::1] segs, const cnp.intp_t[:, ::1] pairs, double size):
    """:func:`graspcore.path._curve_crossings` of the segment pairs ``pairs`` (P, 2) of the
    table ``segs`` (n, 16): arrays ``pair`` (c,) (the row of ``pairs``), ``ta``, ``tb`` (c,),
    in the order of the pairs and, within one, the order the Python version finds them."""
    cdef Py_ssize_t p, npairs = pairs.shape[0]
    cdef int cap = GRID * GRID, r, got
    cdef double[::1] buf = np.empty(2 * cap)
    out_p = []
    out_a = []
    out_b = []
    # crossings are few: lists of Python numbers are cheap
    for p in range(npairs):
        with nogil:
            got = pair_crossings(&segs[pairs[p, 0], 0], &segs[pairs[p, 1], 0], size, &buf[0], cap)
        for r in range(got):
            out_p.append(p)
            out_a.append(buf[2 * r])
            out_b.append(buf[2 * r + 1])
    return (
        np.array(out_p, dtype=np.intp),
        np.array(out_a, dtype=np.float64),
        np.array(out_b, dtype=np.float64),
    )


# ----------------------------------------------------------------- distance to the part
cdef inline double box_distance(const double* box, double x, double y) noexcept nogil:
    cdef double dx = 0.0, dy = 0.0
    if x < box[0]:
        dx = box[0] - x
    elif x > box[2]:
        dx = x - box[2]
    if y < box[1]:
        dy = box[1] - y
    elif y > box[3]:
        dy = y - box[3]
    return hypot(dx, dy)


cdef double segment_distance(const double* s, double x, double y) noexcept nogil:
    """path._distance_to's distance from (x, y) to one segment: exact for lines and arcs, the
    nearest of 65 samples then 12 Newton steps on (r(t) - q) . r'(t) = 0 for polynomials."""
    cdef int kind = <int>s[0]
    cdef int n, q, g, it
    cdef double wx, wy, dvx, dvy, t, rx, ry, rr, ang, rel, sgn, d0, d1, ex, ey
    cdef double px, py, dd, best, bt, d1x, d1y, d2x, d2y, gg, hh, step, px1, py1
    if kind == 0:
        wx = x - s[1]
        wy = y - s[2]
        dvx = s[3] - s[1]
        dvy = s[4] - s[2]
        t = (wx * dvx + wy * dvy) / (dvx * dvx + dvy * dvy)
        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
        rx = wx - t * dvx
        ry = wy - t * dvy
        return hypot(rx, ry)
    if kind == 1:
        wx = x - s[1]
        wy = y - s[2]
        rr = hypot(wx, wy)
        ang = atan2(wy, wx)
        sgn = 1.0 if s[5] > 0 else (-1.0 if s[5] < 0 else 0.0)
        rel = np_mod((ang - s[4]) * sgn, TWO_PI)
        if rel <= fabs(s[5]):
            return fabs(rr - s[3])
        ex = s[1] + s[3] * cos(s[4])
        ey = s[2] + s[3] * sin(s[4])
        d0 = hypot(x - ex, y - ey)
        ex = s[1] + s[3] * cos(s[4] + s[5])
        ey = s[2] + s[3] * sin(s[4] + s[5])
        d1 = hypot(x - ex, y - ey)
        return d0 if d0 <= d1 else d1
    n = <int>s[1]
    best = INFINITY
    bt = 0.0
    for g in range(SAMPLES):
        t = g / <double>(SAMPLES - 1)
        point_at(s, t, &px, &py)
        dd = hypot(x - px, y - py)
        if dd < best:
            best = dd
            bt = t
    t = bt
    for it in range(12):
        # r, r' and r'' by Horner on the coefficients a_k, k a_k and k (k - 1) a_k
        px = s[2 + n - 1]
        py = s[8 + n - 1]
        for q in range(n - 2, -1, -1):
            px = px * t + s[2 + q]
            py = py * t + s[8 + q]
        rx = px - x
        ry = py - y
        d1x = (n - 1) * s[2 + n - 1]
        d1y = (n - 1) * s[8 + n - 1]
        for q in range(n - 2, 0, -1):
            d1x = d1x * t + q * s[2 + q]
            d1y = d1y * t + q * s[8 + q]
        if n >= 3:
            d2x = (n - 1) * (n - 2) * s[2 + n - 1]
            d2y = (n - 1) * (n - 2) * s[8 + n - 1]
            for q in range(n - 2, 1, -1):
                d2x = d2x * t + q * (q - 1) * s[2 + q]
                d2y = d2y * t + q * (q - 1) * s[8 + q]
        else:
            d2x = 0.0
            d2y = 0.0
        gg = rx * d1x + ry * d1y
        hh = (d1x * d1x + d1y * d1y) + (rx * d2x + ry * d2y)
        step = -gg / hh if hh > 0 else 0.0
        t = t + step
        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
    point_at(s, t, &px1, &py1)
    dd = hypot(px1 - x, py1 - y)
    return dd if dd <= best else best


def nearer_than(const double[:, ::1] segs, const double[:, ::1] boxes, const double[:, ::1] q,
                const double[::1] limit):
    """Whether each point ``q[i]`` (n, 2) lies nearer than ``limit[i]`` to the part, the
    segments ``segs`` (m, 16) with bounding boxes ``boxes`` (m, 4: x0, y0, x1, y1, padded by
    the caller). A segment whose box is at least ``limit[i]`` away is not evaluated (it cannot
    come nearer), and the scan of a point stops at the first segment nearer than its limit:
    the same decisions as ``path._distance_to(path, q) < limit``, without the distances."""
    cdef Py_ssize_t i, k, n = q.shape[0], m = segs.shape[0]
    out = np.zeros(n, dtype=np.bool_)
    cdef cnp.npy_bool[::1] o = out
    cdef double x, y, lim
    with nogil:
        for i in range(n):
            x = q[i, 0]
            y = q[i, 1]
            lim = limit[i]
            for k in range(m):
                if box_distance(&boxes[k, 0], x, y) >= lim:
                    continue
                if segment_distance(&segs[k, 0], x, y) < lim:
                    o[i] = True
                    break
    return out


# ----------------------------------------------------------------- box pairs
def overlapping_pairs(const double[:, ::1] lo, const double[:, ::1] hi):
    """Every pair ``(i, j)``, i < j, of the boxes ``[lo, hi]`` (n, 2 each) that overlap (closed
    boxes: ``lo_i <= hi_j`` and ``lo_j <= hi_i`` on both axes), as an (p, 2) array sorted by
    ``i`` then ``j``: a sweep over the boxes in the order of their left edges instead of the
    n² table of comparisons."""
    cdef Py_ssize_t n = lo.shape[0], a, b, i, j, p = 0
    cdef cnp.intp_t[::1] order = np.argsort(np.asarray(lo[:, 0]), kind="stable").astype(np.intp)
    found = []
    cdef cnp.intp_t[:, ::1] out
    for a in range(n):
        i = order[a]
        for b in range(a + 1, n):
            j = order[b]
            if lo[j, 0] > hi[i, 0]:
                break  # every later box starts right of box i's right edge
            if lo[i, 1] <= hi[j, 1] and lo[j, 1] <= hi[i, 1] and lo[i, 0] <= hi[j, 0]:
                found.append((i, j) if i < j else (j, i))
    arr = np.array(found, dtype=np.intp).reshape(-1, 2)
    if arr.shape[0]:
        arr = arr[np.lexsort((arr[:, 1], arr[:, 0]))]
    return np.ascontiguousarray(arr)


# ----------------------------------------------------------------- Hermite offsets
# path._hermite_offsets in two compiled passes around numpy's sp**3 (numpy's power is its own
# SIMD routine, whose last bits differ from libm's pow: it stays numpy's). The rest is the same
# arithmetic, operation for operation: Horner sums (path._horner_rows), np.hypot's hypot, the
# cubic's power basis as Bezier.power sums it.
def hermite_frames(const double[:, :, ::1] power, const double[::1] t0, const double[::1] t1,
                   const double[::1] t):
    """Points, first and second derivatives of the nodes' spans (k, r, 2) each at the local
    parameters ``t`` (r,) of the nodes ``[t0, t1]`` (the derivatives in the node's parameter),
    and the speeds (k, r)."""
    cdef Py_ssize_t k = power.shape[0], n1 = power.shape[1], r = t.shape[0], i, j, q
    p_arr = np.empty((k, r, 2))
    d_arr = np.zeros((k, r, 2))
    dd_arr = np.zeros((k, r, 2))
    sp_arr = np.empty((k, r))
    cdef double[:, :, ::1] p = p_arr
    cdef double[:, :, ::1] d = d_arr
    cdef double[:, :, ::1] dd = dd_arr
    cdef double[:, ::1] sp = sp_arr
    cdef double w, w2, tt, ax, ay
    for i in range(k):
        w = t1[i] - t0[i]
        w2 = w * w  # numpy's w**2 is its square
        for j in range(r):
            tt = t0[i] + w * t[j]
            ax = power[i, n1 - 1, 0]
            ay = power[i, n1 - 1, 1]
            for q in range(n1 - 2, -1, -1):
                ax = ax * tt + power[i, q, 0]
                ay = ay * tt + power[i, q, 1]
            p[i, j, 0] = ax
            p[i, j, 1] = ay
            # dpower = power[:, 1:] * (1 .. n1 - 1)
            ax = power[i, n1 - 1, 0] * <double>(n1 - 1)
            ay = power[i, n1 - 1, 1] * <double>(n1 - 1)
            for q in range(n1 - 3, -1, -1):
                ax = ax * tt + power[i, q + 1, 0] * <double>(q + 1)
                ay = ay * tt + power[i, q + 1, 1] * <double>(q + 1)
            d[i, j, 0] = ax * w
            d[i, j, 1] = ay * w
            sp[i, j] = hypot(d[i, j, 0], d[i, j, 1])
            if n1 >= 3:
                # power[:, 2:] * (e (e - 1)), e = 2 .. n1 - 1
                ax = power[i, n1 - 1, 0] * <double>((n1 - 1) * (n1 - 2))
                ay = power[i, n1 - 1, 1] * <double>((n1 - 1) * (n1 - 2))
                for q in range(n1 - 4, -1, -1):
                    ax = ax * tt + power[i, q + 2, 0] * <double>((q + 2) * (q + 1))
                    ay = ay * tt + power[i, q + 2, 1] * <double>((q + 2) * (q + 1))
                dd[i, j, 0] = ax * w2
                dd[i, j, 1] = ay * w2
    return p_arr, d_arr, dd_arr, sp_arr


def hermite_pieces(const double[:, :, ::1] p, const double[:, :, ::1] d, const double[:, :, ::1] dd,
                   const double[:, ::1] sp, const double[:, ::1] sp3, double rho, const double[::1] t):
    """From :func:`hermite_frames` at ``[0, 1, t...]`` and ``sp3 = where(sp > 0, sp**3, 1)``:
    the Hermite cubics' control points (k, 4, 2), their power bases (k, 4, 2) and their largest
    distances (k,) from the offset at the interior parameters ``t`` (r - 2,)."""
    cdef Py_ssize_t k = p.shape[0], r = p.shape[1], i, j, m, a, j2
    ctrl_arr = np.empty((k, 4, 2))
    cpow_arr = np.empty((k, 4, 2))
    err_arr = np.empty(k)
    cdef double[:, :, ::1] ctrl = ctrl_arr
    cdef double[:, :, ::1] cpow = cpow_arr
    cdef double[::1] err = err_arr
    cdef double s, tx, ty, kappa, ox, oy, dx, dy, f, acc, best, dist, tt, cx, cy
    cdef double ex[2]
    cdef double ey[2]
    cdef double gx[2]
    cdef double gy[2]
    cdef int sign
    cdef double comb3[4]
    comb3[0] = 1.0
    comb3[1] = 3.0
    comb3[2] = 3.0
    comb3[3] = 1.0
    cdef double combk[4][4]
    combk[0][0] = 1.0
    combk[1][0] = 1.0
    combk[1][1] = 1.0
    combk[2][0] = 1.0
    combk[2][1] = 2.0
    combk[2][2] = 1.0
    combk[3][0] = 1.0
    combk[3][1] = 3.0
    combk[3][2] = 3.0
    combk[3][3] = 1.0
    for i in range(k):
        best = -INFINITY
        for j in range(r):
            s = sp[i, j] if sp[i, j] > 0 else 1.0
            tx = d[i, j, 0] / s
            ty = d[i, j, 1] / s
            kappa = (d[i, j, 0] * dd[i, j, 1] - d[i, j, 1] * dd[i, j, 0]) / sp3[i, j]
            ox = p[i, j, 0] + rho * ty  # the normal (ty, -tx)
            oy = p[i, j, 1] + rho * -tx
            f = 1.0 + rho * kappa
            if j < 2:
                ex[j] = ox
                ey[j] = oy
                gx[j] = d[i, j, 0] * f
                gy[j] = d[i, j, 1] * f
                if j == 1:
                    ctrl[i, 0, 0] = ex[0]
                    ctrl[i, 0, 1] = ey[0]
                    ctrl[i, 1, 0] = ex[0] + gx[0] / 3.0
                    ctrl[i, 1, 1] = ey[0] + gy[0] / 3.0
                    ctrl[i, 2, 0] = ex[1] - gx[1] / 3.0
                    ctrl[i, 2, 1] = ey[1] - gy[1] / 3.0
                    ctrl[i, 3, 0] = ex[1]
                    ctrl[i, 3, 1] = ey[1]
                    for m in range(4):  # Bezier.power: acc = 0; acc += (-1)^(m-a) C(m, a) P_a
                        for a in range(2):
                            acc = 0.0
                            for j2 in range(m + 1):
                                sign = 1 if (m - j2) % 2 == 0 else -1
                                acc += (sign * combk[m][j2]) * ctrl[i, j2, a]
                            cpow[i, m, a] = comb3[m] * acc
                continue
            tt = t[j - 2]
            cx = cpow[i, 3, 0]
            cy = cpow[i, 3, 1]
            for m in range(2, -1, -1):
                cx = cx * tt + cpow[i, m, 0]
                cy = cy * tt + cpow[i, m, 1]
            dist = hypot(cx - ox, cy - oy)
            if dist != dist or best != best:
                best = dist if dist != dist else best  # np.max propagates NaN
            elif dist > best:
                best = dist
        err[i] = best
    return ctrl_arr, cpow_arr, err_arr
