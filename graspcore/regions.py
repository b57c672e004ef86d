"""The force-closure regions {S < μ} exactly: a merge tree of the minima and saddles of S.

In the feasible interior every critical point of S is a seed (docs/MATH.md, "Regions
exactly"): the type 1 seeds and type 2 minima, where a region is born, and the type 2 saddles,
where two regions may join. S tends to infinity at the infeasible boundary and at the diagonal,
so the sublevel sets stay inside the feasible interior and their components follow from the
0-th persistent homology of S: a union-find of the minima in order of S, joined at each
saddle's S by the two minima its descending paths reach.

Each saddle lies on a ridge |α1| = |α2| of S = max(|tan α1|, |tan α2|) that is V-shaped across
and has a maximum along it; its two descending paths start along the ridge, one each way.
They are followed on the spline (no grid): steepest descent of the maximum of the four smooth
pieces ±tan α1, ±tan α2, in the direction of minus the least-norm element of the convex hull of
the gradients of the pieces within ε of the maximum (ε shrinks with the step, which a
backtracking search sets). On a V-shaped ridge that direction runs along the ridge; elsewhere
it is the gradient of the one piece in charge. A path ends where no step lowers S, at a
minimum: it is named by the nearest seed minimum, with the finger swap taken into account
(the grasp (s1, s2) is the grasp (s2, s1)). The count is then ``#births < μ - #merges < μ``,
and it does not depend on any grid.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from graspcore._types import FloatArray, IntArray
from graspcore.contour import Contour
from graspcore.grasp import fields_at
from graspcore.seeds import Seed

# Descent controls, in the spline parameter u (u in [0, 1) along each finger).
_START_STEP = 2e-4  # first step off the saddle along the ridge
_MAX_STEP = 2e-2
_MIN_STEP = 1e-12
_MAX_ITER = 4000
_ARMIJO = 1e-4
# An end point within this (in u, max over fingers, torus-wrapped) of a listed minimum is it.
_MATCH = 2e-3
# Points with S below this are at a type 1 seed (S = 0 exactly there).
_S_ZERO = 1e-11
# A path whose S falls below this fraction of the lowest saddle's S is inside the small
# parallelogram {S < ε} around one type 1 seed (S = 0 only at type 1 seeds, and no two of these
# parallelograms meet below the lowest saddle): it ends there.
_TYPE1_STOP = 1e-3
_FAMILY_STEP = 4e-3  # walk along a flat bottom (a continuum of minima), in u


@dataclass(frozen=True, eq=False)
class MergeTree:
    """0-th persistence of the sublevel sets {S < μ} modulo the finger swap.

    Attributes
    ----------
    births : (k,) S of each minimum (node), sorted increasing; 0 for type 1 seeds.
    minima : (k, 2) spline parameters (u1, u2) of each node's minimum.
    kinds : (k,) seed type of each node ("1", "2s", "2a"; "?" for a minimum that the seed list
        does not hold, reached by a descending path, e.g. on a continuum of minima).
    merges : (m,) S of each saddle that joins two different regions, sorted increasing.
    merge_pairs : (m, 2) the nodes each of those saddles joins (the older region's root first:
        the younger, higher-born region dies there, the elder rule).
    loops : (p,) S of the saddles whose two paths reach the same region (they close a loop of
        the region instead of joining two).
    deaths : (k,) S at which each node's region joins an older one; +inf for the survivors.
    unmatched : number of descending paths that did not end at a listed minimum.
    """

    births: FloatArray
    minima: FloatArray
    kinds: tuple[str, ...]
    merges: FloatArray
    merge_pairs: IntArray
    loops: FloatArray
    deaths: FloatArray
    unmatched: int = 0

    def count(self, mu: float) -> int:
        """Number of distinct force-closure regions (components of {S < μ} modulo the swap)."""
        return int(np.count_nonzero(self.births < mu)) - int(np.count_nonzero(self.merges < mu))

    def counts(self, mu: ArrayLike) -> IntArray:
        """:meth:`count` at each of ``mu`` (any shape)."""
        m = np.asarray(mu, dtype=np.float64)
        born = np.searchsorted(self.births, m, side="left")
        merged = np.searchsorted(self.merges, m, side="left")
        return (born - merged).astype(np.intp)

    def events(self, mu_max: float = np.inf) -> list[tuple[float, str, int]]:
        """Births and merges up to ``mu_max`` in order of S: ``(S, "birth" | "merge", count after)``."""
        ev = [(float(b), "birth") for b in self.births if b <= mu_max]
        ev += [(float(s), "merge") for s in self.merges if s <= mu_max]
        ev.sort(key=lambda e: (e[0], e[1] == "merge"))  # a saddle is never below the minima it joins
        out: list[tuple[float, str, int]] = []
        n = 0
        for s, kind in ev:
            n += 1 if kind == "birth" else -1
            out.append((s, kind, n))
        return out

    def to_dict(self) -> dict[str, object]:
        return {
            "births": [float(b) for b in self.births],
            "birth_types": list(self.kinds),
            "merges": [float(s) for s in self.merges],
            "merge_pairs": self.merge_pairs.tolist(),
            "loops": [float(s) for s in self.loops],
            "unmatched_paths": int(self.unmatched),
        }


def merge_tree(contour: Contour, seeds: Sequence[Seed]) -> MergeTree:
    """The merge tree of {S < μ} from the seeds' minima and saddles (see the module docstring).

    A continuum of minima (two parallel straight sides, mirror pairs on a straight wedge) is
    one minimum: listed minima that lie on no isolated point, and path ends that match no
    listed minimum, are one node where S stays at their common level along the straight
    segment (in arc length) between them.
    """
    mins = [sd for sd in seeds if sd.kind == "min"]
    saddles = [sd for sd in seeds if sd.type != "1" and sd.kind == "saddle"]
    node_u = [np.asarray(sd.grasp.u, dtype=np.float64) for sd in mins]
    node_s = [0.0 if sd.type == "1" else float(sd.grasp.friction) for sd in mins]
    node_kind = [sd.type for sd in mins]
    flat = [not sd.isolated for sd in mins]
    unmatched = 0
    ends_at: list[tuple[float, int, int]] = []
    if saddles:
        starts, owner, level = _path_starts(contour, saddles)
        ends, end_s, ok = descend(contour, starts, s_stop=min(1e-4, _TYPE1_STOP * float(np.min(level))))
        end_node = np.full(ends.shape[0], -1, dtype=np.intp)
        for p in range(ends.shape[0]):
            if not ok[p]:
                continue
            k = _match(ends[p], node_u)
            if k < 0:
                # a minimum the seed list does not hold (e.g. on a continuum of minima)
                node_u.append(np.mod(ends[p], 1.0))
                node_s.append(float(end_s[p]) if end_s[p] > _S_ZERO else 0.0)
                node_kind.append("?")
                flat.append(True)
                k = len(node_u) - 1
                unmatched += 1
            end_node[p] = k
        for i in range(len(saddles)):
            a, b = end_node[owner == i]
            if a >= 0 and b >= 0:
                ends_at.append((float(level[i]), int(a), int(b)))
    keep, where = _collapse_families(contour, node_u, node_s, flat)
    joins = [(s, int(where[a]), int(where[b])) for s, a, b in ends_at]
    # a family whose flat bottom spills over at one end is no basin: it joins the region
    # below at its own level (born and joined at one S, it never counts)
    fam = [k for k in keep if flat[k]]
    if fam:
        spill, froms = _family_spills(contour, np.array([node_u[k] for k in fam]), np.array([node_s[k] for k in fam]))
        if spill.shape[0]:
            ends, _, ok = descend(contour, spill, s_stop=1e-12)
            for q in range(spill.shape[0]):
                k = _match(ends[q], node_u) if ok[q] else -1
                if k >= 0:
                    joins.append((float(node_s[fam[froms[q]]]), int(where[fam[froms[q]]]), int(where[k])))
    births = np.array([node_s[k] for k in keep], dtype=np.float64)
    minima = np.array([node_u[k] for k in keep], dtype=np.float64).reshape(-1, 2)
    return _persistence(births, minima, tuple(node_kind[k] for k in keep), joins, unmatched)


def _collapse_families(
    contour: Contour, node_u: Sequence[FloatArray], node_s: Sequence[float], flat: Sequence[bool]
) -> tuple[list[int], IntArray]:
    """Nodes kept (one per family of non-isolated minima) and, per node, its kept index."""
    n = len(node_u)
    parent = list(range(n))

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    cand = [k for k in range(n) if flat[k]]
    for i, a in enumerate(cand):
        for b in cand[i + 1 :]:
            if find(a) != find(b) and _same_flat_bottom(contour, node_u[a], node_u[b], node_s[a], node_s[b]):
                parent[find(b)] = find(a)
    # the representative of each family is its lowest member
    best: dict[int, int] = {}
    for k in range(n):
        r = find(k)
        if r not in best or node_s[k] < node_s[best[r]]:
            best[r] = k
    keep = sorted(best.values())
    index = {k: i for i, k in enumerate(keep)}
    where = np.array([index[best[find(k)]] for k in range(n)], dtype=np.intp)
    return keep, where


def _family_spills(contour: Contour, u: FloatArray, level: FloatArray) -> tuple[FloatArray, IntArray]:
    """Walk each flat bottom along its ridge both ways while S stays at its level; where S falls
    below it, the point there (a descent start) and the family's index."""
    starts: list[FloatArray] = []
    froms: list[int] = []
    for f in range(u.shape[0]):
        tol = 1e-9 * max(1.0, float(level[f]))
        for direction in (1.0, -1.0):
            x = np.mod(u[f : f + 1].copy(), 1.0)
            for _ in range(int(1.0 / _FAMILY_STEP)):
                vals, grads, _, _ = _pieces(contour, x)
                pa = int(np.argmax(vals[0, 0:2]))
                pb = 2 + int(np.argmax(vals[0, 2:4]))
                normal = grads[0, pa] - grads[0, pb]
                nn = float(np.hypot(normal[0], normal[1]))
                if not nn > 0:
                    break
                tangent = direction * np.array([-normal[1], normal[0]]) / nn
                y = x + _FAMILY_STEP * tangent
                for _ in range(3):  # back onto the ridge f_a = f_b
                    yv, yg, _, _ = _pieces(contour, np.mod(y, 1.0))
                    dg = yg[0, pa] - yg[0, pb]
                    dd = float(dg @ dg)
                    va, vb = float(yv[0, pa]), float(yv[0, pb])
                    if not (dd > 0 and math.isfinite(va) and math.isfinite(vb)):
                        break  # a branch is infinite here (a finger would pull): no ridge to follow
                    y = y - (va - vb) / dd * dg
                y = np.mod(y, 1.0)
                sy = float(_pieces(contour, y)[2][0])
                if sy > level[f] + tol or not np.isfinite(sy):
                    break  # the bottom rises: the family is a basin on this side
                if sy < level[f] - tol:
                    starts.append(y[0])
                    froms.append(f)
                    break
                x = y
    return np.array(starts, dtype=np.float64).reshape(-1, 2), np.array(froms, dtype=np.intp)


def _same_flat_bottom(contour: Contour, ua: FloatArray, ub: FloatArray, sa: float, sb: float) -> bool:
    """S stays at the common level of two minima along the straight arc-length segment between
    them (either finger order, across the seams)."""
    level = max(sa, sb)
    tol = 1e-7 * max(1.0, level) + 1e-10
    if abs(sa - sb) > tol:
        return False
    L = contour.perimeter
    a = contour.s_of_u(np.mod(ua, 1.0))
    t = np.linspace(0.0, 1.0, 129)[:, None]
    for b in (contour.s_of_u(np.mod(ub, 1.0)), contour.s_of_u(np.mod(ub[::-1], 1.0))):
        delta = np.mod(b - a + 0.5 * L, L) - 0.5 * L
        path = contour.u_of_s(np.mod(a + t * delta, L).ravel()).reshape(-1, 2)
        if np.all(fields_at(contour, path[:, 0], path[:, 1]).friction <= level + tol):
            return True
    return False


def _persistence(
    births: FloatArray, minima: FloatArray, kinds: tuple[str, ...], joins: list[tuple[float, int, int]], unmatched: int
) -> MergeTree:
    """Union-find with the elder rule; nodes renumbered in order of birth."""
    order = np.argsort(births, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    parent = list(range(order.size))

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    merges: list[float] = []
    pairs: list[tuple[int, int]] = []
    loops: list[float] = []
    deaths = np.full(order.size, np.inf)
    for s, a, b in sorted(joins):
        ra, rb = find(int(rank[a])), find(int(rank[b]))
        if ra == rb:
            loops.append(s)
            continue
        old, young = min(ra, rb), max(ra, rb)  # renumbered by birth: the smaller index is older
        parent[young] = old
        deaths[young] = s
        merges.append(s)
        pairs.append((old, young))
    return MergeTree(
        births=births[order].astype(np.float64),
        minima=minima[order].astype(np.float64) if minima.size else np.zeros((0, 2)),
        kinds=tuple(kinds[i] for i in order),
        merges=np.array(merges, dtype=np.float64),
        merge_pairs=np.array(pairs, dtype=np.intp).reshape(-1, 2),
        loops=np.array(loops, dtype=np.float64),
        deaths=deaths,
        unmatched=unmatched,
    )


def _path_starts(contour: Contour, saddles: Sequence[Seed]) -> tuple[FloatArray, IntArray, FloatArray]:
    """Two starts per saddle, a small step either way along its ridge, where S is below the
    saddle's; returns starts (2m, 2) in u, the saddle index of each, and the saddles' S."""
    u = np.array([sd.grasp.u for sd in saddles], dtype=np.float64)
    level = np.array([sd.grasp.friction for sd in saddles], dtype=np.float64)
    _, grads, _, alpha = _pieces(contour, u)
    # ridge of 2s: α1 = α2, normal ∇(α1 - α2); of 2a: α1 = -α2, normal ∇(α1 + α2)
    sign = np.array([-1.0 if sd.type == "2s" else 1.0 for sd in saddles])
    g1 = grads[:, 0] * np.cos(alpha[:, 0:1]) ** 2  # ∇α1 (the piece tan α1 is sec² α1 ∇α1)
    g2 = grads[:, 2] * np.cos(alpha[:, 1:2]) ** 2
    normal = g1 + sign[:, None] * g2
    tangent = np.stack([-normal[:, 1], normal[:, 0]], axis=1)
    tangent /= np.maximum(np.hypot(tangent[:, 0], tangent[:, 1]), 1e-300)[:, None]
    starts = np.empty((2 * len(saddles), 2))
    owner = np.repeat(np.arange(len(saddles)), 2)
    for k, direction in enumerate((1.0, -1.0)):
        step = np.full(len(saddles), _START_STEP)
        pts = u + direction * step[:, None] * tangent
        for _ in range(30):  # shrink the step until S is below the saddle (it is a maximum along the ridge)
            s = fields_at(contour, np.mod(pts[:, 0], 1.0), np.mod(pts[:, 1], 1.0)).friction
            bad = ~(s < level)
            if not np.any(bad):
                break
            step[bad] *= 0.5
            pts[bad] = u[bad] + direction * step[bad, None] * tangent[bad]
        starts[k::2] = pts
    return np.mod(starts, 1.0), owner, level


def _pieces(contour: Contour, u: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The four smooth pieces of S and their gradients in u.

    Returns
    -------
    values : (m, 4) tan α1, -tan α1, tan α2, -tan α2 (+inf where infeasible).
    grads : (m, 4, 2) their gradients with respect to (u1, u2).
    friction : (m,) S, the largest piece.
    alpha : (m, 2) α1, α2.
    """
    a, b = np.mod(u[:, 0], 1.0), np.mod(u[:, 1], 1.0)
    pf = fields_at(contour, a, b)
    speed = contour.frame(np.concatenate([a, b]), with_s=False, with_dkappa=False).speed.reshape(2, -1).T
    jac = pf.jacobian() * speed[:, None, :]  # ∂α_i/∂u_j = ∂α_i/∂s_j ds_j/du_j
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = pf.sin_b1 / pf.cos_b1
        t2 = -pf.sin_b2 / pf.cos_b2
        sec1 = 1.0 / (pf.cos_b1 * pf.cos_b1)
        sec2 = 1.0 / (pf.cos_b2 * pf.cos_b2)
    feasible = pf.feasible
    values = np.stack([t1, -t1, t2, -t2], axis=1)
    values[~feasible] = np.inf
    g1 = jac[:, 0, :] * sec1[:, None]
    g2 = jac[:, 1, :] * sec2[:, None]
    grads = np.stack([g1, -g1, g2, -g2], axis=1)
    alpha = np.stack([pf.alpha1, pf.alpha2], axis=1).astype(np.float64)
    return values, grads, np.max(values, axis=1), alpha


def _least_norm(grads: FloatArray, active: NDArray[np.bool_]) -> FloatArray:
    """Least-norm point of the convex hull of the active gradients, per row.

    grads (m, 4, 2), active (m, 4) with at least one True per row; returns (m, 2). In the plane
    the least-norm point is a vertex, a point on an edge, or the origin inside a triangle.
    """
    m = grads.shape[0]
    best = np.full((m, 2), np.nan)
    best_n = np.full(m, np.inf)

    def offer(p: FloatArray, ok: NDArray[np.bool_]) -> None:
        nrm = np.einsum("ij,ij->i", p, p)
        better = ok & (nrm < best_n)
        best[better] = p[better]
        best_n[better] = nrm[better]

    for i in range(4):
        offer(grads[:, i], active[:, i])
    for i in range(4):
        for j in range(i + 1, 4):
            a, b = grads[:, i], grads[:, j]
            e = b - a
            ee = np.einsum("ij,ij->i", e, e)
            with np.errstate(divide="ignore", invalid="ignore"):
                t = np.clip(-np.einsum("ij,ij->i", a, e) / ee, 0.0, 1.0)
            t = np.where(ee > 0, t, 0.0)
            offer(a + t[:, None] * e, active[:, i] & active[:, j])
    for i, j, k in ((0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3)):
        a, b, c = grads[:, i], grads[:, j], grads[:, k]
        d1 = _cross(b - a, -a)
        d2 = _cross(c - b, -b)
        d3 = _cross(a - c, -c)
        inside = ((d1 >= 0) & (d2 >= 0) & (d3 >= 0)) | ((d1 <= 0) & (d2 <= 0) & (d3 <= 0))
        offer(np.zeros((m, 2)), inside & active[:, i] & active[:, j] & active[:, k])
    return best


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    return a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]


def descend(
    contour: Contour, starts: ArrayLike, s_stop: float = _S_ZERO
) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """Follow steepest descent of S on the spline from each start to a minimum.

    Parameters
    ----------
    contour : the outline.
    starts : (m, 2) feasible parameter pairs (u1, u2).
    s_stop : a path also ends once S falls below this (at a type 1 seed, where S = 0).

    Returns
    -------
    ends : (m, 2) end points in u (mod 1).
    friction : (m,) S there.
    converged : (m,) the path stopped because no step lowers S (rather than the step limit).
    """
    x = np.array(starts, dtype=np.float64).reshape(-1, 2)
    m = x.shape[0]
    vals, grads, s, _ = _pieces(contour, x)
    h = np.full(m, 10 * _START_STEP)
    done = ~np.isfinite(s)
    converged = np.zeros(m, dtype=bool)
    for _ in range(_MAX_ITER):
        idx = np.flatnonzero(~done)
        if idx.size == 0:
            break
        gnorm = np.max(np.hypot(grads[idx, :, 0], grads[idx, :, 1]), axis=1)
        # pieces within a step's change of S are in charge; never both signs of one finger's
        # tan α unless S itself is about zero (at a type 1 seed), so ε is at most S / 2
        eps = np.minimum(h[idx] * gnorm, 0.5 * s[idx])
        active = vals[idx] >= (s[idx] - eps)[:, None]
        p = _least_norm(grads[idx], active)
        pn = np.hypot(p[:, 0], p[:, 1])
        stationary = (pn <= 1e-12 * np.maximum(gnorm, 1e-300)) & (h[idx] <= 1e3 * _MIN_STEP)
        zero = s[idx] <= s_stop
        stop = stationary | zero
        converged[idx[stop]] = True
        done[idx[stop]] = True
        idx, p, pn, active = idx[~stop], p[~stop], pn[~stop], active[~stop]
        if idx.size == 0:
            break
        with np.errstate(divide="ignore", invalid="ignore"):
            d = np.where(pn[:, None] > 0, -p / pn[:, None], 0.0)
        trial = np.mod(x[idx] + h[idx, None] * d, 1.0)
        tv, tg, ts, _ = _pieces(contour, trial)
        # on a ridge (a piece of each finger in charge) the step leaves the ridge by its
        # curvature: a Newton step back onto it lets the next step be long
        ridge = np.flatnonzero(np.any(active[:, 0:2], axis=1) & np.any(active[:, 2:4], axis=1) & np.isfinite(ts))
        if ridge.size:
            pa = np.argmax(tv[ridge, 0:2], axis=1)
            pb = 2 + np.argmax(tv[ridge, 2:4], axis=1)
            gap = tv[ridge, pa] - tv[ridge, pb]
            dg = tg[ridge, pa] - tg[ridge, pb]
            dd = np.einsum("ij,ij->i", dg, dg)
            with np.errstate(divide="ignore", invalid="ignore"):
                back = np.where(dd[:, None] > 0, -(gap / dd)[:, None] * dg, 0.0)
            back *= np.minimum(1.0, h[idx[ridge]] / np.maximum(np.hypot(back[:, 0], back[:, 1]), 1e-300))[:, None]
            proj = np.mod(trial[ridge] + back, 1.0)
            pv, pg, ps, _ = _pieces(contour, proj)
            lower = ps < ts[ridge]
            r = ridge[lower]
            trial[r], tv[r], tg[r], ts[r] = proj[lower], pv[lower], pg[lower], ps[lower]
        accept = (pn > 0) & (ts < s[idx] - _ARMIJO * h[idx] * pn)
        a = idx[accept]
        x[a], vals[a], grads[a], s[a] = trial[accept], tv[accept], tg[accept], ts[accept]
        h[a] = np.minimum(h[a] * 2.0, _MAX_STEP)
        r = idx[~accept]
        h[r] *= 0.3
        small = r[h[r] < _MIN_STEP]
        converged[small] = True
        done[small] = True
    return np.mod(x, 1.0), s, converged


def _torus_gap(a: FloatArray, b: FloatArray) -> float:
    d = np.abs(np.mod(a - b + 0.5, 1.0) - 0.5)
    return float(np.max(d))


def _match(end: FloatArray, nodes: Sequence[FloatArray]) -> int:
    """Index of the node within ``_MATCH`` of ``end`` (either finger order), else -1."""
    best, best_d = -1, _MATCH
    for k, u in enumerate(nodes):
        d = min(_torus_gap(end, u), _torus_gap(end, u[::-1]))
        if d < best_d:
            best, best_d = k, d
    return best
