"""Ball enclosures of a uniform periodic B-spline and its derivatives (python-flint's arb).

The curve is read in the *knot coordinate* g in [0, n): span j covers g in [j, j + 1] with
local parameter t = g - j, and u = g / n is the contour's parameter. Derivatives are taken in
g (t), so the knots are exact floats and a float box tiles the torus without gaps (MATH.md,
"Certified seeds").
"""

from __future__ import annotations

import math
from fractions import Fraction
from functools import lru_cache

from flint import arb, fmpq

# a 2-D vector of balls
Vec = tuple[arb, arb]


def interval(lo: float, hi: float) -> arb:
    """The ball holding every real in [lo, hi] (lo <= hi, floats, exact endpoints)."""
    a = arb(lo)
    return a if lo == hi else a.union(arb(hi))


def span_weights(k: int) -> list[list[Fraction]]:
    """Exact power-basis weights of a uniform B-spline span of degree ``k``: the weight of
    control point ``P_{j+m}`` on span ``j`` at local ``t`` is ``sum_e W[m][e] t**e``."""
    out = [[Fraction(0)] * (k + 1) for _ in range(k + 1)]
    for m in range(k + 1):
        p = k - m  # the piece of the cardinal B-spline N_k on [p, p + 1]
        for i in range(p + 1):
            c = Fraction((-1) ** i * math.comb(k + 1, i), math.factorial(k))
            shift = p - i
            for e in range(k + 1):
                out[m][e] += c * math.comb(k, e) * shift ** (k - e)
    return out


class SplineBalls:
    """Span polynomials of a uniform periodic B-spline as balls, from its control points.

    Parameters
    ----------
    control_points : (n, 2) floats, taken as exact (they are the input).
    degree : spline degree k.

    The power coefficients of span j are sums of control points times the exact rational
    weights of :func:`span_weights`, rounded outward by arb at the context precision.
    """

    def __init__(self, control_points: list[list[float]], degree: int) -> None:
        self.n = len(control_points)
        self.k = int(degree)
        w = span_weights(self.k)
        pts = [
            (fmpq(Fraction(x).numerator, Fraction(x).denominator), fmpq(Fraction(y).numerator, Fraction(y).denominator))
            for x, y in control_points
        ]
        self.coef: list[tuple[list[arb], list[arb]]] = []
        for j in range(self.n):
            cx, cy = [], []
            for e in range(self.k + 1):
                sx = sum(
                    (fmpq(wm[e].numerator, wm[e].denominator) * pts[(j + m) % self.n][0] for m, wm in enumerate(w)),
                    fmpq(0),
                )
                sy = sum(
                    (fmpq(wm[e].numerator, wm[e].denominator) * pts[(j + m) % self.n][1] for m, wm in enumerate(w)),
                    fmpq(0),
                )
                cx.append(arb(sx))
                cy.append(arb(sy))
            self.coef.append((cx, cy))

    def _taylor(self, c: list[arb], m: arb) -> list[arb]:
        """Taylor coefficients ``p^(i)(m) / i!`` of the polynomial ``c`` at ``m``."""
        a = list(c)
        k = len(a) - 1
        for i in range(k):
            for e in range(k - 1, i - 1, -1):
                a[e] = a[e] + m * a[e + 1]
        return a

    def jets(self, lo: float, hi: float, order: int) -> list[Vec]:
        """Enclosures of r^(o)(g) for g in [lo, hi], o = 0..order, derivatives in g.

        ``[lo, hi]`` may cross knots (each span is enclosed on its part, then the union) and
        may run past n (read mod n). Each span is expanded about the middle of its part, so
        the enclosure's overestimate shrinks with the square of the width.
        """
        out: list[list[arb]] | None = None
        j = math.floor(lo)
        while True:
            a, b = max(lo, float(j)), min(hi, float(j + 1))
            if a > b:
                break
            part = self._jets_on(j % self.n, a - j, b - j, order)
            out = part if out is None else [[out[o][c].union(part[o][c]) for c in range(2)] for o in range(order + 1)]
            if b >= hi:
                break
            j += 1
        assert out is not None
        return [(v[0], v[1]) for v in out]

    def _jets_on(self, j: int, ta: float, tb: float, order: int) -> list[list[arb]]:
        mid = 0.5 * (ta + tb)
        m = arb(mid)
        d = interval(ta, tb) - m  # a ball about 0 holding t - mid
        point = ta == tb
        falling = _falling(self.k)
        res: list[list[arb]] = [[arb(0), arb(0)] for _ in range(order + 1)]
        for c in range(2):
            tc = self._taylor(self.coef[j][c], m)
            k = len(tc) - 1
            for o in range(order + 1):
                if point:  # p^(o)(mid) = o! T_o
                    res[o][c] = tc[o] * falling[o][o] if o <= k else arb(0)
                    continue
                # p^(o)(t) = sum_{i >= o} i! / (i - o)! T_i d^(i - o), Horner in d
                acc = arb(0)
                for i in range(k, o - 1, -1):
                    acc = acc * d + tc[i] * falling[o][i]
                res[o][c] = acc
        return res


@lru_cache(maxsize=16)
def _falling(k: int) -> list[list[int]]:
    """``[o][i] = i! / (i - o)!`` for o, i <= k (0 where i < o)."""
    return [[math.factorial(i) // math.factorial(i - o) if i >= o else 0 for i in range(k + 1)] for o in range(k + 1)]


class Dual:
    """A ball with its two partial derivatives (forward mode in the box's two coordinates)."""

    __slots__ = ("a", "b", "v")

    def __init__(self, v: arb, a: arb, b: arb) -> None:
        self.v, self.a, self.b = v, a, b

    def __add__(self, o: Dual) -> Dual:
        return Dual(self.v + o.v, self.a + o.a, self.b + o.b)

    def __sub__(self, o: Dual) -> Dual:
        return Dual(self.v - o.v, self.a - o.a, self.b - o.b)

    def __neg__(self) -> Dual:
        return Dual(-self.v, -self.a, -self.b)

    def __mul__(self, o: Dual) -> Dual:
        return Dual(self.v * o.v, self.a * o.v + self.v * o.a, self.b * o.v + self.v * o.b)


DVec = tuple[Dual, Dual]


def dual_jets(jets: list[Vec], first: bool) -> list[DVec]:
    """r, r', r'', ... of one finger as duals: their derivative in that finger's coordinate is
    the next jet, in the other finger's coordinate 0. ``jets`` holds one order more than used."""
    z = arb(0)
    out: list[DVec] = []
    for o in range(len(jets) - 1):
        nxt = jets[o + 1]
        if first:
            out.append((Dual(jets[o][0], nxt[0], z), Dual(jets[o][1], nxt[1], z)))
        else:
            out.append((Dual(jets[o][0], z, nxt[0]), Dual(jets[o][1], z, nxt[1])))
    return out
