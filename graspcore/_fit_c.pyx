# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Compiled loops of the periodic B-spline fit of sampled points (issue 22:
:func:`graspcore.contour.fit_points`), one pass each where numpy took dozens of calls:

- :func:`lsq_control_points`: the normal equations of the least-squares fit at fixed
  parameters, assembled as a periodic band (a sample on segment ``j`` couples control points
  ``j .. j + k`` only) and solved by a banded Cholesky factorisation of the interior block with
  the last ``k`` unknowns as a border (a Schur complement of size ``k``): O(m k² + n k²);
- :func:`project`: Newton steps moving each sample's parameter to its closest curve point;
- :func:`distances`: each sample's distance to the curve at its parameter;
- :func:`dense_samples`: points and speeds at ``d`` uniform parameters per segment (the
  validity checks of :meth:`graspcore.contour.Contour.from_control_points`);
- :func:`spline_area`: the exact area enclosed by the spline (``contour._control_polygon_spline_area``);
- :func:`primitive`: the line or arc of ``outline_fit._primitive`` through a run's ends within
  a tolerance of every sample (called hundreds of times per outline by the covers and merges).

Segment ``j`` of a uniform periodic spline of degree ``k`` with control points ``P`` is
``r(t) = sum_{a, e} M[a, e] t**e P_{j+a}`` for ``t`` in [0, 1) (``M`` of
:func:`graspcore.pieces._piece_matrix`), at global parameter ``u = (j + t) / n``. Division and
NaN follow IEEE (no fast-math).
"""

import numpy as np

cimport numpy as cnp

from graspcore._geometry cimport np_mod
from libc.math cimport INFINITY, atan2, copysign, cos, fabs, floor, fmod, hypot, sin, sqrt

cnp.import_array()


cdef inline Py_ssize_t segment_of(double u, Py_ssize_t n, double* t) noexcept nogil:
    """Segment index and local parameter of global parameter ``u`` (taken mod 1)."""
    cdef double x = (u if 0.0 <= u < 1.0 else np_mod(u, 1.0)) * n
    cdef double fj = floor(x)
    cdef Py_ssize_t j = <Py_ssize_t>fj
    if j > n - 1:
        j = n - 1
    t[0] = x - <double>j
    return j


def _coefficients(const double[:, ::1] ctrl, const double[:, ::1] mat):
    """Power-basis coefficients per segment, (n, k + 1, 2): ``c[j, e] = sum_a M[a, e] P_{j+a}``."""
    cdef Py_ssize_t n = ctrl.shape[0], k1 = mat.shape[0], j, a, e, q
    out = np.zeros((n, k1, 2))
    cdef double[:, :, ::1] c = out
    for j in range(n):
        for a in range(k1):
            q = (j + a) % n
            for e in range(k1):
                c[j, e, 0] += mat[a, e] * ctrl[q, 0]
                c[j, e, 1] += mat[a, e] * ctrl[q, 1]
    return out


cdef int _cholesky_band(double[:, ::1] b, Py_ssize_t p, Py_ssize_t k) noexcept nogil:
    """In place: the lower banded Cholesky factor of the first ``p`` rows of ``b`` (row ``i``
    holds ``A[i, i + d]`` in ``b[i, d]``, d = 0..k); on return ``b[i, d]`` is ``L[i + d, i]``.
    Returns 0, or -1 at a pivot that is not positive."""
    cdef Py_ssize_t i, d, e, r
    cdef double piv, s
    for i in range(p):
        piv = b[i, 0]
        if not piv > 0.0:
            return -1
        piv = sqrt(piv)
        b[i, 0] = piv
        for d in range(1, k + 1):
            if i + d < p:
                b[i, d] = b[i, d] / piv
        # update the trailing rows i + d (d >= 1) with column i
        for d in range(1, k + 1):
            r = i + d
            if r >= p:
                break
            s = b[i, d]
            for e in range(d, k + 1):
                if i + e >= p:
                    break
                b[r, e - d] -= s * b[i, e]
    return 0


cdef void _solve_band(const double[:, ::1] b, Py_ssize_t p, Py_ssize_t k, double[:, ::1] x) noexcept nogil:
    """In place ``x <- (L Lᵀ)⁻¹ x`` for the factor of :func:`_cholesky_band` (all columns at
    once: the columns' recurrences are independent, so they overlap in the pipeline)."""
    cdef Py_ssize_t i, d, c, nc = x.shape[1]
    cdef double piv
    for i in range(p):  # L y = x
        piv = b[i, 0]
        for c in range(nc):
            for d in range(1, k + 1):
                if i - d < 0:
                    break
                x[i, c] -= b[i - d, d] * x[i - d, c]
            x[i, c] = x[i, c] / piv
    for i in range(p - 1, -1, -1):  # Lᵀ z = y
        piv = b[i, 0]
        for c in range(nc):
            for d in range(1, k + 1):
                if i + d >= p:
                    break
                x[i, c] -= b[i, d] * x[i + d, c]
            x[i, c] = x[i, c] / piv


cdef int _gauss_solve(double[:, ::1] a, double[:, ::1] b, Py_ssize_t k) noexcept nogil:
    """In place ``b <- a⁻¹ b`` for a small dense ``a`` (k, k) and ``b`` (k, 2): Gaussian
    elimination with partial pivoting; returns -1 at a zero (or NaN) pivot."""
    cdef Py_ssize_t i, j, r, piv, c
    cdef double f, tmp
    for i in range(k):
        piv = i
        for r in range(i + 1, k):
            if fabs(a[r, i]) > fabs(a[piv, i]):
                piv = r
        if not fabs(a[piv, i]) > 0.0:
            return -1
        if piv != i:
            for c in range(k):
                tmp = a[i, c]
                a[i, c] = a[piv, c]
                a[piv, c] = tmp
            for c in range(2):
                tmp = b[i, c]
                b[i, c] = b[piv, c]
                b[piv, c] = tmp
        for r in range(i + 1, k):
            f = a[r, i] / a[i, i]
            for c in range(i, k):
                a[r, c] -= f * a[i, c]
            b[r, 0] -= f * b[i, 0]
            b[r, 1] -= f * b[i, 1]
    for i in range(k - 1, -1, -1):
        for c in range(2):
            tmp = b[i, c]
            for j in range(i + 1, k):
                tmp -= a[i, j] * b[j, c]
            b[i, c] = tmp / a[i, i]
    return 0


def lsq_control_points(
    const double[::1] u, const double[:, ::1] pts, Py_ssize_t n, const double[:, ::1] mat,
    double ridge, double smooth
):
    """Control points (n, 2) minimising ``sum_i |r(u_i) - p_i|²`` + penalties, or None when the
    normal matrix is not positive definite in floating point.

    Parameters
    ----------
    u : (m,) parameters of the samples (taken mod 1).
    pts : (m, 2) the samples.
    n : number of control points, at least ``2 k + 2`` (the band does not wrap onto itself).
    mat : (k + 1, k + 1) the segment's power-basis matrix.
    ridge : added to the diagonal (the fit's tiny regulariser).
    smooth : weight of the periodic second-difference penalty ``|D2 P|²`` (0: none).
    """
    cdef Py_ssize_t m = pts.shape[0], k1 = mat.shape[0], k = k1 - 1
    cdef Py_ssize_t i, j, a, bb, e, q, p = n - k, r, c, c2
    cdef double t, tp, wa
    cdef double w[8]
    if n < 2 * k + 2:
        raise ValueError("lsq_control_points needs n >= 2 k + 2")
    band_arr = np.zeros((n, k1))
    rhs_arr = np.zeros((n, 2))
    cdef double[:, ::1] band = band_arr
    cdef double[:, ::1] rhs = rhs_arr
    # samples in order share segments: each segment's block is summed locally, then added
    cdef double loc[8][8]
    cdef double lr[8][2]
    cdef double mm[8][8]
    cdef Py_ssize_t cur = -1
    for a in range(k1):
        for e in range(k1):
            mm[a][e] = mat[a, e]
    with nogil:
        for i in range(m + 1):
            j = segment_of(u[i], n, &t) if i < m else -2
            if j != cur:
                if cur >= 0:
                    for a in range(k1):
                        q = (cur + a) % n
                        rhs[q, 0] += lr[a][0]
                        rhs[q, 1] += lr[a][1]
                        for bb in range(a, k1):
                            band[q, bb - a] += loc[a][bb]
                if i == m:
                    break
                cur = j
                for a in range(k1):
                    lr[a][0] = 0.0
                    lr[a][1] = 0.0
                    for bb in range(k1):
                        loc[a][bb] = 0.0
            for a in range(k1):
                wa = 0.0
                tp = 1.0
                for e in range(k1):
                    wa += tp * mm[a][e]
                    tp *= t
                w[a] = wa
            for a in range(k1):
                lr[a][0] += w[a] * pts[i, 0]
                lr[a][1] += w[a] * pts[i, 1]
                for bb in range(a, k1):
                    loc[a][bb] += w[a] * w[bb]
        for i in range(n):
            band[i, 0] += ridge
            if smooth != 0.0:  # (D2ᵀ D2) of a periodic second difference: 6, -4, 1
                band[i, 0] += 6.0 * smooth
                band[i, 1] += -4.0 * smooth
                band[i, 2] += smooth
    # the border: the last k unknowns; C (p, k) couples them to the interior, D (k, k) alone
    cmat_arr = np.zeros((p, k + 2))  # k columns of C, then the interior right-hand side
    dmat_arr = np.zeros((k, k))
    cdef double[:, ::1] cm = cmat_arr
    cdef double[:, ::1] dm = dmat_arr
    cdef double s
    cdef int ok
    with nogil:
        for i in range(n):
            for e in range(k1):
                c = (i + e) % n  # entry (i, c) = (c, i)
                if i >= p and c >= p:
                    dm[i - p, c - p] = band[i, e]
                    dm[c - p, i - p] = band[i, e]
                elif i >= p:
                    cm[c, i - p] = band[i, e]
                elif c >= p:
                    cm[i, c - p] = band[i, e]
        ok = _cholesky_band(band, p, k)
    if ok != 0:
        return None
    out_arr = np.zeros((n, 2))
    cdef double[:, ::1] out = out_arr
    cdef double[:, ::1] sol = np.zeros((p, k + 2))
    with nogil:
        for i in range(p):
            for c in range(k):
                sol[i, c] = cm[i, c]
            sol[i, k] = rhs[i, 0]
            sol[i, k + 1] = rhs[i, 1]
        _solve_band(band, p, k, sol)
    # Schur complement S = D - Cᵀ B⁻¹ C and g = f_b - Cᵀ B⁻¹ f_i, solved densely (k <= 7)
    sm_arr = np.empty((k, k))
    g_arr = np.empty((k, 2))
    cdef double[:, ::1] sm = sm_arr
    cdef double[:, ::1] g = g_arr
    cdef Py_ssize_t ii, nb = 2 * k if p > 2 * k else p
    with nogil:
        # C is zero but in its first and last k rows (the wrap and the band's reach)
        for r in range(k):
            for c in range(k):
                s = dm[r, c]
                for ii in range(nb):
                    i = ii if (ii < k or nb == p) else p - 2 * k + ii
                    s -= cm[i, r] * sol[i, c]
                sm[r, c] = s
            for c2 in range(2):
                s = rhs[p + r, c2]
                for ii in range(nb):
                    i = ii if (ii < k or nb == p) else p - 2 * k + ii
                    s -= cm[i, r] * sol[i, k + c2]
                g[r, c2] = s
    if _gauss_solve(sm, g, k) != 0:
        return None
    cdef double[:, ::1] xbv = g
    with nogil:
        for i in range(p):
            for c2 in range(2):
                s = sol[i, k + c2]
                for c in range(k):
                    s -= sol[i, c] * xbv[c, c2]
                out[i, c2] = s
        for r in range(k):
            out[p + r, 0] = xbv[r, 0]
            out[p + r, 1] = xbv[r, 1]
    return out_arr


def _derivative_coefficients(double[:, :, ::1] c, Py_ssize_t order, double scale):
    """Coefficients of the ``order``-th derivative in t, times ``scale``: (n, k + 1 - order, 2)."""
    cdef Py_ssize_t n = c.shape[0], k1 = c.shape[1], j, e, f
    cdef double w
    out = np.zeros((n, max(k1 - order, 1), 2))
    cdef double[:, :, ::1] d = out
    for j in range(n):
        for e in range(k1 - order):
            w = scale
            for f in range(order):
                w *= e + order - f
            d[j, e, 0] = w * c[j, e + order, 0]
            d[j, e, 1] = w * c[j, e + order, 1]
    return out


cdef inline void horner(const double* c, Py_ssize_t deg, double t, double* x, double* y) noexcept nogil:
    """``sum_e c[e] t**e`` of interleaved (x, y) coefficients ``c[2 e], c[2 e + 1]``."""
    cdef double sx = c[2 * deg], sy = c[2 * deg + 1]
    cdef Py_ssize_t e
    for e in range(deg - 1, -1, -1):
        sx = sx * t + c[2 * e]
        sy = sy * t + c[2 * e + 1]
    x[0] = sx
    y[0] = sy


def project(const double[:, ::1] ctrl, const double[:, ::1] mat, const double[:, ::1] pts, const double[::1] u):
    """Newton steps on ``|r(u) - p|²`` per sample (at most 8, each clipped to half a segment,
    stopping once below 1e-14); returns the parameters reduced mod 1, shape (m,)."""
    cdef Py_ssize_t n = ctrl.shape[0], k1 = mat.shape[0], m = pts.shape[0], i, j, it, k = k1 - 1
    cdef double fn = <double>n
    coef = _coefficients(ctrl, mat)
    cdef double[:, :, ::1] c0 = coef
    cdef double[:, :, ::1] c1 = _derivative_coefficients(coef, 1, fn)
    cdef double[:, :, ::1] c2 = _derivative_coefficients(coef, 2, fn * fn)
    out_arr = np.empty(m)
    cdef double[::1] out = out_arr
    cdef double uu, t, rx, ry, r1x, r1y, r2x, r2y, dx, dy, gr, h, step, lim = 0.5 / n
    with nogil:
        for i in range(m):
            uu = u[i]
            for it in range(8):
                j = segment_of(uu, n, &t)
                horner(&c0[j, 0, 0], k, t, &rx, &ry)
                horner(&c1[j, 0, 0], k - 1, t, &r1x, &r1y)
                horner(&c2[j, 0, 0], k - 2, t, &r2x, &r2y)
                dx = rx - pts[i, 0]
                dy = ry - pts[i, 1]
                gr = dx * r1x + dy * r1y
                h = (r1x * r1x + r1y * r1y) + (dx * r2x + dy * r2y)
                step = -gr / h if h > 0 else 0.0
                if step > lim:
                    step = lim
                elif step < -lim:
                    step = -lim
                uu = uu + step
                if fabs(step) < 1e-14:
                    break
            out[i] = np_mod(uu, 1.0)
    return out_arr


def distances(const double[:, ::1] ctrl, const double[:, ::1] mat, const double[:, ::1] pts, const double[::1] u):
    """``|r(u_i) - p_i|`` per sample, shape (m,)."""
    cdef Py_ssize_t n = ctrl.shape[0], k1 = mat.shape[0], m = pts.shape[0], i, j, e
    coef = _coefficients(ctrl, mat)
    cdef double[:, :, ::1] c = coef
    out_arr = np.empty(m)
    cdef double[::1] out = out_arr
    cdef double t, rx, ry, tp
    with nogil:
        for i in range(m):
            j = segment_of(u[i], n, &t)
            rx = ry = 0.0
            tp = 1.0
            for e in range(k1):
                rx += tp * c[j, e, 0]
                ry += tp * c[j, e, 1]
                tp *= t
            rx -= pts[i, 0]
            ry -= pts[i, 1]
            out[i] = sqrt(rx * rx + ry * ry)
    return out_arr


def dense_samples(const double[:, ::1] ctrl, const double[:, ::1] mat, Py_ssize_t d):
    """Points (n d, 2) and speeds ``|dr/du|`` (n d,) at ``t = i / d``, i = 0..d-1, of every
    segment (the contour's :attr:`~graspcore.contour.Contour.dense_u` for ``d = 32``)."""
    cdef Py_ssize_t n = ctrl.shape[0], k1 = mat.shape[0], j, e, i, row
    coef = _coefficients(ctrl, mat)
    cdef double[:, :, ::1] c = coef
    pts_arr = np.empty((n * d, 2))
    sp_arr = np.empty(n * d)
    cdef double[:, ::1] p = pts_arr
    cdef double[::1] sp = sp_arr
    cdef double t, rx, ry, r1x, r1y, tp, tp1, fn = <double>n
    with nogil:
        for j in range(n):
            for i in range(d):
                t = <double>i / <double>d
                rx = ry = r1x = r1y = 0.0
                tp = 1.0
                for e in range(k1):
                    rx += tp * c[j, e, 0]
                    ry += tp * c[j, e, 1]
                    tp *= t
                tp1 = 1.0
                for e in range(1, k1):
                    r1x += e * tp1 * c[j, e, 0]
                    r1y += e * tp1 * c[j, e, 1]
                    tp1 *= t
                row = j * d + i
                p[row, 0] = rx
                p[row, 1] = ry
                sp[row] = fn * sqrt(r1x * r1x + r1y * r1y)
    return pts_arr, sp_arr


def spline_area(const double[:, ::1] ctrl, const double[:, ::1] mat):
    """Signed area ``1/2 sum_j int_0^1 r × r' dt`` of the spline, exactly (products of power
    series integrate term by term)."""
    cdef Py_ssize_t n = ctrl.shape[0], k1 = mat.shape[0], j, a, b
    coef = _coefficients(ctrl, mat)
    cdef double[:, :, ::1] c = coef
    cdef double total = 0.0, cr
    with nogil:
        for j in range(n):
            for a in range(k1):
                for b in range(1, k1):  # r' = sum_b b c_b t^(b-1)
                    cr = c[j, a, 0] * c[j, b, 1] - c[j, a, 1] * c[j, b, 0]
                    total += cr * b / <double>(a + b)
    return 0.5 * total


def primitive(const double[:, ::1] part, double tol, bint single):
    """``outline_fit._primitive``: a line or an arc from ``part[0]`` to ``part[-1]`` within
    ``tol`` of every sample, or none. Returns ``()`` for none, ``(0,)`` for the line,
    ``(1, cx, cy, r, theta0, sweep)`` for the arc; the same tests in the same order (the
    total-least-squares line's normal from the closed-form principal axes of the 2 x 2
    scatter matrix instead of an SVD)."""
    cdef Py_ssize_t m = part.shape[0], i, s
    cdef double ax = part[0, 0], ay = part[0, 1], bx = part[m - 1, 0], by = part[m - 1, 1]
    cdef double abx = bx - ax, aby = by - ay, length = hypot(abx, aby)
    cdef double nx, ny, dev, mx, my, sxx, sxy, syy, dx, dy, th, vx, vy, midx, midy, half
    cdef double x, y, w, den, num, h, r, cx, cy, err, th0, th1, sweep, ysum, spacing, far, best, px, py
    cdef double two_pi = 6.283185307179586
    if length == 0:
        return ()
    nx = -aby / length
    ny = abx / length
    dev = 0.0
    for i in range(m):
        dev = max(dev, fabs((part[i, 0] - ax) * nx + (part[i, 1] - ay) * ny))
    if dev <= tol or (single and m <= 2):
        return (0,)
    if m < 4:
        return ()
    mx = my = 0.0
    for i in range(m):
        mx += part[i, 0]
        my += part[i, 1]
    mx /= m
    my /= m
    sxx = sxy = syy = 0.0
    for i in range(m):
        dx = part[i, 0] - mx
        dy = part[i, 1] - my
        sxx += dx * dx
        sxy += dx * dy
        syy += dy * dy
    th = 0.5 * atan2(2.0 * sxy, sxx - syy)  # the major axis; its normal is the minor one
    vx = -sin(th)
    vy = cos(th)
    dev = 0.0
    for i in range(m):
        dev = max(dev, fabs((part[i, 0] - mx) * vx + (part[i, 1] - my) * vy))
    if dev <= tol:
        return (0,)
    # circles through a and b: centre on the chord's bisector, c = mid + h nrm; least squares in h
    midx = 0.5 * (ax + bx)
    midy = 0.5 * (ay + by)
    half = 0.5 * length
    den = num = ysum = 0.0
    for i in range(m):
        dx = part[i, 0] - midx
        dy = part[i, 1] - midy
        x = dx * (abx / length) + dy * (aby / length)
        y = dx * nx + dy * ny
        w = 2.0 * y
        den += w * w
        num += w * (x * x + y * y - half * half)
        ysum += y
    if den == 0:
        return ()
    h = num / den
    r = hypot(half, h)
    if r > 1e3 * length:
        return ()
    cx = midx + h * nx
    cy = midy + h * ny
    for i in range(m):
        err = fabs(hypot(part[i, 0] - cx, part[i, 1] - cy) - r)
        if err > tol:
            return ()
    th0 = atan2(ay - cy, ax - cx)
    th1 = atan2(by - cy, bx - cx)
    # a CCW path's convex arc bulges to the right of its chord and runs CCW about its centre
    sweep = np_mod(th1 - th0, two_pi)
    if not ysum / m < 0:
        sweep -= two_pi
    # the arc must pass through the samples: 9 probes along it against the samples
    spacing = 0.0
    for i in range(m - 1):
        spacing = max(spacing, hypot(part[i + 1, 0] - part[i, 0], part[i + 1, 1] - part[i, 1]))
    far = 0.0
    for s in range(9):
        th = th0 + (s / 8.0) * sweep
        px = cx + r * cos(th)
        py = cy + r * sin(th)
        best = INFINITY
        for i in range(m):
            best = min(best, hypot(px - part[i, 0], py - part[i, 1]))
        far = max(far, best)
    if far > tol + spacing:
        return ()
    return (1, cx, cy, r, th0, sweep)


def control_stats(const double[:, ::1] ctrl):
    """``(finite, extent, far, gap)`` of a control polygon (n, 2): whether every coordinate is
    finite, the bounding-box diagonal, the largest absolute coordinate and the shortest edge
    (the closing one included), as the checks of ``Contour.from_control_points`` use them."""
    cdef Py_ssize_t n = ctrl.shape[0], i, q
    cdef double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY, far = 0.0, gap = INFINITY, d, x, y
    cdef bint finite = True
    for i in range(n):
        x = ctrl[i, 0]
        y = ctrl[i, 1]
        if not (fabs(x) < INFINITY and fabs(y) < INFINITY):
            finite = False
        x0 = min(x0, x)
        x1 = max(x1, x)
        y0 = min(y0, y)
        y1 = max(y1, y)
        far = max(far, max(fabs(x), fabs(y)))
        q = i + 1 if i + 1 < n else 0
        d = hypot(ctrl[q, 0] - x, ctrl[q, 1] - y)
        gap = min(gap, d)
    return finite, hypot(x1 - x0, y1 - y0), far, gap


def fillet_residuals(
    const double[:, ::1] xs, const Py_ssize_t[::1] grp, const double[::1] quarter, const Py_ssize_t[::1] off,
    const Py_ssize_t[::1] l_of, const Py_ssize_t[::1] l_rows, const double[:, ::1] l_q,
    const Py_ssize_t[::1] a_prev, const Py_ssize_t[::1] a_next, const Py_ssize_t[::1] a_par,
    const double[::1] a_sgn, const unsigned char[::1] a_anti,
    const Py_ssize_t[::1] a_of, const Py_ssize_t[::1] a_rows, const double[:, ::1] a_q, Py_ssize_t m
):
    """The residuals of ``_outline_refine._Model.batch_residuals`` for each row of ``xs``
    (b, p): signed distances of the samples to their lines' carriers ``ν(φ_g + quarter) · p = d``
    and to their fillets' circles (radius and centre from the two neighbouring carriers, or
    half their distance for antiparallel ones); a row whose carriers of a fillet do not meet
    (|det| < 1e-12) is 1e3 throughout. The same formulas in the same order (libm cos and sin,
    as numpy's here)."""
    cdef Py_ssize_t b = xs.shape[0], nl = grp.shape[0], na = a_prev.shape[0], row, i, l, a, pa, pb
    out = np.empty((b, m))
    cdef double[:, ::1] res = out
    cdef double[:, ::1] nux = np.empty((b, nl))
    cdef double[:, ::1] nuy = np.empty((b, nl))
    cdef double[:, ::1] cx = np.empty((b, na))
    cdef double[:, ::1] cy = np.empty((b, na))
    cdef double[:, ::1] rr = np.empty((b, na))
    cdef double ph, ux, uy, da, db, ea, eb, det, r, sg
    cdef bint broken
    with nogil:
        for row in range(b):
            for l in range(nl):
                ph = xs[row, grp[l]] + quarter[l]
                nux[row, l] = -sin(ph)
                nuy[row, l] = cos(ph)
            for i in range(l_rows.shape[0]):
                l = l_of[i]
                res[row, l_rows[i]] = l_q[i, 0] * nux[row, l] + l_q[i, 1] * nuy[row, l] - xs[row, off[l]]
            broken = False
            for a in range(na):
                pa = a_prev[a]
                pb = a_next[a]
                sg = a_sgn[a]
                da = xs[row, off[pa]]
                db = xs[row, off[pb]]
                if a_anti[a]:
                    r = -sg * (da + db) / 2.0
                    ea = da + sg * r
                    # u = (cos, sin) of the previous line: (ν_y, -ν_x)
                    cx[row, a] = nux[row, pa] * ea + nuy[row, pa] * xs[row, a_par[a]]
                    cy[row, a] = nuy[row, pa] * ea + (-nux[row, pa]) * xs[row, a_par[a]]
                else:
                    r = xs[row, a_par[a]]
                    ea = da + sg * r
                    eb = db + sg * r
                    det = nux[row, pa] * nuy[row, pb] - nuy[row, pa] * nux[row, pb]
                    if fabs(det) < 1e-12:
                        broken = True
                    cx[row, a] = (ea * nuy[row, pb] - eb * nuy[row, pa]) / det
                    cy[row, a] = (nux[row, pa] * eb - nux[row, pb] * ea) / det
                rr[row, a] = r
            for i in range(a_rows.shape[0]):
                a = a_of[i]
                res[row, a_rows[i]] = hypot(a_q[i, 0] - cx[row, a], a_q[i, 1] - cy[row, a]) - rr[row, a]
            if broken:
                for i in range(m):
                    res[row, i] = 1e3
    return out


def normal_equations(const double[:, ::1] jac, const double[::1] r):
    """``(JᵀJ, Jᵀr)`` of a tall Jacobian (m, p) with few nonzeros a row (a sample's residual
    depends on its piece's parameters only): each row's nonzero columns, then their products."""
    cdef Py_ssize_t m = jac.shape[0], p = jac.shape[1], i, j, a, b, nz
    jtj_arr = np.zeros((p, p))
    g_arr = np.zeros(p)
    cdef double[:, ::1] jtj = jtj_arr
    cdef double[::1] g = g_arr
    cdef Py_ssize_t[::1] cols = np.empty(p, dtype=np.intp)
    with nogil:
        for i in range(m):
            nz = 0
            for j in range(p):
                if jac[i, j] != 0.0:
                    cols[nz] = j
                    nz += 1
            for a in range(nz):
                g[cols[a]] += jac[i, cols[a]] * r[i]
                for b in range(nz):
                    jtj[cols[a], cols[b]] += jac[i, cols[a]] * jac[i, cols[b]]
    return jtj_arr, g_arr


def douglas_peucker(const double[:, ::1] sub, double tol):
    """Douglas-Peucker of the open polyline ``sub`` (k, 2): flags (k,) of the kept points, the
    ends included (``outline_fit._dp``: a span's farthest point from its chord, the first of
    equals, is kept while farther than ``tol``; the chord's normal distance, or the distance to
    its start when the chord has no length)."""
    cdef Py_ssize_t k = sub.shape[0], i, j, q, top, best
    keep_arr = np.zeros(k, dtype=np.uint8)
    cdef unsigned char[::1] keep = keep_arr
    if k == 0:
        return keep_arr.astype(np.bool_)
    keep[0] = 1
    keep[k - 1] = 1
    cdef Py_ssize_t[:, ::1] stack = np.empty((k + 1, 2), dtype=np.intp)
    cdef double ax, ay, abx, aby, length, nx, ny, d, dmax
    top = 0
    stack[0, 0] = 0
    stack[0, 1] = k - 1
    top = 1
    with nogil:
        while top > 0:
            top -= 1
            i = stack[top, 0]
            j = stack[top, 1]
            if j <= i + 1:
                continue
            ax = sub[i, 0]
            ay = sub[i, 1]
            abx = sub[j, 0] - ax
            aby = sub[j, 1] - ay
            length = hypot(abx, aby)
            nx = -aby
            ny = abx
            dmax = -1.0
            best = i + 1
            for q in range(i + 1, j):
                if length == 0:
                    d = hypot(sub[q, 0] - ax, sub[q, 1] - ay)
                else:
                    d = fabs(((sub[q, 0] - ax) * nx + (sub[q, 1] - ay) * ny) / length)
                if d > dmax:
                    dmax = d
                    best = q
            if dmax > tol:
                keep[best] = 1
                stack[top, 0] = i
                stack[top, 1] = best
                stack[top + 1, 0] = best
                stack[top + 1, 1] = j
                top += 2
    return keep_arr.astype(np.bool_)



def path_distances(
    const double[:, ::1] pts, const double[:, ::1] a, const double[:, ::1] ab,
    const double[:, ::1] centre, const double[::1] radius, const double[::1] th0, const double[::1] sweep,
    const double[:, ::1] ends
):
    """Distance of each sample (m, 2) to the nearest of the chords ``a + t ab`` (t in [0, 1])
    and the arcs (centre, radius, start angle, signed sweep; ``ends`` their 2 A end points):
    ``outline_fit._distances``'s formulas (on an arc's angular range ``| |p - c| - r |``, else
    the nearer end), per sample in one pass."""
    cdef Py_ssize_t m = pts.shape[0], nl = a.shape[0], na = radius.shape[0], ne = ends.shape[0], i, s
    out_arr = np.empty(m)
    cdef double[::1] out = out_arr
    cdef double px, py, rx, ry, den, t, qx, qy, best, d, frac, sg, two_pi = 6.283185307179586
    with nogil:
        for i in range(m):
            px = pts[i, 0]
            py = pts[i, 1]
            best = INFINITY
            for s in range(nl):
                den = ab[s, 0] * ab[s, 0] + ab[s, 1] * ab[s, 1]
                if not den > 0:
                    den = 1.0
                rx = px - a[s, 0]
                ry = py - a[s, 1]
                t = (rx * ab[s, 0] + ry * ab[s, 1]) / den
                t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
                qx = rx - t * ab[s, 0]
                qy = ry - t * ab[s, 1]
                d = hypot(qx, qy)
                if d < best:
                    best = d
            for s in range(na):
                rx = px - centre[s, 0]
                ry = py - centre[s, 1]
                sg = 1.0 if sweep[s] > 0 else (-1.0 if sweep[s] < 0 else 0.0)
                frac = np_mod((atan2(ry, rx) - th0[s]) * sg, two_pi)
                if frac <= fabs(sweep[s]):
                    d = fabs(hypot(rx, ry) - radius[s])
                    if d < best:
                        best = d
            for s in range(ne):
                d = hypot(px - ends[s, 0], py - ends[s, 1])
                if d < best:
                    best = d
            out[i] = best
    return out_arr


def nearest_piece(
    const double[:, ::1] pts, const unsigned char[::1] is_arc, const double[:, ::1] geo
):
    """Index of the piece nearest to each sample (``_outline_refine._nearest_piece``: the
    first of equals; true distances to bounded pieces). Row ``k`` of ``geo`` (K, 9) is a line
    ``(ax, ay, abx, aby, ...)`` or an arc ``(cx, cy, r, theta0, dtheta, sx, sy, ex, ey)``."""
    cdef Py_ssize_t m = pts.shape[0], nk = geo.shape[0], i, k
    out_arr = np.zeros(m, dtype=np.intp)
    cdef Py_ssize_t[::1] out = out_arr
    cdef double px, py, best, d, t, den, rx, ry, frac, sg, two_pi = 6.283185307179586
    with nogil:
        for i in range(m):
            px = pts[i, 0]
            py = pts[i, 1]
            best = INFINITY
            for k in range(nk):
                if not is_arc[k]:
                    den = geo[k, 2] * geo[k, 2] + geo[k, 3] * geo[k, 3]
                    t = ((px - geo[k, 0]) * geo[k, 2] + (py - geo[k, 1]) * geo[k, 3]) / den
                    t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
                    d = hypot(geo[k, 0] + t * geo[k, 2] - px, geo[k, 1] + t * geo[k, 3] - py)
                else:
                    rx = px - geo[k, 0]
                    ry = py - geo[k, 1]
                    sg = 1.0 if geo[k, 4] > 0 else (-1.0 if geo[k, 4] < 0 else 0.0)
                    frac = np_mod((atan2(ry, rx) - geo[k, 3]) * sg, two_pi) / fabs(geo[k, 4])
                    if frac <= 1.0:
                        d = fabs(hypot(rx, ry) - geo[k, 2])
                    else:
                        d = min(hypot(px - geo[k, 5], py - geo[k, 6]), hypot(px - geo[k, 7], py - geo[k, 8]))
                if d < best:
                    best = d
                    out[i] = k
    return out_arr
