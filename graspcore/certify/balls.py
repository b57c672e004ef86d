"""Ball enclosures of a uniform periodic B-spline and its derivatives (python-flint's arb).

The curve is read in the *knot coordinate* g in [0, n): span j covers g in [j, j + 1] with
local parameter t = g - j, and u = g / n is the contour's parameter. Derivatives are taken in
g (t), so the knots are exact floats and a float box tiles the torus without gaps (MATH.md,
"Certified seeds").
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from fractions import Fraction
from typing import Any

from flint import arb, arb_poly, fmpq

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
        self.polys = [(arb_poly(cx), arb_poly(cy)) for cx, cy in self.coef]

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
        # the span's polynomial composed with mid + d (its Taylor coefficients at mid, in
        # balls), then each derivative by Horner in the ball d = [ta, tb] - mid (arb_poly: C loops)
        mid = 0.5 * (ta + tb)
        m = arb(mid)
        d = interval(ta, tb) - m
        shift = arb_poly([m, 1])
        res: list[list[arb]] = [[arb(0), arb(0)] for _ in range(order + 1)]
        for c in range(2):
            p = self.polys[j][c](shift)
            for o in range(order + 1):
                res[o][c] = p(d)
                p = p.derivative()
        return res


class Dual:
    """A ball with its two partial derivatives (forward mode in the box's two coordinates); a
    partial that is identically 0 (a quantity of one finger only, in the other finger's
    coordinate) is None, so products skip it (a third of the multiplications)."""

    __slots__ = ("a", "b", "v")

    def __init__(self, v: arb, a: arb | None, b: arb | None) -> None:
        self.v, self.a, self.b = v, a, b

    def __add__(self, o: Dual) -> Dual:
        return Dual(self.v + o.v, _add(self.a, o.a), _add(self.b, o.b))

    def __sub__(self, o: Dual) -> Dual:
        return Dual(self.v - o.v, _sub(self.a, o.a), _sub(self.b, o.b))

    def __neg__(self) -> Dual:
        return Dual(-self.v, None if self.a is None else -self.a, None if self.b is None else -self.b)

    def __mul__(self, o: Dual) -> Dual:
        u, v = self.v, o.v
        return Dual(u * v, _add_mul(self.a, v, u, o.a), _add_mul(self.b, v, u, o.b))

    def da(self) -> arb:
        """The first partial as a ball (0 when known to vanish)."""
        return _ZERO if self.a is None else self.a

    def db(self) -> arb:
        return _ZERO if self.b is None else self.b


_ZERO = arb(0)


def _add(x: arb | None, y: arb | None) -> arb | None:
    if x is None:
        return y
    return x if y is None else x + y


def _sub(x: arb | None, y: arb | None) -> arb | None:
    if y is None:
        return x
    return -y if x is None else x - y


def _add_mul(xa: arb | None, v: arb, u: arb, ya: arb | None) -> arb | None:
    """xa v + u ya with None for 0 (the product rule's two terms)."""
    if xa is None:
        return None if ya is None else u * ya
    return xa * v if ya is None else xa * v + u * ya


DVec = tuple[Dual, Dual]


def dual_jets(jets: list[Vec], first: bool) -> list[DVec]:
    """r, r', r'', ... of one finger as duals: their derivative in that finger's coordinate is
    the next jet, in the other finger's coordinate 0. ``jets`` holds one order more than used."""
    out: list[DVec] = []
    for o in range(len(jets) - 1):
        nxt = jets[o + 1]
        if first:
            out.append((Dual(jets[o][0], nxt[0], None), Dual(jets[o][1], nxt[1], None)))
        else:
            out.append((Dual(jets[o][0], None, nxt[0]), Dual(jets[o][1], None, nxt[1])))
    return out


class _Sym:
    """A scalar of a straight-line program being recorded: each arithmetic operation appends
    one line ``tN = x op y`` to the tape (see :func:`compile_fields`)."""

    __slots__ = ("name", "tape")

    def __init__(self, tape: list[str], name: str) -> None:
        self.tape, self.name = tape, name

    def _op(self, line: str) -> _Sym:
        name = f"t{len(self.tape)}"
        self.tape.append(f"    {name} = {line}")
        return _Sym(self.tape, name)

    def __add__(self, o: _Sym) -> _Sym:
        return self._op(f"{self.name} + {o.name}")

    def __sub__(self, o: _Sym) -> _Sym:
        return self._op(f"{self.name} - {o.name}")

    def __mul__(self, o: _Sym) -> _Sym:
        return self._op(f"{self.name} * {o.name}")

    def __neg__(self) -> _Sym:
        return self._op(f"-{self.name}")


def compile_fields(
    fields: Callable[[Any, Any], Sequence[Any]], duals: bool
) -> Callable[[list[Vec], list[Vec]], list[Any]]:
    """``fields(j1, j2)`` as one straight-line Python function of the two fingers' jets.

    ``fields`` is run once on symbols (as duals of :func:`dual_jets` when ``duals``) and its
    arithmetic recorded in the order it ran, so the compiled function performs the very same
    arb operations on the same operands (the same balls, bit for bit) without the duals'
    Python objects, which were most of a box's cost. It takes the jets r, r', r'', r''' of
    each finger (as :meth:`SplineBalls.jets` with order 3) and returns, per field, its value
    or (duals) the triple (value, ∂/∂p, ∂/∂q), a partial known to vanish as the ball 0.
    """
    tape: list[str] = []
    ins = [[[_Sym(tape, f"{f}{o}{c}") for c in range(2)] for o in range(4)] for f in "pq"]
    if duals:
        s1: Any = [(v[0], v[1]) for v in ins[0]]  # symbols where dual_jets expects balls
        s2: Any = [(v[0], v[1]) for v in ins[1]]
        got = fields(dual_jets(s1, True), dual_jets(s2, False))
        outs = [(d.v, d.a, d.b) for d in got]
    else:
        outs = [(v,) for v in fields(ins[0], ins[1])]
    names = [", ".join("_ZERO" if s is None else s.name for s in o) for o in outs]
    head = ["    " + ", ".join(f"({f}{o}0, {f}{o}1)" for o in range(4)) + f" = j{i + 1}" for i, f in enumerate("pq")]
    ret = ", ".join(f"({n})" if duals else n for n in names)
    src = "\n".join(["def fields(j1, j2):", *head, *tape, f"    return [{ret}]"])
    space: dict[str, Any] = {"_ZERO": _ZERO}
    exec(compile(src, f"<graspcore.certify fields {getattr(fields, '__name__', '')}>", "exec"), space)
    return space["fields"]
