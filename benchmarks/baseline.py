"""The baseline of ``python -m benchmarks.bench``: what a user would otherwise write.

A straightforward numpy/scipy pipeline for the same questions that
:func:`graspcore.analysis.analyze` answers, written from ``docs/MATH.md`` only (it imports
nothing from graspcore):

1. the contour as a periodic :class:`scipy.interpolate.BSpline` built from the control
   polygon (uniform knots ``j / n`` extended periodically, coefficients ``P_{i mod n}``);
2. S, α1 and α2 on a dense uniform grid in the spline parameter ``(u1, u2)``;
3. the grid's local minima of S (8-neighbour, both axes periodic), one per unordered pair;
4. :func:`scipy.optimize.minimize` (Nelder–Mead, since S = max(|tan α1|, |tan α2|) is not
   smooth at its minima) from every grid minimum, with tolerances ``xatol`` (in u) and
   ``fatol``;
5. ``contourpy`` zero sets of α1 - α2 (symmetry set), α1 + α2 (anti-symmetry set) and of a
   finite-difference det ∂(α1, α2)/∂(u1, u2) (critical set), unrefined grid polylines.

The grid is uniform in u rather than in arc length (what a user would do first); positions
are compared in metres, so the parametrisation does not matter for the accuracy figures.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import contourpy
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import BSpline
from scipy.optimize import minimize

from graspcore._types import FloatArray

# Grid minima closer to the diagonal u1 = u2 than this many cells are ignored: the fingers
# coincide there and every angle is undefined.
DIAGONAL_BAND_CELLS = 2
# Value returned for infeasible pairs inside Nelder–Mead (finite, so the simplex arithmetic
# never meets inf - inf).
INFEASIBLE_PENALTY = 1e12
# Runs ending closer than this (in u, or 10 xatol if larger) found the same minimum.
MERGE_TOL = 1e-6


def periodic_bspline(control_points: ArrayLike, degree: int = 3) -> BSpline:
    """Uniform periodic B-spline of a closed control polygon as a scipy ``BSpline``.

    Parameters
    ----------
    control_points : (n, 2) control polygon ``P_0 .. P_{n-1}`` (counter-clockwise).
    degree : spline degree ``k``.

    Returns
    -------
    BSpline
        Periodic in ``u`` with period 1; segment ``j`` (``u`` in ``[j/n, (j+1)/n]``) uses
        ``P_j .. P_{j+k}``, as in MATH.md.
    """
    pts = np.asarray(control_points, dtype=np.float64)
    n, k = pts.shape[0], int(degree)
    knots = np.arange(-k, n + k + 1, dtype=np.float64) / n
    coef = pts[np.arange(n + k) % n]
    return BSpline(knots, coef, k, extrapolate="periodic")  # pyright: ignore[reportArgumentType]


@dataclass(frozen=True)
class Curve:
    """A periodic spline and its first two derivatives.

    Attributes
    ----------
    spline, d1, d2 : r(u), r'(u), r''(u) as ``BSpline`` objects.
    """

    spline: BSpline
    d1: BSpline
    d2: BSpline

    @classmethod
    def from_control_points(cls, control_points: ArrayLike, degree: int = 3) -> Curve:
        """Build the spline from its control polygon (see :func:`periodic_bspline`)."""
        spl = periodic_bspline(control_points, degree)
        d1 = spl.derivative(1)
        return cls(spline=spl, d1=d1, d2=d1.derivative(1))

    def geometry(self, u: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Points, outward unit normals, curvature and speed at ``u``.

        Parameters
        ----------
        u : (m,) spline parameters.

        Returns
        -------
        r : (m, 2) points.
        normal : (m, 2) outward unit normals ``(t_y, -t_x)``.
        kappa : (m,) signed curvature (> 0 convex).
        speed : (m,) ``|dr/du|``.
        """
        uu = np.mod(np.asarray(u, dtype=np.float64), 1.0)
        r, r1, r2 = self.spline(uu), self.d1(uu), self.d2(uu)
        speed = np.hypot(r1[:, 0], r1[:, 1])
        t = r1 / speed[:, None]
        normal = np.stack([t[:, 1], -t[:, 0]], axis=1)
        kappa = (r1[:, 0] * r2[:, 1] - r1[:, 1] * r2[:, 0]) / speed**3
        return r, normal, kappa, speed


def grasp_angles(
    r1: FloatArray, n1: FloatArray, r2: FloatArray, n2: FloatArray
) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """Paper angles of finger pairs (MATH.md, "A grasp"), broadcasting over leading axes.

    Parameters
    ----------
    r1, n1, r2, n2 : (..., 2) finger points and outward unit normals.

    Returns
    -------
    alpha1, alpha2 : (...) α1 = β1 and α2 = -β2 in radians.
    feasible : (...) cos β1 > 0 and cos β2 > 0 (and the fingers are apart).
    """
    dx = r2[..., 0] - r1[..., 0]
    dy = r2[..., 1] - r1[..., 1]
    ell = np.hypot(dx, dy)
    with np.errstate(divide="ignore", invalid="ignore"):
        dx, dy = dx / ell, dy / ell
    # cos β1 = -n1·d, sin β1 = (-n1) × d; cos β2 = n2·d, sin β2 = (-n2) × (-d) = n2 × d
    cos_b1 = -(n1[..., 0] * dx + n1[..., 1] * dy)
    sin_b1 = -(n1[..., 0] * dy - n1[..., 1] * dx)
    cos_b2 = n2[..., 0] * dx + n2[..., 1] * dy
    sin_b2 = n2[..., 0] * dy - n2[..., 1] * dx
    feasible = (cos_b1 > 0) & (cos_b2 > 0) & (ell > 0)
    return np.arctan2(sin_b1, cos_b1), -np.arctan2(sin_b2, cos_b2), feasible


def friction_of(alpha1: FloatArray, alpha2: FloatArray, feasible: NDArray[np.bool_]) -> FloatArray:
    """S = max(|tan α1|, |tan α2|) where feasible, +inf elsewhere."""
    with np.errstate(invalid="ignore"):
        s = np.maximum(np.abs(np.tan(alpha1)), np.abs(np.tan(alpha2)))
    return np.where(feasible, s, np.inf)


@dataclass(frozen=True, eq=False)
class BaselineGrid:
    """S and the paper angles on an ``n × n`` grid uniform in ``(u1, u2)``.

    Attributes
    ----------
    u : (n,) grid parameters ``i / n``.
    friction, alpha1, alpha2 : (n, n) S, α1, α2 (axis 0 = finger 1).
    feasible : (n, n) both fingers push into the body.
    """

    u: FloatArray
    friction: FloatArray
    alpha1: FloatArray
    alpha2: FloatArray
    feasible: NDArray[np.bool_]

    @property
    def n(self) -> int:
        return int(self.u.size)


def friction_grid(curve: Curve, n: int) -> BaselineGrid:
    """Evaluate S, α1, α2 on the ``n × n`` grid (vectorised broadcast of all pairs)."""
    u = np.arange(n, dtype=np.float64) / n
    r, normal, _, _ = curve.geometry(u)
    a1, a2, feas = grasp_angles(r[:, None, :], normal[:, None, :], r[None, :, :], normal[None, :, :])
    return BaselineGrid(u=u, friction=friction_of(a1, a2, feas), alpha1=a1, alpha2=a2, feasible=feas)


def _diagonal_gap(n: int) -> NDArray[np.intp]:
    idx = np.arange(n)
    gap = np.abs(idx[:, None] - idx[None, :])
    return np.minimum(gap, n - gap)


def grid_local_minima(friction: FloatArray, band_cells: int = DIAGONAL_BAND_CELLS) -> NDArray[np.intp]:
    """Grid nodes where S is no larger than its 8 neighbours (both axes periodic).

    Only finite S away from the diagonal is considered, and only one node of each mirror pair
    ``(i, j) ~ (j, i)`` is kept (the one with ``(j - i) mod n <= n / 2``).

    Returns
    -------
    (m, 2) integer node indices ``(i, j)``.
    """
    n = friction.shape[0]
    is_min = np.isfinite(friction)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if di or dj:
                is_min &= friction <= np.roll(friction, (di, dj), axis=(0, 1))
    is_min &= _diagonal_gap(n) > band_cells
    idx = np.arange(n)
    is_min &= (idx[None, :] - idx[:, None]) % n <= n // 2
    return np.argwhere(is_min)


def friction_at(curve: Curve, x: FloatArray) -> float:
    """S at one pair ``x = (u1, u2)`` (the Nelder–Mead objective; a large value if infeasible)."""
    r, normal, _, _ = curve.geometry(np.asarray(x, dtype=np.float64))
    a1, a2, feas = grasp_angles(r[0], normal[0], r[1], normal[1])
    if not feas:
        return INFEASIBLE_PENALTY
    return float(max(abs(np.tan(a1)), abs(np.tan(a2))))


@dataclass(frozen=True, eq=False)
class RefinedMinima:
    """Local minima of S after Nelder–Mead, one per distinct unordered pair.

    Attributes
    ----------
    u : (m, 2) spline parameters in [0, 1).
    friction : (m,) S there.
    starts : number of Nelder–Mead runs (grid minima).
    nfev : total objective evaluations.
    unconverged : runs stopped by the evaluation limit.
    """

    u: FloatArray
    friction: FloatArray
    starts: int
    nfev: int
    unconverged: int = 0


def refine_minima(
    curve: Curve,
    starts: FloatArray,
    xatol: float,
    fatol: float,
    step: float,
    restarts: int = 1,
    maxfev: int = 20_000,
) -> RefinedMinima:
    """Nelder–Mead from every start, then merge runs that found the same minimum.

    Parameters
    ----------
    curve : the contour.
    starts : (m, 2) starting pairs ``(u1, u2)``.
    xatol, fatol : Nelder–Mead's absolute tolerances on the simplex (u) and on S.
    step : initial simplex edge in u (one grid cell).
    restarts : extra runs from each result with a fresh simplex of edge ``sqrt(step xatol)``
        (the usual cure for a simplex that collapsed before the minimum).
    maxfev : evaluation limit per run.
    """
    found: list[FloatArray] = []
    values: list[float] = []
    nfev = 0
    unconverged = 0

    def objective(x: FloatArray) -> float:
        return friction_at(curve, x)

    for x0 in np.asarray(starts, dtype=np.float64):
        x = x0
        edge = step
        for _ in range(1 + restarts):
            simplex = x[None, :] + np.array([[0.0, 0.0], [edge, 0.0], [0.0, edge]])
            res = minimize(
                objective,
                x,
                method="Nelder-Mead",
                options={
                    "xatol": xatol,
                    "fatol": fatol,
                    "initial_simplex": simplex,
                    "maxfev": maxfev,
                    "maxiter": maxfev,
                },
            )
            nfev += int(res.nfev)
            unconverged += int(res.status != 0)
            x = np.asarray(res.x, dtype=np.float64)
            edge = float(np.sqrt(step * xatol))
        found.append(np.mod(x, 1.0))
        values.append(float(objective(x)))
    u, friction = _merge(np.array(found).reshape(-1, 2), np.array(values), tol=min(max(10 * xatol, MERGE_TOL), step))
    return RefinedMinima(u=u, friction=friction, starts=len(found), nfev=nfev, unconverged=unconverged)


def _torus_distance(a: FloatArray, b: FloatArray) -> FloatArray:
    d = np.abs(a - b) % 1.0
    return np.minimum(d, 1.0 - d)


def _merge(u: FloatArray, friction: FloatArray, tol: float) -> tuple[FloatArray, FloatArray]:
    """Keep the lowest-S run of each cluster of unordered pairs closer than ``tol`` (in u)."""
    keep_u: list[FloatArray] = []
    keep_f: list[float] = []
    for k in np.argsort(friction, kind="stable"):
        x = u[k]
        if not np.isfinite(friction[k]) or friction[k] >= INFEASIBLE_PENALTY:
            continue
        dup = False
        for y in keep_u:
            same = np.max(_torus_distance(x, y)) < tol
            swapped = np.max(_torus_distance(x, y[::-1])) < tol
            if same or swapped:
                dup = True
                break
        if not dup:
            keep_u.append(x)
            keep_f.append(float(friction[k]))
    return np.array(keep_u).reshape(-1, 2), np.array(keep_f)


def _zero_lines(z: FloatArray, mask: NDArray[np.bool_]) -> list[FloatArray]:
    """Zero set of a periodic grid field (masked where invalid) as (m, 2) polylines in u."""
    n = z.shape[0]
    z_pad = np.pad(z, ((0, 1), (0, 1)), mode="wrap")
    m_pad = np.pad(mask, ((0, 1), (0, 1)), mode="wrap")
    coords = np.arange(n + 1, dtype=np.float64) / n
    gen = contourpy.contour_generator(coords, coords, np.ma.array(z_pad, mask=m_pad), name="serial")
    # contourpy's x runs along axis 1 (finger 2): report (u1, u2) = (y, x)
    return [np.asarray(line, dtype=np.float64)[:, ::-1] for line in gen.lines(0.0)]


def curve_sets(grid: BaselineGrid, band_cells: int = DIAGONAL_BAND_CELLS) -> dict[str, list[FloatArray]]:
    """Symmetry, anti-symmetry and critical sets as unrefined grid polylines in ``(u1, u2)``.

    The critical set is the zero set of det ∂(α1, α2)/∂(u1, u2) by central differences (its
    zero set is that of det ∂(α1, α2)/∂(s1, s2), since ds/du > 0).
    """
    n = grid.n
    invalid = ~grid.feasible | (_diagonal_gap(n) <= band_cells)
    a1 = np.where(grid.feasible, grid.alpha1, 0.0)
    a2 = np.where(grid.feasible, grid.alpha2, 0.0)
    h = 2.0 / n

    def central(a: FloatArray, axis: int) -> FloatArray:
        return (np.roll(a, -1, axis=axis) - np.roll(a, 1, axis=axis)) / h

    det = central(a1, 0) * central(a2, 1) - central(a1, 1) * central(a2, 0)
    stencil_bad = invalid.copy()
    for axis in (0, 1):
        stencil_bad |= np.roll(invalid, 1, axis=axis) | np.roll(invalid, -1, axis=axis)
    return {
        "symmetry": _zero_lines(a1 - a2, invalid),
        "anti_symmetry": _zero_lines(a1 + a2, invalid),
        "critical": _zero_lines(det, stencil_bad),
    }


@dataclass(frozen=True, eq=False)
class BaselineResult:
    """Everything :func:`run_baseline` computes.

    Attributes
    ----------
    grid : S and the angles on the grid.
    minima : refined local minima of S.
    points : (m, 2, 2) finger points of the minima (metres).
    curves : the three curve sets (unrefined polylines in u).
    timings : milliseconds per stage (``grid``, ``grid_minima``, ``refine``, ``curves``,
        ``total``), from ``time.perf_counter``.
    """

    grid: BaselineGrid
    minima: RefinedMinima
    points: FloatArray
    curves: dict[str, list[FloatArray]]
    timings: dict[str, float] = field(default_factory=dict)


def run_baseline(
    control_points: ArrayLike,
    degree: int = 3,
    grid: int = 256,
    xatol: float = 1e-10,
    fatol: float | None = None,
    restarts: int = 1,
) -> BaselineResult:
    """Run the whole baseline pipeline on one contour.

    Parameters
    ----------
    control_points : (n, 2) counter-clockwise control polygon (metres).
    degree : spline degree.
    grid : grid nodes per side.
    xatol : Nelder–Mead tolerance on the simplex, in u.
    fatol : Nelder–Mead tolerance on S (default ``xatol``: dS/du is of order one).
    restarts : Nelder–Mead restarts per minimum (see :func:`refine_minima`).
    """
    t0 = time.perf_counter()
    curve = Curve.from_control_points(control_points, degree)
    g = friction_grid(curve, grid)
    t1 = time.perf_counter()
    nodes = grid_local_minima(g.friction)
    t2 = time.perf_counter()
    minima = refine_minima(
        curve, nodes / grid, xatol=xatol, fatol=xatol if fatol is None else fatol, step=1.0 / grid, restarts=restarts
    )
    t3 = time.perf_counter()
    curves = curve_sets(g)
    t4 = time.perf_counter()
    if minima.u.size:
        r, _, _, _ = curve.geometry(minima.u.ravel())
        points = r.reshape(-1, 2, 2)
    else:
        points = np.zeros((0, 2, 2))
    timings = {
        "grid": (t1 - t0) * 1e3,
        "grid_minima": (t2 - t1) * 1e3,
        "refine": (t3 - t2) * 1e3,
        "curves": (t4 - t3) * 1e3,
        "total": (t4 - t0) * 1e3,
    }
    return BaselineResult(grid=g, minima=minima, points=points, curves=curves, timings=timings)
