"""Compiled hot loops: grid fields, curve tracing and refinement, Newton, cell predictions.

The loops are Cython (``_kernels_c.pyx``, built at install) and run without the GIL, so
threads can analyse in parallel; this module gives them named ids and named results. The
per-element formulas live in one place, ``_geometry.pxd``: the evaluation of a piece table
(:mod:`graspcore.pieces`; the kernels never see the kind of a piece), the grasp quantities of
``grasp.pair_fields`` and the five fields. :mod:`graspcore._reference` holds a numpy version
of every kernel, and ``tests/graspcore/test_kernels.py`` holds the two together. Division
follows IEEE (inf or nan, never ZeroDivisionError).
"""

from __future__ import annotations

from enum import IntEnum
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from graspcore import _kernels_c as _c
from graspcore._types import FloatArray, IntArray

BoolArray = NDArray[np.bool_]


class FieldId(IntEnum):
    """Fields of the curve sets and seed systems (all vanish on the diagonal s1 = s2)."""

    SYMMETRY = 0  # sin(α1 - α2)
    ANTI_SYMMETRY = 1  # n1 × n2
    CRITICAL = 2  # l² det J
    SIN_B1 = 3  # sin β1
    SIN_B2 = 4  # sin β2


class SystemId(IntEnum):
    """Seed systems, each a pair of fields (:data:`SYSTEM_FIELDS`)."""

    TYPE1 = 0  # sin β1 = sin β2 = 0: both normals along the chord
    TYPE2S = 1  # symmetric and critical
    TYPE2A = 2  # anti-symmetric and critical


SYSTEM_FIELDS: dict[SystemId, tuple[FieldId, FieldId]] = {
    SystemId.TYPE1: (FieldId.SIN_B1, FieldId.SIN_B2),
    SystemId.TYPE2S: (FieldId.SYMMETRY, FieldId.CRITICAL),
    SystemId.TYPE2A: (FieldId.ANTI_SYMMETRY, FieldId.CRITICAL),
}


class GridArrays(NamedTuple):
    """The (n, n) grids of :func:`grid_fields` (axis 0 = finger 1)."""

    friction: FloatArray
    symmetry: FloatArray
    anti_symmetry: FloatArray
    critical: FloatArray
    cos_b1: FloatArray
    sin_b1: FloatArray


class Traced(NamedTuple):
    """Zero-set polylines of :func:`zero_set_lines`, every vertex refined on its grid edge.

    Attributes
    ----------
    offsets : (p + 1,) start of each polyline in the vertex arrays (closed ones repeat
        their first vertex at the end).
    moving_first : (m,) the vertex lies on a column line (finger 1 moves along the edge).
    fixed_idx : (m,) node index (0..n) of the fixed finger.
    lo_idx : (m,) node index (0..n-1) at the lower end of the moving finger's bracket.
    u : (m,) refined parameter of the moving finger (in [u_lo, u_hi], possibly >= 1 on the seam).
    residual : (m,) |z| at the refined point.
    keep : (m,) refined and feasible.
    source : (m,) the vertex whose root this one shares (itself, or its mirror image across
        the diagonal): quantities of the moving finger need computing only where
        ``source == arange(m)``.
    """

    offsets: IntArray
    moving_first: BoolArray
    fixed_idx: IntArray
    lo_idx: IntArray
    u: FloatArray
    residual: FloatArray
    keep: BoolArray
    source: IntArray


class ArcTable(NamedTuple):
    """What arc length needs of a contour: its piece table, ``nq`` equal sub-intervals in u
    (a multiple of the piece count), the cumulative lengths ``cum`` (nq + 1,) at their starts
    and the Gauss-Legendre rule for partial sub-intervals (``Contour.arc_kernel_args``)."""

    pieces: FloatArray
    nq: int
    cum: FloatArray
    nodes: FloatArray
    weights: FloatArray


class CurvePoints(NamedTuple):
    """:func:`assemble_curve`: points (m, 2) = (s1, s2), the start and end (exclusive) of every
    kept run, and the largest kept residual."""

    points: FloatArray
    starts: IntArray
    ends: IntArray
    worst: float


class NewtonResult(NamedTuple):
    """Refined parameters (m,) of both fingers (in [0, 1)) and |F|∞ there (inf: abandoned)."""

    u1: FloatArray
    u2: FloatArray
    residual: FloatArray


class Svd2(NamedTuple):
    """Singular values (m, 2) (σ_max, σ_min) and σ_min's right and left vectors (m, 2) each,
    with J v = σ_min w."""

    sigma: FloatArray
    v_min: FloatArray
    w_min: FloatArray


class Starts(NamedTuple):
    """Extra Newton starts (p1, p2) and the index of the root each comes from."""

    u1: FloatArray
    u2: FloatArray
    parent: IntArray


class CellPredictions(NamedTuple):
    """Cells whose linearised seed system has a root near them: system ids, cell rows and
    columns, and the predicted root in cell units (x along axis 0, y along axis 1)."""

    system: IntArray
    rows: IntArray
    cols: IntArray
    x: FloatArray
    y: FloatArray


# ---------------------------------------------------------------------------- grid fields
def grid_fields(
    rx: FloatArray, ry: FloatArray, tx: FloatArray, ty: FloatArray, kap: FloatArray, rad: float = 0.0
) -> GridArrays:
    """Grid fields from node frames (n,) each: friction, symmetry, anti-symmetry, critical,
    cos β1, sin β1, each (n, n) with axis 0 = finger 1 (written row by row); cos β2 and sin β2
    are the transposes of cos β1 and sin β1 (finger swap). ``rad`` the contact radius of disc
    fingers (the frames are their centres'), 0 for point fingers."""
    return GridArrays(*_c.grid_fields(rx, ry, tx, ty, kap, rad))


def grid_friction(
    rx: FloatArray, ry: FloatArray, tx: FloatArray, ty: FloatArray, kap: FloatArray, rad: float = 0.0
) -> FloatArray:
    """The friction grid of :func:`grid_fields` alone, (n, n), the same values bitwise."""
    return _c.grid_friction(rx, ry, tx, ty, kap, rad)


# ---------------------------------------------------------------------------- curve sets
def refine_edges(
    pieces: FloatArray,
    fid: FieldId | int,
    moving_first: BoolArray,
    fixed: FloatArray,
    a: FloatArray,
    b: FloatArray,
    fa: FloatArray,
    fb: FloatArray,
) -> tuple[FloatArray, FloatArray, BoolArray]:
    """Illinois regula falsi for field ``fid`` along grid edges [a, b] (field values fa, fb).

    ``fixed`` is (m, 5): (rx, ry, tx, ty, κ) of the finger that stays on its grid node; the
    moving finger is finger 1 where ``moving_first``. Returns roots u (m,), |field| there and
    whether the grasp at the root is feasible.
    """
    return _c.refine_edges(pieces, int(fid), moving_first, fixed, a, b, fa, fb)


def _march_tables() -> tuple[NDArray[np.int8], NDArray[np.int8], NDArray[np.int8]]:
    """Marching-squares tables indexed by ``key = case | joined << 4`` and a cell side
    (0 bottom, 1 right, 2 top, 3 left).

    ``case`` has bit 0 for the node (i, j) above zero, bit 1 for (i, j+1), bit 2 for
    (i+1, j+1), bit 3 for (i+1, j); ``joined`` (saddles 5 and 10 only) says the segments
    cut off nodes (i, j+1) and (i+1, j). Returns the side a segment joins each side to, the
    segment (0 or 1) that holds each side, and the sides in the order the cell meets them
    (-1 where none).
    """
    partner = np.full((32, 4), -1, dtype=np.int8)
    segment = np.full((32, 4), -1, dtype=np.int8)
    order = np.full((32, 4), -1, dtype=np.int8)
    for key in range(32):
        case, joined = key & 15, key >> 4
        if case in (0, 15) or (joined and case not in (5, 10)):
            continue
        a, b, c, d = case & 1, (case >> 1) & 1, (case >> 2) & 1, (case >> 3) & 1
        if case in (5, 10):
            pairs = ((0, 1), (3, 2)) if joined else ((3, 0), (1, 2))
        else:
            sides = [s for s, crosses in enumerate((a != b, b != c, d != c, a != d)) if crosses]
            pairs = ((sides[0], sides[-1]),)
        for sg, (x, y) in enumerate(pairs):
            partner[key, x], partner[key, y] = y, x
            segment[key, x] = segment[key, y] = sg
        met = [s for pair in pairs for s in pair]
        order[key, : len(met)] = met
    return partner, segment, order


_MARCH = _march_tables()


_NO_HOLE = np.zeros((0, 0), dtype=np.bool_)


def trace_lines(
    z: FloatArray, hole: BoolArray | None = None
) -> tuple[IntArray, BoolArray, IntArray, IntArray, IntArray]:
    """Marching squares for ``z = 0`` on the torus grid (n, n), chained into polylines.

    The grid is padded by wrapping to (n + 1) × (n + 1) nodes, so lines end at the seams as
    contourpy's would; saddle cells are split by the sign of the cell mean. Cells marked in
    ``hole`` (n, n) (cell (i, j) spans nodes i..i+1 × j..j+1) are left out: lines end on their
    sides as at the seams (a field that is discontinuous or identically zero there). Lines are
    followed from cell to cell: open ones from their seam ends first, then the closed ones,
    each from the first of its edges met in a row-major scan of the cells. Returns offsets,
    moving_first, fixed_idx, lo_idx (as in :class:`Traced`) and the grid edge of every vertex
    (horizontal edges ``i n + j``, vertical ones ``(n + 1) n + i (n + 1) + j``).
    """
    return _c.trace_lines(z, *_MARCH, _NO_HOLE if hole is None else np.ascontiguousarray(hole, dtype=np.bool_))


def zero_set_lines(
    pieces: FloatArray,
    fid: FieldId | int,
    z: FloatArray,
    feasible: BoolArray,
    u_nodes: FloatArray,
    node_frame: FloatArray,
    band: float,
    hole: BoolArray | None = None,
) -> Traced:
    """:func:`trace_lines` for field ``fid``'s grid ``z``, then every vertex refined on its edge.

    Only vertices outside the diagonal band (``band`` cells) with a feasible edge end are
    refined (from the grid's cubic along the edge: Newton and secant steps, regula falsi as
    the fallback); the others come back with ``keep`` False. Vertices below the diagonal copy
    their mirror's root (the fields are exactly (anti)symmetric under the finger swap).

    Parameters
    ----------
    z, feasible : (n, n) field and feasibility at the node pairs (axis 0 = finger 1).
    u_nodes : (n,) parameters of the nodes.
    node_frame : (n, 5) (rx, ry, tx, ty, κ) at the nodes.
    hole : (n, n) cells left out (:func:`trace_lines`), or None.
    """
    offsets, first, fixed, lo, edge = trace_lines(z, hole)
    u, res, keep, source = _c.refine_lines(pieces, int(fid), z, feasible, u_nodes, node_frame, band, first, fixed,
                                           lo, edge)  # fmt: skip
    return Traced(offsets, first, fixed, lo, u, res, keep, source)


def assemble_curve(traced: Traced, s_nodes: FloatArray, perimeter: float, band: float, arc: ArcTable) -> CurvePoints:
    """The output of :func:`zero_set_lines` as arc-length points and kept runs.

    Each kept root's arc length is computed once (mirror vertices share it; roots infeasible
    or unrefined leave their points undefined); a root at the top of a bracket on the seam
    keeps s = L, not 0. Vertices closer than ``band`` (arc length) to the diagonal are dropped;
    runs of at least two kept vertices within a polyline are returned.
    """
    t = traced
    points, starts, ends, worst = _c.assemble_curve(
        t.offsets, t.moving_first, t.fixed_idx, t.lo_idx, t.u, t.residual, t.keep, t.source,
        s_nodes, perimeter, band, *arc,
    )  # fmt: skip
    return CurvePoints(points, starts, ends, float(worst))


# ---------------------------------------------------------------------------- seeds
def newton(
    pieces: FloatArray,
    system: SystemId | int,
    u1: FloatArray,
    u2: FloatArray,
    max_step: float,
    iterations: int,
    parent1: FloatArray,
    parent2: FloatArray,
) -> NewtonResult:
    """2-D Newton on a seed system (forward-difference Jacobian, capped steps).

    Each finger's frame is evaluated once per offset (centre, +h) and shared by both fields
    and all Jacobian entries: 4 evaluations per step. With h = 1.5e-8 ≈ √ε the Jacobian is
    good to ~1e-8, which leaves Newton quadratic down to the 1e-14 residuals.

    ``parent1``, ``parent2`` (m,) or empty: a known root per start; a start whose iterate comes
    within 1e-7 of its parent (closer than roots are told apart) is abandoned with residual
    inf, as it brings nothing new.
    """
    return NewtonResult(*_c.newton(pieces, int(system), u1, u2, max_step, iterations, parent1, parent2))


def system_jacobians(pieces: FloatArray, system: SystemId | int, u1: FloatArray, u2: FloatArray) -> FloatArray:
    """Central-difference Jacobian (h = 1e-7 in u) of a seed system at each pair, (m, 2, 2):
    rows are the system's two fields, columns ∂/∂u1 and ∂/∂u2."""
    return _c.system_jacobians(pieces, int(system), u1, u2)


def fold_partner_starts(
    pieces: FloatArray, system: SystemId | int, u1: FloatArray, u2: FloatArray, step: float
) -> Starts:
    """Extra Newton starts near roots ``(u1, u2)`` (m,) of a seed system where a second, close
    root may hide; see ``seeds._fold_partner_starts`` for the model: the fold starts for the
    offsets in turn (each over all roots), then the mirrors across the nearest joint between
    pieces in u1, in u2, and in both."""
    return Starts(*_c.fold_partner_starts(pieces, int(system), u1, u2, step))


def svd_2x2(jac: FloatArray) -> Svd2:
    """Singular values and σ_min's singular vectors of each 2 × 2 matrix of ``jac`` (m, 2, 2).

    Closed form: v_max from the angle of JᵀJ's principal axis, σ_min = |det J| / σ_max (no
    cancellation), w ⟂ J v_max. Signs are arbitrary but consistent (J v = σ w).
    """
    return Svd2(*_c.svd_2x2(np.ascontiguousarray(jac, dtype=np.float64)))


def seed_cell_predictions(
    sin_b1: FloatArray,
    sin_b2: FloatArray,
    sym: FloatArray,
    anti: FloatArray,
    crit: FloatArray,
    friction: FloatArray,
    band: int,
    type2_s_max: float,
) -> CellPredictions:
    """Cells whose linearised seed system has its root within one cell of them, for the three
    systems in one scan (type 1: sin β1, sin β2; 2s: symmetry, critical; 2a: anti-symmetry,
    critical), the critical fit shared.

    Only cells with finger 2 ahead of finger 1 by more than ``band`` and at most n/2 + 1 cells
    (S is symmetric) and with a feasible corner (finite S); for the type 2 systems a corner
    must also have ``S <= type2_s_max``.
    """
    return CellPredictions(*_c.seed_cell_predictions(sin_b1, sin_b2, sym, anti, crit, friction, band, type2_s_max))


def distinct_pairs(type_id: IntArray, lo: FloatArray, hi: FloatArray, order: IntArray, tol: float) -> BoolArray:
    """Which unordered pairs to keep: taken in ``order``, a pair is dropped if one already kept
    of its type matches it within ``tol`` on the unit torus, as (lo, hi) or swapped."""
    return _c.distinct_pairs(type_id, lo, hi, order, tol)


def ridge_second_difference(
    pieces: FloatArray, fid: FieldId | int, u1: FloatArray, u2: FloatArray, steps: FloatArray
) -> FloatArray:
    """Second difference of |α1| along the ridge ``field fid = 0`` through each (u1, u2).

    Points ``±h`` along the ridge tangent are projected back onto the ridge (Newton along the
    field gradient, central differences); one row per point, one column per step h.
    """
    return _c.ridge_second_difference(pieces, int(fid), u1, u2, steps)


# ---------------------------------------------------------------------------- grasps
def grasp_readouts(pieces: FloatArray, u1: FloatArray, u2: FloatArray) -> tuple[FloatArray, FloatArray]:
    """What ``grasp.evaluate_grasps`` reports, in one pass: per finger (m, 2, 7) rows
    (rx, ry, nx, ny, κ, cx, cy), c the osculating centre r - n / κ (NaN where κ = 0), and per
    grasp (m, 10) rows (l, α1, α2, S, feasible, J11, J12, J21, J22, det J)."""
    return _c.grasp_readouts(pieces, u1, u2)


def pair_fields_at(pieces: FloatArray, u1: FloatArray, u2: FloatArray) -> FloatArray:
    """``grasp.pair_fields`` at parameter pairs: (11, m) rows cos β1, sin β1, cos β2, sin β2,
    l, a1, a2, κ1, κ2, n1 × n2, n1 · n2."""
    return _c.pair_fields_at(pieces, u1, u2)


# ---------------------------------------------------------------------------- the curve
def subinterval_lengths(pieces: FloatArray, nq: int, gl_x: FloatArray, gl_w: FloatArray) -> FloatArray:
    """Arc length of each of ``nq`` equal sub-intervals of u in [0, 1] (``nq`` a multiple of the
    piece count): exact on arcs and lines, Gauss-Legendre elsewhere."""
    return _c.subinterval_lengths(pieces, nq, gl_x, gl_w)


def curve_frames(pieces: FloatArray, u: FloatArray) -> FloatArray:
    """(m, 6) rows rx, ry, tx, ty, κ, |dr/du| at parameters u (m,)."""
    return _c.curve_frames(pieces, u)


def arc_length(arc: ArcTable, u: FloatArray) -> FloatArray:
    """s(u) from the arc table (exact on arcs and lines)."""
    return _c.arc_length(*arc, u)


def param_of_arc_length(arc: ArcTable, s: FloatArray) -> FloatArray:
    """u(s) for s in [0, L): the arc table's linear guess, then Newton on s(u) - s per point
    (to |step| < 1e-15, at most 12 steps), u kept in [0, 1)."""
    return _c.param_of_arc_length(*arc, s)


def label_components(mask: BoolArray) -> tuple[NDArray[np.int32], int]:
    """4-connected components of a boolean grid (no wrapping): labels (int32, 0 outside)
    numbered 1.. in the raster order of each component's first cell, and their count; the
    result of ``scipy.ndimage.label(mask)``, without importing scipy."""
    labels, k = _c.label_components(np.ascontiguousarray(mask, dtype=np.bool_))
    return labels, int(k)


# ---------------------------------------------------------------------------- type 1 pair search
def antiparallel_pairs(elements: FloatArray, slack: float) -> tuple[IntArray, IntArray]:
    """Candidate pairs of the exact type 1 search (:func:`graspcore.families.exact_type1`).

    Parameters
    ----------
    elements : (k, 8) one row per element: kind (0 line, 1 arc, 2 polynomial piece, 3 convex
        corner), the range of its outward normal's angle ``[lo - pad, lo + width + pad]``
        (radians, counter-clockwise; width 0 for a line, the cone's turn for a corner, 2π or
        more for the whole circle), then its geometry: a line's start and end ``x0, y0, x1,
        y1``; an arc's centre and radius ``cx, cy, r, 0``; a corner's point ``px, py, 0, 0``.
    slack : absolute tolerance (metres) of the geometric conditions.

    Returns
    -------
    (a, b) : element indices, ``a <= b``, each pair once, in lexicographic order: the pairs
        whose normal ranges hold two antiparallel directions (a sweep of the ranges round the
        circle against the ranges turned by π: O(k log k) plus the candidates) and that pass
        the exact conditions of a double normal, relaxed by ``slack``: a line's partner (a
        corner, an arc's circle, the other line's end) on its inward side and projecting
        within it; a corner pair's chord inside both cones (within ``pad``). Polynomial
        pieces pair with corners only; a line or a corner never with itself; an arc with itself
        when its range exceeds a half turn.
    """
    a, b = _c.antiparallel_pairs(np.ascontiguousarray(elements, dtype=np.float64), float(slack))
    return a, b
