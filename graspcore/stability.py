"""Static and dynamic stability of grasps (MATH.md, "Stability").

Dynamic: fingers joined by a spring, potential P = |r1 - r2|² / 2; at an equilibrium a minimum
of P is stable, a saddle conditionally stable, a maximum unstable. Static: the safe range of
each finger at friction μ with the other finger fixed, found by root-finding of S = μ along
the axis (not from the linearisation, which is reported beside it).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from graspcore import _stability_c
from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.grasp import Grasp, fields_at

DYNAMIC_CLASSES = ("stable", "conditional", "unstable")


def spring_hessian(contour: Contour, u1: float, u2: float) -> FloatArray:
    """Hessian of P = |r2 - r1|²/2 with respect to arc lengths (s1, s2), shape (2, 2).

    ``∂²P/∂s1² = 1 + κ1 D·n1``, ``∂²P/∂s2² = 1 - κ2 D·n2``, ``∂²P/∂s1∂s2 = -t1·t2`` with
    ``D = r2 - r1``.
    """
    return spring_hessians(contour, np.array([u1]), np.array([u2]))[0]


def spring_hessians(contour: Contour, u1: FloatArray, u2: FloatArray) -> FloatArray:
    """:func:`spring_hessian` for many pairs, shape (m, 2, 2)."""
    m = u1.size
    fr = contour.frame(np.concatenate([u1, u2]), with_s=False, with_dkappa=False)
    return spring_hessians_at(
        np.stack([fr.r[:m], fr.r[m:]], axis=1), np.stack([fr.n[:m], fr.n[m:]], axis=1),
        np.stack([fr.kappa[:m], fr.kappa[m:]], axis=1),
    )  # fmt: skip


def spring_hessians_at(points: FloatArray, normals: FloatArray, kappa: FloatArray) -> FloatArray:
    """:func:`spring_hessian` from the fingers' points and outward normals (m, 2, 2) and
    curvatures (m, 2) (axis 1 = finger); shape (m, 2, 2)."""
    d = points[:, 1] - points[:, 0]
    n1, n2 = normals[:, 0], normals[:, 1]
    out = np.empty((points.shape[0], 2, 2))
    out[:, 0, 0] = 1.0 + kappa[:, 0] * np.einsum("ij,ij->i", d, n1)
    out[:, 1, 1] = 1.0 - kappa[:, 1] * np.einsum("ij,ij->i", d, n2)
    # t = n rotated +90°: t1 · t2 = n1 · n2
    out[:, 0, 1] = out[:, 1, 0] = -np.einsum("ij,ij->i", n1, n2)
    return out


def dynamic_class(hessian: FloatArray) -> str:
    """'stable' (min of P), 'conditional' (saddle) or 'unstable' (max) from the Hessian."""
    return dynamic_classes(hessian[None])[0]


def dynamic_classes(hessians: FloatArray) -> list[str]:
    """:func:`dynamic_class` for a stack of Hessians, shape (m, 2, 2)."""
    if hessians.shape[0] == 0:
        return []
    eig = np.linalg.eigvalsh(hessians)
    return ["stable" if e0 > 0 else ("unstable" if e1 < 0 else "conditional") for e0, e1 in eig.tolist()]


def linear_safe_range(jacobian: FloatArray, mu: float) -> FloatArray:
    """First-order safe half-ranges ``μ / max(|J_1i|, |J_2i|)`` per finger, shape (2,)."""
    col = np.max(np.abs(jacobian), axis=0)
    with np.errstate(divide="ignore"):
        return np.where(col > 0, mu / col, np.inf)


def region_area(det_j: float, mu: float) -> float:
    """Area 4μ²/|det J| of the first-order region {S < μ} around a type 1 seed (arc length²)."""
    return float(4.0 * mu * mu / abs(det_j)) if det_j != 0 else float("inf")


def safe_interval(contour: Contour, u1: float, u2: float, mu: float) -> FloatArray:
    """Exact safe interval of each finger at friction ``mu`` with the other finger fixed.

    Returns
    -------
    (2, 2) array ``[[lo1, hi1], [lo2, hi2]]`` of arc-length offsets (lo <= 0 <= hi): finger i
    may move by δ in (lo_i, hi_i) and S stays below μ. Offsets are capped at L/2. NaN if the
    grasp itself needs friction ≥ μ.
    """
    return safe_intervals(contour, np.array([u1]), np.array([u2]), mu)[0]


def safe_intervals(contour: Contour, u1: FloatArray, u2: FloatArray, mu: float) -> FloatArray:
    """Vectorised :func:`safe_interval` for ``m`` grasps; returns shape (m, 2, 2).

    Each (grasp, finger, side) is marched along the outline piece by piece from the grasp to
    the first crossing of S = μ (:func:`safe_offsets`): exact across joints and corners.
    """
    m = u1.size
    if m == 0:
        return np.zeros((0, 2, 2))
    key = None
    if m == 1:
        # one grasp asked again (a family's chosen member when it was built, then its row in a
        # batch): the same call, so the same floats; kept on the contour per (u1, u2, μ)
        key = ("safe_interval", float(u1[0]), float(u2[0]), float(mu))
        done = contour.memo.get(key)
        if done is not None:
            return np.array(done)
    out = _safe_intervals(contour, u1, u2, mu, m)
    if key is not None:
        contour.memo[key] = out.copy()
    return out


def _safe_intervals(contour: Contour, u1: FloatArray, u2: FloatArray, mu: float, m: int) -> FloatArray:
    """:func:`safe_intervals` of m > 0 grasps, computed."""
    fr = contour.frame(np.concatenate([u1, u2]), with_s=False, with_dkappa=False)
    contact = fr.r - contour.contact_radius * fr.n  # the fixed finger's contact (its centre for R = 0)
    r = np.stack([contact[:m], contact[m:]], axis=1)
    nrm = np.stack([fr.n[:m], fr.n[m:]], axis=1)
    u = np.stack([u1, u2], axis=1)
    # problems in (grasp, finger, side) order: side 0 moves against the orientation
    g = np.repeat(np.arange(m), 4)
    finger = np.tile(np.repeat([0, 1], 2), m)
    sign = np.tile([-1.0, 1.0, -1.0, 1.0], m)
    off = safe_offsets(contour, u[g, finger], sign, r[g, 1 - finger], nrm[g, 1 - finger], mu)
    out = (sign * off).reshape(m, 2, 2)
    base = fields_at(contour, u1, u2).friction
    out[base >= mu] = np.nan
    return out


def stability_score(grasp: Grasp, interval: FloatArray) -> float:
    """Static stability used for ranking: the smaller finger safe half-range (arc length)."""
    return float(stability_scores(interval[None])[0])


def stability_scores(intervals: FloatArray) -> FloatArray:
    """:func:`stability_score` for stacked safe intervals (m, 2, 2); 0 where any is not finite."""
    half = np.minimum(-intervals[:, :, 0], intervals[:, :, 1])
    finite = np.all(np.isfinite(half), axis=1)
    return np.where(finite, np.min(np.where(finite[:, None], half, 0.0), axis=1), 0.0)


# ------------------------------------------------------------------ exact marching safe offsets
_LINE, _ARC, _CURVE = 0, 1, 2
_AHEAD = 16  # pieces examined per round of the march
_CURVE_SAMPLES = 33  # per polynomial piece: the bracket of the first crossing, then bisection
_SHIFTS = np.arange(-2, 3) * 2.0 * np.pi  # arc angles are unwrapped over |Δθ| <= 2π
# march contours of polynomial pieces only, or of lines only, with the compiled kernels
# (graspcore/_stability_c.pyx, the same march one problem at a time); False: the numpy rounds
# below (their reference, in tests; they serve arcs and mixed contours)
_COMPILED_MARCH = True


def _piece_kinds(tab: FloatArray) -> NDArray[np.int8]:
    """Per piece: line (a degree-1 POLY), arc, or curve (any other POLY)."""
    terms = (tab.shape[1] - 2) // 2
    arc = tab[:, 0] == 1.0
    high = np.any(tab[:, 3 : 1 + terms] != 0, axis=1) | np.any(tab[:, 3 + terms : 1 + 2 * terms] != 0, axis=1)
    return np.where(arc, _ARC, np.where(high, _CURVE, _LINE)).astype(np.int8)


def _piece_frames(
    tab: FloatArray, k: NDArray[np.intp], t: FloatArray, lines: bool = False
) -> tuple[FloatArray, FloatArray]:
    """Points and outward unit normals of pieces ``k`` at local ``t`` (n,), one-sided: t = 1 is
    the end of piece k itself, not the start of the next (at a corner the two differ).
    ``lines``: every piece k is a line (:func:`_piece_kinds`), read from its two coefficients."""
    terms = (tab.shape[1] - 2) // 2
    if lines:
        # Horner's last two steps, the higher coefficients being zero: p = c1 t + c0, d = c1
        # (+ 0.0: Horner's derivative is 0 + c1, a +0 where c1 is ±0), the same floats
        p = np.empty((k.size, 2))
        d = np.empty((k.size, 2))
        for axis, col in enumerate((1, 1 + terms)):
            c1 = tab[k, col + 1]
            p[:, axis] = c1 * t + tab[k, col]
            d[:, axis] = c1 + 0.0
        nrm = np.stack([d[:, 1], -d[:, 0]], axis=1)
        nrm /= np.hypot(nrm[:, 0], nrm[:, 1])[:, None]
        return p - tab[k, -1, None] * nrm, nrm
    arc = tab[k, 0] == 1.0
    p = np.empty((k.size, 2))
    d = np.empty((k.size, 2))
    if not np.all(arc):
        kp, tp = k[~arc], t[~arc]
        for axis, col in enumerate((1, 1 + terms)):
            # Horner for the value and the derivative
            val = tab[kp, col + terms - 1].copy()
            der = np.zeros_like(val)
            for j in range(terms - 2, -1, -1):
                der = der * tp + val
                val = val * tp + tab[kp, col + j]
            p[~arc, axis] = val
            d[~arc, axis] = der
    if np.any(arc):
        ra = tab[k[arc]]
        phi = ra[:, 4] + t[arc] * ra[:, 5]
        e = np.stack([np.cos(phi), np.sin(phi)], axis=1)
        p[arc] = ra[:, 1:3] + ra[:, 3, None] * e
        d[arc] = np.sign(ra[:, 5])[:, None] * np.stack([-e[:, 1], e[:, 0]], axis=1)
    nrm = np.stack([d[:, 1], -d[:, 0]], axis=1)
    nrm /= np.hypot(nrm[:, 0], nrm[:, 1])[:, None]
    # disc fingers (the table's last column holds their radius R, 0 for point fingers): the
    # point that matters is the contact on the part, c − R n, not the disc centre c
    return p - tab[k, -1, None] * nrm, nrm


def _rot(v: FloatArray, a: float | FloatArray) -> FloatArray:
    c, s = np.cos(a), np.sin(a)
    return np.stack([c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1]], axis=1)


def _cross2(a: FloatArray, b: FloatArray) -> FloatArray:
    return a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]


def _margin(
    tab: FloatArray, k: NDArray[np.intp], t: FloatArray, q: FloatArray, n_lo: FloatArray, cone: FloatArray,
    gamma: float, lines: bool = False,
) -> FloatArray:  # fmt: skip
    """atan μ − max(|α_moving|, α_fixed) for the moving finger on piece k at t (> 0: S < μ);
    ``lines``: every piece k is a line (:func:`_piece_frames`).

    The moving finger pushes along q − p, so its α is the angle from its normal to p − q; the
    fixed finger's is the angle from −(p − q) to its normal cone [n_lo, n_lo turned by cone]
    (0 inside; a smooth finger has cone = 0)."""
    p, nm = _piece_frames(tab, k, t, lines)
    w = p - q
    a_m = np.abs(np.arctan2(_cross2(nm, w), np.einsum("ij,ij->i", nm, w)))
    rel = np.mod(np.arctan2(-w[:, 1], -w[:, 0]) - np.arctan2(n_lo[:, 1], n_lo[:, 0]), 2 * np.pi)
    a_f = np.where(rel <= cone, 0.0, np.minimum(rel - cone, 2 * np.pi - rel))
    return gamma - np.maximum(a_m, a_f)


def _boundary_roots(
    tab: FloatArray, kind: int, k: NDArray[np.intp], q: FloatArray, n_lo: FloatArray, cone: FloatArray,
    gamma: float,
) -> FloatArray:  # fmt: skip
    """Local parameters (n, K) on line or arc pieces k where an α reaches ±atan μ in closed form
    (NaN where none): the chord p − q is parallel to a normal turned by ±γ. Every change of the
    predicate S < μ on the piece is at one of them (the angles are continuous while l > 0)."""
    rows = tab[k]
    n_hi = _rot(n_lo, cone)
    fixed_dirs = [_rot(n_lo, -gamma), _rot(n_hi, gamma)]
    out = []
    if kind == _LINE:
        terms = (tab.shape[1] - 2) // 2
        a0 = np.stack([rows[:, 1], rows[:, 1 + terms]], axis=1)
        a1 = np.stack([rows[:, 2], rows[:, 2 + terms]], axis=1)
        nm = np.stack([a1[:, 1], -a1[:, 0]], axis=1)
        nm /= np.hypot(nm[:, 0], nm[:, 1])[:, None]
        a0 = a0 - rows[:, -1, None] * nm  # disc fingers: the contacts' line, R inside the centres'
        # (a0 + t a1 − q) × e = 0 is linear in t
        for e in [_rot(nm, gamma), _rot(nm, -gamma), *fixed_dirs]:
            den = _cross2(e, a1)
            with np.errstate(divide="ignore", invalid="ignore"):
                out.append(np.where(den != 0, -_cross2(e, a0 - q) / den, np.nan))
        return np.stack(out, axis=1)
    c, r, th0, dth = rows[:, 1:3], rows[:, 3], rows[:, 4], rows[:, 5]
    # disc fingers: the contacts' arc, R nearer the centre on a convex arc (radius 0 on the arcs
    # around the part's corners: the contact stays on the corner while the normal turns)
    r = r - rows[:, -1] * np.sign(dth)
    dvec = c - q
    phis = []
    big = np.hypot(dvec[:, 0], dvec[:, 1])
    delta = np.arctan2(dvec[:, 0], dvec[:, 1])
    for g in (gamma, -gamma):
        # moving normal ±E(φ): D_y cos ψ − D_x sin ψ = r sin g with ψ = φ + g
        with np.errstate(divide="ignore", invalid="ignore"):
            x = r * math.sin(g) / big
        ok = np.abs(x) <= 1.0
        ac = np.arccos(np.clip(x, -1.0, 1.0))
        for sgn in (1.0, -1.0):
            phis.append(np.where(ok, -delta + sgn * ac - g, np.nan))
    for e in fixed_dirs:
        # fixed direction e: e × (D + r E(φ)) = 0, i.e. sin(φ − β) = −(e × D) / r
        beta = np.arctan2(e[:, 1], e[:, 0])
        with np.errstate(divide="ignore", invalid="ignore"):
            x = -_cross2(e, dvec) / r  # r = 0: the chord's direction does not change (no root)
        ok = np.abs(x) <= 1.0
        asn = np.arcsin(np.clip(x, -1.0, 1.0))
        phis.append(np.where(ok, beta + asn, np.nan))
        phis.append(np.where(ok, beta + np.pi - asn, np.nan))
    phi = np.stack(phis, axis=1)[:, :, None] + _SHIFTS[None, None, :]
    return ((phi - th0[:, None, None]) / dth[:, None, None]).reshape(k.size, -1)


def safe_offsets(
    contour: Contour, u_start: FloatArray, sign: FloatArray, fixed_point: FloatArray, fixed_normal: FloatArray,
    mu: float, fixed_cone: FloatArray | None = None,
) -> FloatArray:  # fmt: skip
    """How far (arc length) each moving finger may slide along the outline, the other fixed,
    keeping S < μ: the first crossing of S = μ, marched piece by piece across joints and corners.

    Parameters
    ----------
    contour : the outline.
    u_start : (P,) the moving finger's start parameter (its S there is taken to be < μ).
    sign : (P,) +1 to move along the orientation (CCW, increasing s), −1 against it.
    fixed_point, fixed_normal : (P, 2) the fixed finger's contact (on the part: for disc fingers
        not their centre) and outward normal; at a
        convex corner ``fixed_normal`` is the cone's first edge (the incoming edge's normal).
    mu : friction coefficient.
    fixed_cone : (P,) the fixed finger's normal cone width (the corner's turn, radians), 0 for
        a smooth contact; None: all smooth.

    Returns
    -------
    (P,) offsets in [0, L/2] (L/2 when S stays below μ for half the outline).

    Notes
    -----
    On each piece the crossing is the first root in the direction of motion: in closed form on
    lines and arcs (the chord is parallel to a normal turned by ±atan μ, :func:`_boundary_roots`;
    the predicate is tested between consecutive roots), by a bracket on 33 samples refined by
    Illinois on polynomial pieces (a window of S >= μ narrower than 1/32 of such a piece can be
    missed). Entering a piece the finger takes that piece's normal: if S ≥ μ there
    the crossing is the joint itself (at a convex corner the point finger's cone contains the
    incoming normal, so the corner is never worse than the end of the piece before it).
    """
    tab = np.asarray(contour.pieces, dtype=np.float64)
    m = tab.shape[0]
    total = contour.perimeter
    n = u_start.size
    gamma = math.atan(mu)
    cone = np.zeros(n) if fixed_cone is None else np.asarray(fixed_cone, dtype=np.float64)
    kinds = _piece_kinds(tab)
    s_knot = np.append(contour.s_of_u(np.arange(m) / m), total)
    s_knot[0] = 0.0
    x = np.mod(u_start, 1.0) * m
    k = np.minimum(np.floor(x).astype(np.intp), m - 1)
    t0 = x - k
    fwd = sign > 0
    back_at_joint = ~fwd & (t0 <= 0.0)
    k = np.where(back_at_joint, (k - 1) % m, k)
    ta = np.where(fwd, t0, 0.0)
    tb = np.where(fwd, 1.0, np.where(back_at_joint, 1.0, t0))
    first = ~back_at_joint
    s0 = contour.s_of_u(np.mod(u_start, 1.0))
    ahead = min(_AHEAD, m)
    if _COMPILED_MARCH and np.all(kinds == _CURVE):
        # polynomial pieces only (a B-spline): each march compiled, stopping at its own crossing
        hit_k, hit_t = _stability_c.march_curves(
            tab, np.ascontiguousarray(k, dtype=np.intp), np.ascontiguousarray(ta), np.ascontiguousarray(tb),
            np.ascontiguousarray(fwd), np.ascontiguousarray(first), np.ascontiguousarray(sign, dtype=np.float64),
            np.ascontiguousarray(s0), np.ascontiguousarray(s_knot), float(total),
            np.ascontiguousarray(fixed_point, dtype=np.float64), np.ascontiguousarray(fixed_normal, dtype=np.float64),
            np.ascontiguousarray(cone), gamma, (m // ahead + 3) * ahead,
        )  # fmt: skip
        return _offsets_of_hits(contour, hit_k, hit_t, sign, s0, m, total)
    if _COMPILED_MARCH and np.all(kinds == _LINE):
        # lines only (a polygon read as drawn): each march compiled, stopping at its own crossing;
        # the trigonometry numpy does per problem or once is done here, so the floats agree
        n_lo = np.asarray(fixed_normal, dtype=np.float64)
        fixed_dirs = np.concatenate([_rot(n_lo, -gamma), _rot(_rot(n_lo, cone), gamma)], axis=1)
        hit_k, hit_t = _stability_c.march_lines(
            tab, np.ascontiguousarray(k, dtype=np.intp), np.ascontiguousarray(ta), np.ascontiguousarray(tb),
            np.ascontiguousarray(fwd), np.ascontiguousarray(first), np.ascontiguousarray(sign, dtype=np.float64),
            np.ascontiguousarray(s0), np.ascontiguousarray(s_knot), float(total),
            np.ascontiguousarray(fixed_point, dtype=np.float64), np.ascontiguousarray(n_lo),
            np.ascontiguousarray(cone), np.ascontiguousarray(fixed_dirs), float(np.cos(gamma)), float(np.sin(gamma)),
            float(np.cos(-gamma)), float(np.sin(-gamma)), gamma, (m // ahead + 3) * ahead,
        )  # fmt: skip
        return _offsets_of_hits(contour, hit_k, hit_t, sign, s0, m, total)
    hit_k = np.full(n, -1, dtype=np.intp)
    hit_t = np.zeros(n)
    active = np.ones(n, dtype=bool)
    # each round looks `ahead` pieces on at once (one numpy pass instead of one per piece)
    step = np.arange(ahead)
    for _ in range(m // ahead + 3):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        dirn = np.where(fwd[idx], 1, -1)
        kk = (k[idx, None] + dirn[:, None] * step[None, :]) % m  # (a, ahead)
        lead = step[None, :] == 0
        ta_e = np.where(lead, ta[idx, None], 0.0)
        tb_e = np.where(lead, tb[idx, None], 1.0)
        first_e = lead & first[idx, None]
        fwd_e = np.broadcast_to(fwd[idx, None], kk.shape)
        # half the outline: a piece whose entry is beyond it ends the march there
        s_entry = np.where(fwd_e, s_knot[kk], s_knot[kk + 1])
        beyond = (np.mod(sign[idx, None] * (s_entry - s0[idx, None]), total) >= 0.5 * total) & ~first_e
        tau = np.full(kk.shape, np.nan)  # progress from the entry, in local t, of the crossing
        tau_hi = np.full(kk.shape, np.nan)
        prob = np.broadcast_to(idx[:, None], kk.shape)
        for kind in (_LINE, _ARC, _CURVE):
            sel = (kinds[kk] == kind) & ~beyond
            if not np.any(sel):
                continue
            g = prob[sel]
            tau[sel], tau_hi[sel] = _first_crossing(tab, kind, kk[sel], ta_e[sel], tb_e[sel], fwd_e[sel],
                                                    first_e[sel], fixed_point[g], fixed_normal[g], cone[g],
                                                    gamma)  # fmt: skip
        stop = beyond | np.isfinite(tau)
        done = np.any(stop, axis=1)
        j = np.argmax(stop, axis=1)
        rows = np.flatnonzero(done)
        hit = rows[~beyond[rows, j[rows]]]
        gh = idx[hit]
        hit_k[gh] = kk[hit, j[hit]]
        t_lo, t_hi = tau[hit, j[hit]], tau_hi[hit, j[hit]]
        entry = np.where(fwd[gh], ta_e[hit, j[hit]], tb_e[hit, j[hit]])
        t_hit = _refine(tab, hit_k[gh], entry, np.where(fwd[gh], 1.0, -1.0), t_lo, t_hi, fixed_point[gh],
                        fixed_normal[gh], cone[gh], gamma)  # fmt: skip
        hit_t[gh] = entry + np.where(fwd[gh], t_hit, -t_hit)
        active[idx[rows]] = False
        go = idx[~done]
        k[go] = (k[go] + np.where(fwd[go], ahead, -ahead)) % m
        ta[go] = 0.0
        tb[go] = 1.0
        first[go] = False
    return _offsets_of_hits(contour, hit_k, hit_t, sign, s0, m, total)


def _offsets_of_hits(
    contour: Contour, hit_k: NDArray[np.intp], hit_t: FloatArray, sign: FloatArray, s0: FloatArray, m: int,
    total: float,
) -> FloatArray:  # fmt: skip
    """The offsets (P,) of the crossings at local ``hit_t`` of pieces ``hit_k`` (-1: none)."""
    found = hit_k >= 0
    u_hit = np.mod((np.maximum(hit_k, 0) + hit_t) / m, 1.0)
    off = np.mod(sign * (contour.s_of_u(u_hit) - s0), total)
    off = np.where(off > total * (1 - 1e-12), 0.0, off)  # a crossing at the start, rounded back
    return np.where(found, np.minimum(off, 0.5 * total), 0.5 * total)


def _refine(
    tab: FloatArray, k: NDArray[np.intp], entry: FloatArray, dirn: FloatArray, lo: FloatArray, hi: FloatArray,
    q: FloatArray, n_lo: FloatArray, cone: FloatArray, gamma: float,
) -> FloatArray:  # fmt: skip
    """The crossing in brackets [lo, hi] of progress (margin > 0 at lo, <= 0 at hi): Illinois
    on the margin to 1e-14 of the piece, then the bad end (so that S >= μ there)."""
    lo, hi = lo.copy(), hi.copy()
    open_ = np.flatnonzero(hi - lo > 1e-14)
    if open_.size == 0:
        return hi

    def margin(x: FloatArray, sel: NDArray[np.intp]) -> FloatArray:
        return _margin(tab, k[sel], entry[sel] + dirn[sel] * x, q[sel], n_lo[sel], cone[sel], gamma)

    a, b = lo[open_], hi[open_]
    fa, fb = margin(a, open_), margin(b, open_)
    for _ in range(100):
        c = b - fb * (b - a) / (fb - fa)
        c = np.where((c > np.minimum(a, b)) & (c < np.maximum(a, b)), c, 0.5 * (a + b))
        fc = margin(c, open_)
        same = (fc > 0) == (fb > 0)
        fa = np.where(same, 0.5 * fa, fb)
        a = np.where(same, a, b)
        b, fb = c, fc
        if np.all(np.abs(b - a) <= 1e-14):
            break
    # the end where S >= μ
    hi[open_] = np.where(fb <= 0, b, a)
    return hi


def _first_crossing(
    tab: FloatArray, kind: int, k: NDArray[np.intp], ta: FloatArray, tb: FloatArray, fwd: NDArray[np.bool_],
    first: NDArray[np.bool_], q: FloatArray, n_lo: FloatArray, cone: FloatArray, gamma: float,
) -> tuple[FloatArray, FloatArray]:  # fmt: skip
    """Progress (local t from the entry) of the first point of pieces k in [ta, tb], walked
    forwards or backwards, where S reaches μ, as a bracket (lo, hi): exact (lo = hi) on lines
    and arcs, between two samples on polynomial pieces; NaN if S < μ all along. The entry
    itself counts unless it is the start of the march (``first``)."""
    n = k.size
    span = tb - ta
    entry = np.where(fwd, ta, tb)
    out = np.full(n, np.nan)
    lines = kind == _LINE
    at_entry = ~first & (_margin(tab, k, entry, q, n_lo, cone, gamma, lines) <= 0)
    out[at_entry] = 0.0
    out_hi = out.copy()
    dirn = np.where(fwd, 1.0, -1.0)
    if kind == _CURVE:
        # a bracket [tau, tau_hi] of the first crossing on samples, refined once chosen
        frac = np.linspace(0.0, 1.0, _CURVE_SAMPLES)
        taus = span[:, None] * frac[None, :]
        rep = np.repeat(np.arange(n), frac.size)
        h = _margin(tab, k[rep], (entry[:, None] + dirn[:, None] * taus).ravel(), q[rep], n_lo[rep], cone[rep],
                    gamma).reshape(n, frac.size)  # fmt: skip
        bad = h[:, 1:] <= 0
        has = bad.any(axis=1) & ~at_entry
        j = np.argmax(bad, axis=1)
        out[has] = taus[np.arange(n), j][has]
        out_hi[has] = taus[np.arange(n), j + 1][has]
        return out, out_hi
    roots = _boundary_roots(tab, kind, k, q, n_lo, cone, gamma)
    taus = dirn[:, None] * (roots - entry[:, None])
    inside = (taus > 0) & (taus < span[:, None])
    taus = np.sort(np.where(inside, taus, span[:, None]), axis=1)
    cuts = np.concatenate([np.zeros((n, 1)), taus, span[:, None]], axis=1)
    mids = 0.5 * (cuts[:, :-1] + cuts[:, 1:])
    real = cuts[:, 1:] > cuts[:, :-1]
    kk = cuts.shape[1] - 1
    # the margin at the middle of each non-empty interval only (most pieces have no root
    # inside: one interval of the K + 1); row by row, the values are those of all of them
    flat = np.flatnonzero(real.ravel())
    rep = flat // kk
    h = np.full(n * kk, np.nan)  # an empty interval is never the crossing
    h[flat] = _margin(tab, k[rep], entry[rep] + dirn[rep] * mids.ravel()[flat], q[rep], n_lo[rep], cone[rep],
                      gamma, lines)  # fmt: skip
    h = h.reshape(n, kk)
    bad = real & (h <= 0)
    has = bad.any(axis=1) & ~at_entry
    j = np.argmax(bad, axis=1)
    out[has] = cuts[np.arange(n), j][has]
    return out, out.copy()
