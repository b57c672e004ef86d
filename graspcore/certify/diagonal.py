"""The symmetric field near the diagonal with its h⁴ taken out (MATH.md, "Certified seeds",
"Diagonal quotient (2s)").

For fingers at p and q = p + h (h > 0, within a few spans), the 2s field is exactly
f1 = h⁴ Q with

    Q = −|a|² (a × C*) / 6 + 2 (a · M)(a × M) + 2 |a|² (B × M) + h Im(conj(a B) M²),
    a = r′(p), b = r″(p), M = b / 2 + h C3 / 6, B = b + h C2 / 2,
    B × M = h (b × C3 / 6 − b × C2 / 4) + h² (C2 × C3) / 12,

where C2, C3 and C* are means of r‴ over [p, q] with the weights 2(1 − y), 3(1 − y)² and
6 y (1 − y) (y = (t − p) / h). On a cubic B-spline r‴ is constant on each span (c on p's
span) and jumps by J_κ at each knot κ, so C = c + Σ_κ J_κ φ(y_κ), y_κ = (κ − p) / h, with
φ2 = (1 − y)², φ3 = (1 − y)³ and φ* = (1 − y)² (1 + 2 y), each falling from 1 to 0 on [0, 1];
y_κ falls in p and in q, so its range over a box is read at two corners and each φ's at its
ends. Q is enclosed as a polynomial in d = p − m (m the middle of the box's p-range; a and b
are p's span polynomials, h = (q − m) − d) with ball coefficients (from q and the means),
by Horner at the ball of d. A box is excluded when 0 is outside that enclosure: f1 ≠ 0 at
every h ≠ 0 in it. On splines of degree > 3 the three means lie in the hull of r‴ over [p, q] (used as such).
"""

from __future__ import annotations

import math
from typing import Any

from flint import arb, arb_poly

from graspcore.certify.balls import SplineBalls, Vec, interval

H_MAX = 8.0  # spans: the quotient is tried on boxes whose fingers are at most this far apart
MIN_WIDTH = 2.0**-3  # spans: smaller boxes are left to the other tests (their lines carry roots)
BAND = 2.0  # spans: the type 2 band about the diagonal (MATH.md, "The type 2 band")
BAND_MIN_WIDTH = 2.0**-6  # spans: the least width tried inside the band
MAX_WIDTH = 2.0  # spans: larger boxes are bisected first (their enclosures hold 0)
GIVE_UP = 6  # failures in a cell, with no success there, after which the test is skipped in it
PARTS_MAX = 4  # a box whose first finger crosses more knots than this is left to bisection


def _cross(a: Vec, b: Vec) -> arb:
    return a[0] * b[1] - a[1] * b[0]


def _dot(a: Vec, b: Vec) -> arb:
    return a[0] * b[0] + a[1] * b[1]


class DiagonalQuotient:
    """The quotient test of one spline (its spans' r‴ and their jumps at the knots)."""

    def __init__(self, balls: SplineBalls) -> None:
        self.balls = balls
        self.n = balls.n
        self.cubic = balls.k == 3
        self._record: dict[tuple[int, int], list[int]] = {}  # cell -> [held, failed]
        if self.cubic:
            # r‴ on span j: 6 × its cubic power coefficient (g derivatives, t = g − j)
            self.third = [(6 * cx[3], 6 * cy[3]) for cx, cy in balls.coef]
            self.jump = [
                (self.third[j][0] - self.third[j - 1][0], self.third[j][1] - self.third[j - 1][1])
                for j in range(self.n)
            ]

    def excludes(self, box: tuple[float, float, float, float], jets: Any) -> bool:
        """True when the 2s field f1 has no zero in ``box`` (g coordinates) off the diagonal,
        by 0 ∉ Q; ``jets(lo, hi)`` gives the span jets r, r′, r″, r‴ on [lo, hi]."""
        p0, p1, q0, q1 = box
        n = float(self.n)
        lo, hi = q0 - p1, q1 - p0  # q − p over the box (to rounding: only chooses the turn)
        width = max(p1 - p0, q1 - q0)
        # within BAND of the diagonal the boxes about the band's roots are smaller (f1 ~ h⁴)
        least = BAND_MIN_WIDTH if any(lo + k * n > -BAND and hi + k * n < BAND for k in (-1, 0, 1)) else MIN_WIDTH
        if not least <= width <= MAX_WIDTH:
            return False
        if not (
            (lo > -H_MAX - 1.0 and hi < H_MAX + 1.0)
            or (lo + n > -H_MAX - 1.0 and hi + n < H_MAX + 1.0)
            or (lo - n > -H_MAX - 1.0 and hi - n < H_MAX + 1.0)
        ):
            return False
        for k in (-1.0, 0.0, 1.0):
            s0, s1 = _shifted(q0, q1, k * n)
            if s0 - p1 > 0.0 and s1 - p0 <= H_MAX:
                return self._tally(p0, p1, s0, s1, jets)
            if s0 - p1 >= -H_MAX and s1 - p0 < 0.0:  # finger 2 behind: f1 is symmetric, exchange them
                return self._tally(s0, s1, p0, p1, jets)
        return False

    def _tally(self, p0: float, p1: float, q0: float, q1: float, jets: Any) -> bool:
        """The test, skipped (a cost choice only: the box is then left to the other tests) in a
        cell of (p's span, q − p in whole spans) where it has failed GIVE_UP times and never
        held (near straight stretches, where κ′ ≈ 0 and Q's enclosure keeps 0)."""
        key = (math.floor(p0) % self.n, math.floor(q0) - math.floor(p0))
        got = self._record.get(key)
        if got is not None and got[0] == 0 and got[1] >= GIVE_UP:
            return False
        ok = self._excludes(p0, p1, q0, q1, jets)
        if got is None:
            got = self._record[key] = [0, 0]
        got[0 if ok else 1] += 1
        return ok

    def _excludes(self, p0: float, p1: float, q0: float, q1: float, jets: Any) -> bool:
        j0, j1 = math.floor(p0), max(math.ceil(p1), math.floor(p0) + 1)
        if j1 - j0 > PARTS_MAX:
            return False
        # the first finger's part in each span it crosses (at least one float wide)
        for j in range(j0, j1):
            a0, a1 = max(p0, float(j)), min(p1, float(j + 1))
            if a0 > a1:
                continue
            if not self._part_excludes(j, a0, a1, q0, q1, jets):
                return False
        return True

    def _means(self, j: int, p0: float, p1: float, q0: float, q1: float, jets: Any) -> tuple[Vec, Vec, Vec]:
        """Enclosures of C2, C3, C* for p in [p0, p1] ⊂ span j, q in [q0, q1]."""
        if not self.cubic:
            big = jets(p0, q1)[3]
            return big, big, big
        c = self.third[j % self.n]
        c2x, c2y, c3x, c3y, csx, csy = c[0], c[1], c[0], c[1], c[0], c[1]
        ap0, ap1, aq0, aq1 = arb(p0), arb(p1), arb(q0), arb(q1)
        d1, d0 = aq1 - ap1, aq0 - ap0
        for kn in range(j + 1, math.ceil(q1)):
            # y = (κ − p) / (q − p) falls in p and q: its range is [y(p1, q1), y(p0, q0)], y ≤ 1;
            # in u = 1 − y = (q − κ) / (q − p): φ2 = u², φ3 = u³, φ* = 3u² − 2u³, each rising on [0, 1]
            u_hi = (aq1 - kn) / d1
            s_hi = u_hi * u_hi
            t_hi = s_hi * u_hi
            if kn >= q0:  # the knot may lie past q: u down to 0, where each φ is 0
                f2, f3, fs = s_hi.union(_ZERO), t_hi.union(_ZERO), (3 * s_hi - 2 * t_hi).union(_ZERO)
            else:
                u_lo = (aq0 - kn) / d0
                s_lo = u_lo * u_lo
                t_lo = s_lo * u_lo
                f2, f3, fs = s_hi.union(s_lo), t_hi.union(t_lo), (3 * s_hi - 2 * t_hi).union(3 * s_lo - 2 * t_lo)
            jx, jy = self.jump[kn % self.n]
            c2x, c2y = c2x + jx * f2, c2y + jy * f2
            c3x, c3y = c3x + jx * f3, c3y + jy * f3
            csx, csy = csx + jx * fs, csy + jy * fs
        return (c2x, c2y), (c3x, c3y), (csx, csy)

    def _part_excludes(self, j: int, p0: float, p1: float, q0: float, q1: float, jets: Any) -> bool:
        return not self.enclose_centred(j, p0, p1, q0, q1, jets).contains(0)

    def enclose_centred(self, j: int, p0: float, p1: float, q0: float, q1: float, jets: Any) -> arb:
        """A ball holding Q over the box, with its dependence on p kept exact: a = r′ and
        b = r″ are span j's polynomials in d = p − m (m the middle of [p0, p1]) and
        h = (q − m) − d, so Q is a polynomial in d whose coefficients are balls (from q − m
        and the means); it is evaluated by Horner at the ball d = [p0, p1] − m."""
        mid = 0.5 * (p0 + p1)
        shift = arb_poly([arb(mid) - j, 1])
        px, py = self.balls.polys[j % self.n]
        x, y = px(shift), py(shift)
        a = (x.derivative(), y.derivative())
        b = (a[0].derivative(), a[1].derivative())
        c2, c3, cs = self._means(j, p0, p1, q0, q1, jets)
        h0 = (arb(q0).union(arb(q1))) - arb(mid)
        h = arb_poly([h0, -1])
        const = [(arb_poly([v[0]]), arb_poly([v[1]])) for v in (c2, c3, cs)]
        poly = _quotient(a, b, const[0], const[1], const[2], h, _as_poly)
        return poly(interval(p0, p1) - arb(mid))

    def enclose(self, j: int, p0: float, p1: float, q0: float, q1: float, jets: Any) -> arb:
        """A ball holding Q = f1 / h⁴ for every p in [p0, p1] (inside span j, g) and q in
        [q0, q1] (q0 > p1, the same turn of the torus as p): the natural enclosure."""
        jp = jets(p0, p1)
        c2, c3, cs = self._means(j, p0, p1, q0, q1, jets)
        h = (arb(q0) - arb(p1)).union(arb(q1) - arb(p0))
        return _quotient(jp[1], jp[2], c2, c3, cs, h)


def _quotient(a: Any, b: Any, c2: Any, c3: Any, cs: Any, h: Any, dual: Any = None) -> Any:
    """Q of MATH.md from a = r′(p), b = r″(p), the means and h (balls; or duals, with
    ``dual`` the class that makes the constants duals too)."""

    def k(num: int, den: int = 1) -> Any:
        v = arb(num) / den
        return v if dual is None else dual(v, None, None)

    aa = _dot(a, a)
    m = (b[0] * k(1, 2) + h * c3[0] * k(1, 6), b[1] * k(1, 2) + h * c3[1] * k(1, 6))
    bb = (b[0] + h * c2[0] * k(1, 2), b[1] + h * c2[1] * k(1, 2))
    bxm = h * (_cross(b, c3) * k(1, 6) - _cross(b, c2) * k(1, 4)) + h * h * _cross(c2, c3) * k(1, 12)
    # Im(conj(a B) M²), a B the complex product
    ab = (a[0] * bb[0] - a[1] * bb[1], a[0] * bb[1] + a[1] * bb[0])
    m2 = (m[0] * m[0] - m[1] * m[1], m[0] * m[1] * k(2))
    im = ab[0] * m2[1] - ab[1] * m2[0]
    return aa * _cross(a, cs) * k(-1, 6) + _dot(a, m) * _cross(a, m) * k(2) + aa * bxm * k(2) + h * im


_ZERO = arb(0)


def _as_poly(v: arb, _a: None, _b: None) -> arb_poly:
    return arb_poly([v])


_ONE = arb(1)


def _shifted(lo: float, hi: float, by: float) -> tuple[float, float]:
    """[lo, hi] + by in floats, rounded outward (a turn of the torus added to a box)."""
    if by == 0.0:
        return lo, hi
    return math.nextafter(lo + by, -math.inf), math.nextafter(hi + by, math.inf)
