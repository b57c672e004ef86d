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

It does not re-cover the torus (a dropped box is not detected): the closed forms are the
cover, and the verifier re-proves what they list.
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
        p, _tp0 = self.piece_t(0.5 * (p0 + p1))
        q, _tq0 = self.piece_t(0.5 * (q0 + q1))
        bp, bq = math.floor(0.5 * (p0 + p1)), math.floor(0.5 * (q0 + q1))
        xp, xq = _a(p0 - bp).union(_a(p1 - bp)), _a(q0 - bq).union(_a(q1 - bq))
        mp, mq = _a(0.5 * (p0 + p1) - bp), _a(0.5 * (q0 + q1) - bq)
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
    if cert["complete"] and unknown:
        rep.fail("complete is claimed, yet unknown boxes are listed")
    if cert["complete"]:
        held = {bx["seed"] for bx in cert["boxes"] if bx["status"] in ("unique", "family")}
        for i, sd in enumerate(v.seeds):
            if sd["type"] in cert.get("systems", ["1"]) and i not in held:
                rep.fail(f"complete is claimed, yet seed {i} (type {sd['type']}) sits in no box")
    _ = m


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
