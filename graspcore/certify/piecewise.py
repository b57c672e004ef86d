"""Type 1 roots of a piecewise contour (lines, arcs, convex corners) in closed form, in ball
arithmetic (MATH.md, "Certified seeds", "Piecewise contours").

The torus is read in the piece coordinate g = m u: piece i covers g in [i, i + 1], t = g - i.
Every cell [i, i + 1] x [j, j + 1] of two pieces is solved as a whole:

- two lines: F = 0 forces w ⊥ d1 and w ⊥ d2, so w = 0 (no grasp) unless the lines are
  parallel (within PARALLEL rad); then F1 = 0 is one linear equation in (t1, t2) (F2 is a
  multiple of it) and its segment in the cell is a *family* (none when it misses the cell or
  the lines share their carrier, where w ∥ d makes w = 0);
- a line and an arc: w ⊥ d1 and w ∥ (r2 - c), so r2 = c ± R d1⊥/|d1| and r1 is the foot of
  the centre on the line (t1 exact in rationals);
- two arcs: non-concentric, e1 and e2 are ± the unit vector between the centres (4 roots at
  most); concentric (centres within CONCENTRIC of the size), F = R1 R2 sin(θ2 − θ1) (Δ1, Δ2),
  so the roots are the lines θ2 − θ1 = kπ of the cell: families (k even only if the radii
  differ);
- a convex corner C (finger 1) and a piece: (r(t) − C) · r'(t) = 0 in closed form, kept when
  the chord is strictly inside the corner's normal cone (−w · d_in > 0 > −w · d_out); two
  convex corners: the chord strictly inside both cones. On a cone's edge the grasp is the end
  root of the neighbouring piece, found in its cell.

A root whose |w|² enclosure holds 0 is the diagonal (the fingers coincide), not a grasp.
Polynomial pieces of degree >= 2 (Béziers, B-spline spans of a path) are not solved in closed
form: their cells are reported unknown.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np
from flint import arb, ctx, fmpq

from graspcore import pieces as _pieces
from graspcore.contour import Contour

V = Any  # a 2-vector of balls or of exact rationals

PARALLEL = 1e-9  # rad: lines this close to parallel carry a family (as graspcore.families)
CONCENTRIC = 1e-9  # of the size: arcs whose centres are this close are concentric
PRECISIONS = (53, 212, 848)  # bits: corner systems are retried at these until decided
MERGE = 1e-9  # spans: roots (and family ends) this close in g are one root


def _q(x: float) -> fmpq:
    f = Fraction(float(x))
    return fmpq(f.numerator, f.denominator)


@dataclass(frozen=True)
class Piece:
    """One piece as exact data: a line r = p + t d (fmpq), an arc c + R e(θ0 + t Δ), or a
    curved polynomial (``kind == "poly"``, not solved in closed form)."""

    kind: str  # "line", "arc", "poly"
    p: tuple[fmpq, fmpq] = field(default_factory=lambda: (fmpq(0), fmpq(0)))
    d: tuple[fmpq, fmpq] = field(default_factory=lambda: (fmpq(0), fmpq(0)))
    c: tuple[fmpq, fmpq] = field(default_factory=lambda: (fmpq(0), fmpq(0)))
    r: fmpq = field(default_factory=lambda: fmpq(0))
    th0: float = 0.0
    dth: float = 0.0

    def point(self, t: arb) -> V:
        if self.kind == "line":
            return (arb(self.p[0]) + t * arb(self.d[0]), arb(self.p[1]) + t * arb(self.d[1]))
        th = arb(self.th0) + t * arb(self.dth)
        return (arb(self.c[0]) + arb(self.r) * th.cos(), arb(self.c[1]) + arb(self.r) * th.sin())

    def tangent(self, t: arb) -> V:
        if self.kind == "line":
            return (arb(self.d[0]), arb(self.d[1]))
        th = arb(self.th0) + t * arb(self.dth)
        k = arb(self.r) * arb(self.dth)
        return (-k * th.sin(), k * th.cos())


def read_pieces(contour: Contour) -> list[Piece]:
    """The contour's piece table as :class:`Piece` rows (its floats taken as exact)."""
    tab = np.asarray(contour.pieces)
    nc = _pieces.poly_terms(tab)
    out = []
    for row in tab:
        if row[_pieces.KIND] == _pieces.PieceKind.ARC:
            out.append(
                Piece(
                    "arc",
                    c=(_q(row[_pieces.ARC_CX]), _q(row[_pieces.ARC_CY])),
                    r=_q(row[_pieces.ARC_R]),
                    th0=float(row[_pieces.ARC_THETA0]),
                    dth=float(row[_pieces.ARC_DTHETA]),
                )
            )
            continue
        xs, ys = row[1 : 1 + nc], row[1 + nc : 1 + 2 * nc]
        if np.any(xs[2:] != 0) or np.any(ys[2:] != 0):
            out.append(Piece("poly"))
        else:
            out.append(Piece("line", p=(_q(xs[0]), _q(ys[0])), d=(_q(xs[1]), _q(ys[1]))))
    return out


@dataclass(frozen=True)
class Root:
    """A type 1 root at (g1, g2) (balls; g1 or g2 an exact integer at a corner)."""

    g1: arb
    g2: arb
    corner: tuple[bool, bool] = (False, False)


@dataclass(frozen=True)
class Fam:
    """A family: the segment of g from ``a`` to ``b`` (pairs of balls) in cell (i, j)."""

    cell: tuple[int, int]
    kind: str  # "edges" or "arcs"
    a: V
    b: V


@dataclass(frozen=True)
class Open:
    """A cell or a corner system left unknown, with its reason (g box as floats)."""

    box: tuple[float, float, float, float]
    reason: str


@dataclass
class Result:
    roots: list[Root]
    families: list[Fam]
    unknown: list[Open]
    leaves: int = 0
    excluded: int = 0


def _dot(a: V, b: V) -> arb:
    return a[0] * b[0] + a[1] * b[1]


def _sub(a: V, b: V) -> V:
    return (a[0] - b[0], a[1] - b[1])


def _in01(t: arb) -> bool:
    """t may lie in [0, 1] (the ball meets it)."""
    return bool(t.overlaps(arb(0).union(arb(1))))


def _apart(w: V) -> bool:
    """|w| > 0 provably (else the fingers may coincide: the diagonal)."""
    return bool(_dot(w, w) > 0)


def _shifts(base: arb, period: arb) -> list[arb]:
    """base + k period for every integer k with the value possibly in [0, 1]."""
    b, p = float(base.mid()), float(period.mid())
    out = []
    for k in range(math.floor(-b / p) - 1, math.ceil((1 - b) / p) + 2) if p > 0 else ():
        t = base + k * period
        if _in01(t):
            out.append(t)
    return out


def _arc_t(pc: Piece, theta: arb) -> list[arb]:
    """Local t of the arc ``pc`` at angle theta (mod 2π), every copy in [0, 1]."""
    dth = arb(pc.dth)
    base = (theta - arb(pc.th0)) / dth
    return _shifts(base, abs(2 * arb.pi() / dth))


def _atan2(v: V) -> arb:
    return arb.atan2(v[1], v[0])


class Pieces:
    """Closed-form type 1 roots of a contour of lines, arcs and convex corners."""

    def __init__(self, contour: Contour) -> None:
        self.contour = contour
        self.m = contour.n_pieces
        self.size = float(contour.size)
        self.p = read_pieces(contour)
        self.balls = PieceBalls(contour)
        cs = contour.corners
        self.corners = [int(i) for i, a in zip(cs.index, cs.angle, strict=True) if a > 0]  # convex only

    # --- corners -----------------------------------------------------------------------
    def corner_frame(self, j: int) -> tuple | None:
        """(C, d_in, d_out) at the start of piece j, or None if a neighbour is polynomial;
        exact rationals (fmpq) between two lines, else balls."""
        a, b = self.p[(j - 1) % self.m], self.p[j]
        if a.kind == "line" and b.kind == "line":
            return b.p, a.d, b.d
        if a.kind == "poly" or b.kind == "poly":  # the pieces' own power form at t = 0 and 1
            pb = PieceBalls.on(self.balls, j % self.m, 0.0, 0.0, 1)
            pa = PieceBalls.on(self.balls, (j - 1) % self.m, 1.0, 1.0, 1)
            return (pb[0][0], pb[0][1]), (pa[1][0], pa[1][1]), (pb[1][0], pb[1][1])
        return b.point(arb(0)), a.tangent(arb(1)), b.tangent(arb(0))

    # --- cells -------------------------------------------------------------------------
    def solve(self) -> Result:
        res = Result([], [], [])
        m = self.m
        for i in range(m):
            for j in range(m):
                res.leaves += 1
                a, b = self.p[i], self.p[j]
                if a.kind == "poly" or b.kind == "poly":
                    res.leaves -= 1
                    self._poly_cell(i, j, res)
                    continue
                got = self._cell(i, j, a, b, res)
                if not got:
                    res.excluded += 1
        frames = {j: self.corner_frame(j) for j in self.corners}
        for j in self.corners:
            fr = frames[j]
            for k in range(m):
                res.leaves += 1
                if self.p[k].kind == "poly":
                    if not self._precise(lambda r, j=j, k=k: self._corner_poly(j, self.corner_frame(j), k, r), res):
                        res.excluded += 1
                    continue
                if not self._precise(lambda r, j=j, k=k: self._corner_piece(j, self.corner_frame(j), k, r), res):
                    res.excluded += 1
            for k in self.corners:
                if k == j:
                    continue
                res.leaves += 1
                fk = frames[k]
                if fr is None or fk is None:
                    res.unknown.append(
                        Open((float(j), float(j), float(k), float(k)), "a corner next to a polynomial piece")
                    )
                    continue
                if not self._precise(
                    lambda r, j=j, k=k: self._corner_corner(j, self.corner_frame(j), k, self.corner_frame(k), r), res
                ):
                    res.excluded += 1
        # a family of one point (segments that only touch) is a root; it is then merged into
        # the family it ends, if any
        point = [f for f in res.families if _length(f) <= MERGE]
        res.families = [f for f in res.families if _length(f) > MERGE]
        res.roots += [Root(f.a[0].union(f.b[0]), f.a[1].union(f.b[1])) for f in point]
        res.roots = _merge(res.roots, res.families, m)
        return res

    def _poly_cell(self, i: int, j: int, res: Result) -> None:
        """A cell with a curved polynomial piece: branch and prune (graspcore.certify.solver)
        on the pieces' own jets, started on the cell."""
        from graspcore.certify.solver import Solver, Tally

        tally = Tally()
        solver = Solver(self.balls)
        leaves = [lf for box in cell_boxes(i, j) for lf in solver.solve("1", tally, start=box)]
        for lf in leaves:
            if lf.status == "unique":
                nb = lf.narrow
                res.roots.append(Root(arb(nb[0]).union(arb(nb[1])), arb(nb[2]).union(arb(nb[3]))))
            else:
                res.unknown.append(Open(lf.box, lf.reason))
        res.leaves += tally.leaves
        res.excluded += tally.excluded

    def _corner_poly(self, j: int, fr: Any, k: int, res: Result) -> bool:
        """Corner j (finger 1) and the polynomial piece k: the roots of f(t) = (r(t) − C) · r'(t)
        by 1-D branch and prune (natural enclosure; Krawczyk with f' = |r'|² + (r − C) · r''),
        each kept when the chord is strictly inside the cone."""
        c = tuple(arb(x) for x in fr[0])
        d_in, d_out = tuple(arb(x) for x in fr[1]), tuple(arb(x) for x in fr[2])

        def ev(a: float, b: float) -> tuple[arb, arb, V]:
            r, d, e = PieceBalls.on(self.balls, k, a, b, 2)
            w = (r[0] - c[0], r[1] - c[1])
            return w[0] * d[0] + w[1] * d[1], d[0] * d[0] + d[1] * d[1] + w[0] * e[0] + w[1] * e[1], w

        stack, found = [(0.0, 1.0)], False
        while stack:
            a, b = stack.pop()
            f, df, w = ev(a, b)
            if not f.contains(0) or self._cone(w, d_in, d_out, True) is False:
                continue
            if k in (j % self.m, (j - 1) % self.m):
                # the corner's own piece: r(t) − C = ±|t − t_C| W, W in the hull of r' between,
                # so f = 0 only at t_C (the fingers coincide) where W · r' > 0
                lo, hi = (0.0, b) if k == j % self.m else (a, 1.0)
                big_w = PieceBalls.on(self.balls, k, lo, hi, 1)[1]
                d = PieceBalls.on(self.balls, k, a, b, 1)[1]
                if bool(big_w[0] * d[0] + big_w[1] * d[1] > 0):
                    continue
            mid = 0.5 * (a + b)
            fm, _, _ = ev(mid, mid)
            y = 1.0 / float(df.mid()) if float(df.mid()) != 0.0 else 0.0
            x = arb(a).union(arb(b))
            kk = arb(mid) - y * fm + (1 - y * df) * (x - arb(mid))
            if y != 0.0 and not kk.overlaps(x):
                continue
            if y != 0.0 and x.contains_interior(kk):
                t = kk
                lo, hi = max(a, float(t.lower())), min(b, float(t.upper()))
                for _ in range(60):  # narrow: each K(T) ∩ T holds the root
                    if hi - lo < 1e-15:
                        break
                    t0 = 0.5 * (lo + hi)
                    f0, _, _ = ev(t0, t0)
                    _, d1, _ = ev(lo, hi)
                    nt = arb(t0) - y * f0 + (1 - y * d1) * (arb(lo).union(arb(hi)) - arb(t0))
                    nlo, nhi = max(lo, float(nt.lower())), min(hi, float(nt.upper()))
                    if nhi - nlo >= 0.5 * (hi - lo):
                        break  # no longer shrinking
                    lo, hi = nlo, nhi
                t = arb(lo).union(arb(hi))
                _, _, wt = ev(float(t.lower()), float(t.upper()))
                inside = self._cone(wt, d_in, d_out, True)
                if inside is None:
                    res.unknown.append(Open((float(j), float(j), k + a, k + b), "on a corner's cone edge"))
                    found = True
                elif inside and _apart(wt):
                    found = True
                    self._add(res, j, arb(0), k, t, (True, False))
                    self._add(res, k, t, j, arb(0), (False, True))
                continue
            if b - a < 2.0**-40:
                res.unknown.append(Open((float(j), float(j), k + a, k + b), "not resolved at the subdivision limit"))
                found = True
                continue
            stack += [(a, mid), (mid, b)]
        return found

    def _add(self, res: Result, i: int, t1: arb, j: int, t2: arb, corner: tuple[bool, bool] = (False, False)) -> None:
        res.roots.append(Root(i + t1, j + t2, corner))

    def _cell(self, i: int, j: int, a: Piece, b: Piece, res: Result) -> bool:
        if a.kind == "line" and b.kind == "line":
            return self._line_line(i, j, a, b, res)
        if a.kind == "line":
            return self._line_arc(i, j, a, b, res, swap=False)
        if b.kind == "line":
            return self._line_arc(j, i, b, a, res, swap=True)
        return self._arc_arc(i, j, a, b, res)

    def _line_line(self, i: int, j: int, a: Piece, b: Piece, res: Result) -> bool:
        d1, d2 = a.d, b.d
        cr = d1[0] * d2[1] - d1[1] * d2[0]
        n1, n2 = d1[0] ** 2 + d1[1] ** 2, d2[0] ** 2 + d2[1] ** 2
        if cr * cr > _q(PARALLEL) ** 2 * n1 * n2:
            return False  # w ⊥ d1, d2 independent: w = 0
        dp = (b.p[0] - a.p[0], b.p[1] - a.p[1])
        h = dp[0] * d1[1] - dp[1] * d1[0]  # |d1| × the distance between the carriers
        if h * h <= _q(CONCENTRIC * self.size) ** 2 * n1:
            return False  # one carrier: w ∥ d1, so F1 = 0 forces w = 0
        # F1 = dp·d1 + t2 (d2·d1) − t1 |d1|² = 0: t1 = (bb + c t2) / n1
        bb = dp[0] * d1[0] + dp[1] * d1[1]
        c = d1[0] * d2[0] + d1[1] * d2[1]
        lo, hi = (-bb / c, (n1 - bb) / c) if c > 0 else ((n1 - bb) / c, -bb / c)
        lo, hi = max(lo, fmpq(0)), min(hi, fmpq(1))
        if lo > hi:
            return False
        ends = [((bb + c * t2) / n1, t2) for t2 in (lo, hi)]
        res.families.append(
            Fam((i, j), "edges", (i + arb(ends[0][0]), j + arb(ends[0][1])), (i + arb(ends[1][0]), j + arb(ends[1][1])))
        )
        return True

    def _line_arc(self, i: int, j: int, a: Piece, b: Piece, res: Result, swap: bool) -> bool:
        """Line ``a`` (piece i) and arc ``b`` (piece j); ``swap``: the arc is finger 1."""
        d = a.d
        n1 = d[0] ** 2 + d[1] ** 2
        t1 = ((b.c[0] - a.p[0]) * d[0] + (b.c[1] - a.p[1]) * d[1]) / n1  # the centre's foot
        if t1 < 0 or t1 > 1:
            return False
        nrm = (arb(-d[1]), arb(d[0]))
        found = False
        foot = a.point(arb(t1))
        for sgn in (1, -1):
            th = _atan2((sgn * nrm[0], sgn * nrm[1]))
            for t2 in _arc_t(b, th):
                if not _apart(_sub(b.point(t2), foot)):
                    continue
                found = True
                if swap:
                    self._add(res, j, t2, i, arb(t1))
                else:
                    self._add(res, i, arb(t1), j, t2)
        return found

    def _arc_arc(self, i: int, j: int, a: Piece, b: Piece, res: Result) -> bool:
        dc = (b.c[0] - a.c[0], b.c[1] - a.c[1])
        if float(dc[0]) ** 2 + float(dc[1]) ** 2 <= (CONCENTRIC * self.size) ** 2:
            return self._concentric(i, j, a, b, res)
        th = _atan2((arb(dc[0]), arb(dc[1])))
        found = False
        for s1 in (0, 1):
            for t1 in _arc_t(a, th + s1 * arb.pi()):
                for s2 in (0, 1):
                    for t2 in _arc_t(b, th + s2 * arb.pi()):
                        if _apart(_sub(b.point(t2), a.point(t1))):
                            found = True
                            self._add(res, i, t1, j, t2)
        return found

    def _concentric(self, i: int, j: int, a: Piece, b: Piece, res: Result) -> bool:
        same_r = abs(float(a.r) - float(b.r)) <= CONCENTRIC * self.size
        d1, d2 = arb(a.dth), arb(b.dth)
        found = False
        pi = arb.pi()
        # θ0b + t2 Δ2 − θ0a − t1 Δ1 = k π: t1 = (θ0b − θ0a − k π + t2 Δ2) / Δ1
        base = arb(b.th0) - arb(a.th0)
        kmax = math.ceil((abs(a.dth) + abs(b.dth) + abs(b.th0 - a.th0)) / math.pi) + 1
        for k in range(-kmax, kmax + 1):
            if k % 2 == 0 and same_r:
                continue  # the same circle, same side: w = 0
            # t2 range where t1 is in [0, 1], intersected with [0, 1]
            e0 = (-(base - k * pi)) / d2  # t2 where t1 = 0
            e1 = (d1 - (base - k * pi)) / d2  # t2 where t1 = 1
            lo, hi = _max(arb(0), _min(e0, e1)), _min(arb(1), _max(e0, e1))
            if bool(lo > hi):
                continue
            ends = [((base - k * pi + t2 * d2) / d1, t2) for t2 in (lo, hi)]
            res.families.append(Fam((i, j), "arcs", (i + ends[0][0], j + ends[0][1]), (i + ends[1][0], j + ends[1][1])))
            found = True
        return found

    def _cone(self, w: V, d_in: V, d_out: V, first: bool) -> bool | None:
        """The chord w from finger 1 strictly inside the corner's normal cone (finger 1's
        outward normal is −ŵ, finger 2's +ŵ): True, False, or None when a ball decides nothing."""
        sg = -1 if first else 1
        x, y = sg * _dot(w, d_in), sg * _dot(w, d_out)  # n · d_in > 0 > n · d_out
        if bool(x > 0) and bool(y < 0):
            return True
        if bool(x <= 0) or bool(y >= 0):
            return False
        return None

    def _precise(self, fn: Callable[[Result], bool], res: Result) -> bool:
        """Run a corner system at rising precision until no ball is undecided (a chord on a
        cone's edge to 1e-16, as where a family of concentric arcs ends at a corner: the
        floats of the table put it strictly inside or outside), keeping the last try."""
        old = ctx.prec
        part, found = Result([], [], []), False
        try:
            for prec in PRECISIONS:
                ctx.prec = prec
                part = Result([], [], [])
                found = fn(part)
                if not part.unknown:
                    break
        finally:
            ctx.prec = old
        res.roots += part.roots
        res.unknown += part.unknown
        return found

    def _corner_piece(self, j: int, fr: Any, k: int, res: Result) -> bool:
        c, d_in, d_out = fr
        pc = self.p[k]
        ts: list[arb] = []
        exact = isinstance(c[0], fmpq) and pc.kind == "line"
        if exact:  # a corner between lines and a line: decided in rationals
            tq = _dot(_sub(c, pc.p), pc.d) / _dot(pc.d, pc.d)
            if tq < 0 or tq > 1:
                return False
            w = (pc.p[0] + tq * pc.d[0] - c[0], pc.p[1] + tq * pc.d[1] - c[1])
            if _dot(w, w) == 0 or not self._cone(w, d_in, d_out, True):
                return False
            self._add(res, j, arb(0), k, arb(tq), (True, False))
            self._add(res, k, arb(tq), j, arb(0), (False, True))
            return True
        if self._on_edge(j, pc):
            return False
        c = tuple(arb(x) for x in c)
        d_in, d_out = tuple(arb(x) for x in d_in), tuple(arb(x) for x in d_out)
        if pc.kind == "line":
            d = (arb(pc.d[0]), arb(pc.d[1]))
            t = _dot(_sub(c, (arb(pc.p[0]), arb(pc.p[1]))), d) / _dot(d, d)
            if _in01(t):
                ts.append(t)
        else:
            v = _sub(c, (arb(pc.c[0]), arb(pc.c[1])))
            if not bool(_dot(v, v) > 0):
                return False  # the corner at the centre: never on the arc's normal
            th = _atan2(v)
            ts = _arc_t(pc, th) + _arc_t(pc, th + arb.pi())
        found = False
        for t in ts:
            w = _sub(pc.point(t), c)
            if not _apart(w):
                continue
            inside = self._cone(w, d_in, d_out, True)
            if inside is None:
                res.unknown.append(
                    Open((float(j), float(j), k + float(t.lower()), k + float(t.upper())), "on a corner's cone edge")
                )
                found = True
            elif inside:
                found = True
                self._add(res, j, arb(0), k, t, (True, False))
                self._add(res, k, t, j, arb(0), (False, True))
        return found

    def _on_edge(self, j: int, pc: Piece) -> bool:
        """Every chord from corner j normal to ``pc`` lies on an edge of the corner's cone, by
        an identity the balls cannot see: a neighbour line parallel to the line ``pc`` (the
        chord ⊥ both), or a neighbour arc concentric with the arc ``pc`` (the chord radial to
        both). Such a chord is the end root of that neighbour's cell (a family's end)."""
        for nb in (self.p[(j - 1) % self.m], self.p[j]):
            if nb.kind == pc.kind == "line" and nb.d[0] * pc.d[1] - nb.d[1] * pc.d[0] == 0:
                return True
            if nb.kind == pc.kind == "arc" and nb.c == pc.c:
                return True
        return False

    def _corner_corner(self, j: int, fj: Any, k: int, fk: Any, res: Result) -> bool:
        if not (isinstance(fj[0][0], fmpq) and isinstance(fk[0][0], fmpq)):
            fj = tuple(tuple(arb(x) for x in v) for v in fj)
            fk = tuple(tuple(arb(x) for x in v) for v in fk)
        w = _sub(fk[0], fj[0])
        if not _apart(w):
            return False
        a, b = self._cone(w, fj[1], fj[2], True), self._cone(w, fk[1], fk[2], False)
        if a is False or b is False:
            return False
        if a is None or b is None:
            res.unknown.append(Open((float(j), float(j), float(k), float(k)), "on a corner's cone edge"))
            return True
        self._add(res, j, arb(0), k, arb(0), (True, True))
        return True


def _length(f: Fam) -> float:
    return max(abs(float(f.a[0].mid()) - float(f.b[0].mid())), abs(float(f.a[1].mid()) - float(f.b[1].mid())))


def _min(x: arb, y: arb) -> arb:
    if bool(x <= y):
        return x
    if bool(y <= x):
        return y
    return arb(min(float(x.lower()), float(y.lower()))).union(arb(min(float(x.upper()), float(y.upper()))))


def _max(x: arb, y: arb) -> arb:
    return -_min(-x, -y)


def _wrapped(x: float, n: float) -> float:
    return x - n * math.floor(x / n)


def _near(a: float, b: float, n: float, tol: float) -> bool:
    d = abs(_wrapped(a - b + 0.5 * n, n) - 0.5 * n)
    return d <= tol


def _on_family(r: Root, f: Fam, m: int, tol: float = MERGE) -> bool:
    """The root lies on the family's segment (within ``tol`` spans, on the torus)."""
    p = (float(r.g1.mid()), float(r.g2.mid()))
    a = (float(f.a[0].mid()), float(f.a[1].mid()))
    ab = (float(f.b[0].mid()) - a[0], float(f.b[1].mid()) - a[1])
    den = ab[0] * ab[0] + ab[1] * ab[1]
    for sp in (-m, 0, m):
        for sq in (-m, 0, m):
            q = (p[0] + sp - a[0], p[1] + sq - a[1])
            lam = 0.0 if den == 0 else min(max((q[0] * ab[0] + q[1] * ab[1]) / den, 0.0), 1.0)
            if max(abs(lam * ab[0] - q[0]), abs(lam * ab[1] - q[1])) <= tol:
                return True
    return False


def _merge(roots: list[Root], families: list[Fam], m: int) -> list[Root]:
    """One root per point of the torus (a root at a joint is found in both cells), none on a
    family (a family's end is found again in the neighbouring cells)."""
    by_cell: dict[tuple[int, int], list[Fam]] = {}
    for f in families:
        by_cell.setdefault(f.cell, []).append(f)
    out: dict[tuple[int, int], Root] = {}
    for r in roots:
        g1, g2 = _wrapped(float(r.g1.mid()), m), _wrapped(float(r.g2.mid()), m)
        i, j = int(g1) % m, int(g2) % m
        near = [f for di in (-1, 0, 1) for dj in (-1, 0, 1) for f in by_cell.get(((i + di) % m, (j + dj) % m), ())]
        if any(_on_family(r, f, m) for f in near):
            continue
        # keys near the seam: g just below m is read as just below 0
        h1, h2 = (g1 - m if g1 > m - 2 * MERGE else g1), (g2 - m if g2 > m - 2 * MERGE else g2)
        key = (math.floor(h1 / (4 * MERGE)), math.floor(h2 / (4 * MERGE)))
        hit = None
        for dk in ((0, 0), (1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, -1), (1, -1), (-1, 1)):
            o = out.get((key[0] + dk[0], key[1] + dk[1]))
            if o is not None and _near(g1, float(o.g1.mid()), m, MERGE) and _near(g2, float(o.g2.mid()), m, MERGE):
                hit = (key[0] + dk[0], key[1] + dk[1])
                break
        if hit is None:
            out[key] = r
        elif sum(r.corner) > sum(out[hit].corner):
            out[hit] = r
    return list(out.values())


def cell_boxes(i: int, j: int) -> list[tuple[float, float, float, float]]:
    """Cell (i, j) cut at 1/π of each piece, so that no dyadic bisection point falls on the
    middle of a piece, where the roots of symmetric pieces lie (as the torus' seam)."""
    from graspcore.certify.solver import SEAM

    xs, ys = (float(i), i + SEAM, float(i + 1)), (float(j), j + SEAM, float(j + 1))
    return [(xs[a], xs[a + 1], ys[b], ys[b + 1]) for a in (0, 1) for b in (0, 1)]


class PieceBalls:
    """Jets r, r′, r″, r‴ of a piece table over g intervals (the solver's ``balls``):
    lines and polynomials by Horner in the t ball, arcs by c + R e(θ0 + t Δ). Over a range
    that crosses a corner, r″ and r‴ are unbounded (the tangent jumps there: no Taylor
    remainder holds), so the type 2 diagonal lemma never reaches across a corner."""

    def __init__(self, contour: Contour) -> None:
        self.tab = np.asarray(contour.pieces)
        self.n = self.tab.shape[0]
        self.nc = _pieces.poly_terms(self.tab)
        self.corner = {int(i) for i in contour.corners.index}

    def jets(self, lo: float, hi: float, order: int) -> list[tuple[arb, arb]]:
        out: list[list[arb]] | None = None
        j = math.floor(lo)
        crossed = False
        while True:
            a, b = max(lo, float(j)), min(hi, float(j + 1))
            if a > b:
                break
            part = self._on(j % self.n, a - j, b - j, order)
            out = part if out is None else [[out[o][c].union(part[o][c]) for c in range(2)] for o in range(order + 1)]
            if b >= hi:
                break
            j += 1
            crossed |= (j % self.n) in self.corner
        assert out is not None
        if crossed:
            big = arb(0, math.inf)
            out = [o if k < 2 else [big, big] for k, o in enumerate(out)]
        return [(v[0], v[1]) for v in out]

    def on(self, i: int, ta: float, tb: float, order: int) -> list[list[arb]]:
        """Jets of piece i on local t in [ta, tb] (the piece's own formula)."""
        return self._on(i, ta, tb, order)

    def _on(self, i: int, ta: float, tb: float, order: int) -> list[list[arb]]:
        row = self.tab[i]
        t = arb(ta) if ta == tb else arb(ta).union(arb(tb))
        if row[_pieces.KIND] == _pieces.PieceKind.ARC:
            c = (arb(float(row[_pieces.ARC_CX])), arb(float(row[_pieces.ARC_CY])))
            rad, dth = arb(float(row[_pieces.ARC_R])), arb(float(row[_pieces.ARC_DTHETA]))
            th = arb(float(row[_pieces.ARC_THETA0])) + t * dth
            co, si = th.cos(), th.sin()
            res = [[c[0] + rad * co, c[1] + rad * si]]
            k = rad
            cur = (co, si)
            for _ in range(order):  # d/dt (cos, sin) = Δ (-sin, cos): each order turns by 90°
                k = k * dth
                cur = (-cur[1], cur[0])
                res.append([k * cur[0], k * cur[1]])
            return res
        res = []
        for col in (1, 1 + self.nc):
            cur = [arb(float(x)) for x in row[col : col + self.nc]]
            vals = []
            for _ in range(order + 1):
                acc = arb(0)
                for x in reversed(cur):
                    acc = acc * t + x
                vals.append(acc)
                cur = [cur[e] * e for e in range(1, len(cur))] or [arb(0)]
            res.append(vals)
        return [[res[0][o], res[1][o]] for o in range(order + 1)]
