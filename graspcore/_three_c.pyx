# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Compiled μ* of three contacts (use through :mod:`graspcore.three.grid`; MATH.md, "Three
fingers"). The 20 triple determinants of the six cone-edge wrenches are polynomials of degree
≤ 3 in μ; force closure is read off their signs. μ* is bracketed by bisection on θ = atan μ
(closed above, open below) until at most four determinants change sign across the bracket;
their roots, solved to rounding, are tried smallest first, and the first that closes at
μ(1 + 1e-14) and not at μ(1 − 1e-14) is μ* (closure is monotone in μ)."""

import itertools

import numpy as np

from libc.math cimport atan, fabs, sqrt, tan, INFINITY, M_PI

cdef double COEF_ZERO = 1e-13
cdef double SAME_CONTACT = 1e-12

# tables built once from the same enumeration as graspcore/three/mu.py
cdef int N_CONTRIB
cdef int C_TRI[160]
cdef int C_POW[160]
cdef int C_BASIS[160]
cdef double C_MULT[160]
cdef int B_ROWS[20][3]
cdef int P_TRI[15][4]
cdef double P_SGN[15][4]
cdef int P_SKIP_FINGERS[15][2]  # the two fingers of a same-side pair of edges, or -1
cdef double MID_FRAC[5]  # where to cut the bracket: the middle, else beside it
MID_FRAC[:] = [0.5, 0.375, 0.625, 0.25, 0.75]


def perm_sign(seq):
    """The sign (±1) of the permutation that sorts ``seq`` (distinct items).

    Shared with the numpy reference (:mod:`graspcore.three.mu`), which imports it from here.
    """
    s = 1
    a = list(seq)
    for i in range(len(a)):
        for j in range(i + 1, len(a)):
            if a[i] > a[j]:
                s = -s
    return s


def _build_tables():
    global N_CONTRIB
    triples = list(itertools.combinations(range(6), 3))
    index = {t: i for i, t in enumerate(triples)}
    for i, tri in enumerate(triples):  # basis rows: 2f = N of finger f, 2f + 1 = T of finger f
        for j in range(3):
            B_ROWS[i][j] = tri[j]
    k = 0
    for ti, tri in enumerate(triples):
        for choice in itertools.product((0, 1), repeat=3):
            rows = tuple(2 * (e // 2) + x for e, x in zip(tri, choice))
            if len(set(rows)) < 3:
                continue
            mult = perm_sign(rows)
            for e, x in zip(tri, choice):
                if x and e % 2:
                    mult = -mult
            C_TRI[k] = ti
            C_POW[k] = sum(choice)
            C_BASIS[k] = index[tuple(sorted(rows))]
            C_MULT[k] = mult
            k += 1
    N_CONTRIB = k
    for p, (a, b) in enumerate(itertools.combinations(range(6), 2)):
        others = [e for e in range(6) if e not in (a, b)]
        for j, e in enumerate(others):
            P_TRI[p][j] = index[tuple(sorted((a, b, e)))]
            P_SGN[p][j] = perm_sign((a, b, e))
        if a // 2 != b // 2 and a % 2 == b % 2:
            P_SKIP_FINGERS[p][0] = a // 2
            P_SKIP_FINGERS[p][1] = b // 2
        else:
            P_SKIP_FINGERS[p][0] = -1
            P_SKIP_FINGERS[p][1] = -1


_build_tables()


cdef inline double det3(double* a, double* b, double* c) noexcept nogil:
    return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0])


cdef inline double sgn(double x) noexcept nogil:
    return (x > 0) - (x < 0)


cdef inline bint closed(double* s, bint* skip) noexcept nogil:
    """Force closure from the 20 determinant signs (or values)."""
    cdef int p, j
    cdef bint pos, neg, any_pair = False
    cdef double v
    for p in range(15):
        if skip[p]:
            continue
        any_pair = True
        pos = False
        neg = False
        for j in range(4):
            v = P_SGN[p][j] * s[P_TRI[p][j]]
            if v > 0:
                pos = True
            elif v < 0:
                neg = True
        if not (pos and neg):
            return False
    return any_pair


cdef inline void values_at(double (*coef)[4], double mu, double* out) noexcept nogil:
    cdef int i
    for i in range(20):
        out[i] = ((coef[i][3] * mu + coef[i][2]) * mu + coef[i][1]) * mu + coef[i][0]


cdef inline bint values_sure(double (*coef)[4], double mu, double* out) noexcept nogil:
    """The 20 values at μ, and whether every sign is sure: no value within 1e-12 of its
    terms' size Σ|c_k| μ^k (rounding). At such a μ (a root of some D to rounding) the signs of
    the computed polynomials need not be the signs of any real grasp: two roots that are one
    (two wrenches antiparallel at that μ: every det through both vanishes) differ by rounding,
    and the closure test can read "open" where the grasp is closed."""
    cdef int i
    cdef double size
    cdef bint sure = True
    for i in range(20):
        out[i] = ((coef[i][3] * mu + coef[i][2]) * mu + coef[i][1]) * mu + coef[i][0]
        size = ((fabs(coef[i][3]) * mu + fabs(coef[i][2])) * mu + fabs(coef[i][1])) * mu + fabs(coef[i][0])
        if size > 0 and fabs(out[i]) <= 1e-12 * size:
            sure = False
    return sure


cdef inline double poly(double* c, double mu) noexcept nogil:
    return ((c[3] * mu + c[2]) * mu + c[1]) * mu + c[0]


cdef inline double dpoly(double* c, double mu) noexcept nogil:
    return (3.0 * c[3] * mu + 2.0 * c[2]) * mu + c[1]


cdef double root_in(double* c, double lo, double hi, double flo) noexcept nogil:
    """The root of the polynomial c in [lo, hi] (a sign change; flo = its value at lo), by
    Newton steps kept inside the bracket, bisection otherwise."""
    cdef double x = 0.5 * (lo + hi), f, df, xn
    cdef int it
    for it in range(200):
        f = poly(c, x)
        if f == 0:
            return x
        if (f > 0) == (flo > 0):
            lo = x
        else:
            hi = x
        if hi - lo <= 4e-16 * hi:
            break
        df = dpoly(c, x)
        xn = x - f / df if df != 0 else 0.5 * (lo + hi)
        if not (lo < xn < hi):
            xn = 0.5 * (lo + hi)
        elif fabs(xn - x) <= 2e-16 * fabs(x):
            return xn  # Newton has converged (the bracket may keep one far end)
        x = xn
    return 0.5 * (lo + hi)


cdef inline int narrow(double (*coef)[4], bint* skip, double theta, double* lo, double* hi, double* slo,
                       double* shi, double* smid) noexcept nogil:
    """Test closure at θ and move the bracket's end (and its sign vector) there: 1 if closed
    there, 0 if not, -1 if θ is outside the bracket (nothing tested)."""
    cdef int i
    if not (lo[0] < theta < hi[0]):
        return -1
    if not values_sure(coef, tan(theta), smid):
        return -1  # on a root: its signs would mislead the bracket
    if closed(smid, skip):
        hi[0] = theta
        for i in range(20):
            shi[i] = sgn(smid[i])
        return 1
    lo[0] = theta
    for i in range(20):
        slo[i] = sgn(smid[i])
    return 0


cdef inline void bracket_hint(double (*coef)[4], bint* skip, double hint, double* lo, double* hi, double* slo,
                              double* shi, double* smid) noexcept nogil:
    """Narrow the bracket to μ* within ±1 % of ``hint``; where μ* lies outside, widen the
    step fourfold on that side (±4 %, ±16 %, ±64 %) before bisection takes over, so a guess
    that is close but not that close still saves most of the bisection."""
    cdef double w = 0.01
    cdef int k, c
    c = narrow(coef, skip, atan(hint * (1.0 + w)), lo, hi, slo, shi, smid)
    if c == 1:  # μ* below (1 + w) hint: find an open point below
        for k in range(4):
            if narrow(coef, skip, atan(hint * (1.0 - w)), lo, hi, slo, shi, smid) != 1:
                return
            w *= 4.0
            if w >= 1.0:
                return
    elif c == 0:  # μ* above: find a closed point above
        for k in range(4):
            w *= 4.0
            if narrow(coef, skip, atan(hint * (1.0 + w)), lo, hi, slo, shi, smid) != 0:
                return


cdef double mu_one(double* pt, double* tg, double hint, int* which) noexcept nogil:
    """μ* of three contacts: points pt[6] and tangents tg[6] (x, y per contact); ``hint``, a
    neighbour's μ* (or 0), narrows the first bracket to ±1 % of it. ``which`` (in and out):
    the determinant whose root the neighbour's μ* was (-1: none); its root next to ``hint``,
    if closure starts there (the same test as below), is μ* at once. On return, the
    determinant whose root μ* is (-1 if μ* is 0, +inf or the bisection's end)."""
    cdef double base[6][3]
    cdef double bdet[20]
    cdef double coef[20][4]
    cdef double slo[20]
    cdef double shi[20]
    cdef double smid[20]
    cdef bint skip[15]
    cdef double roots[4]
    cdef int rootdet[4]
    cdef int nroot, w, jw
    cdef double tx[3]
    cdef double ty[3]
    cdef double qx[3]
    cdef double qy[3]
    cdef double mx = (pt[0] + pt[2] + pt[4]) / 3.0, my = (pt[1] + pt[3] + pt[5]) / 3.0
    cdef double spread = 0.0, r, nx, ny, lo, hi, mid, mu, mu_lo, mu_hi, x
    cdef int i, j, k, nflip, it, f1, f2
    cdef bint c_mid
    for i in range(3):
        r = sqrt(tg[2 * i] * tg[2 * i] + tg[2 * i + 1] * tg[2 * i + 1])
        tx[i] = tg[2 * i] / r
        ty[i] = tg[2 * i + 1] / r
        qx[i] = pt[2 * i] - mx
        qy[i] = pt[2 * i + 1] - my
        r = sqrt(qx[i] * qx[i] + qy[i] * qy[i])
        if r > spread:
            spread = r
    for i in range(3):
        if spread > 0:
            qx[i] /= spread
            qy[i] /= spread
        nx = -ty[i]
        ny = tx[i]
        base[2 * i][0] = nx
        base[2 * i][1] = ny
        base[2 * i][2] = qx[i] * ny - qy[i] * nx
        base[2 * i + 1][0] = tx[i]
        base[2 * i + 1][1] = ty[i]
        base[2 * i + 1][2] = qx[i] * ty[i] - qy[i] * tx[i]
    for i in range(20):
        bdet[i] = det3(base[B_ROWS[i][0]], base[B_ROWS[i][1]], base[B_ROWS[i][2]])
        for j in range(4):
            coef[i][j] = 0.0
    for k in range(N_CONTRIB):
        coef[C_TRI[k]][C_POW[k]] += C_MULT[k] * bdet[C_BASIS[k]]
    for i in range(20):
        for j in range(4):
            if fabs(coef[i][j]) < COEF_ZERO:
                coef[i][j] = 0.0
        # signs as μ -> 0+ and μ -> ∞: the lowest and the highest non-zero coefficient
        slo[i] = 0.0
        for j in range(4):
            if coef[i][j] != 0:
                slo[i] = sgn(coef[i][j])
                break
        shi[i] = 0.0
        for j in range(3, -1, -1):
            if coef[i][j] != 0:
                shi[i] = sgn(coef[i][j])
                break
    for i in range(15):
        skip[i] = False
        f1 = P_SKIP_FINGERS[i][0]
        f2 = P_SKIP_FINGERS[i][1]
        if f1 >= 0:
            skip[i] = (fabs(pt[2 * f1] - pt[2 * f2]) + fabs(pt[2 * f1 + 1] - pt[2 * f2 + 1]) <= SAME_CONTACT * spread
                       and fabs(tx[f1] - tx[f2]) + fabs(ty[f1] - ty[f2]) <= SAME_CONTACT)
    w = which[0]
    which[0] = -1
    if not closed(shi, skip):
        return INFINITY
    if closed(slo, skip):
        return 0.0
    if 0 <= w < 20 and hint > 0 and hint < INFINITY:
        # along a row μ* is mostly the root of one determinant: Newton from the guess on it,
        # then the closure test that makes any candidate μ* (1e-14, as below)
        x = hint
        for it in range(12):
            mu = dpoly(coef[w], x)
            if mu == 0:
                break
            mid = poly(coef[w], x) / mu
            x -= mid
            if fabs(mid) <= 2e-16 * fabs(x):
                if x > 0:
                    values_at(coef, x * (1.0 + 1e-14), smid)
                    if closed(smid, skip):
                        values_at(coef, x * (1.0 - 1e-14), smid)
                        if not closed(smid, skip):
                            which[0] = w
                            return x
                break
    lo = 0.0
    hi = 0.5 * M_PI
    if hint > 0 and hint < INFINITY:
        bracket_hint(coef, skip, hint, &lo, &hi, slo, shi, smid)
    for it in range(80):
        # one determinant alone changing sign across the bracket: closure starts at its root
        nflip = 0
        for i in range(20):
            if slo[i] * shi[i] < 0:
                nflip += 1
        if 1 <= nflip <= 4 and hi < 0.5 * M_PI:
            # the roots of the determinants changing sign, smallest first; one that closes just
            # above and not just below is μ* to 1e-14 (closure is monotone). Several flip
            # together where the cones' span sets μ* (a plateau: one root shared)
            mu_lo = tan(lo)
            mu_hi = tan(hi)
            nroot = 0
            for i in range(20):
                if slo[i] * shi[i] < 0:
                    roots[nroot] = root_in(coef[i], mu_lo, mu_hi, slo[i])
                    rootdet[nroot] = i
                    nroot += 1
            for i in range(nroot):  # insertion sort of at most 4
                x = roots[i]
                jw = rootdet[i]
                j = i - 1
                while j >= 0 and roots[j] > x:
                    roots[j + 1] = roots[j]
                    rootdet[j + 1] = rootdet[j]
                    j -= 1
                roots[j + 1] = x
                rootdet[j + 1] = jw
            for i in range(nroot):
                x = roots[i]
                # 1e-14: two roots closer than that are one to the caller (rounding is ~1e-16)
                values_at(coef, x * (1.0 + 1e-14), smid)
                if closed(smid, skip):
                    values_at(coef, x * (1.0 - 1e-14), smid)
                    if not closed(smid, skip):
                        which[0] = rootdet[i]
                        return x
                    break
        # the midpoint, or beside it if a determinant vanishes there to rounding (the signs at
        # the bracket's ends must be sure, else a false "open" moves lo above μ*)
        for k in range(5):
            mid = lo + MID_FRAC[k] * (hi - lo)
            if values_sure(coef, tan(mid), smid):
                break
        else:
            mid = 0.5 * (lo + hi)  # a bracket inside rounding of its roots: plain bisection
            values_at(coef, tan(mid), smid)
        if mid <= lo or mid >= hi:
            break
        c_mid = closed(smid, skip)
        for i in range(20):
            if c_mid:
                shi[i] = sgn(smid[i])
            else:
                slo[i] = sgn(smid[i])
        if c_mid:
            hi = mid
        else:
            lo = mid
    return tan(hi)


def mu_triples(const double[:, :, ::1] points, const double[:, :, ::1] tangents):
    """μ* of k contact triples: points and tangents (k, 3, 2); +inf where no μ closes."""
    cdef Py_ssize_t m = points.shape[0], i, j
    out_a = np.empty(m)
    cdef double[::1] out = out_a
    cdef double pt[6]
    cdef double tg[6]
    cdef int which
    with nogil:
        for i in range(m):
            for j in range(3):
                pt[2 * j] = points[i, j, 0]
                pt[2 * j + 1] = points[i, j, 1]
                tg[2 * j] = tangents[i, j, 0]
                tg[2 * j + 1] = tangents[i, j, 1]
            which = -1
            out[i] = mu_one(pt, tg, 0.0, &which)
    return out_a


def mu_grid(const double[:, ::1] r1, const double[:, ::1] t1, const double[:, ::1] ra, const double[:, ::1] ta,
            const double[:, ::1] rb, const double[:, ::1] tb):
    """μ* (n, m): thumb at the n nodes (r1, t1) against the pair at the m centres, its fingers
    at (ra, ta) and (rb, tb)."""
    cdef Py_ssize_t n = r1.shape[0], m = ra.shape[0], i, j
    out_a = np.empty((n, m))
    cdef double[:, ::1] out = out_a
    cdef double pt[6]
    cdef double tg[6]
    cdef double hint, m1, m2
    cdef int which
    with nogil:
        for i in range(n):
            which = -1
            pt[0] = r1[i, 0]
            pt[1] = r1[i, 1]
            tg[0] = t1[i, 0]
            tg[1] = t1[i, 1]
            for j in range(m):
                pt[2] = ra[j, 0]
                pt[3] = ra[j, 1]
                pt[4] = rb[j, 0]
                pt[5] = rb[j, 1]
                tg[2] = ta[j, 0]
                tg[3] = ta[j, 1]
                tg[4] = tb[j, 0]
                tg[5] = tb[j, 1]
                # the row's last two cells, extrapolated, are a close guess (μ* is continuous,
                # piecewise smooth, off the corners; linear on a rectangle's faces)
                hint = 0.0
                if j > 0:
                    m1 = out[i, j - 1]
                    hint = m1
                    if j > 1:
                        m2 = out[i, j - 2]
                        if 0 < m2 < INFINITY and 0 < m1 < INFINITY and 2.0 * m1 - m2 > 0:
                            hint = 2.0 * m1 - m2
                out[i, j] = mu_one(pt, tg, hint, &which)
    return out_a
