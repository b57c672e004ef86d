"""Seed grasps and the other extrema of S (MATH.md, "Seeds and other extrema of S").

Candidates come from grid cells where both fields of a pair change sign (type 1: sin β1 and
sin β2; type 2s: the symmetry and critical fields; type 2a: the anti-symmetry and critical
fields), with the neighbouring cells included so that a root near a cell edge is not lost.
Each candidate is refined by Newton on the spline (finite-difference Jacobian in u, steps
capped); unordered pairs are reported once, with u1 < u2.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from graspcore import _kernels, _seed_polish, _smooth_c
from graspcore._kernels import FieldId, SystemId
from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.cspace import GridFields, GridPairs
from graspcore.grasp import Grasp, PairFields, fields_at, frozen_from, frozen_instance, grasp_arrays
from graspcore.stability import (
    dynamic_classes,
    region_area,
    safe_intervals,
    spring_hessians_at,
    stability_scores,
)

PairFn = Callable[[PairFields | GridPairs], tuple[FloatArray, FloatArray]]

SEED_TYPES = ("1", "2s", "2a")
KINDS = ("min", "saddle", "regular")
RESIDUAL_TOL = 1e-10
# the two fields each seed type zeroes (the morph tracker and the bench read them too)
SEED_SYSTEMS: dict[str, PairFn] = {
    "1": lambda pf: (pf.sin_b1, pf.sin_b2),
    "2s": lambda pf: (pf.symmetry, pf.critical),
    "2a": lambda pf: (pf.anti_symmetry, pf.critical),
}
_SYSTEM_IDS = {"1": SystemId.TYPE1, "2s": SystemId.TYPE2S, "2a": SystemId.TYPE2A}  # the compiled kernels' ids
# Points with |s1 - s2| below this fraction of the perimeter are not reported: every field
# vanishes on the diagonal s1 = s2 (the fingers coincide) and grasps there need S -> inf.
DIAGONAL_BAND = 0.01
# Type 2 points needing more friction than this (α > 84°) are not reported: no real finger has
# it, and such points crowd the ill-conditioned strip near the diagonal.
S_MAX = 10.0
_TYPE2_CELL_S_MAX = 3.0 * S_MAX
# Bounds that keep degenerate shapes (circles: every diameter a seed, det J ≡ 0) fast.
MAX_CANDIDATES = 4096
MAX_ROOTS_PER_TYPE = 1000
# A root whose Jacobian has σ_min / σ_max below this lies on a continuum of roots.
ISOLATED = 1e-6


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
    spring_hessian : (2, 2) Hessian of P = |r1 - r2|²/2 in arc length (type 1; NaN otherwise).
    isolated : False where the point lies on a continuum of such points (the Jacobian of its
        equations is singular): e.g. mirror pairs on the straight sides of a wedge.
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
    isolated: bool = True

    @property
    def safe_range(self) -> FloatArray:
        """Half-width of each finger's safe interval (the smaller side), shape (2,)."""
        return np.minimum(-self.safe_interval[:, 0], self.safe_interval[:, 1])

    @property
    def friction(self) -> float:
        return self.grasp.friction

    def to_dict(self) -> dict[str, object]:
        """JSON form used by the CLI: the seed's class, its grasp and its stability figures."""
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
            "isolated": bool(self.isolated),
        }


def _finite_or_none(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def find_seeds(grid: GridFields, mu_static: float = 0.05, hull_starts: FloatArray | None = None) -> tuple[Seed, ...]:
    """All type 1 seeds and classified type 2s/2a points, ranked most stable first.

    See :func:`find_seeds_with_notes` (this drops the notes).
    """
    return find_seeds_with_notes(grid, mu_static, hull_starts)[0]


def find_seeds_with_notes(
    grid: GridFields,
    mu_static: float = 0.05,
    hull_starts: FloatArray | None = None,
    exclude: Callable[[str, FloatArray, FloatArray], NDArray[np.bool_]] | None = None,
) -> tuple[tuple[Seed, ...], tuple[str, ...]]:
    """Seeds, and notes on anything the search had to leave out.

    Parameters
    ----------
    grid : grid fields of the seed grid.
    mu_static : friction for the static safe ranges.
    hull_starts : optional (m, 2) extra type 1 starts (u1, u2), e.g. the local minima of the
        parallel-jaw profile: every type 1 seed on the convex hull is a zero of S(θ) there,
        so these starts catch the seeds the theory guarantees even where a sharp tip varies
        faster than a grid cell.

    exclude : optional ``exclude(type, u1, u2) -> (m,) bool``: roots it marks are dropped
        before seeds are built (the exact treatment of lines, arcs and corners replaces them).

    Returns
    -------
    seeds : ranked most stable first.
    notes : human-readable sentences, e.g. when a continuum of grasps (a circular arc, a
        straight wedge) made the points non-isolated and only isolated ones were kept.
    """
    contour = grid.contour
    found: list[tuple[str, float, float, float]] = []
    isolation: list[float] = []
    notes: list[str] = []
    band = DIAGONAL_BAND * contour.perimeter
    starts = _candidates(grid)
    for typ in SEED_TYPES:
        u1, u2 = starts[typ]
        if exclude is not None and u1.size:
            # starts in a block whose roots are dropped anyway (a continuum, or solved exactly)
            # only feed Newton and the de-duplication with more of them
            keep = ~exclude(typ, u1, u2)
            u1, u2 = u1[keep], u2[keep]
        if u1.size > MAX_CANDIDATES:
            # a degenerate system (det J ≡ 0 on a circle) makes every cell a candidate
            keep = np.linspace(0, u1.size - 1, MAX_CANDIDATES).astype(np.intp)
            u1, u2 = u1[keep], u2[keep]
        if typ == "1" and hull_starts is not None and len(hull_starts):
            u1 = np.concatenate([u1, hull_starts[:, 0]])
            u2 = np.concatenate([u2, hull_starts[:, 1]])
        if u1.size == 0:
            continue
        step = 2.0 / grid.n
        # good starts converge in under 6 steps; what has not by 8 is heading for the diagonal
        s1, s2 = u1, u2
        u1, u2, res = _newton_local(grid, typ, s1, s2, step)
        if not contour.is_piecewise:
            k1, k2 = _knot_side_starts(grid, s1, s2, u1[: s1.size], u2[: s1.size], res[: s1.size], step)
            if k1.size:
                q1, q2, qres = _newton_local(grid, typ, k1, k2, step)
                u1, u2, res = np.concatenate([u1, q1]), np.concatenate([u2, q2]), np.concatenate([res, qres])
        # a root next to a fold has its partner along the Jacobian's null direction, often in
        # the same cell: start again from there so that close min/saddle pairs both appear
        r1, r2 = _unique_roots(u1[res < RESIDUAL_TOL], u2[res < RESIDUAL_TOL])
        # roots deep in the diagonal band (every field vanishes on s1 = s2) are dropped below,
        # and partner starts around them only find more of them
        sr = contour.s_of_u(np.concatenate([r1, r2])).reshape(2, -1)
        r_gap = np.abs(sr[0] - sr[1])
        off_diagonal = np.minimum(r_gap, contour.perimeter - r_gap) > 0.5 * band
        r1, r2 = r1[off_diagonal], r2[off_diagonal]
        if r1.size <= MAX_ROOTS_PER_TYPE:
            p1, p2, parent = _fold_partner_starts(contour, typ, r1, r2, step)
            if p1.size:
                q1, q2, qres = _newton(contour, typ, p1, p2, max_step=step, iterations=10, parents=(r1, r2, parent))
                u1, u2, res = np.concatenate([u1, q1]), np.concatenate([u2, q2]), np.concatenate([res, qres])
        conv = np.flatnonzero(res < RESIDUAL_TOL)
        u1, u2, res = u1[conv], u2[conv], res[conv]
        pf = fields_at(contour, u1, u2)
        ok = pf.feasible
        s = contour.s_of_u(np.concatenate([u1, u2])).reshape(2, -1)
        gap = np.abs(s[0] - s[1])
        ok &= np.minimum(gap, contour.perimeter - gap) > band
        if typ != "1":
            # S = 0 points are the type 1 seeds; beyond S_MAX no finger holds anything
            ok &= (pf.friction > 1e-9) & (pf.friction <= S_MAX)
        if exclude is not None:
            ok &= ~exclude(typ, u1, u2)
        lo, hi, r = _dedupe(*_collapse_repeats(u1[ok], u2[ok], res[ok]))
        if not contour.is_piecewise:
            lo, hi, r = _polish_singular(contour, typ, lo, hi, r)
        roots = [(typ, x, y, z) for x, y, z in zip(lo.tolist(), hi.tolist(), r.tolist(), strict=True)]
        ratio = _isolation(contour, typ, lo, hi)
        if len(roots) > MAX_ROOTS_PER_TYPE:
            roots, ratio, note = _keep_isolated(contour, typ, roots, ratio)
            notes.append(note)
        found.extend(roots)
        isolation.extend(float(q) for q in ratio)
    return _make_seeds(contour, found, mu_static, [q > ISOLATED for q in isolation]), tuple(notes)


# roots whose Jacobian has σ_min / σ_max below this are polished (:mod:`graspcore._seed_polish`)
POLISH_BELOW = 1e-3


# per contour: the 1-D root finder on its exact mirror lines, or None (kept beside the contour,
# not in its memo: the arb balls do not pickle, and the app sends contours to a helper process)
_MIRROR: weakref.WeakKeyDictionary[Contour, _seed_polish.MirrorLine | None] = weakref.WeakKeyDictionary()


def _mirror_line(contour: Contour) -> _seed_polish.MirrorLine | None:
    """The 1-D root finder on the contour's exact mirror lines (None: no such line), once per
    contour."""
    if contour.is_piecewise:
        return None
    if contour not in _MIRROR:
        from graspcore.certify.mirror import exact_mirror_lines  # flint: only for B-splines

        lines = exact_mirror_lines(contour)
        _MIRROR[contour] = _seed_polish.MirrorLine(contour, lines) if lines else None
    return _MIRROR[contour]


def _polish_singular(
    contour: Contour, typ: str, lo: FloatArray, hi: FloatArray, res: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """On a B-spline with an exact mirror symmetry: roots at a singular Jacobian moved to the
    critical point of a field whose gradient vanishes there (a crossing of two branches of its
    zero set, as on a mirror line) where that point satisfies the system at least as well, and
    2s roots near a mirror line onto the sign change of G along it; then de-duplicated again
    (two starts that stalled on either side of one such root are one seed). Other roots and
    other contours are untouched."""
    if lo.size == 0 or lo.size > MAX_ROOTS_PER_TYPE:
        return lo, hi, res
    singular = np.flatnonzero(_isolation(contour, typ, lo, hi) < POLISH_BELOW)
    # only where an exact mirror symmetry makes such roots singular by construction (tested
    # only once a singular root is there)
    if singular.size == 0 or _mirror_line(contour) is None:
        return lo, hi, res
    lo, hi, res = lo.copy(), hi.copy(), res.copy()
    line = _mirror_line(contour) if typ == "2s" else None
    moved = False
    for i in singular.tolist():
        # a 2s root near a mirror line: the zero of G along the line bracketed by proven signs
        # (a root of the system); the seed moves there unless it already sits on it (to
        # 1e-12 spans: rounding for the residual)
        on_line = None if line is None else line.root_near(float(lo[i]), float(hi[i]))
        if line is not None and on_line is not None:
            if max(abs(on_line[0] - lo[i]), abs(on_line[1] - hi[i])) * line.n > 1e-12:
                lo[i], hi[i] = on_line
                res[i] = _residuals(contour, typ, np.array([on_line[0]]), np.array([on_line[1]]))[0]
                moved = True
            continue
        for row in _seed_polish.rows_by_gradient(contour, typ, float(lo[i]), float(hi[i])):
            got = _seed_polish.polish(contour, typ, float(lo[i]), float(hi[i]), row)
            if got is None:
                continue
            r = _residuals(contour, typ, np.array([got[0]]), np.array([got[1]]))[0]
            if r <= res[i]:
                lo[i], hi[i], res[i] = got[0], got[1], r
                moved = True
                break  # the field whose gradient vanishes is tried first
    return _dedupe(lo, hi, res) if moved else (lo, hi, res)


def _residuals(contour: Contour, typ: str, u1: FloatArray, u2: FloatArray) -> FloatArray:
    """max |equation| of seed system ``typ`` at (u1, u2) (the fields Newton zeroes), shape (m,)."""
    f, g = SEED_SYSTEMS[typ](fields_at(contour, u1, u2))
    return np.maximum(np.abs(f), np.abs(g))


def _keep_isolated(
    contour: Contour, typ: str, roots: list[tuple[str, float, float, float]], ratio: FloatArray
) -> tuple[list[tuple[str, float, float, float]], FloatArray, str]:
    """Too many roots: drop those on continua (singular Jacobian), keep at most the cap."""
    keep = np.flatnonzero(ratio > ISOLATED)
    if keep.size > MAX_ROOTS_PER_TYPE:
        friction = fields_at(contour, np.array([roots[i][1] for i in keep]), np.array([roots[i][2] for i in keep]))
        keep = np.sort(keep[np.argsort(friction.friction, kind="stable")[:MAX_ROOTS_PER_TYPE]])
    label = {"1": "type 1", "2s": "type 2s", "2a": "type 2a"}[typ]
    note = (
        f"{len(roots)} {label} points found, {len(roots) - int(np.sum(ratio > ISOLATED))} of them on continuous "
        f"families (a degenerate shape such as a circular arc or straight sides): {keep.size} isolated ones kept"
    )
    return [roots[i] for i in keep], ratio[keep], note


def _isolation(contour: Contour, typ: str, u1: FloatArray, u2: FloatArray) -> FloatArray:
    """σ_min / σ_max of the system's Jacobian at each root (0 on a continuum of roots)."""
    sing = _kernels.svd_2x2(_system_jacobians(contour, typ, u1, u2)).sigma
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(sing[:, 0] > 0, sing[:, 1] / sing[:, 0], 0.0)


def _system_jacobians(contour: Contour, typ: str, u1: FloatArray, u2: FloatArray) -> FloatArray:
    """Central-difference Jacobian of seed system ``typ`` in (u1, u2), shape (m, 2, 2)."""
    return _kernels.system_jacobians(
        contour.pieces, _SYSTEM_IDS[typ],
        np.ascontiguousarray(u1, dtype=np.float64), np.ascontiguousarray(u2, dtype=np.float64),
    )  # fmt: skip


_KIND_ORDER = {"min": 1, "saddle": 2, "regular": 3}


def rank_seeds(seeds: list[Seed]) -> tuple[Seed, ...]:
    """Most stable first: type 1 by the smaller finger safe range (larger first), then type 2
    minima by S (smaller first), then saddles and regular points by S."""
    order = _rank_order(seeds)
    # every field copied but the rank (dataclasses.replace would run __init__: 40 µs a seed)
    return tuple(frozen_instance(type(seeds[i]), **{**seeds[i].__dict__, "rank": r}) for r, i in enumerate(order))


def _rank_order(seeds: list[Seed]) -> list[int]:
    """The indices of ``seeds`` in :func:`rank_seeds`' order."""
    # the keys: type 1 by score (computed at once, row by row: the same floats), then kind and S
    t1 = [sd.type == "1" for sd in seeds]
    held = [sd.safe_interval for sd, one in zip(seeds, t1, strict=True) if one]
    scores = iter(stability_scores(np.array(held, dtype=np.float64).reshape(-1, 2, 2)).tolist())
    keys = [
        (0, -next(scores)) if one else (_KIND_ORDER[sd.kind], sd.grasp.friction)
        for sd, one in zip(seeds, t1, strict=True)
    ]
    return sorted(range(len(seeds)), key=keys.__getitem__)


def _make_seeds(
    contour: Contour,
    found: list[tuple[str, float, float, float]],
    mu_static: float,
    isolated: list[bool],
    ranked: bool = True,
    cls: type[Seed] | None = None,
    extra: list[dict[str, object]] | None = None,
) -> tuple[Seed, ...]:
    """Seeds from refined roots, batched: grasp, hull test, classification, the type 1 safe
    intervals, and the rank (each seed is built once, in its final order).

    ``ranked=False``: in the order of ``found``, every rank 0 (for a caller that ranks them
    with others). ``cls``: a subclass of :class:`Seed` to build instead, ``extra[i]`` the
    fields of seed i it adds or overrides (the caller gives every field the subclass adds)."""
    if not found:
        return ()
    u1 = np.array([f[1] for f in found])
    u2 = np.array([f[2] for f in found])
    arrays = grasp_arrays(contour, u1, u2)
    grasps = arrays.grasps()
    on_hull = contour.supports_at(arrays.points.reshape(-1, 2), arrays.normals.reshape(-1, 2)).reshape(-1, 2)
    both_on_hull = on_hull[:, 0] & on_hull[:, 1]
    types = [f[0] for f in found]
    kinds = classify_type2_batch(contour, types, u1, u2, arrays.jacobian)
    hessians = spring_hessians_at(arrays.points, arrays.normals, arrays.kappa)
    classes = dynamic_classes(hessians)
    intervals = np.full((len(found), 2, 2), np.nan)
    is_type1 = np.array(types) == "1"
    if np.any(is_type1):
        intervals[is_type1] = safe_intervals(contour, u1[is_type1], u2[is_type1], mu_static)
    if ranked:
        # the keys of rank_seeds, with the scores computed at once
        score = stability_scores(intervals).tolist()
        keys = [
            (0, -score[i]) if typ == "1" else (_KIND_ORDER[kinds[i]], grasps[i].friction) for i, typ in enumerate(types)
        ]
        order = sorted(range(len(found)), key=keys.__getitem__)
    else:
        order = list(range(len(found)))  # in the order found, every rank 0
    hessians[~is_type1] = np.nan  # the spring Hessian is reported for type 1 only
    # the region area is reported for type 1 only (NaN otherwise, below)
    area = [region_area(g.det_j, mu_static) if t == "1" else 0.0 for g, t in zip(grasps, types, strict=True)]
    hull = both_on_hull.tolist()
    seeds = []
    for rank, i in enumerate(order):
        typ, _, _, r = found[i]
        t1 = typ == "1"
        fields: dict[str, object] = dict(
            type=typ,
            kind="min" if t1 else kinds[i],
            grasp=grasps[i],
            residual=r,
            stability=classes[i] if t1 else None,
            on_hull=hull[i],
            safe_interval=intervals[i],
            mu_static=mu_static,
            region_area=area[i] if t1 else float("nan"),
            rank=rank if ranked else 0,
            spring_hessian=hessians[i],
            isolated=isolated[i],
        )
        if extra is not None:
            fields.update(extra[i])
        seeds.append(frozen_from(Seed if cls is None else cls, fields))
    return tuple(seeds)


def classify_type2(contour: Contour, typ: str, u1: float, u2: float) -> str:
    """'min', 'saddle' or 'regular' for a type 2 point (MATH.md, ridge test).

    V-shaped across the ridge |α1| = |α2| iff the gradients of |α1| and |α2| are
    antiparallel: for 2s (α1 = α2) the rows of J are antiparallel, for 2a (α1 = -α2) they are
    parallel. Along the ridge, the second difference of |α| at projected points tells a
    minimum from a maximum.
    """
    return classify_type2_batch(contour, [typ], np.array([u1]), np.array([u2]))[0]


_RIDGE_STEPS = np.array([2e-3, 5e-4])  # the finer decides unless lost in round-off
_RIDGE_FIELD_IDS = {"2s": FieldId.SYMMETRY, "2a": FieldId.ANTI_SYMMETRY}


def classify_type2_batch(
    contour: Contour, types: list[str], u1: FloatArray, u2: FloatArray, jacobian: FloatArray | None = None
) -> list[str]:
    """:func:`classify_type2` for many points (entries of type "1" come back as "min");
    ``jacobian`` (m, 2, 2), J at the points if known."""
    jac = fields_at(contour, u1, u2).jacobian() if jacobian is None else jacobian
    dot = np.einsum("ij,ij->i", jac[:, 0, :], jac[:, 1, :])
    out = ["min"] * len(types)
    for typ, fid in _RIDGE_FIELD_IDS.items():
        idx = np.array([i for i, t in enumerate(types) if t == typ], dtype=np.intp)
        if idx.size == 0:
            continue
        v_shaped = dot[idx] < 0 if typ == "2s" else dot[idx] > 0
        for i in idx[~v_shaped]:
            out[i] = "regular"
        ridge = idx[v_shaped]  # only a V across the ridge can be a minimum or a saddle
        if ridge.size == 0:
            continue
        diffs = _kernels.ridge_second_difference(contour.pieces, fid, u1[ridge], u2[ridge], _RIDGE_STEPS)
        # the finest difference decides unless it is lost in round-off
        d = np.where(np.abs(diffs[:, -1]) > 1e-12, diffs[:, -1], diffs[:, 0])
        for i, dd in zip(ridge, d, strict=True):
            out[i] = "min" if dd > 0 else "saddle"
    return out


def _candidates(grid: GridFields) -> dict[str, tuple[FloatArray, FloatArray]]:
    """Newton starts per seed type: cells whose linearised system has its root within one
    cell (one compiled scan for the three systems)."""
    pf = grid.pairs
    n = grid.n
    c = np.ascontiguousarray
    # sin β2 is the transpose of sin β1 (finger swap): read in place, not copied (a 512 kB
    # copy at grid 256, cache-cold after other work)
    fields = c(pf.sin_b1), pf.sin_b2, c(pf.symmetry), c(pf.anti_symmetry), c(pf.critical), c(pf.friction)
    # Type 2 points beyond S_MAX are not reported; a cell whose corners all need more than
    # three times that holds none (the reported ones lie in cells with a corner below 7 on
    # the samples), and such cells were most of the starts that never converged.
    system, i, j, x, y = _kernels.seed_cell_predictions(*fields, _band_cells(grid), _TYPE2_CELL_S_MAX)
    # Newton starts need no exact arc length: interpolate u between the grid nodes
    u_nodes = np.append(grid.frame.u, 1.0 + grid.frame.u[0])
    u = np.interp(np.concatenate([i + x, j + y]) % n, np.arange(n + 1), u_nodes) % 1.0
    u1, u2 = u[: i.size], u[i.size :]
    return {typ: (u1[system == sid], u2[system == sid]) for typ, sid in _SYSTEM_IDS.items()}


# a knot-side start sits this far (in u) from its knot: beyond Newton's difference step
# (1.5e-8), so its first Jacobian is the side's own, and far inside any cell
_KNOT_SIDE = 1e-6


def _knot_side_starts(
    grid: GridFields, u1: FloatArray, u2: FloatArray, r1: FloatArray, r2: FloatArray, res: FloatArray, step: float
) -> tuple[FloatArray, FloatArray]:
    """Extra Newton starts across the knot lines that cross the cells of starts that escaped.

    On a B-spline dκ/ds jumps at the knots u = j/m, so the critical field (it holds κ) has a
    kink on the knot lines: its slope on the two sides can differ a hundredfold. A cell the
    line crosses mixes both sides in its linear prediction, and a start on one side can miss
    a root just across the knot: Newton then runs to a root of the other side's smooth
    extension, or cycles between the two. So a start (u1, u2) whose Newton run (r1, r2, res)
    did not converge, or ended more than ``step`` away in u, and whose cell holds a knot in
    u1 (or u2) gets a twin on the knot's other side, :data:`_KNOT_SIDE` from it, the other
    coordinate kept (and one with both moved where both cells hold one). Starts that
    converged nearby get none (a twin would only find their root again).
    Returns the twins (p1, p2), shape (k,) each.
    """

    def c(a: FloatArray) -> FloatArray:
        return np.ascontiguousarray(a, dtype=np.float64)

    # compiled in one pass (the same arithmetic as the numpy version it replaced)
    nodes, m = c(grid.frame.u), grid.contour.n_pieces
    return _smooth_c.knot_side_starts(
        nodes, m, c(u1), c(u2), c(r1), c(r2), c(res), float(step), RESIDUAL_TOL, _KNOT_SIDE
    )


def _band_cells(grid: GridFields) -> int:
    """Cells of the diagonal band the scan skips: ``int(0.01 n)`` on the uniform grid; on a
    grid refined at tight bends, as many as the longest cell fits in 1% of L (so that no cell
    farther than the band from the diagonal is skipped)."""
    n = grid.n
    s = np.asarray(grid.frame.s)
    longest = float(np.max(np.diff(np.append(s, s[0] + grid.contour.perimeter))))
    uniform = grid.contour.perimeter / n
    if longest >= uniform * (1.0 - 1e-9):
        return int(DIAGONAL_BAND * n)
    return int(DIAGONAL_BAND * grid.contour.perimeter / longest)


def _newton_local(
    grid: GridFields, typ: str, u1: FloatArray, u2: FloatArray, step: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`_newton` (8 iterations) with steps capped at ``step``; where a grid refined at a
    tight bend has cells shorter than half the longest, the starts in them are run a second
    time with steps capped at twice their cell's width in u (a step of 2/n can leave the
    bend), grouped by powers of two, and both results returned (the roots are de-duplicated
    later)."""
    out = _newton(grid.contour, typ, u1, u2, max_step=step, iterations=8)
    short = _short_cells(grid)
    if short is None or u1.size == 0:
        return out
    u_nodes = np.asarray(grid.frame.u)
    width = np.diff(np.append(u_nodes, 1.0 + u_nodes[0]))
    cell_step = np.where(short, 2.0 * width, step)
    local = np.full(u1.size, step)
    for u in (u1, u2):
        cell = (np.searchsorted(u_nodes, np.mod(u, 1.0), side="right") - 1) % u_nodes.size
        local = np.minimum(local, cell_step[cell])
    group = np.floor(np.log2(np.maximum(local, 1e-300)))
    parts = [out]
    for g in np.unique(group[local < step]):
        at = np.flatnonzero((local < step) & (group == g))
        parts.append(_newton(grid.contour, typ, u1[at], u2[at], max_step=float(2.0**g), iterations=8))
    return tuple(np.concatenate([p[k] for p in parts]) for k in range(3))  # type: ignore[return-value]


# per grid: its short cells (read by every seed system's Newton runs, up to six per analysis)
_SHORT: weakref.WeakKeyDictionary[GridFields, NDArray[np.bool_] | None] = weakref.WeakKeyDictionary()


def _short_cells(grid: GridFields) -> NDArray[np.bool_] | None:
    """Which cells of ``grid`` are shorter than half its longest (arc length), or None if none is."""
    if grid in _SHORT:
        return _SHORT[grid]
    s = np.asarray(grid.frame.s)
    length = np.diff(np.append(s, s[0] + grid.contour.perimeter))
    short = length < 0.5 * float(np.max(length))
    got = short if np.any(short) else None
    _SHORT[grid] = got
    return got


def _unique_roots(u1: FloatArray, u2: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Roots with duplicates (to 1e-9 in u) removed; many cells converge to one root."""
    if u1.size == 0:
        return u1, u2
    _, first = np.unique(_pair_keys(np.mod(u1, 1.0), np.mod(u2, 1.0), 1e9), return_index=True)
    return u1[first], u2[first]


def _pair_keys(a: FloatArray, b: FloatArray, scale: float) -> NDArray[np.int64]:
    """One int64 per pair of values in [0, 1]: both rounded to 1/scale (scale <= 1e9 < 2^30),
    so that a 1-D unique replaces the slow row-wise one."""
    return np.round(a * scale).astype(np.int64) * (1 << 31) + np.round(b * scale).astype(np.int64)


def _fold_partner_starts(
    contour: Contour, typ: str, u1: FloatArray, u2: FloatArray, step: float
) -> tuple[FloatArray, FloatArray, NDArray[np.intp]]:
    """Extra Newton starts near each root where a second, close root may hide (compiled).

    Along the Jacobian's null direction v (fold partners): with F(x + t v) ≈ t σ w + t²/2
    F_vv (σ_min, w its left singular vector, F_vv by a second difference with h = 1e-4),
    the partner root sits near t* = -2σ / (w · F_vv); the starts are 0.6, 1 and 1.5 t*
    (where |t*| < 4 steps), and one step either way as a hedge for a poor fold model (starts
    two steps away were dropped: on 87 shapes they never added or changed a seed). And
    across nearby knot lines: dκ/ds jumps at the knots, so the critical set has corners on
    the knot lines u_i = j/n and may cross a ridge on both sides of one, so each root within
    two steps of a knot line is mirrored across it.
    Returns the starts (p1, p2) and the index of the root each comes from.
    """
    if u1.size == 0:
        return u1, u2, np.zeros(0, dtype=np.intp)
    return _kernels.fold_partner_starts(
        contour.pieces, _SYSTEM_IDS[typ],
        np.ascontiguousarray(u1, dtype=np.float64), np.ascontiguousarray(u2, dtype=np.float64), step,
    )  # fmt: skip


def _newton(
    contour: Contour,
    typ: str,
    u1: FloatArray,
    u2: FloatArray,
    max_step: float,
    iterations: int = 40,
    parents: tuple[FloatArray, FloatArray, NDArray[np.intp]] | None = None,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """2-D Newton on the system of seed type ``typ`` in (u1, u2) (compiled); returns refined u
    and |F|∞. With ``parents`` (roots r1, r2 and each start's index into them), starts that
    fall back onto their own root are abandoned (residual inf)."""
    sid = _SYSTEM_IDS[typ]
    if parents is None:
        pa = pb = np.zeros(0)
    else:
        pa, pb = np.ascontiguousarray(parents[0][parents[2]]), np.ascontiguousarray(parents[1][parents[2]])
    return _kernels.newton(
        contour.pieces, sid, np.ascontiguousarray(u1),
        np.ascontiguousarray(u2), max_step, iterations, pa, pb,
    )  # fmt: skip


def _collapse_repeats(u1: FloatArray, u2: FloatArray, res: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Unordered pairs that agree to 1e-8 in u collapsed to one (the smallest residual kept).

    Many starts converge to the same root; this numpy pass leaves :func:`_dedupe` only the
    distinct ones to merge within its tolerance.
    """
    if u1.size == 0:
        return u1, u2, res
    a, b = np.mod(u1, 1.0), np.mod(u2, 1.0)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    order = np.argsort(res, kind="stable")
    _, first = np.unique(_pair_keys(lo[order], hi[order], 1e8), return_index=True)
    pick = order[np.sort(first)]
    return lo[pick], hi[pick], res[pick]


def _dedupe(
    u1: FloatArray, u2: FloatArray, res: FloatArray, tol: float = 1e-6
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """One entry per unordered pair of one seed type, with u1 < u2, the smallest residual
    kept; returns (lo, hi, residual), smallest residual first.

    Roots closer than ``tol`` in u (about 1e-7 of the perimeter) are one root: distinct
    roots that close are not resolvable in double precision near a fold. Compiled pairwise
    test (the lists are short once :func:`_collapse_repeats` has run).
    """
    a, b = np.mod(u1, 1.0), np.mod(u2, 1.0)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    order = np.argsort(res, kind="stable")
    keep = _kernels.distinct_pairs(np.zeros(lo.size, dtype=np.intp), lo, hi, order, tol)
    idx = order[keep[order]]
    return lo[idx], hi[idx], res[idx]
