"""An independent check of a certificate (``graspcore verify-certificate OUT.json``).

It reads only the contour and the certificate from the JSON and shares no code with the
solver: its own evaluator (the truncated-power form of the cardinal B-spline, span by span),
its own fields and forward-mode derivatives, at a higher precision (128 bits). It re-proves

- each unique box: the Krawczyk test on the box (mapped to the knot coordinate and widened by
  the arc-length margin) holds exactly one root, which narrowing puts inside the box itself;
  the box is at most 1e-9 of the perimeter wide and holds its seed (either finger order);
- the rest of the torus: its own branch and prune over every system the certificate names,
  where a box is done when a field's enclosure (natural or mean-value) misses 0, the diagonal
  lemma (type 1) or the S > 10 tests (type 2) hold, or it lies in a listed box's isolation zone
  (a larger box that the Krawczyk test shows holds only that root), an unknown box, or the
  type 2 diagonal band the certificate declares; a box it cannot settle is a failure;
- ``complete`` is true only if no unknown box is listed, and then every seed of a certified
  system sits in a unique box.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from flint import arb, ctx, fmpq

PREC = 128
SEAM = 0.36787944117144233  # 1/e of a span: not the solver's cut
S_MAX = 10.0
MIN_WIDTH = 2.0**-30
MAX_BOXES = 400_000
NARROW = 1e-9
BAND_SPANS = 2.0  # the type 2 band MATH.md leaves out; a certificate may not declare a wider one


@dataclass
class Report:
    ok: bool = True
    problems: list[str] = field(default_factory=list)
    unique_checked: int = 0
    cover_boxes: int = 0

    def fail(self, msg: str) -> None:
        self.ok = False
        if len(self.problems) < 20:
            self.problems.append(msg)


class _Curve:
    """r and its derivatives in g on [lo, hi] (one span or two), from the control points."""

    def __init__(self, pts: list[list[float]], k: int) -> None:
        self.n, self.k = len(pts), k
        self.px = [arb(fmpq(*float(x).as_integer_ratio())) for x, _ in pts]
        self.py = [arb(fmpq(*float(y).as_integer_ratio())) for _, y in pts]
        self.inv_fact = arb(fmpq(1, math.factorial(k)))
        self._cache: dict[tuple[float, float, int], list[tuple[arb, arb]]] = {}

    def taylor(self, j: int, mid: float, o: int) -> tuple[list[arb], list[arb]]:
        """Taylor coefficients in d = t - mid of x^(o), y^(o) on span j: with
        N_k(t + k - m) = 1/k! sum_{i <= k - m} (-1)^i C(k+1, i) (t + k - m - i)^k, each power
        (mid + c + d)^p expanded by the binomial theorem at the point mid."""
        k = self.k
        p = k - o
        cx = [arb(0)] * (p + 1)
        cy = [arb(0)] * (p + 1)
        if p < 0:
            return [arb(0)], [arb(0)]
        scale = self.inv_fact * (math.factorial(k) // math.factorial(p))
        for m in range(k + 1):
            px, py = self.px[(j + m) % self.n], self.py[(j + m) % self.n]
            for i in range(k - m + 1):
                base = arb(mid) + (k - m - i)
                w = (-1) ** i * math.comb(k + 1, i)
                for e in range(p + 1):
                    a = scale * (w * math.comb(p, e)) * base ** (p - e)
                    cx[e] += a * px
                    cy[e] += a * py
        return cx, cy

    def jets(self, lo: float, hi: float, order: int) -> list[tuple[arb, arb]]:
        key = (lo, hi, order)
        got = self._cache.get(key)
        if got is None:
            if len(self._cache) > 200_000:
                self._cache.clear()
            got = self._cache[key] = self._jets(lo, hi, order)
        return got

    def _jets(self, lo: float, hi: float, order: int) -> list[tuple[arb, arb]]:
        out: list[tuple[arb, arb]] | None = None
        j = math.floor(lo)
        while True:
            a, b = max(lo, float(j)), min(hi, float(j + 1))
            mid = 0.5 * (a + b)
            d = (arb(a - j) if a == b else arb(a - j).union(arb(b - j))) - (mid - j)
            part = []
            for o in range(order + 1):
                cx, cy = self.taylor(j % self.n, mid - j, o)
                x = y = arb(0)
                for e in range(len(cx) - 1, -1, -1):
                    x = x * d + cx[e]
                    y = y * d + cy[e]
                part.append((x, y))
            if out is not None:
                part = [(u[0].union(v[0]), u[1].union(v[1])) for u, v in zip(out, part, strict=True)]
            out = part
            if b >= hi:
                return out
            j += 1


class _D:
    """Value and two partials."""

    __slots__ = ("a", "b", "v")

    def __init__(self, v: Any, a: Any, b: Any) -> None:
        self.v, self.a, self.b = v, a, b

    def __add__(self, o: _D) -> _D:
        return _D(self.v + o.v, self.a + o.a, self.b + o.b)

    def __sub__(self, o: _D) -> _D:
        return _D(self.v - o.v, self.a - o.a, self.b - o.b)

    def __mul__(self, o: _D) -> _D:
        return _D(self.v * o.v, self.v * o.a + self.a * o.v, self.v * o.b + self.b * o.v)

    def __neg__(self) -> _D:
        return _D(-self.v, -self.a, -self.b)


def _fields(name: str, r1: Any, r2: Any) -> tuple[Any, Any]:
    """The seed system ``name`` (MATH.md, "Certified seeds") on jets r_i = (r, r', r'')."""
    (x1, y1), (dx1, dy1), (ex1, ey1) = r1[0], r1[1], r1[2]
    (x2, y2), (dx2, dy2), (ex2, ey2) = r2[0], r2[1], r2[2]
    wx, wy = x2 - x1, y2 - y1
    if name == "1":
        return wx * dx1 + wy * dy1, wx * dx2 + wy * dy2
    c1, c2 = dx1 * ey1 - dy1 * ex1, dx2 * ey2 - dy2 * ex2
    # G = -(c1 c2 |w|² + c2 |r1'|² r1'·w⊥ - c1 |r2'|² r2'·w⊥), w⊥ = (-wy, wx)
    crit = (c1 * c2 * (wx * wx + wy * wy) + c2 * (dx1 * dx1 + dy1 * dy1) * (dy1 * wx - dx1 * wy)) - c1 * (
        dx2 * dx2 + dy2 * dy2
    ) * (dy2 * wx - dx2 * wy)
    if name == "2a":
        return dx1 * dy2 - dy1 * dx2, crit
    xa, ya, xb, yb = _sincos(r1, r2)
    return xa * yb + ya * xb, crit


def _sincos(r1: Any, r2: Any) -> tuple[Any, Any, Any, Any]:
    (x1, y1), (dx1, dy1) = r1[0], r1[1]
    (x2, y2), (dx2, dy2) = r2[0], r2[1]
    wx, wy = x2 - x1, y2 - y1
    # -N1 = (-dy1, dx1), N2 = (dy2, -dx2)
    return (-dy1) * wy - dx1 * wx, (-dy1) * wx + dx1 * wy, dy2 * wy + dx2 * wx, dy2 * wx - dx2 * wy


class Verifier:
    def __init__(self, data: dict[str, Any]) -> None:
        con = data.get("contour") or {}
        if con.get("kind") != "bspline":
            raise ValueError("the certificate's contour must be a B-spline")
        self.pts = con["control_points"]
        self.k = int(con["degree"])
        self.curve = _Curve(self.pts, self.k)
        self.n = self.curve.n
        self.cert = data["certificate"]
        self.seeds = data.get("seeds", [])
        from graspcore.contour import Contour  # the arc-length map s -> u only

        self.contour = Contour.from_control_points(self.pts, self.k)
        self.big_l = self.contour.perimeter

    # --- boxes -------------------------------------------------------------------------
    def g_of_s(self, s: float) -> float:
        turns = math.floor(s / self.big_l)
        u = float(np.asarray(self.contour.u_of_s(np.array([s - turns * self.big_l])))[0])
        return (u + turns) * self.n

    def g_box(self, s: list[list[float]], margin: float) -> tuple[float, float, float, float]:
        m = margin * self.big_l
        (a, b), (c, d) = s
        return (self.g_of_s(a - m), self.g_of_s(b + m), self.g_of_s(c - m), self.g_of_s(d + m))

    def jet(self, lo: float, hi: float, first: bool) -> list[tuple[_D, _D]]:
        j = self.curve.jets(lo, hi, 3)
        z = arb(0)
        if first:
            return [(_D(j[o][0], j[o + 1][0], z), _D(j[o][1], j[o + 1][1], z)) for o in range(3)]
        return [(_D(j[o][0], z, j[o + 1][0]), _D(j[o][1], z, j[o + 1][1])) for o in range(3)]

    def point(self, p: float, q: float) -> tuple[list[tuple[arb, arb]], list[tuple[arb, arb]]]:
        return self.curve.jets(p, p, 2), self.curve.jets(q, q, 2)

    def krawczyk(
        self, name: str, box: tuple[float, float, float, float]
    ) -> tuple[bool, tuple[float, float, float, float] | None]:
        """(K(X) inside the interior of X, K(X) ∩ X or None when empty)."""
        p0, p1, q0, q1 = box
        f1, f2 = _fields(name, self.jet(p0, p1, True), self.jet(q0, q1, False))
        mp, mq = 0.5 * (p0 + p1), 0.5 * (q0 + q1)
        fm = _fields(name, *self.point(mp, mq))
        j = ((f1.a, f1.b), (f2.a, f2.b))
        a, b, c, d = (float(x.mid()) for x in (j[0][0], j[0][1], j[1][0], j[1][1]))
        det = a * d - b * c
        if not det or not math.isfinite(det):
            return False, box
        y = ((d / det, -b / det), (-c / det, a / det))
        xp = arb(p0).union(arb(p1))
        xq = arb(q0).union(arb(q1))
        dp, dq = xp - mp, xq - mq
        ks = []
        for i in range(2):
            yi0, yi1 = arb(y[i][0]), arb(y[i][1])
            e0 = (1 if i == 0 else 0) - (yi0 * j[0][0] + yi1 * j[1][0])
            e1 = (1 if i == 1 else 0) - (yi0 * j[0][1] + yi1 * j[1][1])
            ks.append(arb(mp if i == 0 else mq) - (yi0 * fm[0] + yi1 * fm[1]) + e0 * dp + e1 * dq)
        inside = xp.contains_interior(ks[0]) and xq.contains_interior(ks[1])
        if not (ks[0].overlaps(xp) and ks[1].overlaps(xq)):
            return False, None
        lo_p, hi_p = max(p0, _down(ks[0])), min(p1, _up(ks[0]))
        lo_q, hi_q = max(q0, _down(ks[1])), min(q1, _up(ks[1]))
        if lo_p > hi_p or lo_q > hi_q:
            return False, None
        return inside, (lo_p, hi_p, lo_q, hi_q)

    # --- checks ------------------------------------------------------------------------
    def check_unique(self, bx: dict[str, Any], rep: Report) -> tuple[float, float, float, float] | None:
        name, s = bx["system"], bx["s"]
        where = f"type {name} box s = {s}"
        if max(s[0][1] - s[0][0], s[1][1] - s[1][0]) > NARROW * self.big_l:
            rep.fail(f"{where}: wider than 1e-9 of the perimeter")
        outer, inner = self.g_box(s, 0.5e-13), self.g_box(s, -0.5e-13)
        ok, cur = self.krawczyk(name, outer)
        if not ok or cur is None:
            zone = _mirror_unique(self, outer, inner) if name == "2s" else None
            if zone is None:
                rep.fail(f"{where}: the Krawczyk test does not prove one root in it")
                return None
            self._check_seed(bx, where, rep)
            rep.unique_checked += 1
            return zone
        for _ in range(40):
            if max(cur[1] - cur[0], cur[3] - cur[2]) < 1e-15 * self.n:
                break
            _, nxt = self.krawczyk(name, cur)
            if nxt is None or nxt == cur:
                break
            cur = nxt
        if not (inner[0] <= cur[0] and cur[1] <= inner[1] and inner[2] <= cur[2] and cur[3] <= inner[3]):
            rep.fail(f"{where}: its root is not inside the box")
        self._check_seed(bx, where, rep)
        rep.unique_checked += 1
        # isolation zone: the largest box about the root that holds only it
        cp, cq = 0.5 * (cur[0] + cur[1]), 0.5 * (cur[2] + cur[3])
        zone = outer
        for h in (1e-3, 1e-4, 1e-5, 1e-6, 1e-8):
            z = (cp - h, cp + h, cq - h, cq + h)
            if self.krawczyk(name, z)[0]:
                zone = z
                break
        else:
            # a root on a mirror line, unique by Krawczyk on its own box only: the lemma's zone
            mirror = _mirror_unique(self, outer, inner) if name == "2s" else None
            zone = outer if mirror is None else mirror
        return zone

    def _check_seed(self, bx: dict[str, Any], where: str, rep: Report) -> None:
        seed, name, s = bx.get("seed"), bx["system"], bx["s"]
        if seed is not None:
            if not (0 <= seed < len(self.seeds)) or self.seeds[seed]["type"] != name:
                rep.fail(f"{where}: seed {seed} is not a type {name} seed")
            elif not self._holds(s, self.seeds[seed]["s"]):
                rep.fail(f"{where}: seed {seed} is not in the box")

    def _holds(self, s: list[list[float]], seed_s: list[float]) -> bool:
        big_l = self.big_l
        for a, b in ((seed_s[0], seed_s[1]), (seed_s[1], seed_s[0])):
            if all(any(lo <= x + k * big_l <= hi for k in (-1, 0, 1)) for x, (lo, hi) in zip((a, b), s, strict=False)):
                return True
        return False

    def cover(self, name: str, zones: list[tuple[float, float, float, float]], band: float, rep: Report) -> None:
        n, g0 = float(self.n), SEAM
        stack = [(g0, g0 + n, g0, g0 + n)]
        while stack:
            box = stack.pop()
            rep.cover_boxes += 1
            if rep.cover_boxes > MAX_BOXES:
                rep.fail(f"type {name}: the cover needs more than {MAX_BOXES} boxes")
                return
            if self._settled(name, box, zones, band):
                continue
            p0, p1, q0, q1 = box
            if max(p1 - p0, q1 - q0) < MIN_WIDTH:
                u = [round(x / n % 1, 12) for x in (p0, q0)]
                rep.fail(f"type {name}: a root may lie near u = {u}, outside every listed box")
                return
            if p1 - p0 >= q1 - q0:
                m = 0.5 * (p0 + p1)
                stack += [(p0, m, q0, q1), (m, p1, q0, q1)]
            else:
                m = 0.5 * (q0 + q1)
                stack += [(p0, p1, q0, m), (p0, p1, m, q1)]

    def _quotient_settles(self, box: tuple[float, float, float, float]) -> bool:
        """The 2s field has no zero off the diagonal in the box, by the diagonal quotient
        (MATH.md, "Diagonal quotient (2s)"), with the fingers within 8 spans."""
        p0, p1, q0, q1 = box
        n = float(self.n)
        if p1 - p0 > 4.0:
            return False
        for k in (-n, 0.0, n):
            # the other turn of q, its ends rounded outward
            s0 = q0 if k == 0.0 else math.nextafter(q0 + k, -math.inf)
            s1 = q1 if k == 0.0 else math.nextafter(q1 + k, math.inf)
            if s0 - p1 > 0.0 and s1 - p0 <= 8.0:
                return _quotient_box(self, p0, p1, s0, s1)
            if p0 - s1 > 0.0 and p1 - s0 <= 8.0 and s1 - s0 <= 4.0:
                return _quotient_box(self, s0, s1, p0, p1)  # f1 is symmetric
        return False

    def _settled(self, name: str, box: tuple[float, float, float, float], zones: list[Any], band: float) -> bool:
        p0, p1, q0, q1 = box
        n = float(self.n)
        for z in zones:
            for kp in (-n, 0.0, n):
                for kq in (-n, 0.0, n):
                    if z[0] <= p0 + kp and p1 + kp <= z[1] and z[2] <= q0 + kq and q1 + kq <= z[3]:
                        return True
        ja, jb = self.jet(p0, p1, True), self.jet(q0, q1, False)
        f = _fields(name, ja, jb)
        if not (f[0].v.contains(0) and f[1].v.contains(0)):
            return True
        lo, hi = q0 - p1, q1 - p0
        near = [k for k in (-1, 0, 1) if lo + k * n > -2.0 and hi + k * n < 2.0]
        if near:
            k = near[0]
            hull = (min(p0, q0 + k * n), max(p1, q1 + k * n))
            if name == "1":
                wv = self.curve.jets(hull[0], hull[1], 1)[1]
                d1 = (ja[1][0].v, ja[1][1].v)
                if not (wv[0] * d1[0] + wv[1] * d1[1]).contains(0):
                    return True
            else:
                vv = self.curve.jets(hull[0], hull[1], 2)[2]
                dist = arb(max(abs(hi + k * n), abs(lo + k * n)))
                for jj in (ja, jb):
                    dx, dy = jj[1][0].v, jj[1][1].v
                    cr = abs(dy * vv[1] + dx * vv[0])  # N x V with N = (dy, -dx)
                    dt = abs(dy * vv[0] - dx * vv[1])
                    if bool(dx * dx + dy * dy - dist * (cr + S_MAX * dt) / 2 > 0):
                        return True
                if -band < lo + k * n and hi + k * n < band:
                    return True  # the declared type 2 band: not claimed
        if name == "2s" and self._quotient_settles(box):
            return True
        mp, mq = 0.5 * (p0 + p1), 0.5 * (q0 + q1)
        dp = arb(p0).union(arb(p1)) - mp
        dq = arb(q0).union(arb(q1)) - mq
        fm = _fields(name, *self.point(mp, mq))
        for i in range(2):
            if not (fm[i] + f[i].a * dp + f[i].b * dq).contains(0):
                return True
        if name != "1":
            xs = _sincos(ja, jb)
            xm = _sincos(*self.point(mp, mq))
            for i in (0, 2):
                if bool(abs(xs[i].v) - S_MAX * xs[i + 1].v > 0):
                    return True
                for sg in (1, -1):
                    da, db = sg * xs[i].a - S_MAX * xs[i + 1].a, sg * xs[i].b - S_MAX * xs[i + 1].b
                    if bool(sg * xm[i] - S_MAX * xm[i + 1] + da * dp + db * dq > 0):
                        return True
        return False


def _quotient_part(v: Verifier, j: int, p0: float, p1: float, q0: float, q1: float) -> bool:
    """MATH.md's diagonal quotient on p in [p0, p1] (inside span j), q in [q0, q1], q > p:
    True when 0 lies outside its enclosure of Q = f1 / h⁴."""
    quot = _quotient_enclosure(v, j, p0, p1, q0, q1)
    return quot is not None and not quot.contains(0)


def _quotient_enclosure(v: Verifier, j: int, p0: float, p1: float, q0: float, q1: float) -> arb | None:
    """A ball holding Q = f1 / h⁴ over the box (None unless q > p throughout)."""
    cv = v.curve
    r = cv.jets(p0, p1, 2)
    (ax, ay), (bx, by) = r[1], r[2]
    if cv.k == 3:
        third = [cv.taylor(i % v.n, 0.0, 3) for i in range(j, math.ceil(q1))]
        base = (third[0][0][0], third[0][1][0])
        means = [[base[0], base[1]] for _ in range(3)]  # C2, C3, C*
        for i in range(1, len(third)):
            knot = j + i
            jx, jy = third[i][0][0] - third[i - 1][0][0], third[i][1][0] - third[i - 1][1][0]
            # the weight past the knot, 1 - W(y) with W the kernel's distribution, at the
            # ends of y's range [y(p1, q1), y(p0, q0)] (y falls in p and in q; y <= 1)
            ys = [(arb(knot) - p1) / (arb(q1) - p1), arb(1) if knot >= q0 else (arb(knot) - p0) / (arb(q0) - p0)]
            for m, tail in enumerate(
                (lambda y: (1 - y) ** 2, lambda y: (1 - y) ** 3, lambda y: 1 - 3 * y**2 + 2 * y**3)
            ):
                wgt = tail(ys[0]).union(tail(ys[1]))
                means[m][0] += jx * wgt
                means[m][1] += jy * wgt
        (c2x, c2y), (c3x, c3y), (csx, csy) = means
    else:
        big = cv.jets(p0, q1, 3)[3]
        c2x = c3x = csx = big[0]
        c2y = c3y = csy = big[1]
    h = arb(q0).union(arb(q1)) - arb(p0).union(arb(p1))
    if not bool(h > 0):
        return None
    aa = ax * ax + ay * ay
    mx, my = bx / 2 + h * c3x / 6, by / 2 + h * c3y / 6
    bbx, bby = bx + h * c2x / 2, by + h * c2y / 2
    b_x_m = h * ((bx * c3y - by * c3x) / 6 - (bx * c2y - by * c2x) / 4) + h * h * (c2x * c3y - c2y * c3x) / 12
    # h Im(conj(a) conj(B) M^2), complex products written out
    zr, zi = ax * bbx - ay * bby, -(ax * bby + ay * bbx)
    wr, wi = mx * mx - my * my, 2 * mx * my
    im = zr * wi + zi * wr
    return -aa * (ax * csy - ay * csx) / 6 + 2 * (ax * mx + ay * my) * (ax * my - ay * mx) + 2 * aa * b_x_m + h * im


def _quotient_box(v: Verifier, p0: float, p1: float, q0: float, q1: float) -> bool:
    for j in range(math.floor(p0), max(math.ceil(p1), math.floor(p0) + 1)):
        lo, hi = max(p0, float(j)), min(p1, float(j + 1))
        if lo <= hi and not _quotient_part(v, j, lo, hi, q0, q1):
            return False
    return True


def verify(data: dict[str, Any]) -> Report:
    """Re-check ``data["certificate"]`` against ``data["contour"]`` (an ``analyze --certify
    --json`` file's content); see the module docstring for what is checked."""
    rep = Report()
    old = ctx.prec
    ctx.prec = PREC
    try:
        if (data.get("contour") or {}).get("kind") == "pieces":
            from graspcore.certify.verify_pieces import verify_pieces

            verify_pieces(data, rep)
            return rep
        v = Verifier(data)
        cert = v.cert
        systems = cert.get("systems", ["1", "2s", "2a"])
        band = float(cert.get("band_spans", 0.0))
        if not 0.0 <= band <= BAND_SPANS:
            rep.fail(f"a type 2 band of {band} knot spans; at most {BAND_SPANS} are left out (MATH.md)")
            band = BAND_SPANS
        zones: dict[str, list[Any]] = {s: [] for s in systems}
        unknown = 0
        for bx in cert["boxes"]:
            if bx["system"] not in zones:
                rep.fail(f"a box of system {bx['system']!r}, which the certificate does not certify")
                continue
            if bx["status"] == "unique":
                z = v.check_unique(bx, rep)
                if z is not None:
                    zones[bx["system"]].append(z)
            elif bx["status"] == "unknown":
                unknown += 1
                zones[bx["system"]].append(v.g_box(bx["s"], 1e-13))
            else:
                rep.fail(f"a box with status {bx['status']!r}")
        said = int(cert.get("unknown", -1))
        if said < unknown or (said > 0) != (unknown > 0):  # touching unknown leaves are listed as one box
            rep.fail(f"the certificate counts {said} unknown leaves but lists {unknown} unknown boxes")
        if cert["complete"] and unknown:
            rep.fail("complete is claimed, yet unknown boxes are listed")
        if cert["complete"]:
            held = {bx["seed"] for bx in cert["boxes"] if bx["status"] == "unique"}
            for i, sd in enumerate(v.seeds):
                if sd["type"] in zones and i not in held:
                    rep.fail(f"complete is claimed, yet seed {i} (type {sd['type']}) sits in no unique box")
        for name in systems:
            v.cover(name, zones[name], band, rep)
    finally:
        ctx.prec = old
    return rep


# --- the mirror lemma (MATH.md, "Mirror lemma (2s)"), re-proved ----------------------------
_MONO = [(i, d - i) for d in range(4) for i in range(d + 1)]  # (τ, ν) powers, total degree <= 3
_PAIRS = [
    (x, y, _MONO.index((a + c, b + e)))
    for x, (a, b) in enumerate(_MONO)
    for y, (c, e) in enumerate(_MONO)
    if a + b + c + e <= 3
]


class _Poly:
    """A polynomial in (dτ, dν) cut at total degree 3, coefficients in the order of _MONO."""

    __slots__ = ("k",)

    def __init__(self, k: list[Any]) -> None:
        self.k = k

    def __add__(self, o: _Poly) -> _Poly:
        return _Poly([x + y for x, y in zip(self.k, o.k, strict=True)])

    def __sub__(self, o: _Poly) -> _Poly:
        return _Poly([x - y for x, y in zip(self.k, o.k, strict=True)])

    def __neg__(self) -> _Poly:
        return _Poly([-x for x in self.k])

    def __mul__(self, o: _Poly) -> _Poly:
        out = [arb(0)] * len(_MONO)
        for x, y, z in _PAIRS:
            out[z] = out[z] + self.k[x] * o.k[y]
        return _Poly(out)

    def at(self, a: int, b: int) -> arb:
        return self.k[_MONO.index((a, b))]


def _along(v: Verifier, lo: float, hi: float, sign: int) -> list[tuple[_Poly, _Poly]]:
    """r, r', r'' at g + sign dτ + dν (g in [lo, hi], one span) as cut polynomials."""
    jet = v.curve.jets(lo, hi, 5)
    out = []
    for o in range(3):
        pair = []
        for comp in range(2):
            k = [arb(0)] * len(_MONO)
            for i, (a, b) in enumerate(_MONO):
                # the coefficient of dτ^a dν^b in r^(o)(g + e), e = sign dτ + dν: C(a+b, a) sign^a / (a+b)!
                m = a + b
                k[i] = jet[o + m][comp] * (math.comb(m, a) * sign**a) / math.factorial(m)
            pair.append(_Poly(k))
        out.append((pair[0], pair[1]))
    return out


def _exact_lines(v: Verifier) -> list[int]:
    """The constants C of the lines g1 + g2 = C (mod n) of the control polygon's exact mirror
    symmetries P_{(k - i) mod n} = σ(P_i) (C = k - degree + 1), checked in rationals."""
    from fractions import Fraction

    pts = [(Fraction(x), Fraction(y)) for x, y in v.pts]
    n, out = v.n, []
    for k in range(n):
        far = max(range(n), key=lambda i: abs(pts[i][0] - pts[(k - i) % n][0]) + abs(pts[i][1] - pts[(k - i) % n][1]))
        a, b = pts[far], pts[(k - far) % n]
        d = (a[0] - b[0], a[1] - b[1])
        dd = d[0] * d[0] + d[1] * d[1]
        if dd == 0:
            continue
        mx, my = (a[0] + b[0]) / 2, (a[1] + b[1]) / 2
        good = True
        for i in range(n):
            x, y = pts[i]
            t = 2 * ((x - mx) * d[0] + (y - my) * d[1]) / dd
            if (x - t * d[0], y - t * d[1]) != pts[(k - i) % n]:
                good = False
                break
        if good:
            out.append((k - v.k + 1) % n)
    return out


def _mirror_unique(
    v: Verifier, outer: tuple[float, float, float, float], inner: tuple[float, float, float, float]
) -> tuple[float, float, float, float] | None:
    """The box ``outer`` meets an exact mirror line p + q = C and a region D about it,
    symmetric under the mirror, satisfies the lemma, whose root lies in ``inner``: then the
    isolation zone (a square about the root inside D), else None."""
    lines = getattr(v, "_lines", None)
    if lines is None:
        lines = v._lines = _exact_lines(v)  # type: ignore[attr-defined]
    p0, p1, q0, q1 = outer
    # the branch lemma (F changes sign on the line inside the box), then the regular one (G does)
    for sign, holds in ((_f_sign, _lemma_holds), (_g_sign, _regular_holds)):
        for c in lines:
            for turn in range(-1, 3):
                big_c = float(c + turn * v.n)
                if not (p0 + q0 <= big_c <= p1 + q1):
                    continue
                # the line's part inside ``inner``: p in [a, b], q = C - p
                a = max(inner[0], _up(arb(big_c) - inner[3]))
                b = min(inner[1], _down(arb(big_c) - inner[2]))
                if not a < b or sign(v, big_c, a) * sign(v, big_c, b) != -1:
                    continue
                cp, cq = 0.5 * (p0 + p1), 0.5 * (q0 + q1)
                for h in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7):
                    zone = (cp - h, cp + h, cq - h, cq + h)
                    inside = all(zone[i] <= outer[i] for i in (0, 2)) and all(zone[i] >= outer[i] for i in (1, 3))
                    if inside and holds(v, big_c, zone):
                        return zone
    return None


def _g_sign(v: Verifier, big_c: float, p: float) -> int:
    """The sign of the critical polynomial at the line point (p, C - p) (0: undecided)."""
    q = arb(big_c) - p
    crit = _fields("2s", v.curve.jets(p, p, 2), v.curve.jets(_down(q), _up(q), 2))[1]
    return 1 if crit > 0 else (-1 if crit < 0 else 0)


def _regular_holds(v: Verifier, big_c: float, zone: tuple[float, float, float, float]) -> bool:
    """MATH.md's regular mirror lemma on the (τ, ν) rectangle D holding ``zone``: 0 ∉ ∂f1/∂ν
    over D (so f1 ≠ 0 off the line there), and at most one zero of the critical polynomial
    along the line's part in D: on the pieces between knots (G is continuous; on the line p
    is a knot exactly when q is) either 0 ∉ G, or its slope has one strict sign, the same on
    all such pieces, which are adjacent (G strictly monotone on their union)."""
    p0, p1, q0, q1 = zone
    xp, xq = arb(p0).union(arb(p1)), arb(q0).union(arb(q1))
    tau, nu = (xp - xq) / 2, (xp + xq - big_c) / 2
    w = max(abs(_down(nu)), abs(_up(nu)))
    half = arb(big_c) / 2
    tt = arb(_down(tau)).union(arb(_up(tau)))
    pp, qq = half + tt + arb(-w).union(arb(w)), half - tt + arb(-w).union(arb(w))
    f1 = _fields("2s", v.jet(_down(pp), _up(pp), True), v.jet(_down(qq), _up(qq), False))[0]
    if (f1.a + f1.b).contains(0):
        return False
    lo, hi = _down(half + tt), _up(half + tt)
    ends = [lo] + [float(k) for k in range(math.floor(lo) + 1, math.ceil(hi))] + [hi]
    kinds = []  # per piece: None (no zero: 0 ∉ G), else the slope's sign
    for a, b in itertools.pairwise(ends):
        q = arb(big_c) - arb(a).union(arb(b))
        crit = _fields("2s", v.jet(a, b, True), v.jet(_down(q), _up(q), False))[1]
        slope = crit.a - crit.b  # along the line, q = C - p
        if not crit.v.contains(0):
            kinds.append(None)
        elif slope.contains(0):
            return False
        else:
            kinds.append(bool(slope > 0))
    # the pieces that may hold a zero: adjacent, of one slope sign (G strictly monotone there)
    idx = [i for i, k in enumerate(kinds) if k is not None]
    return bool(idx) and idx == list(range(idx[0], idx[-1] + 1)) and len({kinds[i] for i in idx}) == 1


def _f_sign(v: Verifier, big_c: float, p: float) -> int:
    """The sign of F = ∂f1/∂ν at the line point (p, C - p) (0: undecided)."""
    q = arb(big_c) - p
    f1 = _fields("2s", _along(v, p, p, 1), _along(v, _down(q), _up(q), -1))[0].at(0, 1)
    return 1 if f1 > 0 else (-1 if f1 < 0 else 0)


def _lemma_holds(v: Verifier, big_c: float, zone: tuple[float, float, float, float]) -> bool:
    """The lemma's (a) and (c) on D = T x [-w, w], the (τ, ν) rectangle holding ``zone``, and
    (b) at the ends of L ∩ D; D inside one cell."""
    p0, p1, q0, q1 = zone
    xp, xq = arb(p0).union(arb(p1)), arb(q0).union(arb(q1))
    tau, nu = (xp - xq) / 2, (xp + xq - big_c) / 2
    w = max(abs(_down(nu)), abs(_up(nu)))
    t_lo, t_hi = _down(tau), _up(tau)
    half = arb(big_c) / 2
    pp = half + arb(t_lo).union(arb(t_hi)) + arb(-w).union(arb(w))
    qq = half - arb(t_lo).union(arb(t_hi)) + arb(-w).union(arb(w))
    lo_p, hi_p, lo_q, hi_q = _down(pp), _up(pp), _down(qq), _up(qq)
    if math.floor(lo_p) + 1 < hi_p or math.floor(lo_q) + 1 < hi_q:
        return False  # across a knot
    f1, crit = _fields("2s", _along(v, lo_p, hi_p, 1), _along(v, lo_q, hi_q, -1))
    if crit.at(1, 0).contains(0):  # (a)
        return False
    if (f1.at(1, 1) * crit.at(0, 2) - f1.at(0, 3) * crit.at(1, 0)).contains(0):  # (c)
        return False
    ends = _f_sign(v, big_c, _down(half + t_lo)), _f_sign(v, big_c, _up(half + t_hi))
    return ends[0] * ends[1] == -1  # (b)


def _down(x: arb) -> float:
    f = float(x.lower())
    return f if arb(f) <= x.lower() else math.nextafter(f, -math.inf)


def _up(x: arb) -> float:
    f = float(x.upper())
    return f if arb(f) >= x.upper() else math.nextafter(f, math.inf)
