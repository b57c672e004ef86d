# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""The one place of every per-element formula the compiled kernels share (inlined, no GIL).

- the evaluation of a piece table (graspcore/pieces.py): frames, derivatives, speed;
- the grasp quantities of a finger pair (the formulas of ``grasp.pair_fields``) and the five
  fields of the seed systems and curve sets, by :class:`graspcore._kernels.FieldId`.

Division follows IEEE (inf or nan, never an exception): the modules compile with cdivision.
"""

from libc.math cimport copysign, cos, fabs, floor, fmod, sin, sqrt, INFINITY


cdef struct Table:
    # a piece table (m, width), C-contiguous; nc POLY coefficients per coordinate; rad the
    # contact radius R of disc fingers (the last column, 0 for point fingers: MATH.md, "Disc
    # fingers: S at the contact points")
    const double* data
    Py_ssize_t m
    Py_ssize_t width
    Py_ssize_t nc
    double rad


cdef struct Frame:
    # the curve's point, tangent, curvature and speed; (px, py) the contact point p = r - R n
    # and lam = dp/ds . t = 1 - R kappa (p = r and lam = 1 for point fingers, R = 0)
    double rx, ry, tx, ty, kappa, speed, px, py, lam


cdef struct Derivs:
    # point and its first two derivatives in u
    double x, y, x1, y1, x2, y2


cdef struct Pair:
    # cos β1, sin β1, cos β2, sin β2, chord length l, a1, a2, n1 × n2
    double cb1, sb1, cb2, sb2, ell, a1, a2, cn


# field ids (graspcore._kernels.FieldId)
cdef enum:
    F_SYMMETRY = 0
    F_ANTI_SYMMETRY = 1
    F_CRITICAL = 2
    F_SIN_B1 = 3
    F_SIN_B2 = 4


cdef inline Table make_table(const double[:, ::1] pieces) noexcept:
    cdef Table tb
    tb.data = &pieces[0, 0]
    tb.m = pieces.shape[0]
    tb.width = pieces.shape[1]
    tb.nc = (pieces.shape[1] - 2) // 2
    tb.rad = pieces[0, pieces.shape[1] - 1] if pieces.shape[0] > 0 else 0.0
    return tb


cdef inline void locate(Py_ssize_t m, double u, Py_ssize_t* j, double* t) noexcept nogil:
    """Piece index and local parameter in [0, 1] of u (taken mod 1) on m pieces."""
    cdef double x = (u - floor(u)) * m
    cdef Py_ssize_t i = <Py_ssize_t>x
    if i > m - 1:
        i = m - 1
    j[0] = i
    t[0] = x - i


cdef inline Derivs poly_derivs(const double* row, Py_ssize_t nc, double t, double m) noexcept nogil:
    """(x, y, x', y', x'', y'') in u of a POLY row at local t (Horner with derivatives)."""
    cdef Derivs d
    cdef double x = row[nc], y = row[2 * nc]
    cdef double x1 = 0.0, y1 = 0.0, x2 = 0.0, y2 = 0.0
    cdef Py_ssize_t e
    for e in range(nc - 2, -1, -1):
        x2 = x2 * t + x1
        x1 = x1 * t + x
        x = x * t + row[1 + e]
        y2 = y2 * t + y1
        y1 = y1 * t + y
        y = y * t + row[1 + nc + e]
    cdef double mm = 2.0 * m * m
    d.x = x
    d.y = y
    d.x1 = x1 * m
    d.y1 = y1 * m
    d.x2 = x2 * mm
    d.y2 = y2 * mm
    return d


cdef inline Derivs row_derivs(const double* row, Py_ssize_t nc, double t, double m) noexcept nogil:
    """Point and u-derivatives of a row of any kind."""
    cdef Derivs d
    cdef double rad, w, th, c, s
    if row[0] == 1.0:  # ARC
        rad = row[3]
        w = row[5] * m  # dθ/du
        th = row[4] + t * row[5]
        c = cos(th)
        s = sin(th)
        d.x = row[1] + rad * c
        d.y = row[2] + rad * s
        d.x1 = -rad * w * s
        d.y1 = rad * w * c
        d.x2 = -rad * w * w * c
        d.y2 = -rad * w * w * s
        return d
    return poly_derivs(row, nc, t, m)


cdef inline Frame row_frame(const double* row, Py_ssize_t nc, double t, double m) noexcept nogil:
    """(r, t, κ, |dr/du|) of a row at local t: the one frame evaluation of every kernel.
    Arcs in closed form (κ = ±1/r exactly), polynomials from their derivatives."""
    cdef Frame f
    cdef double rad, dth, th, c, s, sg, sp
    cdef Derivs d
    if row[0] == 1.0:  # ARC
        rad = row[3]
        dth = row[5]
        th = row[4] + t * dth
        c = cos(th)
        s = sin(th)
        sg = 1.0 if dth > 0 else -1.0
        f.rx = row[1] + rad * c
        f.ry = row[2] + rad * s
        f.tx = -sg * s
        f.ty = sg * c
        f.kappa = sg / rad
        f.speed = m * rad * fabs(dth)
        f.px = f.rx
        f.py = f.ry
        f.lam = 1.0
        return f
    d = poly_derivs(row, nc, t, m)
    sp = sqrt(d.x1 * d.x1 + d.y1 * d.y1)
    f.rx = d.x
    f.ry = d.y
    f.tx = d.x1 / sp
    f.ty = d.y1 / sp
    f.kappa = (d.x1 * d.y2 - d.y1 * d.x2) / (sp * sp * sp)
    f.speed = sp
    f.px = f.rx
    f.py = f.ry
    f.lam = 1.0
    return f


cdef inline void set_contact(Frame* f, double rad) noexcept nogil:
    """Disc fingers of radius rad: the contact p = r - rad n (n = (t_y, -t_x)) and
    lam = 1 - rad kappa; nothing changes for rad = 0 (point fingers, bit for bit)."""
    if rad != 0.0:
        f.px = f.rx - rad * f.ty
        f.py = f.ry + rad * f.tx
        f.lam = 1.0 - rad * f.kappa


cdef inline Frame frame_at(Table tb, double u) noexcept nogil:
    """Frame at global parameter u (with the table's contact point)."""
    cdef Py_ssize_t j
    cdef double t
    locate(tb.m, u, &j, &t)
    cdef Frame f = row_frame(tb.data + j * tb.width, tb.nc, t, <double>tb.m)
    set_contact(&f, tb.rad)
    return f


cdef inline Derivs derivs_at(Table tb, double u) noexcept nogil:
    cdef Py_ssize_t j
    cdef double t
    locate(tb.m, u, &j, &t)
    return row_derivs(tb.data + j * tb.width, tb.nc, t, <double>tb.m)


cdef inline double speed_at(Table tb, double u) noexcept nogil:
    """|dr/du| at global parameter u (first derivatives only)."""
    cdef Py_ssize_t j, e
    cdef double t
    locate(tb.m, u, &j, &t)
    cdef const double* row = tb.data + j * tb.width
    if row[0] == 1.0:
        return tb.m * row[3] * fabs(row[5])
    cdef Py_ssize_t nc = tb.nc
    cdef double x = row[nc], y = row[2 * nc], x1 = 0.0, y1 = 0.0
    for e in range(nc - 2, -1, -1):
        x1 = x1 * t + x
        x = x * t + row[1 + e]
        y1 = y1 * t + y
        y = y * t + row[1 + nc + e]
    return tb.m * sqrt(x1 * x1 + y1 * y1)


cdef inline double constant_speed(Table tb, Py_ssize_t j) noexcept nogil:
    """|dr/du| of row j if it is constant along the piece (an arc or a line), else -1."""
    cdef const double* row = tb.data + j * tb.width
    cdef Py_ssize_t e, nc = tb.nc
    if row[0] == 1.0:
        return tb.m * row[3] * fabs(row[5])
    for e in range(2, nc):
        if row[1 + e] != 0.0 or row[1 + nc + e] != 0.0:
            return -1.0
    return tb.m * sqrt(row[2] * row[2] + row[2 + nc] * row[2 + nc])


cdef inline Pair pair_of(Frame f1, Frame f2) noexcept nogil:
    """The grasp quantities of fingers at frames f1, f2 (``grasp.pair_fields``): the chord
    between the contact points, a_i scaled by lam_i (the contact's speed along the curve)."""
    cdef Pair p
    cdef double dx = f2.px - f1.px, dy = f2.py - f1.py
    cdef double ell = sqrt(dx * dx + dy * dy)
    cdef double inv = 1.0 / ell if ell > 0 else 0.0
    dx *= inv
    dy *= inv
    cdef double n1x = f1.ty, n1y = -f1.tx, n2x = f2.ty, n2y = -f2.tx
    p.cb1 = -(n1x * dx + n1y * dy)
    p.sb1 = -(n1x * dy - n1y * dx)
    p.cb2 = n2x * dx + n2y * dy
    p.sb2 = n2x * dy - n2y * dx
    p.ell = ell
    p.a1 = f1.lam * (dx * f1.ty - dy * f1.tx)
    p.a2 = f2.lam * (dx * f2.ty - dy * f2.tx)
    p.cn = n1x * n2y - n1y * n2x
    return p


cdef inline double symmetry(Pair p) noexcept nogil:
    """sin(α1 - α2)."""
    return p.sb1 * p.cb2 + p.cb1 * p.sb2


cdef inline double critical(Pair p, double k1, double k2) noexcept nogil:
    """l² det J."""
    return -(k1 * k2 * p.ell * p.ell + p.ell * (p.a1 * k2 - p.a2 * k1))


cdef inline double field(int fid, Pair p, double k1, double k2) noexcept nogil:
    if fid == F_SYMMETRY:
        return symmetry(p)
    if fid == F_ANTI_SYMMETRY:
        return p.cn
    if fid == F_CRITICAL:
        return critical(p, k1, k2)
    if fid == F_SIN_B1:
        return p.sb1
    return p.sb2


cdef inline double field_of(int fid, Frame f1, Frame f2) noexcept nogil:
    return field(fid, pair_of(f1, f2), f1.kappa, f2.kappa)


cdef inline bint feasible(Pair p) noexcept nogil:
    """Both fingers push into the body and they are apart (``PairFields.feasible``)."""
    # & rather than `and`: no branches, so that grid rows vectorize
    return (p.cb1 > 0) & (p.cb2 > 0) & (p.ell > 0)


cdef inline double friction(Pair p) noexcept nogil:
    """S = max(|tan α1|, |tan α2|), +inf where infeasible (``PairFields.friction``)."""
    cdef double a = fabs(p.sb1) / p.cb1
    cdef double b = fabs(p.sb2) / p.cb2
    cdef double s = b if b > a else a  # Python max(a, b)
    return s if feasible(p) else INFINITY


cdef inline void system_fields(int system, int* fa, int* fb) noexcept nogil:
    """The two field ids of a seed system (graspcore._kernels.SystemId)."""
    if system == 0:
        fa[0] = F_SIN_B1
        fb[0] = F_SIN_B2
    elif system == 1:
        fa[0] = F_SYMMETRY
        fb[0] = F_CRITICAL
    else:
        fa[0] = F_ANTI_SYMMETRY
        fb[0] = F_CRITICAL


cdef inline Py_ssize_t search_right(const double* a, Py_ssize_t n, double x) noexcept nogil:
    """``numpy.searchsorted(a[:n], x, side="right")``: the number of entries ``<= x`` of the
    sorted ``a`` (binary search; a NaN ``x`` gives 0, where numpy sorts NaN last: callers pass
    numbers). The support table's sectors, the knot-side cells and u(s) all read it."""
    cdef Py_ssize_t lo = 0, hi = n, mid
    while lo < hi:
        mid = (lo + hi) // 2
        if a[mid] <= x:
            lo = mid + 1
        else:
            hi = mid
    return lo


cdef inline double np_mod(double a, double b) noexcept nogil:
    """``np.mod(a, b)`` of floats: numpy's divmod (fmod, then the divisor's sign; a zero takes
    the divisor's sign), so a compiled loop reduces parameters, angles and arc lengths to the
    floats numpy does."""
    cdef double r = fmod(a, b)
    if r != 0.0:
        if (r < 0.0) != (b < 0.0):
            r += b
    else:
        r = copysign(0.0, b)
    return r
