"""Joint least-squares refinement of a fitted closed path of lines and tangent fillet arcs.

:func:`graspcore.outline_fit.fit_outline` fits each line and arc on its own run, with its
ends pinned to the run's ends; the assembled path then carries the end samples' noise (a
sampled slot's residual is 1.7 times the noise's). Here the whole path is refined at once,
with its structure kept exact by the parametrisation itself:

- the lines of one direction group (parallel or perpendicular sides, as
  ``_snap_directions`` made them) share one angle φ; each line has its own offset d, its
  carrier being ``ν(φ) · p = d`` with ν the left normal of its direction;
- a fillet between two non-parallel lines has its radius r as its parameter: its centre is
  where the two carriers moved by r towards the centre's side meet, its ends the feet of the
  centre on them (tangent by construction);
- a fillet between antiparallel lines (a slot's end) has radius half their distance and its
  centre's position s along them as its parameter;
- corners between lines are the carriers' intersections.

Each sample keeps the piece nearest to it on the first path; its residual is its signed
distance to that piece's carrier (line or circle), so the problem is a smooth nonlinear least
squares (Levenberg-Marquardt). The refined path is returned only if it is a valid
path with the same pieces (no line reversed, no arc turned inside out).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from graspcore._types import FloatArray
from graspcore.errors import ContourError
from graspcore.path import Arc, Line, Path, Segment

__all__ = ["refine_lines_arcs"]

_MAX_PARAMS = 64  # beyond this (a polygonised staircase) the refinement costs more than it gains
_SAME_DIR = 1e-7  # radians: directions this close mod π/2 are one group (snapped exactly)
_TANGENT = 1e-6  # radians: an arc joining a line within this is a tangent fillet


def _direction(s: Segment, at_end: bool) -> FloatArray:
    if isinstance(s, Line):
        v = s.end - s.start
        return v / float(np.hypot(*v))
    assert isinstance(s, Arc)
    th = s.theta0 + (s.dtheta if at_end else 0.0)
    sgn = 1.0 if s.dtheta > 0 else -1.0
    return sgn * np.array([-math.sin(th), math.cos(th)])


def _angle_between(a: FloatArray, b: FloatArray) -> float:
    return abs(math.atan2(a[0] * b[1] - a[1] * b[0], float(a @ b)))


def _nearest_piece(segs: list[Segment], pts: FloatArray) -> np.ndarray:
    """Index of the segment nearest to each sample (true distances to the bounded pieces; the
    first of equals), compiled: :func:`graspcore._fit_c.nearest_piece`."""
    from graspcore import _fit_c

    geo = np.zeros((len(segs), 9))
    is_arc = np.zeros(len(segs), dtype=np.uint8)
    for k, s in enumerate(segs):
        if isinstance(s, Line):
            geo[k, :4] = (*s.start, *(s.end - s.start))
        else:
            assert isinstance(s, Arc)
            is_arc[k] = 1
            geo[k] = (*s.center, s.radius, s.theta0, s.dtheta, *s.start, *s.end)
    return _fit_c.nearest_piece(np.ascontiguousarray(pts, dtype=np.float64), is_arc, geo)


def _meet(na: FloatArray, da: float, nb: FloatArray, db: float) -> FloatArray | None:
    """The point with ``na · p = da`` and ``nb · p = db`` (Cramer), None if parallel."""
    det = float(na[0] * nb[1] - na[1] * nb[0])
    if abs(det) < 1e-12:
        return None
    return np.array([(da * nb[1] - db * na[1]) / det, (na[0] * db - nb[0] * da) / det])


class _Model:
    """The parametrisation of one path's structure (see the module docstring)."""

    def __init__(self, segs: list[Segment]) -> None:
        n = len(segs)
        self.segs = segs
        self.lines = [k for k, s in enumerate(segs) if isinstance(s, Line)]
        # direction groups: lines whose angles agree mod π/2
        phi = {k: math.atan2(*(_direction(segs[k], False)[::-1])) for k in self.lines}
        group_of: dict[int, int] = {}
        ref: list[float] = []
        quarter: dict[int, int] = {}
        for k in self.lines:
            for g, p0 in enumerate(ref):
                q = (phi[k] - p0) / (math.pi / 2)
                if abs(q - round(q)) * (math.pi / 2) <= _SAME_DIR:
                    group_of[k], quarter[k] = g, round(q)
                    break
            else:
                group_of[k], quarter[k] = len(ref), 0
                ref.append(phi[k])
        self.group_of, self.quarter = group_of, quarter
        self.n_groups = len(ref)
        # parameter layout: group angles, line offsets, one per arc
        x0: list[float] = list(ref)
        self.offset_index: dict[int, int] = {}
        for k in self.lines:
            u = _direction(segs[k], False)
            nu = np.array([-u[1], u[0]])
            self.offset_index[k] = len(x0)
            x0.append(float(nu @ segs[k].start))
        self.arc_index: dict[int, int] = {}
        self.antiparallel: dict[int, bool] = {}
        for k, s in enumerate(segs):
            if not isinstance(s, Arc):
                continue
            prv, nxt = (k - 1) % n, (k + 1) % n
            self.arc_index[k] = len(x0)
            anti = quarter[prv] % 2 == quarter[nxt] % 2 and group_of[prv] == group_of[nxt]
            self.antiparallel[k] = anti
            if anti:
                u = _direction(segs[prv], False)
                x0.append(float(u @ np.asarray(s.center)))
            else:
                x0.append(float(s.radius))
        self.x0 = np.array(x0)

    def carriers(self, x: FloatArray) -> dict[int, tuple[FloatArray, FloatArray, float]]:
        """Per line: (direction u, left normal ν, offset d)."""
        out = {}
        for k in self.lines:
            ph = x[self.group_of[k]] + self.quarter[k] * math.pi / 2
            u = np.array([math.cos(ph), math.sin(ph)])
            out[k] = (u, np.array([-u[1], u[0]]), float(x[self.offset_index[k]]))
        return out

    def circles(
        self, x: FloatArray, lines: dict[int, tuple[FloatArray, FloatArray, float]]
    ) -> dict[int, tuple[FloatArray, float]] | None:
        """Per arc: (centre, radius); None where two carriers do not meet."""
        n = len(self.segs)
        out = {}
        for k, j in self.arc_index.items():
            s = self.segs[k]
            assert isinstance(s, Arc)
            sgn = 1.0 if s.dtheta > 0 else -1.0  # the centre lies left of both lines if convex
            ua, na, da = lines[(k - 1) % n]
            _ub, nb, db = lines[(k + 1) % n]
            if self.antiparallel[k]:
                r = -sgn * (da + db) / 2.0  # ν_b = -ν_a: ν_a·c = d_a + sgn r = -(d_b + sgn r)
                c = na * (da + sgn * r) + ua * float(x[j])
            else:
                r = float(x[j])
                c = _meet(na, da + sgn * r, nb, db + sgn * r)
                if c is None:
                    return None
            out[k] = (c, r)
        return out

    def residuals(self, x: FloatArray, groups: list[tuple[np.ndarray, FloatArray]], m: int) -> FloatArray:
        """Signed distances of the samples to their pieces' carriers; ``groups`` holds, per
        piece, the indices of its samples and their coordinates."""
        lines = self.carriers(x)
        circ = self.circles(x, lines)
        res = np.empty(m)
        if circ is None:
            res[:] = 1e3
            return res
        for k, (_u, nu, d) in lines.items():
            idx, q = groups[k]
            res[idx] = q[:, 0] * nu[0] + q[:, 1] * nu[1] - d
        for k, (c, r) in circ.items():
            idx, q = groups[k]
            res[idx] = np.hypot(q[:, 0] - c[0], q[:, 1] - c[1]) - r
        return res

    def batch_residuals(
        self, groups: list[tuple[np.ndarray, FloatArray]], m: int
    ) -> Callable[[FloatArray], FloatArray]:
        """:meth:`residuals` of many parameter vectors at once: a function of ``xs`` (b, p)
        giving (b, m), row for row the same formulas (a forward-difference Jacobian is then
        one call, not p; compiled: :func:`graspcore._fit_c.fillet_residuals`)."""
        from graspcore import _fit_c

        n = len(self.segs)
        pos = {k: i for i, k in enumerate(self.lines)}
        grp = np.array([self.group_of[k] for k in self.lines], dtype=np.intp)
        quarter = np.array([self.quarter[k] * math.pi / 2 for k in self.lines])
        off = np.array([self.offset_index[k] for k in self.lines], dtype=np.intp)
        l_idx = [groups[k][0] for k in self.lines]
        l_of = np.concatenate(
            [np.full(ix.size, i, dtype=np.intp) for i, ix in enumerate(l_idx)] or [np.zeros(0, np.intp)]
        )
        l_rows = np.concatenate(l_idx or [np.zeros(0, np.intp)]).astype(np.intp)
        l_q = np.concatenate([groups[k][1] for k in self.lines] or [np.zeros((0, 2))])
        arcs = list(self.arc_index)
        a_prev = np.array([pos[(k - 1) % n] for k in arcs], dtype=np.intp)
        a_next = np.array([pos[(k + 1) % n] for k in arcs], dtype=np.intp)
        a_par = np.array([self.arc_index[k] for k in arcs], dtype=np.intp)
        a_sgn = np.array([1.0 if self.segs[k].dtheta > 0 else -1.0 for k in arcs])  # type: ignore[union-attr]
        a_anti = np.array([self.antiparallel[k] for k in arcs], dtype=np.bool_)
        a_idx = [groups[k][0] for k in arcs]
        a_of = np.concatenate(
            [np.full(ix.size, i, dtype=np.intp) for i, ix in enumerate(a_idx)] or [np.zeros(0, np.intp)]
        )
        a_rows = np.concatenate(a_idx or [np.zeros(0, np.intp)]).astype(np.intp)
        a_q = np.concatenate([groups[k][1] for k in arcs] or [np.zeros((0, 2))])
        args = (grp, quarter, off, l_of, l_rows, np.ascontiguousarray(l_q, dtype=np.float64), a_prev, a_next, a_par)
        arc_args = (a_sgn, a_anti.view(np.uint8), a_of, a_rows, np.ascontiguousarray(a_q, dtype=np.float64), m)

        def fun(xs: FloatArray) -> FloatArray:
            return _fit_c.fillet_residuals(np.ascontiguousarray(xs, dtype=np.float64), *args, *arc_args)

        return fun

    def build(self, x: FloatArray) -> list[Segment] | None:
        """The path of parameters ``x``, or None if a piece would reverse or turn inside out."""
        n = len(self.segs)
        lines = self.carriers(x)
        circ = self.circles(x, lines)
        if circ is None:
            return None
        start: dict[int, FloatArray] = {}
        end: dict[int, FloatArray] = {}
        arcs: dict[int, Arc] = {}
        for k, (c, r) in circ.items():
            s = self.segs[k]
            assert isinstance(s, Arc)
            if not r > 0:
                return None
            sgn = 1.0 if s.dtheta > 0 else -1.0
            t0 = c - sgn * r * lines[(k - 1) % n][1]
            t1 = c - sgn * r * lines[(k + 1) % n][1]
            th0 = math.atan2(t0[1] - c[1], t0[0] - c[0])
            th1 = math.atan2(t1[1] - c[1], t1[0] - c[0])
            sweep = (th1 - th0) % (2 * math.pi) if sgn > 0 else -((th0 - th1) % (2 * math.pi))
            if abs(sweep - s.dtheta) > 0.5:  # the fillet turned by a different angle: not this path
                return None
            arcs[k] = Arc((float(c[0]), float(c[1])), float(r), th0, sweep)
            end[(k - 1) % n], start[(k + 1) % n] = arcs[k].start, arcs[k].end
        for k in self.lines:
            nxt = (k + 1) % n
            if nxt in lines:
                (_u, na, da), (_v, nb, db) = lines[k], lines[nxt]
                p = _meet(na, da, nb, db)
                if p is None:
                    return None
                end[k], start[nxt] = p, p
        out: list[Segment] = []
        for k in range(n):
            if k in arcs:
                out.append(arcs[k])
                continue
            p, q = start[k], end[k]
            if float((q - p) @ lines[k][0]) <= 0:
                return None
            out.append(Line((float(p[0]), float(p[1])), (float(q[0]), float(q[1]))))
        return out


def _levenberg_marquardt(
    fun: Callable[[FloatArray], FloatArray], x0: FloatArray, size: float, n_angles: int, iters: int = 30
) -> tuple[FloatArray, float]:
    """Minimise ``|f(x)|²`` from ``x0``: Levenberg-Marquardt with a forward-difference
    Jacobian (the first ``n_angles`` parameters are radians, the others lengths of the order of
    ``size``); ``fun`` evaluates f at each row of a (b, p) array (all p perturbed points of the
    Jacobian in one call). Returns the best point and its cost. A few parameters and a smooth
    residual: it converges in a handful of steps, without loading scipy.optimize (a second per
    process)."""
    from graspcore import _fit_c

    x = np.array(x0, dtype=np.float64)
    r = fun(x[None])[0]
    cost = float(r @ r)
    step = np.concatenate([np.full(n_angles, 1e-7), np.full(x.size - n_angles, 1e-7 * size)])
    lam = 1e-3
    for _ in range(iters):
        # column j: (f(x + step_j e_j) - f(x)) / step_j, every column from one batch
        jac = np.ascontiguousarray(((fun(x[None] + np.diag(step)) - r[None]) / step[:, None]).T)
        # not BLAS (threaded GEMM of a tall thin matrix is slow on a loaded machine): a
        # sample's row has its piece's few parameters only, their products are all there is
        jtj, g = _fit_c.normal_equations(jac, r)
        improved = done = False
        while lam < 1e8:
            try:
                dx = np.linalg.solve(jtj + lam * np.diag(np.diag(jtj) + 1e-300), -g)
            except np.linalg.LinAlgError:
                lam *= 10.0
                continue
            xn = x + dx
            rn = fun(xn[None])[0]
            cn = float(rn @ rn)
            if cn < cost:
                done = cost - cn <= 1e-10 * cost
                x, r, cost, lam, improved = xn, rn, cn, max(lam / 10.0, 1e-12), True
                break
            lam *= 10.0
        if not improved or done:
            break
    return x, cost


def refine_lines_arcs(path: Path, pts: FloatArray) -> Path | None:
    """The path of lines and tangent fillets nearest to ``pts`` in least squares.

    Parameters
    ----------
    path : a closed CCW path of lines and arcs, each arc a tangent fillet between two lines
        (as the exact joins of :func:`graspcore.outline_fit.fit_outline` build them).
    pts : (m, 2) the samples it was fitted to (metres, CCW).

    Returns
    -------
    The refined path (same pieces in the same order, parallel and perpendicular line groups
    kept exactly so, fillets exactly tangent), or None when the path has another structure
    (Béziers, arcs not between two lines, a corner between a line and an arc), too many
    parameters, or the refinement does not lower the sum of squared residuals.
    """
    segs = list(path.segments)
    n = len(segs)
    if n < 3:
        return None
    for k, s in enumerate(segs):
        if isinstance(s, Line):
            continue
        if not isinstance(s, Arc):
            return None
        prv, nxt = segs[(k - 1) % n], segs[(k + 1) % n]
        if not (isinstance(prv, Line) and isinstance(nxt, Line)):
            return None
        if _angle_between(_direction(prv, True), _direction(s, False)) > _TANGENT:
            return None
        if _angle_between(_direction(s, True), _direction(nxt, False)) > _TANGENT:
            return None
    model = _Model(segs)
    if model.x0.size > _MAX_PARAMS:
        return None
    which = _nearest_piece(segs, pts)
    groups = [(idx, pts[idx]) for idx in (np.flatnonzero(which == k) for k in range(n))]
    m = pts.shape[0]
    r0 = model.residuals(model.x0, groups, m)
    cost0 = float(r0 @ r0)
    x, cost = _levenberg_marquardt(model.batch_residuals(groups, m), model.x0, path.size, model.n_groups)
    if not cost < cost0:
        return None
    built = model.build(x)
    if built is None:
        return None
    try:
        return Path.from_segments(built, join_tol=1e-9)
    except ContourError:
        return None
