"""The symmetry, anti-symmetry and critical sets as polylines on the C-space torus.

Marching squares (``contourpy``) gives first guesses on the grid; every vertex lies on a grid
edge, so it is refined along that edge onto the exact zero set of the field on the spline
(a bracketed 1-D root, Illinois regula falsi). Infeasible stretches and the trivial
component along the diagonal s1 = s2 are removed; pieces end at the torus seams.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, cast

import contourpy
import numpy as np
from numpy.typing import NDArray

from graspcore import _kernels
from graspcore.contour import Contour
from graspcore.cspace import GridFields, GridPairs
from graspcore.grasp import PairFields, fields_at

FloatArray = NDArray[np.floating[Any]]
FieldFn = Callable[[PairFields | GridPairs], FloatArray]

# ids of the same fields in the compiled kernels
CURVE_FIELD_IDS = {"symmetry": 0, "anti_symmetry": 1, "critical": 2}
CURVE_FIELDS: dict[str, FieldFn] = {
    "symmetry": lambda pf: pf.symmetry,
    "anti_symmetry": lambda pf: pf.anti_symmetry,
    "critical": lambda pf: pf.critical,
}
# Curve points closer to the diagonal than this many grid cells are dropped: every field
# vanishes identically on s1 = s2 (the fingers coincide).
_DIAGONAL_BAND_CELLS = 1.5


@dataclass(frozen=True, eq=False)
class CurveSets:
    """The three curve sets, each a tuple of polyline pieces.

    Each piece is an ``(m, 2)`` array of exact zero-set points ``(s1, s2)`` in arc length,
    inside ``[0, L]²``; a piece that reaches a seam ends there and the curve continues in
    another piece from the opposite seam. Only feasible grasps are kept.
    """

    symmetry: tuple[FloatArray, ...]
    anti_symmetry: tuple[FloatArray, ...]
    critical: tuple[FloatArray, ...]
    max_residual: float

    def by_name(self, name: str) -> tuple[FloatArray, ...]:
        return getattr(self, name)


def curve_sets(grid: GridFields) -> CurveSets:
    """Extract and refine the three curve sets from grid fields (see module docstring)."""
    pieces: dict[str, tuple[FloatArray, ...]] = {}
    worst = 0.0
    for name in CURVE_FIELDS:
        polys, res = _zero_set(grid, name)
        pieces[name] = polys
        worst = max(worst, res)
    return CurveSets(
        symmetry=pieces["symmetry"],
        anti_symmetry=pieces["anti_symmetry"],
        critical=pieces["critical"],
        max_residual=worst,
    )


def _zero_set(grid: GridFields, name: str) -> tuple[tuple[FloatArray, ...], float]:
    contour = grid.contour
    n = grid.n
    fn = CURVE_FIELDS[name]
    z = fn(grid.pairs)
    z_pad = np.pad(z, ((0, 1), (0, 1)), mode="wrap")
    gen = contourpy.contour_generator(
        np.arange(n + 1, dtype=np.float64),
        np.arange(n + 1, dtype=np.float64),
        z_pad,
        name="serial",
        line_type=contourpy.LineType.ChunkCombinedOffset,
        corner_mask=False,
    )
    # ChunkCombinedOffset: ([points or None per chunk], [offsets or None per chunk])
    pts_list, off_list = cast("tuple[list[Any], list[Any]]", gen.lines(0.0))
    if not pts_list or pts_list[0] is None:
        return (), 0.0
    pts = np.asarray(pts_list[0], dtype=np.float64)  # (m, 2) as (x = col = s2 index, y = row = s1 index)
    offsets = np.asarray(off_list[0], dtype=np.intp)
    if pts.shape[0] == 0:
        return (), 0.0
    col, row = pts[:, 0], pts[:, 1]
    on_col_line = np.abs(col - np.round(col)) <= np.abs(row - np.round(row))
    u_pad = np.append(grid.frame.u, 1.0 + grid.frame.u[0])
    s_pad = np.append(grid.frame.s, contour.perimeter)

    # finger whose coordinate is fixed on the edge, and the bracket of the other
    fixed_idx = np.where(on_col_line, np.round(col), np.round(row)).astype(np.intp)
    moving = np.where(on_col_line, row, col)
    lo_idx = np.minimum(np.floor(moving).astype(np.intp), n - 1)
    hi_idx = lo_idx + 1
    u_lo, u_hi = u_pad[lo_idx], u_pad[hi_idx]
    # field values at the bracket ends come straight from the grid
    zi_lo = np.where(on_col_line, z_pad[lo_idx, fixed_idx], z_pad[fixed_idx, lo_idx])
    zi_hi = np.where(on_col_line, z_pad[hi_idx, fixed_idx], z_pad[fixed_idx, hi_idx])

    # only vertices that can survive are refined: away from the diagonal band, and on edges
    # with a feasible end (the refined point's own feasibility decides after)
    feas_pad = np.pad(grid.pairs.feasible, ((0, 1), (0, 1)), mode="wrap")
    ends_feasible = np.where(
        on_col_line,
        feas_pad[lo_idx, fixed_idx] | feas_pad[hi_idx, fixed_idx],
        feas_pad[fixed_idx, lo_idx] | feas_pad[fixed_idx, hi_idx],
    )
    gap_idx = np.abs(row - col) % n
    gap_idx = np.minimum(gap_idx, n - gap_idx)
    todo = np.flatnonzero(ends_feasible & (gap_idx > _DIAGONAL_BAND_CELLS - 1.0))
    fr = grid.frame
    node = fixed_idx[todo] % n
    fixed = np.stack([fr.r[node, 0], fr.r[node, 1], fr.t[node, 0], fr.t[node, 1], fr.kappa[node]], axis=1)
    m = pts.shape[0]
    u_root = np.where(np.abs(zi_lo) <= np.abs(zi_hi), u_lo, u_hi)
    residual = np.zeros(m)
    keep = np.zeros(m, dtype=bool)
    u_root[todo], residual[todo], keep[todo] = _kernels.refine_edges(
        contour.kernel_coef, contour.n_control, contour.degree, CURVE_FIELD_IDS[name], on_col_line[todo],
        fixed, u_lo[todo], u_hi[todo], zi_lo[todo], zi_hi[todo],
    )  # fmt: skip
    s_move = contour.s_of_u(u_root)
    # a root at the top of the bracket on the seam keeps its coordinate L, not 0
    s_move = np.where(u_root >= 1.0, contour.perimeter, s_move)
    s_move = np.where((hi_idx == n) & (s_move < s_pad[lo_idx]), s_move + contour.perimeter, s_move)
    s_fixed = s_pad[fixed_idx]
    s1 = np.where(on_col_line, s_move, s_fixed)
    s2 = np.where(on_col_line, s_fixed, s_move)

    band = _DIAGONAL_BAND_CELLS * contour.perimeter / n
    gap = np.abs(s1 - s2)
    gap = np.minimum(gap, contour.perimeter - gap)
    keep &= gap > band
    points = np.stack([s1, s2], axis=1)
    points.flags.writeable = False
    worst = float(residual[keep].max()) if np.any(keep) else 0.0
    return _runs(points, keep, offsets), worst


def _runs(points: FloatArray, keep: NDArray[np.bool_], offsets: NDArray[np.intp]) -> tuple[FloatArray, ...]:
    """Runs of kept points within each polyline ``points[offsets[i]:offsets[i + 1]]``, of at
    least two vertices (views into ``points``)."""
    m = points.shape[0]
    line_start = np.zeros(m, dtype=bool)
    line_start[offsets[:-1]] = True
    prev_kept = np.concatenate([[False], keep[:-1]]) & ~line_start
    next_kept = np.concatenate([keep[1:], [False]]) & ~np.roll(line_start, -1)
    starts = np.flatnonzero(keep & ~prev_kept)
    ends = np.flatnonzero(keep & ~next_kept) + 1
    return tuple(points[a:b] for a, b in zip(starts, ends, strict=True) if b - a >= 2)


def zero_set_residual(contour: Contour, name: str, points_s: FloatArray) -> FloatArray:
    """|field| of curve set ``name`` at arc-length points ``(m, 2)`` (for tests and checks)."""
    u = contour.u_of_s(points_s.ravel()).reshape(-1, 2)
    return np.abs(CURVE_FIELDS[name](fields_at(contour, u[:, 0], u[:, 1])))
