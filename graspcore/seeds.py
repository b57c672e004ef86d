"""Seed grasps and the other extrema of S (MATH.md, "Seeds and other extrema of S").

Candidates come from grid cells where both fields of a pair change sign (type 1: sin β1 and
sin β2; type 2s: the symmetry and critical fields; type 2a: the anti-symmetry and critical
fields), with the neighbouring cells included so that a root near a cell edge is not lost.
Each candidate is refined by Newton on the spline (finite-difference Jacobian in u, steps
capped); unordered pairs are reported once, with u1 < u2.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from graspcore.contour import Contour
from graspcore.cspace import GridFields
from graspcore.grasp import Grasp, PairFields, evaluate_grasp, fields_at
from graspcore.stability import dynamic_class, region_area, safe_intervals, spring_hessian, stability_score

FloatArray = NDArray[np.float64]
PairFn = Callable[[PairFields], tuple[FloatArray, FloatArray]]

SEED_TYPES = ("1", "2s", "2a")
KINDS = ("min", "saddle", "regular")
RESIDUAL_TOL = 1e-10
_SYSTEMS: dict[str, PairFn] = {
    "1": lambda pf: (pf.sin_b1, pf.sin_b2),
    "2s": lambda pf: (pf.symmetry, pf.critical),
    "2a": lambda pf: (pf.anti_symmetry, pf.critical),
}
_RIDGE: dict[str, Callable[[PairFields], FloatArray]] = {
    "2s": lambda pf: pf.symmetry,
    "2a": lambda pf: pf.anti_symmetry,
}
# Points with |s1 - s2| below this fraction of the perimeter are not reported: every field
# vanishes on the diagonal s1 = s2 (the fingers coincide) and grasps there need S -> inf.
DIAGONAL_BAND = 0.01


@dataclass(frozen=True, eq=False)
class Seed:
    """A type 1, 2s or 2a point, refined on the spline.

    Attributes
    ----------
    type : "1" (S = 0, double normal), "2s" (symmetry ∩ critical) or "2a" (anti-symmetry ∩
        critical).
    kind : "min" (a seed grasp), "saddle", or "regular" (an intersection where S is not
        extremal). Type 1 points are always minima.
    grasp : the exact grasp (u1 < u2).
    residual : max |equation| at the refined point (dimensionless).
    stability : dynamic class for type 1 ("stable", "conditional", "unstable"), else None.
    on_hull : both fingers lie on the convex hull (reachable by plates).
    safe_interval : (2, 2) exact safe arc-length offsets ``[[lo1, hi1], [lo2, hi2]]`` at
        ``mu_static`` (type 1 and type 2 minima below it; NaN otherwise).
    mu_static : the μ of the static figures (0.05, the paper's figs. 3 and 4).
    region_area : first-order area 4μ²/|det J| of {S < μ} around a type 1 seed.
    rank : position in the "most stable first" order (0 first).
    """

    type: str
    kind: str
    grasp: Grasp
    residual: float
    stability: str | None
    on_hull: bool
    safe_interval: FloatArray
    mu_static: float
    region_area: float
    rank: int = 0
    spring_hessian: FloatArray = field(default_factory=lambda: np.full((2, 2), np.nan))

    @property
    def safe_range(self) -> FloatArray:
        """Half-width of each finger's safe interval (the smaller side), shape (2,)."""
        return np.minimum(-self.safe_interval[:, 0], self.safe_interval[:, 1])

    @property
    def friction(self) -> float:
        return self.grasp.friction

    def to_dict(self) -> dict[str, object]:
        """JSON form used by the CLI (see issue 'graspcore' for the field list)."""
        g = self.grasp
        return {
            "type": self.type,
            "kind": self.kind,
            "stability": self.stability,
            "u": [float(x) for x in g.u],
            "s": [float(x) for x in g.s],
            "points": g.points.tolist(),
            "S": float(g.friction),
            "alpha_deg": [float(x) for x in g.alpha_deg],
            "det_j": float(g.det_j),
            "convex": list(g.convex),
            "on_hull": bool(self.on_hull),
            "safe_range": [_finite_or_none(x) for x in self.safe_range],
            "safe_interval": [[_finite_or_none(x) for x in row] for row in self.safe_interval],
            "region_area": _finite_or_none(self.region_area),
            "chord": float(g.length),
            "rank": self.rank,
            "residual": float(self.residual),
        }


def _finite_or_none(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def find_seeds(grid: GridFields, mu_static: float = 0.05) -> tuple[Seed, ...]:
    """All type 1 seeds and classified type 2s/2a points, ranked most stable first."""
    contour = grid.contour
    found: list[tuple[str, float, float, float]] = []
    band = DIAGONAL_BAND * contour.perimeter
    for typ, system in _SYSTEMS.items():
        u1, u2 = _candidates(grid, system)
        if u1.size == 0:
            continue
        step = 2.0 / grid.n
        # good starts converge in under 6 steps; what has not by 8 is heading for the diagonal
        u1, u2, res = _newton(contour, system, u1, u2, max_step=step, iterations=8)
        # a root next to a fold has its partner along the Jacobian's null direction, often in
        # the same cell: start again from there so that close min/saddle pairs both appear
        r1, r2 = _unique_roots(u1[res < RESIDUAL_TOL], u2[res < RESIDUAL_TOL])
        p1, p2 = _fold_partner_starts(contour, system, r1, r2, step)
        if p1.size:
            q1, q2, qres = _newton(contour, system, p1, p2, max_step=step, iterations=10)
            u1, u2, res = np.concatenate([u1, q1]), np.concatenate([u2, q2]), np.concatenate([res, qres])
        ok = res < RESIDUAL_TOL
        pf = fields_at(contour, u1, u2)
        ok &= pf.feasible
        s = contour.s_of_u(np.concatenate([u1, u2])).reshape(2, -1)
        gap = np.abs(s[0] - s[1])
        ok &= np.minimum(gap, contour.perimeter - gap) > band
        if typ != "1":
            ok &= pf.friction > 1e-9  # S = 0 points are the type 1 seeds
        for a, b, r in zip(u1[ok], u2[ok], res[ok], strict=True):
            found.append((typ, float(a), float(b), float(r)))
    unique = _dedupe(found)
    seeds = [_make_seed(contour, typ, a, b, r, mu_static) for typ, a, b, r in unique]
    type1 = [sd for sd in seeds if sd.type == "1"]
    if type1:
        ivals = safe_intervals(
            contour,
            np.array([sd.grasp.u[0] for sd in type1]),
            np.array([sd.grasp.u[1] for sd in type1]),
            mu_static,
        )
        by_id = {id(sd): iv for sd, iv in zip(type1, ivals, strict=True)}
        seeds = [_with(sd, safe_interval=by_id[id(sd)]) if id(sd) in by_id else sd for sd in seeds]
    return rank_seeds(seeds)


def rank_seeds(seeds: list[Seed]) -> tuple[Seed, ...]:
    """Most stable first: type 1 by the smaller finger safe range (larger first), then type 2
    minima by S (smaller first), then saddles and regular points by S."""

    def key(sd: Seed) -> tuple[int, float]:
        if sd.type == "1":
            return (0, -stability_score(sd.grasp, sd.safe_interval))
        order = {"min": 1, "saddle": 2, "regular": 3}[sd.kind]
        return (order, sd.grasp.friction)

    ordered = sorted(seeds, key=key)
    return tuple(_with(sd, rank=i) for i, sd in enumerate(ordered))


def _with(seed: Seed, **changes: object) -> Seed:
    from dataclasses import replace

    return replace(seed, **changes)  # type: ignore[arg-type]


def _make_seed(contour: Contour, typ: str, u1: float, u2: float, residual: float, mu_static: float) -> Seed:
    g = evaluate_grasp(contour, u1, u2)
    on_hull = bool(np.all(contour.on_hull(g.u)))
    if typ == "1":
        hess = spring_hessian(contour, u1, u2)
        return Seed(
            type="1",
            kind="min",
            grasp=g,
            residual=residual,
            stability=dynamic_class(hess),
            on_hull=on_hull,
            safe_interval=np.full((2, 2), np.nan),
            mu_static=mu_static,
            region_area=region_area(g.det_j, mu_static),
            spring_hessian=hess,
        )
    kind = classify_type2(contour, typ, u1, u2)
    return Seed(
        type=typ,
        kind=kind,
        grasp=g,
        residual=residual,
        stability=None,
        on_hull=on_hull,
        safe_interval=np.full((2, 2), np.nan),
        mu_static=mu_static,
        region_area=float("nan"),
    )


def classify_type2(contour: Contour, typ: str, u1: float, u2: float) -> str:
    """'min', 'saddle' or 'regular' for a type 2 point (MATH.md, ridge test).

    V-shaped across the ridge |α1| = |α2| iff the gradients of |α1| and |α2| are
    antiparallel: for 2s (α1 = α2) the rows of J are antiparallel, for 2a (α1 = -α2) they are
    parallel. Along the ridge, the second difference of |α| at projected points tells a
    minimum from a maximum.
    """
    g = evaluate_grasp(contour, u1, u2)
    j = g.jacobian
    dot = float(j[0] @ j[1])
    v_shaped = dot < 0 if typ == "2s" else dot > 0
    if not v_shaped:
        return "regular"
    curvature = _ridge_second_difference(contour, _RIDGE[typ], u1, u2)
    return "min" if curvature > 0 else "saddle"


_RIDGE_STEPS = (2e-3, 1e-3, 5e-4)


def _ridge_second_difference(
    contour: Contour, ridge: Callable[[PairFields], FloatArray], u1: float, u2: float
) -> float:
    """Second difference of |α1| along the ridge ``ridge = 0`` through (u1, u2)."""
    x0 = np.array([u1, u2])
    gr = _ridge_gradient(contour, ridge, x0[None, :])[0]
    tangent = np.array([-gr[1], gr[0]]) / np.hypot(*gr)
    steps = np.array([h * sgn for h in _RIDGE_STEPS for sgn in (1.0, -1.0)])
    q = x0[None, :] + steps[:, None] * tangent[None, :]
    for _ in range(30):
        val = ridge(fields_at(contour, q[:, 0], q[:, 1]))
        if np.max(np.abs(val)) < 1e-14:
            break
        gq = _ridge_gradient(contour, ridge, q)
        q = q - (val / np.einsum("ij,ij->i", gq, gq))[:, None] * gq
    a0 = float(np.abs(fields_at(contour, x0[:1], x0[1:]).alpha1[0]))
    a = np.abs(fields_at(contour, q[:, 0], q[:, 1]).alpha1).reshape(-1, 2)
    diffs = a[:, 0] + a[:, 1] - 2 * a0
    # the finest difference decides unless it is lost in round-off
    return float(diffs[-1] if abs(diffs[-1]) > 1e-12 else diffs[0])


def _ridge_gradient(contour: Contour, ridge: Callable[[PairFields], FloatArray], x: FloatArray) -> FloatArray:
    """Central-difference gradient in (u1, u2) of a ridge field at points ``x`` (m, 2)."""
    h = 1e-7
    m = x.shape[0]
    u1 = np.concatenate([x[:, 0] + h, x[:, 0] - h, x[:, 0], x[:, 0]])
    u2 = np.concatenate([x[:, 1], x[:, 1], x[:, 1] + h, x[:, 1] - h])
    v = ridge(fields_at(contour, u1, u2)).reshape(4, m)
    return np.stack([v[0] - v[1], v[2] - v[3]], axis=1) / (2 * h)


def _cell_predictions(fa: FloatArray, fb: FloatArray) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """Per-cell root of the linearised pair (fa, fb) = 0 (bilinear gradients at the centre).

    Returns the predicted root in cell units (x along axis 0, y along axis 1, the cell
    spanning [0, 1]²) and a mask of cells whose prediction falls within one cell of it.
    """

    def corners(z: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        a = z
        b = np.roll(z, -1, axis=0)
        c = np.roll(z, -1, axis=1)
        d = np.roll(b, -1, axis=1)
        return 0.25 * (a + b + c + d), 0.5 * (b + d - a - c), 0.5 * (c + d - a - b)

    f0, fx, fy = corners(fa)
    g0, gx, gy = corners(fb)
    det = fx * gy - fy * gx
    ok = np.abs(det) > 1e-300
    dets = np.where(ok, det, 1.0)
    dx = -(gy * f0 - fy * g0) / dets
    dy = -(-gx * f0 + fx * g0) / dets
    x = 0.5 + dx
    y = 0.5 + dy
    ok &= (x > -0.5) & (x < 1.5) & (y > -0.5) & (y < 1.5)
    return x, y, ok


def _candidates(grid: GridFields, system: PairFn) -> tuple[FloatArray, FloatArray]:
    pf = grid.pairs
    fa, fb = system(pf)
    n = grid.n
    x, y, cells = _cell_predictions(fa, fb)
    feas = pf.feasible
    near_feasible = feas | np.roll(feas, -1, 0) | np.roll(feas, -1, 1) | np.roll(np.roll(feas, -1, 0), -1, 1)
    cells &= near_feasible
    idx = np.arange(n)
    # only one triangle: S is symmetric, the mirrored cells give the same pairs swapped
    ahead = (idx[None, :] - idx[:, None]) % n
    cells &= (ahead < n // 2 + 2) & (ahead > DIAGONAL_BAND * n)
    i, j = np.nonzero(cells)
    ds = grid.contour.perimeter / n
    s1 = (i + x[i, j]) * ds
    s2 = (j + y[i, j]) * ds
    u = grid.contour.u_of_s(np.concatenate([s1, s2]))
    return u[: i.size], u[i.size :]


def _unique_roots(u1: FloatArray, u2: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Roots with duplicates (to 1e-9 in u) removed; many cells converge to one root."""
    if u1.size == 0:
        return u1, u2
    key = np.round(np.stack([np.mod(u1, 1.0), np.mod(u2, 1.0)], axis=1) * 1e9).astype(np.int64)
    _, first = np.unique(key, axis=0, return_index=True)
    return u1[first], u2[first]


def _fold_partner_starts(
    contour: Contour, system: PairFn, u1: FloatArray, u2: FloatArray, step: float
) -> tuple[FloatArray, FloatArray]:
    """Extra Newton starts near each root where a second, close root may hide.

    Along the Jacobian's null direction (fold partners) and across nearby knot lines.
    """
    if u1.size == 0:
        return u1, u2
    h = 1e-7
    uu1 = np.concatenate([u1 + h, u1 - h, u1, u1])
    uu2 = np.concatenate([u2, u2, u2 + h, u2 - h])
    f1, f2 = system(fields_at(contour, uu1, uu2))
    m = u1.size
    f1, f2 = f1.reshape(4, m), f2.reshape(4, m)
    jac = np.empty((m, 2, 2))
    jac[:, 0, 0] = (f1[0] - f1[1]) / (2 * h)
    jac[:, 0, 1] = (f1[2] - f1[3]) / (2 * h)
    jac[:, 1, 0] = (f2[0] - f2[1]) / (2 * h)
    jac[:, 1, 1] = (f2[2] - f2[3]) / (2 * h)
    left, sing, vt = np.linalg.svd(jac)
    null = vt[:, 1, :]  # right singular vector of the smaller singular value
    # fold model along v: F(x + t v) ≈ t σ w + t²/2 F_vv (w the left singular vector), so
    # the partner root sits near t* = -2σ / (w · F_vv)
    hv = 1e-4
    vv1 = np.concatenate([u1 + hv * null[:, 0], u1 - hv * null[:, 0]])
    vv2 = np.concatenate([u2 + hv * null[:, 1], u2 - hv * null[:, 1]])
    g1, g2 = system(fields_at(contour, vv1, vv2))
    c1, c2 = system(fields_at(contour, u1, u2))
    fvv = np.stack([g1[:m] + g1[m:] - 2 * c1, g2[:m] + g2[m:] - 2 * c2], axis=1) / hv**2
    curv = np.einsum("ij,ij->i", left[:, :, 1], fvv)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_star = np.where(np.abs(curv) > 0, -2.0 * sing[:, 1] / curv, np.inf)
    t_star = np.where(np.abs(t_star) < 4 * step, t_star, 0.0)
    offsets = np.concatenate([np.array([-2.0, -1.0, 1.0, 2.0]) * step, np.zeros(3)])
    multiples = np.array([0, 0, 0, 0, 0.6, 1.0, 1.5])
    t = offsets[:, None] + multiples[:, None] * t_star[None, :]  # (7, m)
    keep = (t != 0).ravel()
    p1 = (u1[None, :] + t * null[None, :, 0]).ravel()[keep]
    p2 = (u2[None, :] + t * null[None, :, 1]).ravel()[keep]
    # dκ/ds jumps at the knots, so the critical set has corners on the knot lines u_i = j/n
    # and may cross a ridge on both sides of one: mirror each root across nearby knot lines
    n_ctrl = contour.n_control
    k1 = np.round(u1 * n_ctrl) / n_ctrl
    k2 = np.round(u2 * n_ctrl) / n_ctrl
    near1 = np.abs(u1 - k1) < 2 * step
    near2 = np.abs(u2 - k2) < 2 * step
    m1 = np.where(near1, 2 * k1 - u1, u1)
    m2 = np.where(near2, 2 * k2 - u2, u2)
    p1 = np.concatenate([p1, m1[near1], u1[near2], m1[near1 & near2]])
    p2 = np.concatenate([p2, u2[near1], m2[near2], m2[near1 & near2]])
    return p1, p2


def _newton(
    contour: Contour, system: PairFn, u1: FloatArray, u2: FloatArray, max_step: float, iterations: int = 40
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Vectorised 2-D Newton on ``system = 0`` in (u1, u2); returns refined u and |F|∞."""
    h = 1e-7
    x1, x2 = u1.copy(), u2.copy()
    res = np.full(x1.size, np.inf)
    active = np.ones(x1.size, dtype=bool)
    for _ in range(iterations):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        a, b = x1[idx], x2[idx]
        uu1 = np.concatenate([a, a + h, a - h, a, a])
        uu2 = np.concatenate([b, b, b, b + h, b - h])
        f1, f2 = system(fields_at(contour, uu1, uu2))
        m = idx.size
        f1 = f1.reshape(5, m)
        f2 = f2.reshape(5, m)
        r = np.maximum(np.abs(f1[0]), np.abs(f2[0]))
        res[idx] = r
        j11 = (f1[1] - f1[2]) / (2 * h)
        j12 = (f1[3] - f1[4]) / (2 * h)
        j21 = (f2[1] - f2[2]) / (2 * h)
        j22 = (f2[3] - f2[4]) / (2 * h)
        det = j11 * j22 - j12 * j21
        safe = np.abs(det) > 1e-300
        dets = np.where(safe, det, 1.0)
        d1 = np.where(safe, -(j22 * f1[0] - j12 * f2[0]) / dets, 0.0)
        d2 = np.where(safe, -(-j21 * f1[0] + j11 * f2[0]) / dets, 0.0)
        norm = np.hypot(d1, d2)
        scale = np.where(norm > max_step, max_step / np.where(norm > 0, norm, 1.0), 1.0)
        done = (r < 1e-14) | ~safe
        x1[idx] = np.where(done, a, a + d1 * scale)
        x2[idx] = np.where(done, b, b + d2 * scale)
        active[idx[done]] = False
        # a step of round-off size means the residual cannot fall further
        active[idx[(norm < 1e-13)]] = False
    # final residual at the returned points
    f1, f2 = system(fields_at(contour, x1, x2))
    res = np.maximum(np.abs(f1), np.abs(f2))
    return np.mod(x1, 1.0), np.mod(x2, 1.0), res


def _dedupe(found: list[tuple[str, float, float, float]], tol: float = 1e-7) -> list[tuple[str, float, float, float]]:
    """One entry per unordered pair and type, with u1 < u2."""
    out: list[tuple[str, float, float, float]] = []
    for typ, a, b, r in found:
        a, b = (a, b) if a <= b else (b, a)
        dup = False
        for k, (t2, a2, b2, r2) in enumerate(out):
            same = _torus_close(a, a2, tol) and _torus_close(b, b2, tol)
            swapped = _torus_close(a, b2, tol) and _torus_close(b, a2, tol)
            if t2 == typ and (same or swapped):
                if r < r2:
                    out[k] = (typ, a, b, r)
                dup = True
                break
        if not dup:
            out.append((typ, a, b, r))
    return out


def _torus_close(x: float, y: float, tol: float) -> bool:
    d = abs(x - y) % 1.0
    return min(d, 1.0 - d) < tol
