"""The independent check of a piecewise contour's type 1 certificate (MATH.md, "Certified
seeds", "Verifier"): its own evaluator of the piece table (power-basis Horner for lines,
c + R e(θ) for arcs), at 128 bits, sharing no code with :mod:`graspcore.certify.piecewise`
(which solves in closed form; this re-proves each listed box by ball tests).

- a unique box away from corners: the Krawczyk test on the box (mapped to g = m u and
  widened by 0.5e-13 L) proves one root, inside the box shrunk by as much;
- a corner box: the corner is a convex joint (its tangents' cross > 0), the partner's 1-D
  Krawczyk test on (r(t) − C) · r'(t) proves one root in the box, and the chord is strictly
  inside the corner's normal cone there (and inside the partner corner's, corner to corner);
- a family box: the two pieces are parallel lines (within 1e-9 rad) or concentric arcs
  (centres within 1e-9 of the size), both ends of the extent are roots (|F| within rounding)
  and each end is on the cell's edge (the family spans its cell: none is cut short);
- every box: at most 1e-9 L wide (unique), and it holds the seed it names.

Then it re-covers the type 1 cells by its own branch and prune (:func:`_cover`), except the
corner systems and the cells of parallel lines or concentric arcs: those are decided by a
function affine in (t1, t2) at the cell's corners (:func:`_family_cell`): no root, or a
segment of roots through the cell (then a family box must list it), or roots on its edge only
(a listed box must touch the cell); arcs whose centres differ within the tolerance are left to
their closed form.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from flint import arb, fmpq

from graspcore.contour import Contour

NARROW = 1e-9
MARGIN = 0.5e-13


def _a(x: float) -> arb:
    return arb(fmpq(*float(x).as_integer_ratio()))


class PieceCheck:
    def __init__(self, data: dict[str, Any]) -> None:
        tab = np.asarray(data["contour"]["pieces"], dtype=np.float64)
        self.tab = tab
        self.m = tab.shape[0]
        self.nc = (tab.shape[1] - 2) // 2
        self.contour = Contour.from_pieces(tab)
        self.big_l = self.contour.perimeter
        self.size = float(self.contour.size)
        self.seeds = data.get("seeds", [])

    # --- evaluation --------------------------------------------------------------------
    def jet(self, i: int, t: arb) -> tuple[tuple[arb, arb], tuple[arb, arb], tuple[arb, arb]]:
        """r, r', r'' of piece i at local t (a ball; the piece's own formula beyond [0, 1])."""
        row = self.tab[i % self.m]
        if row[0] == 1:
            c = (_a(row[1]), _a(row[2]))
            rad, th = _a(row[3]), _a(row[4]) + t * _a(row[5])
            k = rad * _a(row[5])
            co, si = th.cos(), th.sin()
            return (c[0] + rad * co, c[1] + rad * si), (-k * si, k * co), (-k * _a(row[5]) * co, -k * _a(row[5]) * si)
        out = []
        for col in (1, 1 + self.nc):
            coef = [_a(x) for x in row[col : col + self.nc]]
            v = d = e = arb(0)
            for j in range(self.nc - 1, -1, -1):
                e = e * t + 2 * d
                d = d * t + v
                v = v * t + coef[j]
            out.append((v, d, e))
        return (out[0][0], out[1][0]), (out[0][1], out[1][1]), (out[0][2], out[1][2])

    def g_of_s(self, s: float) -> float:
        turns = math.floor(s / self.big_l)
        u = float(np.asarray(self.contour.u_of_s(np.array([s - turns * self.big_l])))[0])
        return (u + turns) * self.m

    def piece_t(self, g: float) -> tuple[int, float]:
        i = math.floor(g)
        return i % self.m, g - i

    # --- fields ------------------------------------------------------------------------
    def fields(self, p: int, tp: arb, q: int, tq: arb) -> tuple[arb, arb, list[list[arb]]]:
        (r1, d1, e1), (r2, d2, e2) = self.jet(p, tp), self.jet(q, tq)
        w = (r2[0] - r1[0], r2[1] - r1[1])
        f1 = w[0] * d1[0] + w[1] * d1[1]
        f2 = w[0] * d2[0] + w[1] * d2[1]
        # ∂F1/∂t1 = -|d1|² + w·e1, ∂F1/∂t2 = d2·d1, ∂F2/∂t1 = -d1·d2, ∂F2/∂t2 = |d2|² + w·e2
        dd = d1[0] * d2[0] + d1[1] * d2[1]
        jac = [
            [-(d1[0] * d1[0] + d1[1] * d1[1]) + w[0] * e1[0] + w[1] * e1[1], dd],
            [-dd, d2[0] * d2[0] + d2[1] * d2[1] + w[0] * e2[0] + w[1] * e2[1]],
        ]
        return f1, f2, jac

    def krawczyk2(self, box: tuple[float, float, float, float]) -> bool:
        """One root of type 1 in box (g, one piece each way), K(X) inside X's interior."""
        p0, p1, q0, q1 = box
        bp, bq = math.floor(0.5 * (p0 + p1)), math.floor(0.5 * (q0 + q1))
        return self.krawczyk_local(bp % self.m, bq % self.m, (p0 - bp, p1 - bp, q0 - bq, q1 - bq))

    def krawczyk_local(self, p: int, q: int, box: tuple[float, float, float, float]) -> bool:
        """The Krawczyk test on pieces p, q over local t box (their formulas, past [0, 1] too)."""
        xp, xq = _a(box[0]).union(_a(box[1])), _a(box[2]).union(_a(box[3]))
        mp, mq = _a(0.5 * (box[0] + box[1])), _a(0.5 * (box[2] + box[3]))
        _, _, jac = self.fields(p, xp, q, xq)
        f1, f2, jm = self.fields(p, mp, q, mq)  # Y: the float inverse of J at the middle
        a, b, c, d = (float(x.mid()) for x in (jm[0][0], jm[0][1], jm[1][0], jm[1][1]))
        det = a * d - b * c
        if not det or not math.isfinite(det):
            return False
        y = [[_a(d / det), _a(-b / det)], [_a(-c / det), _a(a / det)]]
        dp, dq = xp - mp, xq - mq
        ks = []
        for i in range(2):
            e0 = (1 if i == 0 else 0) - (y[i][0] * jac[0][0] + y[i][1] * jac[1][0])
            e1 = (1 if i == 1 else 0) - (y[i][0] * jac[0][1] + y[i][1] * jac[1][1])
            ks.append((mp if i == 0 else mq) - (y[i][0] * f1 + y[i][1] * f2) + e0 * dp + e1 * dq)
        return bool(xp.contains_interior(ks[0]) and xq.contains_interior(ks[1]))

    # --- the cover of the type 1 cells ---------------------------------------------------
    def zone(self, p: int, q: int, t1: float, t2: float) -> tuple[float, float, float, float] | None:
        """The largest square about (t1, t2) (local, cell p, q) that Krawczyk proves holds one root."""
        for h in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8):
            z = (t1 - h, t1 + h, t2 - h, t2 + h)
            if self.krawczyk_local(p, q, z):
                return z
        return None

    def settled(self, p: int, q: int, box: tuple[float, float, float, float], zones: list[Any]) -> bool:
        a0, a1, b0, b1 = box
        for z in zones:
            if z[0] <= a0 and a1 <= z[1] and z[2] <= b0 and b1 <= z[3]:
                return True
        xp, xq = _a(a0).union(_a(a1)), _a(b0).union(_a(b1))
        f1, f2, jac = self.fields(p, xp, q, xq)
        if not (f1.contains(0) and f2.contains(0)):
            return True
        mp, mq = _a(0.5 * (a0 + a1)), _a(0.5 * (b0 + b1))
        g1, g2, _ = self.fields(p, mp, q, mq)
        dp, dq = xp - mp, xq - mq
        if not (g1 + jac[0][0] * dp + jac[0][1] * dq).contains(0) or not (
            g2 + jac[1][0] * dp + jac[1][1] * dq
        ).contains(0):
            return True
        d1, d2 = self.jet(p, xp)[1], self.jet(q, xq)[1]
        if p == q:  # w = (t2 - t1) W, W in the hull of r' between: F1 = 0 only at t1 = t2
            big_w = self.jet(p, _a(min(a0, b0)).union(_a(max(a1, b1))))[1]
            if bool(big_w[0] * d1[0] + big_w[1] * d1[1] > 0):
                return True
        for first in (True, False):
            # the cell of a piece and the next: w = (1 - t_a) W_a + t_b W_b about the joint
            pa, pb = (p, q) if first else (q, p)
            if (pa + 1) % self.m != pb or pa == pb:
                continue
            ta = (a0, a1) if first else (b0, b1)
            tb = (b0, b1) if first else (a0, a1)
            wa = self.jet(pa, _a(ta[0]).union(_a(1.0)))[1]
            wb = self.jet(pb, _a(0.0).union(_a(tb[1])))[1]
            hull = (wa[0].union(wb[0]), wa[1].union(wb[1]))
            # one W for both stretches (a C1 joint): F1 = (Δg) W · d1 with Δg >= 0
            if bool(hull[0] * d1[0] + hull[1] * d1[1] > 0) or bool(hull[0] * d2[0] + hull[1] * d2[1] > 0):
                return True
            # a corner: F = A (1 - t_a, t_b), A = [[W_a · d, W_b · d] for d = d1, d2] non-singular
            m00, m01 = wa[0] * d1[0] + wa[1] * d1[1], wb[0] * d1[0] + wb[1] * d1[1]
            m10, m11 = wa[0] * d2[0] + wa[1] * d2[1], wb[0] * d2[0] + wb[1] * d2[1]
            if not (m00 * m11 - m01 * m10).contains(0):
                return True
        return False

    def corner(self, j: int) -> tuple[tuple[arb, arb], tuple[arb, arb], tuple[arb, arb]] | None:
        """(C, d_in, d_out) if the joint at the start of piece j is a convex corner."""
        c, d_out, _ = self.jet(j, arb(0))
        _, d_in, _ = self.jet(j - 1, arb(1))
        cr = d_in[0] * d_out[1] - d_in[1] * d_out[0]
        n = (d_in[0] * d_in[0] + d_in[1] * d_in[1]) * (d_out[0] * d_out[0] + d_out[1] * d_out[1])
        if not bool(cr * cr > arb(1e-18) * n) or not bool(cr > 0):
            return None
        return c, d_in, d_out

    @staticmethod
    def in_cone(w: tuple[arb, arb], fr: Any, sign: int) -> bool:
        """The finger's outward normal sign·w strictly inside the corner's cone."""
        x = sign * (w[0] * fr[1][0] + w[1] * fr[1][1])
        y = sign * (w[0] * fr[2][0] + w[1] * fr[2][1])
        return bool(x > 0) and bool(y < 0)

    def corner_root(self, j: int, fr: Any, lo: float, hi: float, sign: int) -> bool:
        """One root of (r(t) − C) · r'(t) in g in [lo, hi] (one piece), chord in the cone."""
        k = math.floor(0.5 * (lo + hi))
        x = _a(lo - k).union(_a(hi - k))
        mid = _a(0.5 * (lo + hi) - k)
        c = fr[0]

        def f(t: arb) -> tuple[arb, arb, tuple[arb, arb]]:
            r, d, e = self.jet(k, t)
            w = (r[0] - c[0], r[1] - c[1])
            return w[0] * d[0] + w[1] * d[1], d[0] * d[0] + d[1] * d[1] + w[0] * e[0] + w[1] * e[1], w

        fm, _, _ = f(mid)
        _, dx, w = f(x)
        if lo == hi or float(dx.mid()) == 0.0:
            ok = fm.contains(0) and bool(dx.contains(0) is False)
        else:
            y = _a(1.0 / float(dx.mid()))
            kk = mid - y * fm + (1 - y * dx) * (x - mid)
            ok = bool(x.contains_interior(kk))
        return ok and self.in_cone(w, fr, sign)


def verify_pieces(data: dict[str, Any], rep: Any) -> None:
    """Re-check a piecewise contour's certificate into ``rep`` (:class:`verify.Report`)."""
    v = PieceCheck(data)
    cert = data["certificate"]
    big_l, m = v.big_l, v.m
    unknown = 0
    for bx in cert["boxes"]:
        name, s, status = bx["system"], bx["s"], bx["status"]
        where = f"type {name} box s = {s}"
        if status == "unknown":
            unknown += 1
            continue
        if name != "1":
            if status == "family" and bx.get("family") == "degenerate" and _degenerate_cell(v, s):
                continue
            rep.fail(f"{where}: a type 2 box of a piecewise contour that is not a degenerate cell (not re-checked)")
            continue
        mg = MARGIN * big_l
        g = [v.g_of_s(s[0][0] - mg), v.g_of_s(s[0][1] + mg), v.g_of_s(s[1][0] - mg), v.g_of_s(s[1][1] + mg)]
        if status == "unique":
            if max(s[0][1] - s[0][0], s[1][1] - s[1][0]) > NARROW * big_l:
                rep.fail(f"{where}: wider than 1e-9 of the perimeter")
            corner = bx.get("corner", [False, False])
            if any(corner):
                ok = _check_corner_box(v, g, corner)
            else:
                ok = v.krawczyk2((g[0], g[1], g[2], g[3])) or _point_family(v, g)
            if not ok:
                rep.fail(f"{where}: the ball tests do not prove one root in it")
            rep.unique_checked += 1
        elif status == "family":
            if not _check_family(v, bx):
                rep.fail(f"{where}: not a family of parallel lines or concentric arcs spanning its cell")
        else:
            rep.fail(f"a box with status {status!r}")
            continue
        seed = bx.get("seed")
        if seed is not None:
            if not (0 <= seed < len(v.seeds)) or v.seeds[seed]["type"] != name:
                rep.fail(f"{where}: seed {seed} is not a type {name} seed")
            elif status == "unique" and not _holds(s, v.seeds[seed]["s"], big_l):
                rep.fail(f"{where}: seed {seed} is not in the box")
            elif status == "family" and not _holds(s, v.seeds[seed]["s"], big_l):
                rep.fail(f"{where}: seed {seed} is not in the family's box")
    if "1" in cert.get("systems", ["1"]):
        _cover(v, cert, rep)
    if cert["complete"] and unknown:
        rep.fail("complete is claimed, yet unknown boxes are listed")
    if cert["complete"]:
        held = {bx["seed"] for bx in cert["boxes"] if bx["status"] in ("unique", "family")}
        for i, sd in enumerate(v.seeds):
            if sd["type"] in cert.get("systems", ["1"]) and i not in held:
                rep.fail(f"complete is claimed, yet seed {i} (type {sd['type']}) sits in no box")
    _ = m


CUT = 0.36787944117144233  # cells are first cut at 1/e of each piece (the solver cuts at 1/π)
MIN_WIDTH = 2.0**-26


def _cover(v: PieceCheck, cert: dict[str, Any], rep: Any) -> None:
    """Every type 1 cell settled: a listed family's cell (its pieces checked), two non-parallel
    lines (F = 0 forces w = 0), or by its own branch and prune: a field's enclosure (natural or
    mean-value) missing 0, a diagonal lemma, or a listed root's (or family end's) Krawczyk zone.
    An unknown box's cells are left to it. The corner systems are not re-covered."""
    m = v.m
    fam_cells: set[tuple[int, int]] = set()
    zones: dict[tuple[int, int], list[Any]] = {}
    skip: set[tuple[int, int]] = set()
    points: list[tuple[float, float]] = []
    for bx in cert["boxes"]:
        if bx["system"] != "1":
            continue
        s = bx["s"]
        if bx["status"] == "unknown":
            g = [v.g_of_s(s[0][0]), v.g_of_s(s[0][1]), v.g_of_s(s[1][0]), v.g_of_s(s[1][1])]
            for i in range(math.floor(g[0]), math.ceil(g[1]) + 1):
                for j in range(math.floor(g[2]), math.ceil(g[3]) + 1):
                    skip.add((i % m, j % m))
        elif bx["status"] == "family" and _check_family(v, bx):
            ends = [(v.g_of_s(x), v.g_of_s(y)) for x, y in bx["extent"]]
            mid = (0.5 * (ends[0][0] + ends[1][0]), 0.5 * (ends[0][1] + ends[1][1]))
            fam_cells.add((math.floor(mid[0]) % m, math.floor(mid[1]) % m))
            points.extend(ends)
        elif bx["status"] == "unique" and not any(bx.get("corner", [False, False])):
            points.append((v.g_of_s(0.5 * (s[0][0] + s[0][1])), v.g_of_s(0.5 * (s[1][0] + s[1][1]))))
    for g1, g2 in points:
        for i in {math.floor(g1 + 1e-9), math.floor(g1 - 1e-9)}:
            for j in {math.floor(g2 + 1e-9), math.floor(g2 - 1e-9)}:
                z = v.zone(i % m, j % m, g1 - i, g2 - j)
                if z is not None:
                    zones.setdefault((i % m, j % m), []).append(z)
    anchors = points + [
        (v.g_of_s(0.5 * (bx["s"][0][0] + bx["s"][0][1])), v.g_of_s(0.5 * (bx["s"][1][0] + bx["s"][1][1])))
        for bx in cert["boxes"]
        if bx["system"] == "1" and bx["status"] == "unique" and any(bx.get("corner", [False, False]))
    ]
    for i in range(m):
        for j in range(m):
            if (i, j) in fam_cells or (i, j) in skip or _skew_lines(v, i, j):
                continue
            if _family_pair(v, i, j):
                got = _family_cell(v, i, j)
                if got == "crossed":
                    rep.fail(f"type 1: cell ({i}, {j}) holds a family of roots and no family box lists it")
                elif got == "touched" and not any(_on_cell(g, i, j, m) for g in anchors):
                    rep.fail(f"type 1: cell ({i}, {j}) holds roots on its edge and no listed box is there")
                continue
            xs = (0.0, CUT, 1.0)
            stack = [(xs[a], xs[a + 1], xs[b], xs[b + 1]) for a in (0, 1) for b in (0, 1)]
            while stack:
                box = stack.pop()
                rep.cover_boxes += 1
                if v.settled(i, j, box, zones.get((i, j), [])):
                    continue
                a0, a1, b0, b1 = box
                if max(a1 - a0, b1 - b0) < MIN_WIDTH or rep.cover_boxes > 400_000:
                    rep.fail(f"type 1: a root may lie near g = ({i + a0:.9f}, {j + b0:.9f}), outside every listed box")
                    return
                if a1 - a0 >= b1 - b0:
                    h = 0.5 * (a0 + a1)
                    stack += [(a0, h, b0, b1), (h, a1, b0, b1)]
                else:
                    h = 0.5 * (b0 + b1)
                    stack += [(a0, a1, b0, h), (a0, a1, h, b1)]


def _family_pair(v: PieceCheck, i: int, j: int) -> bool:
    """Parallel lines or concentric arcs: their roots lie on lines of the cell (the closed
    forms), which the family boxes and one-point roots list; not re-covered here."""
    rp, rq = v.tab[i], v.tab[j]
    if rp[0] == rq[0] == 1:
        return math.hypot(rp[1] - rq[1], rp[2] - rq[2]) <= 1e-9 * v.size
    if rp[0] == rq[0] == 0 and not _skew_lines(v, i, j):
        return not (
            np.any(rp[3 : 1 + v.nc]) or np.any(rq[3 : 1 + v.nc]) or np.any(rp[3 + v.nc :]) or np.any(rq[3 + v.nc :])
        )
    return False


def _family_cell(v: PieceCheck, i: int, j: int) -> str:
    """Where a cell of parallel lines or concentric arcs holds type 1 roots, from a function
    that is affine in (t1, t2), so its values at the four corners decide: lines, F1 = w · d1;
    arcs of one centre (exactly), (θ2 − θ1) / π − k (F = R1 R2 sin(θ2 − θ1) (Δ1, Δ2)).
    "empty" (one strict sign over the cell), "crossed" (strictly both signs: a segment of
    roots through the cell), else "touched" (roots at most on the cell's edge, to rounding);
    "unchecked" for arcs whose centres differ within the concentric tolerance."""
    rp, rq = v.tab[i], v.tab[j]
    ts = [(_a(a), _a(b)) for a in (0.0, 1.0) for b in (0.0, 1.0)]
    if rp[0] == 0:
        if _one_carrier(v, i, j):
            return "empty"  # w ∥ d and w ⊥ d: w = 0, the fingers coincide (no grasp)
        vals = [[v.fields(i, a, j, b)[0] for a, b in ts]]
    elif rp[1] == rq[1] and rp[2] == rq[2]:
        xs = [((_a(rq[4]) + b * _a(rq[5])) - (_a(rp[4]) + a * _a(rp[5]))) / arb.pi() for a, b in ts]
        lo, hi = min(float(x.mid()) for x in xs), max(float(x.mid()) for x in xs)
        # on one circle θ2 − θ1 = 2kπ puts the fingers on one point: not a grasp
        step = 2 if rp[3] == rq[3] else 1
        ks = [k for k in range(math.floor(lo) - 1, math.ceil(hi) + 2) if step == 1 or k % 2]
        vals = [[x - k for x in xs] for k in ks]
    else:
        return "unchecked"
    state = "empty"
    for row in vals:
        pos, neg = any(bool(x > 0) for x in row), any(bool(x < 0) for x in row)
        if pos and neg:
            return "crossed"
        if not (all(bool(x > 0) for x in row) or all(bool(x < 0) for x in row)):
            state = "touched"
    return state


def _one_carrier(v: PieceCheck, i: int, j: int) -> bool:
    """Two line pieces on one carrier line, exactly (the table's floats as rationals)."""
    rp, rq = v.tab[i], v.tab[j]
    q = [fmpq(*float(x).as_integer_ratio()) for x in (rp[1], rp[1 + v.nc], rp[2], rp[2 + v.nc])]
    r = [fmpq(*float(x).as_integer_ratio()) for x in (rq[1], rq[1 + v.nc], rq[2], rq[2 + v.nc])]
    d1, d2, w = (q[2], q[3]), (r[2], r[3]), (r[0] - q[0], r[1] - q[1])
    return d1[0] * d2[1] - d1[1] * d2[0] == 0 and d1[0] * w[1] - d1[1] * w[0] == 0


def _on_cell(g: tuple[float, float], i: int, j: int, m: int, tol: float = 1e-9) -> bool:
    """The point g (mod m) lies in the closed cell (i, j), within tol."""
    a, b = (g[0] - i + 0.5 * m) % m - 0.5 * m, (g[1] - j + 0.5 * m) % m - 0.5 * m
    return -tol <= a <= 1 + tol and -tol <= b <= 1 + tol


def _skew_lines(v: PieceCheck, i: int, j: int) -> bool:
    """Two lines that are not parallel: F = 0 makes w ⊥ both, so w = 0 (no grasp)."""
    rp, rq = v.tab[i], v.tab[j]
    if rp[0] != 0 or rq[0] != 0 or np.any(rp[3 : 1 + v.nc]) or np.any(rq[3 : 1 + v.nc]):
        return False
    if np.any(rp[3 + v.nc :]) or np.any(rq[3 + v.nc :]):
        return False
    dp, dq = (rp[2], rp[2 + v.nc]), (rq[2], rq[2 + v.nc])
    return abs(dp[0] * dq[1] - dp[1] * dq[0]) > 1e-9 * math.hypot(*dp) * math.hypot(*dq)


def _check_corner_box(v: PieceCheck, g: list[float], corner: list[bool]) -> bool:
    ja, jb = round(0.5 * (g[0] + g[1])), round(0.5 * (g[2] + g[3]))
    if corner[0] and corner[1]:
        fa, fb = v.corner(ja), v.corner(jb)
        if fa is None or fb is None:
            return False
        w = (fb[0][0] - fa[0][0], fb[0][1] - fa[0][1])
        return v.in_cone(w, fa, -1) and v.in_cone(w, fb, 1)
    if corner[0]:
        fr = v.corner(ja)
        return fr is not None and abs(g[0] - ja) + abs(g[1] - ja) < 1e-6 and v.corner_root(ja, fr, g[2], g[3], -1)
    fr = v.corner(jb)
    # finger 2 on the corner: the chord from finger 1 is −w of the corner's chord, its normal +w
    return fr is not None and abs(g[2] - jb) + abs(g[3] - jb) < 1e-6 and v.corner_root(jb, fr, g[0], g[1], -1)


def _degenerate_cell(v: PieceCheck, s: list[list[float]]) -> bool:
    """The box is one cell of two lines or of one circle (two arcs of one centre and radius),
    where G (or det J) vanishes identically."""
    mg = 1e-9 * v.big_l
    g = [v.g_of_s(s[0][0] + mg), v.g_of_s(s[0][1] - mg), v.g_of_s(s[1][0] + mg), v.g_of_s(s[1][1] - mg)]
    p, q = math.floor(g[0]), math.floor(g[2])
    if math.floor(g[1]) != p or math.floor(g[3]) != q:
        return False
    rp, rq = v.tab[p % v.m], v.tab[q % v.m]
    if rp[0] == rq[0] == 0:
        return not (
            np.any(rp[3 : 1 + v.nc]) or np.any(rq[3 : 1 + v.nc]) or np.any(rp[3 + v.nc :]) or np.any(rq[3 + v.nc :])
        )
    if rp[0] == rq[0] == 1:
        return math.hypot(rp[1] - rq[1], rp[2] - rq[2]) <= 1e-9 * v.size and abs(rp[3] - rq[3]) <= 1e-9 * v.size
    return False


def _point_family(v: PieceCheck, g: list[float]) -> bool:
    """The box is a joint of both fingers where two parallel lines' family meets its cell only
    there (overlapping by one point): a root (|F| within rounding) at the cell's corner, on
    whose extended family the Krawczyk test cannot work (J is singular along it)."""
    gp, gq = round(0.5 * (g[0] + g[1])), round(0.5 * (g[2] + g[3]))
    if abs(0.5 * (g[0] + g[1]) - gp) > 1e-9 or abs(0.5 * (g[2] + g[3]) - gq) > 1e-9:
        return False
    tol = 1e-7 * v.size * v.size
    for p, tp in ((gp - 1, 1), (gp, 0)):
        for q, tq in ((gq - 1, 1), (gq, 0)):
            rp, rq = v.tab[p % v.m], v.tab[q % v.m]
            if rp[0] != 0 or rq[0] != 0 or np.any(rp[3 : 1 + v.nc]) or np.any(rq[3 : 1 + v.nc]):
                continue
            dp, dq = (rp[2], rp[2 + v.nc]), (rq[2], rq[2 + v.nc])
            if abs(dp[0] * dq[1] - dp[1] * dq[0]) > 1e-9 * math.hypot(*dp) * math.hypot(*dq):
                continue
            f1, f2, _ = v.fields(p % v.m, _a(tp), q % v.m, _a(tq))
            if abs(float(f1.mid())) <= tol and abs(float(f2.mid())) <= tol:
                return True
    return False


def _check_family(v: PieceCheck, bx: dict[str, Any]) -> bool:
    ext = bx["extent"]
    ends = [(v.g_of_s(a), v.g_of_s(b)) for a, b in ext]
    mid = (0.5 * (ends[0][0] + ends[1][0]), 0.5 * (ends[0][1] + ends[1][1]))
    p, q = math.floor(mid[0]) % v.m, math.floor(mid[1]) % v.m
    rp, rq = v.tab[p], v.tab[q]
    if rp[0] != rq[0]:
        return False
    if rp[0] == 0:  # lines
        dp = np.array([rp[2], rp[2 + v.nc]])
        dq = np.array([rq[2], rq[2 + v.nc]])
        if np.any(rp[3 : 1 + v.nc]) or np.any(rq[3 : 1 + v.nc]):
            return False
        if abs(float(dp[0] * dq[1] - dp[1] * dq[0])) > 1e-9 * float(np.hypot(*dp) * np.hypot(*dq)):
            return False
    elif float(np.hypot(rp[1] - rq[1], rp[2] - rq[2])) > 1e-9 * v.size:
        return False
    tol = 1e-7 * v.size**2  # the extent's floats: each end a root to rounding
    on_edge = 0
    for a, b in ends:
        ta, tb = a - math.floor(mid[0]), b - math.floor(mid[1])
        if ta < -1e-9 or ta > 1 + 1e-9 or tb < -1e-9 or tb > 1 + 1e-9:
            return False
        f1, f2, _ = v.fields(p, _a(ta), q, _a(tb))
        if not (abs(float(f1.mid())) <= tol and abs(float(f2.mid())) <= tol):
            return False
        on_edge += int(min(abs(ta), abs(ta - 1), abs(tb), abs(tb - 1)) <= 1e-7)
    return on_edge == 2


def _holds(s: list[list[float]], seed_s: list[float], big_l: float) -> bool:
    for a, b in ((seed_s[0], seed_s[1]), (seed_s[1], seed_s[0])):
        if all(
            any(lo - 1e-12 * big_l <= x + k * big_l <= hi + 1e-12 * big_l for k in (-1, 0, 1))
            for x, (lo, hi) in zip((a, b), s, strict=True)
        ):
            return True
    return False
