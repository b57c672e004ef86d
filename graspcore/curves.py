"""The symmetry, anti-symmetry and critical sets as polylines on the C-space torus.

Marching squares (compiled, on the wrapped grid) gives first guesses; every vertex lies on a
grid edge, so it is refined along that edge onto the exact zero set of the field on the
spline (a bracketed 1-D root, Illinois regula falsi), in the same pass. Infeasible stretches and the trivial
component along the diagonal s1 = s2 are removed; pieces end at the torus seams.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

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
    fr = grid.frame
    node_frame = np.stack([fr.r[:, 0], fr.r[:, 1], fr.t[:, 0], fr.t[:, 1], fr.kappa], axis=1)
    offsets, moving_first, fixed_idx, lo_idx, u_root, residual, keep, source = _kernels.zero_set_lines(
        contour.kernel_coef, contour.n_control, contour.degree, CURVE_FIELD_IDS[name],
        np.ascontiguousarray(CURVE_FIELDS[name](grid.pairs)), np.ascontiguousarray(grid.pairs.feasible),
        np.ascontiguousarray(fr.u), node_frame, _DIAGONAL_BAND_CELLS,
    )  # fmt: skip
    if u_root.size == 0:
        return (), 0.0
    s_pad = np.append(fr.s, contour.perimeter)
    # a vertex below the diagonal shares its mirror's root: arc length once per root
    own = np.flatnonzero(source == np.arange(source.size))
    s_move = np.empty_like(u_root)
    s_move[own] = contour.s_of_u(u_root[own])
    s_move = s_move[source]
    # a root at the top of the bracket on the seam keeps its coordinate L, not 0
    s_move = np.where(u_root >= 1.0, contour.perimeter, s_move)
    s_move = np.where((lo_idx == n - 1) & (s_move < s_pad[lo_idx]), s_move + contour.perimeter, s_move)
    s_fixed = s_pad[fixed_idx]
    s1 = np.where(moving_first, s_move, s_fixed)
    s2 = np.where(moving_first, s_fixed, s_move)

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
