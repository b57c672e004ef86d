"""Branch and prune over the torus of finger pairs, in the knot coordinate g (MATH.md,
"Certified seeds").

A box is a pair of float intervals of g in [g0, g0 + n] (the torus cut at g0, an offset no
root of a symmetric shape sits on). Each box of each system is, in this order: excluded by
range (0 outside a ball enclosure of a field), excluded for type 2 because S > S_MAX or the
grasp is infeasible throughout, excluded by the diagonal lemmas (2s: also the quotient
f1 / h⁴, :mod:`graspcore.certify.diagonal`), proven to hold exactly one
root by the Krawczyk test (or none, when K(X) misses X), or bisected; a box still open at the
subdivision limit is unknown, with its reason.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from flint import arb

from graspcore.certify.balls import SplineBalls, Vec, compile_fields, interval
from graspcore.certify.diagonal import DiagonalQuotient
from graspcore.certify.systems import angles, critical, cross, system

S_MAX = 10.0  # type 2 points are seeds up to S = 10 (MATH.md); the type 2 search covers S <= S_MAX
SEAM = 0.31830988618379067  # the torus is cut at g0 = 1/π of a span
KRAWCZYK_WIDTH = 0.25  # Krawczyk is tried on boxes at most this wide (spans)
SINGULAR_WIDTH = 2.0**-17  # a box this small whose det J holds 0 is unknown (a fold, a continuum)
MIN_WIDTH = 2.0**-40  # the subdivision limit (spans)
MAX_LEAVES = 200_000
TYPE2_BAND = 2.0  # spans: on piece tables type 2 is certified outside this band about the diagonal (MATH.md)
SPLINE_BAND = 0.0  # spans: on splines the band is examined too (MATH.md, "The type 2 band")
NARROW_WIDTH = 1e-13  # unique boxes are narrowed below this (spans) or until K stops shrinking

Box = tuple[float, float, float, float]  # p_lo, p_hi, q_lo, q_hi (g)
Side = tuple[list[Vec], float, list[Vec], arb, arb]  # jets, middle m, jets at m, [lo, hi], [lo, hi] - m


@dataclass(frozen=True)
class Leaf:
    """A unique or unknown leaf: ``box`` where it was decided, ``narrow`` the Krawczyk-narrowed
    box holding the root (unique; else ``box``), ``reason`` for unknown leaves."""

    system: str
    status: str
    box: Box
    narrow: Box
    reason: str = ""


@dataclass
class Tally:
    leaves: int = 0
    excluded: int = 0
    band: int = 0


class Solver:
    """Branch and prune for one contour (its spans as balls)."""

    def __init__(self, balls: SplineBalls | Any, band: float = TYPE2_BAND) -> None:
        self.balls = balls
        self.n = balls.n
        self.band = band  # spans about the diagonal left out of type 2 (0: none)
        self._jets: dict[tuple[float, float], list[Vec]] = {}
        self._sides: dict[tuple[float, float], Side] = {}
        self._span2: dict[int, Vec] = {}
        self._hulls: dict[tuple[int, int], Vec] = {}
        self.quotient = DiagonalQuotient(balls) if isinstance(balls, SplineBalls) else None
        self.mirror: Any = None  # a MirrorLemma (graspcore.certify.mirror) on mirror-symmetric splines

    def jets(self, lo: float, hi: float) -> list[Vec]:
        key = (lo, hi)
        got = self._jets.get(key)
        if got is None:
            got = self.balls.jets(lo, hi, 3)
            if len(self._jets) > 400_000:
                self._jets.clear()
            self._jets[key] = got
        return got

    def side(self, lo: float, hi: float) -> Side:
        """One finger's side of a box, [lo, hi]: its jets, middle m, jets at m, the ball
        [lo, hi] and [lo, hi] - m (cached: sibling boxes share a side)."""
        key = (lo, hi)
        got = self._sides.get(key)
        if got is None:
            mid = 0.5 * (lo + hi)
            x = interval(lo, hi)
            got = (self.jets(lo, hi), mid, self.jets(mid, mid), x, x - arb(mid))
            if len(self._sides) > 400_000:
                self._sides.clear()
            self._sides[key] = got
        return got

    def solve(self, name: str, tally: Tally, start: Box | None = None) -> list[Leaf]:
        """Branch and prune over the torus (or over ``start``, e.g. one cell of two pieces)."""
        n, g0 = float(self.n), SEAM
        stack: list[Box] = [(g0, g0 + n, g0, g0 + n) if start is None else start]
        out: list[Leaf] = []
        while stack:
            box = stack.pop()
            if name != "1":
                box = self._clip_band(box)
            verdict = self._decide(name, box)
            if verdict is None:
                stack.extend(_bisect(box))
                continue
            tally.leaves += 1
            if verdict == "excluded":
                tally.excluded += 1
            elif verdict == "band":
                tally.band += 1
            elif isinstance(verdict, Leaf):
                out.append(verdict)
            if tally.leaves > MAX_LEAVES:
                out.extend(Leaf(name, "unknown", b, b, "subdivision budget exhausted") for b in stack)
                tally.leaves += len(stack)
                return out
        return out

    def _decide(self, name: str, box: Box) -> Leaf | str | None:
        p0, p1, q0, q1 = box
        width = max(p1 - p0, q1 - q0)
        if name == "1":
            j1, j2 = self.jets(p0, p1), self.jets(q0, q1)
            f1, f2 = _TYPE1[1](j1, j2)
            if not (f1.contains(_ZERO) and f2.contains(_ZERO)):
                return "excluded"
            if self._diagonal_lemma(name, box):
                return "excluded"
            lin = Linear(self, name, box)
            if lin.excludes():
                return "excluded"
        else:
            if self._in_band(box):
                return "band"
            lin = Linear(self, name, box)
            quotient = self.quotient if name == "2s" else None
            if lin.excludes_type2(
                lambda: self._diagonal_lemma(name, box),
                None if quotient is None else (lambda: quotient.excludes(box, self.jets)),
            ):
                return "excluded"
        if width <= KRAWCZYK_WIDTH:
            k = lin.krawczyk()
            if k == "none":
                return "excluded"
            if isinstance(k, tuple):
                return Leaf(name, "unique", box, self._narrow(name, k))
            if width <= SINGULAR_WIDTH and k == "singular":
                got = None if self.mirror is None else self.mirror.decide(name, box)
                if got is not None:
                    return None if got == "split" else got
                return Leaf(name, "unknown", box, box, self._singular_reason(name, box))
        if width <= MIN_WIDTH:
            return Leaf(name, "unknown", box, box, "not resolved at the subdivision limit")
        return None

    def _narrow(self, name: str, box: Box) -> Box:
        for _ in range(60):
            if max(box[1] - box[0], box[3] - box[2]) <= NARROW_WIDTH:
                break
            k = Linear(self, name, box).krawczyk(narrow=True)
            if not isinstance(k, tuple) or k == box:
                break
            box = k
        return box

    def _diagonal_lemma(self, name: str, box: Box) -> bool:
        """MATH.md's diagonal lemmas, on boxes whose fingers are within a few spans.

        Type 1: w = (q - p) W with W in the hull of r' between the fingers, so F1 = (q - p) W · r_1'
        vanishes only on q = p when 0 is outside the enclosure of W · r_1'. Type 2: with
        w = (q - p) r_1' + (q - p)² V / 2 (V in the hull of r''), Y1 = (q - p)² (-N1) · V / 2 and
        |X1| >= |q - p| (v1² - |q - p| |N1 x V| / 2), so S > S_MAX on q != p wherever
        v1² > D (|N1 x V| + S_MAX |N1 · V|) / 2, D the largest |q - p| in the box (and the same
        with the fingers exchanged)."""
        p0, p1, q0, q1 = box
        n = float(self.n)
        best = None
        for shift in (0.0, n, -n):
            lo, hi = min(p0, q0 + shift), max(p1, q1 + shift)
            if best is None or hi - lo < best[1] - best[0]:
                best = (lo, hi, shift)
        assert best is not None
        lo, hi, shift = best
        if hi - lo > (2.0 if name == "1" else 8.0):  # the fingers are spans apart: no lemma
            return False
        j1, j2 = self.jets(p0, p1), self.jets(q0, q1)
        if name == "1":
            big_w = self.jets(lo, hi)[1]  # r' over the hull
            return not (big_w[0] * j1[1][0] + big_w[1] * j1[1][1]).contains(_ZERO)
        v = self._hull2(lo, hi)  # r'' over the hull
        dist = arb(max(abs(q1 + shift - p0), abs(p1 - q0 - shift)))
        for jj in (j1, j2):
            d = jj[1]
            nn = (d[1], -d[0])
            cr = abs(nn[0] * v[1] - nn[1] * v[0])
            dt = abs(nn[0] * v[0] + nn[1] * v[1])
            if bool(d[0] * d[0] + d[1] * d[1] - dist * (cr + S_MAX * dt) / 2 > 0):
                return True
        return False

    def _hull2(self, lo: float, hi: float) -> Vec:
        """An enclosure of r'' on [lo, hi]: on a spline the union of its whole spans' (cached;
        the lemma's box changes with every box, a fresh enclosure over up to 8 spans would be
        the dearest part of most boxes near the diagonal), else the exact range (a piece table's
        r'' is unbounded across a corner, which only its own jets see)."""
        if not isinstance(self.balls, SplineBalls):
            return self.jets(lo, hi)[2]
        first, last = math.floor(lo), max(math.ceil(hi), math.floor(lo) + 1)
        key = (first, last)  # the unions too are cached: sibling boxes ask for the same spans
        out: Vec | None = self._hulls.get(key)
        if out is not None:
            return out
        for j in range(first, last):
            got = self._span2.get(j % self.n)
            if got is None:
                got = self._span2[j % self.n] = self.balls.jets(float(j % self.n), float(j % self.n + 1), 2)[2]
            out = got if out is None else (out[0].union(got[0]), out[1].union(got[1]))
        assert out is not None
        self._hulls[key] = out
        return out

    def _clip_band(self, box: Box) -> Box:
        """A box (at most ``band`` wide) across one edge of the type 2 band, shrunk to the
        bounding box of its part outside the band (the rest is in the band, not examined): on
        the side q - p + k n >= B that part has p <= q1 + k n - B and q >= p0 - k n + B, on the
        side q - p + k n <= -B, q <= p1 - k n - B and p >= q0 + k n + B (ends rounded outward).
        Without this the band's two diagonal edges are chased by a staircase of ever smaller
        boxes."""
        p0, p1, q0, q1 = box
        big = self.band
        if big <= 0.0 or max(p1 - p0, q1 - q0) > big:
            return box
        lo, hi = q0 - p1, q1 - p0  # q - p over the box (to rounding: only chooses the edge)
        for k in (-1, 0, 1):
            kn = k * self.n
            if lo + kn < big < hi + kn:  # across the edge q - p + k n = B
                np1 = min(p1, _upper(arb(q1) + kn - big))
                nq0 = max(q0, _lower(arb(p0) - kn + big))
                if np1 > p0 and nq0 < q1:
                    return (p0, np1, nq0, q1)
                return box
            if lo + kn < -big < hi + kn:  # across q - p + k n = -B
                nq1 = min(q1, _upper(arb(p1) - kn - big))
                np0 = max(p0, _lower(arb(q0) + kn + big))
                if nq1 > q0 and np0 < p1:
                    return (np0, p1, q0, nq1)
                return box
        return box

    def _in_band(self, box: Box) -> bool:
        """The box lies within ``band`` spans of the diagonal (on the torus); never when 0."""
        p0, p1, q0, q1 = box
        big = self.band
        if big <= 0.0:
            return False
        lo, hi = q0 - p1, q1 - p0  # q - p over the box
        return any(lo + k * self.n > -big and hi + k * self.n < big for k in (-1, 0, 1))

    def _singular_reason(self, name: str, box: Box) -> str:
        p0, p1, q0, q1 = box
        corners = [(p0, q0), (p0, q1), (p1, q0), (p1, q1), (0.5 * (p0 + p1), 0.5 * (q0 + q1))]
        zero = 0
        for p, q in corners:
            f1, f2 = system(name, self.balls.jets(p, p, 3), self.balls.jets(q, q, 3))
            zero += int(f1.contains(0) and f2.contains(0))
        if zero >= 3:
            return "non-isolated: the fields vanish throughout the box (a continuum of roots)"
        return "singular Jacobian: det J holds 0 (a fold, where two roots meet, or a near-continuum)"


def _steep(j1: list[Vec], j2: list[Vec]) -> bool:
    """S > S_MAX (or a finger pulls) everywhere in the box: |X_i| - S_MAX Y_i > 0 for some i."""
    return _steep_of(angles(j1, j2))


def _steep_of(ang: tuple[arb, arb, arb, arb]) -> bool:
    x1, y1, x2, y2 = ang
    return abs(x1) - S_MAX * y1 > _ZERO or abs(x2) - S_MAX * y2 > _ZERO


def _bisect(box: Box) -> list[Box]:
    p0, p1, q0, q1 = box
    if p1 - p0 >= q1 - q0:
        m = 0.5 * (p0 + p1)
        return [(p0, m, q0, q1), (m, p1, q0, q1)]
    m = 0.5 * (q0 + q1)
    return [(p0, p1, q0, m), (p0, p1, m, q1)]


Triple = tuple[arb, arb, arb]  # a field's enclosure over a box and its two partials there
_ZERO = arb(0)


def _first_2s(j1: Any, j2: Any) -> tuple[Any, ...]:
    x1, y1, x2, y2 = angles(j1, j2)
    return x1, y1, x2, y2, x1 * y2 + y1 * x2


def _first_2a(j1: Any, j2: Any) -> tuple[Any, ...]:
    return (*angles(j1, j2), cross(j1[1], j2[1]))


def _type1(j1: Any, j2: Any) -> tuple[Any, ...]:
    return system("1", j1, j2)


def _critical(j1: Any, j2: Any) -> tuple[Any, ...]:
    return (critical(j1, j2),)


# each system's fields compiled to straight-line arb code, (duals over a box, plain at a point):
# the angles X1, Y1, X2, Y2 with the first field (type 2), G, and type 1's two fields
_FIRST = {n: (compile_fields(f, True), compile_fields(f, False)) for n, f in (("2s", _first_2s), ("2a", _first_2a))}
_G = (compile_fields(_critical, True), compile_fields(_critical, False))
_TYPE1 = (compile_fields(_type1, True), compile_fields(_type1, False))


class Linear:
    """The mean-value form of a system on a box: F(m) at the middle m and the enclosure J(X) of
    its Jacobian over the box X (forward-mode duals of the span jets), so that
    F(x) ∈ F(m) + J(X) (x - m) for every x in X (Clarke's mean-value theorem where J jumps at
    a knot: J(X) is the hull of both spans' Jacobians, F stays continuous)."""

    def __init__(self, solver: Solver, name: str, box: Box) -> None:
        p0, p1, q0, q1 = box
        self.box, self.name = box, name
        self.ja, self.mp, self.ma, self.xp, self.dp = solver.side(p0, p1)
        self.jb, self.mq, self.mb, self.xq, self.dq = solver.side(q0, q1)
        # the components are formed when first asked for (G's duals are the dearest)
        self._comp: list[tuple[arb, arb, arb] | None] = [None, None]
        self._nat: list[arb | None] = [None, None]  # the fields' natural enclosures (the duals' values)
        self._ang: list[Triple] | None = None  # the type 2 angles as (value, ∂/∂p, ∂/∂q)
        self._mang: list[arb] | None = None
        if name == "1":
            d1, d2 = _TYPE1[0](self.ja, self.jb)
            m1, m2 = _TYPE1[1](self.ma, self.mb)
            self._comp = [(m1, d1[1], d1[2]), (m2, d2[1], d2[2])]
            self._nat = [d1[0], d2[0]]

    def _angles(self) -> tuple[list[Triple], list[arb]]:
        """X1, Y1, X2, Y2 over the box (as triples) and at its middle; the first field with them."""
        if self._ang is None or self._mang is None:
            dual, plain = _FIRST[self.name]
            got, mid = dual(self.ja, self.jb), plain(self.ma, self.mb)
            self._ang, self._mang = got[:4], mid[:4]
            f1 = got[4]
            self._nat[0] = f1[0]
            self._comp[0] = (mid[4], f1[1], f1[2])
        return self._ang, self._mang

    def comp(self, i: int) -> tuple[arb, arb, arb]:
        """(F_i(m), ∂F_i/∂p over X, ∂F_i/∂q over X)."""
        got = self._comp[i]
        if got is None:
            if i == 0:
                self._angles()
            else:
                d, m = _G[0](self.ja, self.jb)[0], _G[1](self.ma, self.mb)[0]
                self._nat[1] = d[0]
                self._comp[1] = (m, d[1], d[2])
            got = self._comp[i]
            assert got is not None
        return got

    @property
    def jac(self) -> tuple[tuple[arb, arb], tuple[arb, arb]]:
        c0, c1 = self.comp(0), self.comp(1)
        return ((c0[1], c0[2]), (c1[1], c1[2]))

    @property
    def fm(self) -> tuple[arb, arb]:
        return (self.comp(0)[0], self.comp(1)[0])

    def excludes_type2(self, lemma: Callable[[], bool], quotient: Callable[[], bool] | None = None) -> bool:
        """Type 2, the tests that exclude most often first (the box is excluded if any holds,
        so the order changes only the cost): S > S_MAX by the natural enclosure (the duals'
        values) of the angles, the first field natural and mean-value (these exclude ~70 % of
        the boxes), the diagonal lemma ``lemma``, S > S_MAX by the mean-value form, the 2s
        diagonal quotient ``quotient`` (:mod:`graspcore.certify.diagonal`); only then the
        critical polynomial G (the dearest), natural and mean-value."""
        xs, _ = self._angles()
        if _steep_of((xs[0][0], xs[1][0], xs[2][0], xs[3][0])):
            return True
        nat = self._nat
        if not nat[0].contains(_ZERO) or self._mean_excludes(0) or lemma() or self.steep(None):  # type: ignore[union-attr]
            return True
        if quotient is not None and quotient():
            return True
        self.comp(1)
        return not nat[1].contains(_ZERO) or self._mean_excludes(1)  # type: ignore[union-attr]

    def _mean_excludes(self, i: int) -> bool:
        m, a, b = self.comp(i)
        return not (m + a * self.dp + b * self.dq).contains(_ZERO)

    def excludes(self) -> bool:
        """0 lies outside the mean-value enclosure of a field."""
        for i in range(2):
            m, a, b = self.comp(i)
            if not (m + a * self.dp + b * self.dq).contains(_ZERO):
                return True
        return False

    def steep(self, solver: Solver | None = None) -> bool:
        """S > S_MAX (or a finger pulls) throughout the box, by the mean-value form of
        ±X_i - S_MAX Y_i (tighter than :func:`_steep` on small boxes)."""
        xs, ms = self._angles()
        for i in (0, 2):
            x, y, mx, my = xs[i], xs[i + 1], ms[i], ms[i + 1]
            sm, sa, sb = S_MAX * my, S_MAX * y[1], S_MAX * y[2]
            for sg in (1, -1):
                val = sg * mx - sm
                da, db = sg * x[1] - sa, sg * x[2] - sb
                if val + da * self.dp + db * self.dq > _ZERO:
                    return True
        return False

    def krawczyk(self, narrow: bool = False) -> Box | str:
        """The Krawczyk test: a box (K(X) ∩ X) when K(X) lies in the interior of X (exactly
        one root in X), "none" when K(X) misses X (no root), "singular" when the Jacobian's
        enclosure holds a singular matrix, else "open". ``narrow``: return K(X) ∩ X whenever
        it is not empty (X already proven to hold its one root)."""
        jac, fm = self.jac, self.fm
        p0, p1, q0, q1 = self.box
        det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0]
        a, b = float(jac[0][0].mid()), float(jac[0][1].mid())
        c, d = float(jac[1][0].mid()), float(jac[1][1].mid())
        dm = a * d - b * c
        if dm == 0.0 or not all(map(_finite, (a, b, c, d, dm))):
            return "singular" if det.contains(0) else "open"
        y = ((arb(d / dm), arb(-b / dm)), (arb(-c / dm), arb(a / dm)))
        # K = m - Y F(m) + (I - Y J(X)) (X - m)
        k = []
        for i in range(2):
            yf = y[i][0] * fm[0] + y[i][1] * fm[1]
            m00 = (1 if i == 0 else 0) - (y[i][0] * jac[0][0] + y[i][1] * jac[1][0])
            m01 = (1 if i == 1 else 0) - (y[i][0] * jac[0][1] + y[i][1] * jac[1][1])
            k.append(-yf + m00 * self.dp + m01 * self.dq)
        kp, kq = k[0] + arb(self.mp), k[1] + arb(self.mq)
        if not (kp.overlaps(self.xp) and kq.overlaps(self.xq)):
            return "none"
        inside = self.xp.contains_interior(kp) and self.xq.contains_interior(kq)
        if inside or narrow:
            lo_p, hi_p = max(p0, _lower(kp)), min(p1, _upper(kp))
            lo_q, hi_q = max(q0, _lower(kq)), min(q1, _upper(kq))
            if lo_p > hi_p or lo_q > hi_q:
                return "none"
            return (lo_p, hi_p, lo_q, hi_q)
        return "singular" if det.contains(0) else "open"


def _finite(x: float) -> bool:
    return x == x and abs(x) != float("inf")


def _lower(x: arb) -> float:
    """A float at or below every point of the ball."""
    lo = x.lower()
    f = float(lo)
    return f if arb(f) <= lo else _next_down(f)


def _upper(x: arb) -> float:
    hi = x.upper()
    f = float(hi)
    return f if arb(f) >= hi else _next_up(f)


def _next_down(f: float) -> float:
    import math

    return math.nextafter(f, -math.inf)


def _next_up(f: float) -> float:
    import math

    return math.nextafter(f, math.inf)
