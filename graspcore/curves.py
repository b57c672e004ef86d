"""The symmetry, anti-symmetry and critical sets as polylines on the C-space torus.

A compiled marching-squares pass over the wrapped grid chains the crossed grid edges into
polylines and refines every vertex on its edge onto the exact zero set of the field on the
spline (from the grid's cubic along the edge: Newton and secant steps, regula falsi as the
fallback; docs/MATH.md, "Numerics"). The fields are exactly (anti)symmetric under the finger
swap, so vertices below the diagonal copy their mirror's root. Infeasible stretches and the
trivial component along the diagonal s1 = s2 are removed; pieces end at the torus seams.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from graspcore import _kernels
from graspcore._kernels import FieldId
from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.cspace import GridFields, GridPairs
from graspcore.grasp import PairFields, fields_at

FieldFn = Callable[[PairFields | GridPairs], FloatArray]

# ids of the same fields in the compiled kernels
CURVE_FIELD_IDS = {"symmetry": FieldId.SYMMETRY, "anti_symmetry": FieldId.ANTI_SYMMETRY, "critical": FieldId.CRITICAL}
CURVE_FIELDS: dict[str, FieldFn] = {
    "symmetry": lambda pf: pf.symmetry,
    "anti_symmetry": lambda pf: pf.anti_symmetry,
    "critical": lambda pf: pf.critical,
}
# Curve points closer to the diagonal than this many grid cells are dropped: every field
# vanishes identically on s1 = s2 (the fingers coincide).
_DIAGONAL_BAND_CELLS = 1.5
# The critical set is not drawn within this many knot spans of the diagonal (docs/MATH.md,
# "Diagonal band"): there det J = -κ1κ2 + (κ2 c1 + κ1 c2)/l cancels to O(l), the O(l) term
# is set by dκ/ds, and a cubic B-spline's dκ/ds jumps at every knot, so the set traces the knots.
CRITICAL_BAND_SPANS = 2.0


@dataclass(frozen=True, eq=False)
class CurveSets:
    """The three curve sets, each a tuple of polyline pieces.

    Each piece is an ``(m, 2)`` array of exact zero-set points ``(s1, s2)`` in arc length,
    inside ``[0, L]²``; a piece that reaches a seam ends there and the curve continues in
    another piece from the opposite seam. Only feasible grasps are kept.

    ``diagonal_band`` (metres of arc length): the critical set is left out where the fingers are
    closer than this along the contour (|s1 - s2| on the torus), where it is not resolved; views
    mark the band.
    """

    symmetry: tuple[FloatArray, ...]
    anti_symmetry: tuple[FloatArray, ...]
    critical: tuple[FloatArray, ...]
    max_residual: float
    # (name, s1_lo, s1_hi, s2_lo, s2_hi) blocks where a set is not a curve (its field vanishes
    # identically there, graspcore.families.mask_degenerate_curves): drawn as bands
    degenerate: tuple[tuple[str, float, float, float, float], ...] = ()
    diagonal_band: float = 0.0

    def by_name(self, name: str) -> tuple[FloatArray, ...]:
        return getattr(self, name)


def curve_sets(grid: GridFields) -> CurveSets:
    """Extract and refine the three curve sets from grid fields (see module docstring)."""
    fr = grid.frame
    node_frame = np.stack([fr.r[:, 0], fr.r[:, 1], fr.t[:, 0], fr.t[:, 1], fr.kappa], axis=1)
    pieces: dict[str, tuple[FloatArray, ...]] = {}
    worst = 0.0
    for name in CURVE_FIELDS:
        polys, res = _zero_set(grid, name, node_frame)
        pieces[name] = polys
        worst = max(worst, res)
    band = critical_band(grid.contour)
    return CurveSets(
        symmetry=pieces["symmetry"],
        anti_symmetry=pieces["anti_symmetry"],
        critical=_outside_band(pieces["critical"], grid.contour.perimeter, band),
        max_residual=worst,
        diagonal_band=band,
    )


def critical_band(contour: Contour) -> float:
    """Half-width (arc length, m) of the diagonal band where the critical set is unresolved:
    :data:`CRITICAL_BAND_SPANS` knot spans of the spline (L / n_control each); on a piecewise
    contour, that many of its shortest piece (a line or an arc is resolved within itself, and the
    cancellation near the diagonal spans at most one piece)."""
    if contour.is_piecewise:
        from graspcore.pieces import piece_lengths

        return CRITICAL_BAND_SPANS * float(np.min(piece_lengths(contour.pieces)))
    return CRITICAL_BAND_SPANS * contour.perimeter / contour.n_control


def _outside_band(pieces: tuple[FloatArray, ...], perimeter: float, band: float) -> tuple[FloatArray, ...]:
    """The pieces with their points within ``band`` of the diagonal removed (pieces split there)."""
    out: list[FloatArray] = []
    for p in pieces:
        d = np.abs(p[:, 0] - p[:, 1])
        keep = np.minimum(d, perimeter - d) >= band
        if keep.all():
            out.append(p)
            continue
        edges = np.flatnonzero(np.diff(np.r_[0, keep.astype(np.int8), 0]))
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            if b - a >= 2:
                out.append(p[a:b])
    return tuple(out)


def _zero_set(grid: GridFields, name: str, node_frame: FloatArray) -> tuple[tuple[FloatArray, ...], float]:
    contour = grid.contour
    fr = grid.frame
    traced = _kernels.zero_set_lines(
        contour.pieces, CURVE_FIELD_IDS[name],
        np.ascontiguousarray(CURVE_FIELDS[name](grid.pairs)), np.ascontiguousarray(grid.pairs.feasible),
        np.ascontiguousarray(fr.u), node_frame, _DIAGONAL_BAND_CELLS,
    )  # fmt: skip
    if traced.u.size == 0:
        return (), 0.0
    band = _DIAGONAL_BAND_CELLS * contour.perimeter / grid.n
    points, starts, ends, worst = _kernels.assemble_curve(
        traced, np.ascontiguousarray(fr.s), contour.perimeter, band, contour.arc_kernel_args
    )
    points.flags.writeable = False
    return tuple(points[a:b] for a, b in zip(starts.tolist(), ends.tolist(), strict=True)), float(worst)


def zero_set_residual(contour: Contour, name: str, points_s: FloatArray) -> FloatArray:
    """|field| of curve set ``name`` at arc-length points ``(m, 2)`` (for tests and checks)."""
    u = contour.u_of_s(points_s.ravel()).reshape(-1, 2)
    return np.abs(CURVE_FIELDS[name](fields_at(contour, u[:, 0], u[:, 1])))
