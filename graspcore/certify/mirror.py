"""The mirror lemma: a 2s root on a mirror-pair line where the symmetric set branches
(MATH.md, "Certified seeds", "Mirror lemma (2s)").

On a mirror-pair line L: p + q = C of a mirror-symmetric contour
(:mod:`graspcore.certify.symmetry`) take τ = (p - q) / 2 along it and ν = (p + q - C) / 2
across it. The mirror (p, q) -> (C - q, C - p) is (τ, ν) -> (τ, -ν); the symmetric field f1 is
odd in ν, so f1 = ν F, and F and the critical polynomial G are even. At a root where a second
branch of the symmetric set crosses L (F = G = 0 on L), J = [[0, ν-part], [G_τ, 0]] is
singular and no Krawczyk test on (f1, G) isolates it. Read in (τ, μ = ν²) instead, the system
(F, G) has Jacobian [[F_τ, F_μ], [G_τ, G_μ]], regular there. On a region
D = T x [-w, w] (τ, ν) inside one cell of spans, symmetric under the mirror, the lemma proves
exactly one root of (f1, G), on L, when

(a) G_τ ≠ 0 on D (G has at most one zero along L ∩ D);
(b) F changes sign along L ∩ D (a zero τ0 of F there; on L, G = K F with K continuous, so
    G(τ0, 0) = 0 too: the angle argument of MATH.md);
(c) det [[f1_τν, f1_ννν / 6], [G_τ, G_νν / 2]] ≠ 0 on D (these enclose the (τ, μ) Jacobian of
    (F, G) on T x [0, w²], so (F, G) is one-to-one there: no root off L).

All enclosures are natural ones of truncated Taylor arithmetic (degree 3 in (τ, ν)) on the
spans' polynomials, so D must not cross a knot (r‴ jumps there).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from flint import arb

from graspcore.certify.balls import SplineBalls, dual_jets
from graspcore.certify.systems import system
from graspcore.contour import Contour

if TYPE_CHECKING:
    from graspcore.certify.solver import Leaf

Box = tuple[float, float, float, float]
DEG = 3  # Taylor degree in (τ, ν): f1_ννν is the highest coefficient read
NARROW = 1e-13  # spans: the root's line segment is bisected to this width
GROW = 12  # regions D of half-width 2^k times the box's, k < GROW, are tried about a box
LINE_STEPS = 400  # pieces of the 1-D search along the line (regular lemma)
LINE_WIDTH = 1e-12  # spans: a piece of the line this small still open fails the regular lemma
SPLIT_WIDTH = 2.0**-36  # spans: a box straddling the root's segment is bisected down to this
_INDEX = [(a, b) for a in range(DEG + 1) for b in range(DEG + 1 - a)]


class _Taylor:
    """A truncated polynomial in (dτ, dν) of total degree <= DEG with ball coefficients:
    ``c[(a, b)]`` is ∂^(a+b) f / ∂τ^a ∂ν^b / (a! b!)."""

    __slots__ = ("c",)

    def __init__(self, c: dict[tuple[int, int], arb]) -> None:
        self.c = c

    def __add__(self, o: _Taylor) -> _Taylor:
        return _Taylor({k: self.c[k] + o.c[k] for k in _INDEX})

    def __sub__(self, o: _Taylor) -> _Taylor:
        return _Taylor({k: self.c[k] - o.c[k] for k in _INDEX})

    def __neg__(self) -> _Taylor:
        return _Taylor({k: -v for k, v in self.c.items()})

    def __mul__(self, o: _Taylor) -> _Taylor:
        out = {k: arb(0) for k in _INDEX}
        for (a, b), x in self.c.items():
            for (e, f), y in o.c.items():
                if a + b + e + f <= DEG:
                    out[(a + e, b + f)] += x * y
        return _Taylor(out)


def _finger(jets: list[tuple[arb, arb]], along: int) -> list[tuple[_Taylor, _Taylor]]:
    """r, r', r'' of a finger at g + along dτ + dν as truncated Taylor polynomials, from the
    jets r .. r^(2 + DEG) (balls at a point or over an interval of g)."""
    # (along dτ + dν)^k / k!, as coefficient dicts
    powers = []
    for k in range(DEG + 1):
        powers.append({(a, k - a): arb(math.comb(k, a) * along**a) / math.factorial(k) for a in range(k + 1)})
    out = []
    for o in range(3):
        vec = []
        for comp in range(2):
            c = {key: arb(0) for key in _INDEX}
            for k in range(DEG + 1):
                for key, w in powers[k].items():
                    c[key] += w * jets[o + k][comp]
            vec.append(_Taylor(c))
        out.append((vec[0], vec[1]))
    return out


@dataclass(frozen=True)
class Proven:
    """A region D = {|τ - τ_mid| <= half, |ν| <= w} about the line p + q = C (g), proven to
    hold exactly one root of the 2s system, at (p, C - p) with p in [p_lo, p_hi]."""

    line: float
    t_lo: float
    t_hi: float
    w: float
    p_lo: float | None  # None: the region holds no root
    p_hi: float | None

    def covers(self, box: Box) -> bool:
        t_lo, t_hi, n_lo, n_hi = _coords(box, self.line)
        return self.t_lo <= t_lo and t_hi <= self.t_hi and -self.w <= n_lo and n_hi <= self.w

    def square(self) -> Box:
        """An axis-aligned box about the root inside D (so it too holds only that root): half
        width h in p and q moves τ and ν by at most h."""
        assert self.p_lo is not None and self.p_hi is not None
        c2 = self.line / 2
        t_root = (self.p_lo - c2, self.p_hi - c2)
        h = 0.999 * min(self.w, t_root[0] - self.t_lo, self.t_hi - t_root[1])
        r = self.root_box()
        return (r[0] - h, r[1] + h, r[2] - h, r[3] + h)

    def root_box(self) -> Box:
        assert self.p_lo is not None and self.p_hi is not None
        c = arb(self.line)
        return (self.p_lo, self.p_hi, _lower(c - self.p_hi), _upper(c - self.p_lo))


def _coords(box: Box, line: float) -> tuple[float, float, float, float]:
    """Outward bounds of τ = (p - q) / 2 and ν = (p + q - C) / 2 over the box."""
    p0, p1, q0, q1 = box
    tau = (arb(p0).union(arb(p1)) - arb(q0).union(arb(q1))) / 2
    nu = (arb(p0).union(arb(p1)) + arb(q0).union(arb(q1)) - line) / 2
    return _lower(tau), _upper(tau), _lower(nu), _upper(nu)


def exact_mirror_lines(contour: Contour) -> list[float]:
    """The lines of :func:`graspcore.certify.symmetry.mirror_lines` whose symmetry is exact:
    P_{(k - i) mod n} = σ(P_i) in rationals, σ the reflection taking the farthest pair into
    each other (the lemma needs f1 odd and G even exactly, not to 1e-12)."""
    from fractions import Fraction

    from graspcore.certify.symmetry import mirror_lines

    if contour.control_points is None:
        return []
    pts = [(Fraction(float(x)), Fraction(float(y))) for x, y in contour.control_points]
    n, out = len(pts), []
    for c in mirror_lines(contour):
        k = (round(c) + contour.degree - 1) % n
        mate = [pts[(k - i) % n] for i in range(n)]
        far = max(range(n), key=lambda i: abs(pts[i][0] - mate[i][0]) + abs(pts[i][1] - mate[i][1]))
        d = (pts[far][0] - mate[far][0], pts[far][1] - mate[far][1])
        mid = ((pts[far][0] + mate[far][0]) / 2, (pts[far][1] + mate[far][1]) / 2)
        dd = d[0] * d[0] + d[1] * d[1]

        def image(x: tuple[Fraction, Fraction]) -> tuple[Fraction, Fraction]:
            t = 2 * ((x[0] - mid[0]) * d[0] + (x[1] - mid[1]) * d[1]) / dd  # noqa: B023
            return (x[0] - t * d[0], x[1] - t * d[1])  # noqa: B023

        if c == round(c) and all(image(pts[i]) == mate[i] for i in range(n)):
            out.append(c)
    return out


class MirrorLemma:
    """The mirror lemma for one spline contour with mirror-pair lines g1 + g2 = c (mod n)."""

    def __init__(self, balls: SplineBalls, lines: list[float]) -> None:
        self.balls, self.n = balls, balls.n
        self.lines = lines
        self.proven: list[Proven] = []

    def decide(self, name: str, box: Box) -> str | Leaf | None:
        """For a 2s box the solver could not decide: "excluded" (it lies in a proven region
        and misses its root), a unique :class:`Leaf` (it holds the region's root; ``box`` is
        an axis-aligned square about the root inside the region, ``narrow`` the root's
        segment), "split" (it straddles the root's segment: bisect it), or None (no region
        is proven: the box stays unknown)."""
        if name != "2s":
            return None
        width = max(box[1] - box[0], box[3] - box[2])
        for reg in self.proven:
            if reg.covers(box):
                return _against(box, reg, width)
        for line in self._near_lines(box, width):
            t_lo, t_hi, n_lo, n_hi = _coords(box, line)
            w0 = max(-n_lo, n_hi)
            for k in range(GROW - 1, -1, -1):  # the widest region first: it covers the root's neighbours too
                h = width * 2.0**k
                reg = self.prove(line, _lower(arb(t_lo) - h), _upper(arb(t_hi) + h), _upper(arb(w0) + h))
                if reg is not None:
                    self.proven.append(reg)
                    return _against(box, reg, width)
        return None

    def _near_lines(self, box: Box, width: float) -> list[float]:
        out = []
        s_lo, s_hi = box[0] + box[2], box[1] + box[3]
        reach = 2.0 * width * 2.0**GROW  # p + q moves by 2 ν
        for c in self.lines:
            for k in range(-1, 3):
                line = c + k * self.n
                if s_lo - reach <= line <= s_hi + reach:
                    out.append(line)
        return out

    def prove(self, line: float, t_lo: float, t_hi: float, w: float) -> Proven | None:
        """The lemmas on D = [t_lo, t_hi] x [-w, w] in (τ, ν) about p + q = ``line``: the
        branch lemma (one root where F = G = 0 on the line), else the regular one (F ≠ 0 on D:
        the roots in D are G's zeros along the line, none or one)."""
        c2 = arb(line) / 2
        tau, nu = arb(t_lo).union(arb(t_hi)), arb(-w).union(arb(w))
        pp, qq = c2 + tau + nu, c2 - tau + nu
        p_lo, p_hi, q_lo, q_hi = _lower(pp), _upper(pp), _lower(qq), _upper(qq)
        got = self._regular(line, t_lo, t_hi, w, (p_lo, p_hi, q_lo, q_hi))
        if got is not None:
            return got
        if math.floor(p_lo) != math.ceil(p_hi) - 1 or math.floor(q_lo) != math.ceil(q_hi) - 1:
            return None  # D crosses a knot: r‴ jumps there
        f1, g = self._fields(p_lo, p_hi, q_lo, q_hi)
        g_tau = g.c[(1, 0)]
        if g_tau.contains(0):  # (a)
            return None
        det = f1.c[(1, 1)] * g.c[(0, 2)] - f1.c[(0, 3)] * g_tau
        if det.contains(0):  # (c)
            return None
        # (b): F = f1_ν changes sign between the ends of L ∩ D, p = C/2 + τ
        a, b = _lower(c2 + t_lo), _upper(c2 + t_hi)
        sa, sb = self._f_sign(line, a), self._f_sign(line, b)
        if sa == 0 or sb == 0 or sa == sb:
            return None
        return Proven(line, t_lo, t_hi, w, *_narrow(lambda p: self._f_sign(line, p), a, b, sa))

    def _regular(self, line: float, t_lo: float, t_hi: float, w: float, bound: Box) -> Proven | None:
        """The regular lemma: 0 ∉ ∂f1/∂ν over D (f1 is C¹, so its enclosure across knots is
        the hull of the spans'), hence f1 = ν F ≠ 0 off the line and the roots in D are the
        zeros of G along the line p -> (p, C - p); none, or one (:meth:`_line_zero`)."""
        d1, _ = self._duals(*bound)
        if (d1.da() + d1.db()).contains(0):
            return None
        c2 = arb(line) / 2
        got = self._line_zero(line, _lower(c2 + t_lo), _upper(c2 + t_hi))
        if got is None:
            return None
        return Proven(line, t_lo, t_hi, w, *got) if got else Proven(line, t_lo, t_hi, w, None, None)

    def _line_zero(self, line: float, a0: float, b0: float) -> tuple[float, float] | tuple[()] | None:
        """The zeros of G(p, C - p) on [a0, b0]: () for none, (a, b) for exactly one (in
        [a, b], at most NARROW wide), None when undecided. G is continuous, and a polynomial
        between knots; on the line p is a knot exactly when q is (C whole), so the pieces
        are split at whole p and each is then one cell: a piece is settled when 0 ∉ G on it
        (its sign) or 0 ∉ dG/dp on it (its direction), else bisected. Adjacent pieces of one
        direction make a run where G is strictly monotone; a run holds a zero exactly when
        G has opposite signs at its ends."""
        cuts = [a0] + [float(k) for k in range(math.floor(a0) + 1, math.ceil(b0))] + [b0]
        stack = [(cuts[i], cuts[i + 1]) for i in range(len(cuts) - 2, -1, -1)]
        pieces: list[tuple[float, float, str, int]] = []  # (a, b, "sign" | "dir", ±1)
        while stack:
            a, b = stack.pop()
            if len(pieces) + len(stack) > LINE_STEPS:
                return None
            q = arb(line) - arb(a).union(arb(b))
            _, g = self._duals(a, b, _lower(q), _upper(q))
            slope = g.da() - g.db()  # dG/dp along the line (q = C - p)
            if not g.v.contains(0):
                pieces.append((a, b, "sign", 1 if g.v > 0 else -1))
            elif not slope.contains(0):
                pieces.append((a, b, "dir", 1 if slope > 0 else -1))
            elif b - a <= LINE_WIDTH:
                return None
            else:
                m = 0.5 * (a + b)
                stack += [(m, b), (a, m)]
        pieces.sort()
        runs: list[list[float]] = []  # [a, b, direction]
        for i, (a, b, kind, sg) in enumerate(pieces):
            if kind != "dir":
                continue
            if runs and runs[-1][1] == a and runs[-1][2] == sg and pieces[i - 1][2] == "dir":
                runs[-1][1] = b
            else:
                runs.append([a, b, sg])
        zeros = []
        for a, b, _ in runs:
            sa, sb = self._end_sign(line, a, pieces), self._end_sign(line, b, pieces)
            if sa == 0 or sb == 0:
                return None
            if sa != sb:
                zeros.append((a, b, sa))
        if not zeros:
            return ()
        if len(zeros) > 1:
            return None
        a, b, sa = zeros[0]
        return _narrow(lambda p: self._g_sign(line, p), a, b, sa)

    def _end_sign(self, line: float, p: float, pieces: list[tuple[float, float, str, int]]) -> int:
        """The sign of G at a run's end p: at the point, else that of a piece of known sign
        that ends there."""
        s = self._g_sign(line, p)
        if s == 0:
            s = next((sg for a, b, kind, sg in pieces if kind == "sign" and p in (a, b)), 0)
        return s

    def _duals(self, p_lo: float, p_hi: float, q_lo: float, q_hi: float) -> tuple[Any, Any]:
        j1 = dual_jets(self.balls.jets(p_lo, p_hi, 3), True)
        j2 = dual_jets(self.balls.jets(q_lo, q_hi, 3), False)
        return system("2s", j1, j2)

    def _g_sign(self, line: float, p: float) -> int:
        """The sign of G at the line point (p, line - p) (0: not decided)."""
        q = arb(line) - p
        g = system("2s", self.balls.jets(p, p, 2), self.balls.jets(_lower(q), _upper(q), 2))[1]
        return 1 if g > 0 else (-1 if g < 0 else 0)

    def _fields(self, p_lo: float, p_hi: float, q_lo: float, q_hi: float) -> tuple[_Taylor, _Taylor]:
        j1 = _finger(self.balls.jets(p_lo, p_hi, 2 + DEG), 1)
        j2 = _finger(self.balls.jets(q_lo, q_hi, 2 + DEG), -1)
        return system("2s", j1, j2)

    def _f_sign(self, line: float, p: float) -> int:
        """The sign of F = ∂f1/∂ν at the line point (p, line - p) (0: not decided)."""
        q = arb(line) - p
        f1 = self._fields(p, p, _lower(q), _upper(q))[0].c[(0, 1)]
        return 1 if f1 > 0 else (-1 if f1 < 0 else 0)


def _narrow(sign: Callable[[float], int], a: float, b: float, sa: int) -> tuple[float, float]:
    """[a, b] holding the one sign change of a function (``sign`` at a point, 0 undecided;
    ``sa`` its sign at a), bisected to NARROW spans or until the sign is undecided; the cuts
    are off-centre, so that one at the root itself (a knot point, say) is tried elsewhere."""
    while b - a > NARROW:
        for frac in (0.4142, 0.5858, 0.25):
            m = a + frac * (b - a)
            sm = sign(m)
            if sm != 0:
                break
        if sm == 0 or m in (a, b):
            break
        a, b = (m, b) if sm == sa else (a, m)
    return a, b


def _against(box: Box, reg: Proven, width: float) -> str | Leaf | None:
    """A box inside the proven region: excluded when it misses the root's segment, unique
    when it holds it, "split" when it straddles the segment's box (None, unknown, once the
    box is near the subdivision limit)."""
    from graspcore.certify.solver import Leaf

    if reg.p_lo is None:
        return "excluded"
    r = reg.root_box()
    p0, p1, q0, q1 = box
    if r[1] < p0 or r[0] > p1 or r[3] < q0 or r[2] > q1:
        return "excluded"
    if p0 <= r[0] and r[1] <= p1 and q0 <= r[2] and r[3] <= q1:
        return Leaf("2s", "unique", reg.square(), r)
    return "split" if width > SPLIT_WIDTH else None


def _lower(x: arb) -> float:
    from graspcore.certify.solver import _lower as lo

    return lo(x)


def _upper(x: arb) -> float:
    from graspcore.certify.solver import _upper as hi

    return hi(x)
