"""The symmetry, anti-symmetry and critical sets as polylines on the C-space torus.

A compiled marching-squares pass over the wrapped grid chains the crossed grid edges into
polylines and refines every vertex on its edge onto the exact zero set of the field on the
spline (from the grid's cubic along the edge: Newton and secant steps, regula falsi as the
fallback; docs/MATH.md, "Numerics"). The fields are exactly (anti)symmetric under the finger
swap, so vertices below the diagonal copy their mirror's root. Infeasible stretches and the
trivial component along the diagonal s1 = s2 are removed; pieces end at the torus seams.

On a piecewise contour the fields jump where the curvature does (a line meeting an arc), so
the sets are traced block by block: the grid has nodes at both ends of every piece (the
frames of its own two ends, one-sided at the joints) and zero-width cells between pieces that
are not traced, so each piece of a set ends exactly on the joint line it meets. Blocks where a
set's field vanishes identically (:func:`degenerate_pairs`: two lines, two
arcs of one circle) are not traced either; they are listed in ``CurveSets.degenerate``, merged
into rectangles of consecutive runs. A contour of lines only needs no grid: its sets are
straight segments, one per pair of sides at most, in closed form (:func:`_polygon_sets`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from graspcore import _kernels
from graspcore._kernels import FieldId
from graspcore._types import FloatArray
from graspcore.contour import Contour, Frame
from graspcore.cspace import GridFields, GridPairs, grid_fields_at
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
# Cells per piece on a piecewise contour's tracing grid: one per grid cell of its length, and at
# least one per this turn of its tangent (rad), so a short tight arc is resolved at any grid.
_TURN_PER_CELL = math.pi / 16
_STRAIGHT_TOL = 1e-9
"""A B-spline span whose coefficients of degree >= 2 are all below this many sizes is a line
(a span over collinear control points, written in decimal, is straight to ~1e-12)."""
# |κ| L below this is a straight node (a line, or a spline span over collinear control points,
# whose κ is ~1e-9 / L from the decimals of its control points)
_FLAT_KAPPA = 1e-6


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
    """Extract and refine the three curve sets from grid fields (see module docstring).

    On a piecewise contour, or a spline with straight spans, the sets are traced on a grid of
    about ``grid.n`` nodes per side with nodes on both sides of every joint between runs of
    pieces (:func:`run_grid`), not on ``grid``.
    """
    contour = grid.contour
    starts, pairs = degenerate_pairs(contour)
    if contour.is_piecewise and _all_lines(contour):
        return _polygon_sets(contour, grid.n, (starts, pairs))
    wall: NDArray[np.bool_] | None = None
    run: NDArray[np.intp] | None = None
    if contour.is_piecewise or pairs:
        grid, wall, run = run_grid(contour, grid.n, starts)
    fr = grid.frame
    node_frame = np.stack([fr.r[:, 0], fr.r[:, 1], fr.t[:, 0], fr.t[:, 1], fr.kappa], axis=1)
    pieces: dict[str, tuple[FloatArray, ...]] = {}
    worst = 0.0
    for name in CURVE_FIELDS:
        hole = None
        if wall is not None and run is not None:
            hole = wall[:, None] | wall[None, :]
            if name in pairs:
                hole |= pairs[name][run[:, None], run[None, :]]
            if name == "critical":
                # where both fingers have κ = 0 the field -(κ1κ2l² + l(a1κ2 - a2κ1)) is 0 whatever
                # the chord: a cell with such a corner (a line, or the knot where a spline's
                # straight span meets a curved one, κ continuous) has no sign to follow
                flat = np.abs(fr.kappa) * contour.perimeter <= _FLAT_KAPPA
                node = flat[:, None] & flat[None, :]
                corner = node | np.roll(node, -1, axis=0)
                hole |= corner | np.roll(corner, -1, axis=1)
        polys, res = _zero_set(grid, name, node_frame, hole)
        if name in pairs:
            polys = _off_blocks(polys, pairs[name], contour, starts)
        pieces[name] = polys
        worst = max(worst, res)
    band = critical_band(contour)
    return CurveSets(
        symmetry=pieces["symmetry"],
        anti_symmetry=pieces["anti_symmetry"],
        critical=_outside_band(pieces["critical"], contour.perimeter, band),
        max_residual=worst,
        degenerate=degenerate_blocks(contour, (starts, pairs)) if pairs else (),
        diagonal_band=band,
    )


def _all_lines(contour: Contour) -> bool:
    """Every piece a line (a POLY row of degree 1)."""
    from graspcore import pieces as _pieces

    tab = np.asarray(contour.pieces)
    nc = _pieces.poly_terms(tab)
    if np.any(tab[:, _pieces.KIND] != _pieces.PieceKind.POLY):
        return False
    return not np.any(tab[:, 3 : 1 + nc]) and not np.any(tab[:, 3 + nc : 1 + 2 * nc])


def _polygon_sets(contour: Contour, n: int, found: tuple[NDArray[np.intp], dict[str, NDArray[np.bool_]]]) -> CurveSets:
    """The curve sets of a contour of lines in closed form (docs/MATH.md, "Curve sets of a
    polygon"): no grid.

    On two lines the normals n1, n2 are constant, so every field depends on the chord's
    direction d alone. The critical field vanishes identically (κ = 0) and n1 × n2 is a
    constant, zero only on antiparallel lines: both are degenerate blocks or empty. The symmetry
    field sin(α1 - α2) vanishes on feasible pairs iff -n1 and n2 make equal angles with d, i.e.
    d = (n2 - n1) / |n2 - n1| (d = -that has cos β < 0): the chords p2 - p1 = ℓ d, ℓ > 0,
    a straight segment in the block (σ1, σ2) of the two lines, cross(p2 - p1, d) = 0. Each is
    clipped to the block and outside the diagonal band of the tracer (1.5 cells of the
    tracing grid :func:`run_grid` would build, so the band is the one the tracer had) and
    returned as a 2-point polyline, exact at both ends. The pairs are tested in row chunks,
    vectorised, over the pairs j > i (the others are their mirrors): O(k²) arithmetic,
    output-sensitive memory.
    """
    from graspcore import pieces as _pieces

    tab = np.asarray(contour.pieces)
    m = tab.shape[0]
    L = contour.perimeter
    first, last = _pieces.end_points(tab)
    edges = _run_edges(contour, np.arange(m))
    span = np.diff(edges)
    t = last - first
    t /= np.hypot(t[:, 0], t[:, 1])[:, None]
    nrm = np.stack([t[:, 1], -t[:, 0]], axis=1)
    # the tracer's diagonal band: 1.5 cells of the grid run_grid builds (a node at both ends of a piece)
    cells = np.maximum(1.0, np.rint(span * (n / L)))
    band = _DIAGONAL_BAND_CELLS * L / float(np.sum(cells + 1.0))
    tol = 1e-12 * L
    out: list[FloatArray] = []
    worst = 0.0
    chunk = max(1, 1_000_000 // m)
    for i0 in range(0, m, chunk):
        # the pairs j > i only: the block (j, i) holds the mirror s1 <-> s2 of the block (i, j)'s
        # segment (the field is exactly symmetric under the finger swap, d -> -d)
        i = np.arange(i0, min(m, i0 + chunk))[:, None]
        j = np.arange(i0, m)[None, :]
        dx, dy = nrm[j, 0] - nrm[i, 0], nrm[j, 1] - nrm[i, 1]
        # f(σ1, σ2) = c0 + b σ2 - a σ1 = |n2 - n1| cross(p2 - p1, d): the pair's line meets the
        # block iff f changes sign over its corners (the unnormalised f: one division less)
        a = t[i, 0] * dy - t[i, 1] * dx
        b = t[j, 0] * dy - t[j, 1] * dx
        c0 = (first[j, 0] - first[i, 0]) * dy - (first[j, 1] - first[i, 1]) * dx
        f10 = c0 - a * span[i]
        f01 = c0 + b * span[j]
        f11 = f10 + b * span[j]
        lo = np.minimum(np.minimum(c0, f10), np.minimum(f01, f11))
        hi = np.maximum(np.maximum(c0, f10), np.maximum(f01, f11))
        # n1 = n2 (d undefined): cos β1 = -cos β2, nowhere feasible
        hit = (lo <= 0.0) & (hi >= 0.0) & (dx * dx + dy * dy > 1e-18) & (j > i)
        ii, jj = np.nonzero(hit)
        if ii.size == 0:
            continue
        gi, gj = ii + i0, jj + i0
        ha, hb, hc = a[ii, jj], b[ii, jj], c0[ii, jj]
        hd = np.stack([dx[ii, jj], dy[ii, jj]], axis=1)
        li, lj = span[gi], span[gj]
        with np.errstate(divide="ignore", invalid="ignore"):
            # the line's crossings with the block's four sides (σ1 = 0, ℓi; σ2 = 0, ℓj)
            s1 = np.stack([0.0 * ha, li, hc / ha, (hc + hb * lj) / ha])
            s2 = np.stack([-hc / hb, (ha * li - hc) / hb, 0.0 * ha, lj])
        on = np.isfinite(s1) & np.isfinite(s2)
        on &= (s1 >= -tol) & (s1 <= li + tol) & (s2 >= -tol) & (s2 <= lj + tol)
        s1 = np.clip(np.where(on, s1, 0.0), 0.0, li)
        s2 = np.clip(np.where(on, s2, 0.0), 0.0, lj)
        proj = np.where(on, hb * s1 + ha * s2, np.nan)  # along the line's direction (b, a)
        two = np.sum(on, axis=0) >= 2
        gi, gj, hd, s1, s2, proj = gi[two], gj[two], hd[two], s1[:, two], s2[:, two], proj[:, two]
        col = np.arange(gi.size)
        e0, e1 = np.nanargmin(proj, axis=0), np.nanargmax(proj, axis=0)
        p = np.stack(
            [np.stack([s1[e0, col], s2[e0, col]], axis=1), np.stack([s1[e1, col], s2[e1, col]], axis=1)], axis=1
        )  # (h, 2 ends, σ1 σ2)
        # feasible: the chord at the midpoint points along d (its sign is constant along the
        # segment: two lines of a simple polygon meet at a shared vertex at most, ℓ = 0 there)
        mid = 0.5 * (p[:, 0] + p[:, 1])
        ch = first[gj] + mid[:, 1, None] * t[gj] - first[gi] - mid[:, 0, None] * t[gi]
        keep = (np.einsum("ij,ij->i", ch, hd) > 0) & (np.abs(p[:, 1] - p[:, 0]).max(axis=1) > tol)
        p, gi, gj = p[keep], gi[keep], gj[keep]
        p[:, :, 0] += edges[gi][:, None]
        p[:, :, 1] += edges[gj][:, None]
        good, p = _clip_band(p, L, band)
        gi, gj = gi[good], gj[good]
        if p.shape[0]:
            worst = max(worst, _line_pair_symmetry(p, gi, gj, first, t, edges))
            out.extend((p, p[:, :, ::-1]))
    pts = np.concatenate(out) if out else np.zeros((0, 2, 2))
    pts.flags.writeable = False  # its rows, the polylines, are read-only views
    polys = tuple(pts)
    return CurveSets(
        symmetry=tuple(polys),
        anti_symmetry=(),
        critical=(),
        max_residual=worst,
        degenerate=degenerate_blocks(contour, found) if found[1] else (),
        # critical_band's value, from the sides' lengths (piece_lengths integrates lines too)
        diagonal_band=CRITICAL_BAND_SPANS * float(np.min(np.hypot(*(last - first).T))),
    )


def _clip_band(p: FloatArray, perimeter: float, band: float) -> tuple[NDArray[np.bool_], FloatArray]:
    """Segments ``p`` (h, 2, 2) in one block each (s1 - s2 of one sign along each) clipped to
    the torus gap min(|s1 - s2|, L - |s1 - s2|) > ``band``: which are kept (h,) and the kept
    ones clipped; those left shorter than round-off are dropped."""
    d0 = p[:, 0, 0] - p[:, 0, 1]
    d1 = p[:, 1, 0] - p[:, 1, 1]
    sign = np.where(d0 + d1 >= 0, 1.0, -1.0)
    g0, g1 = sign * d0, sign * d1  # |s1 - s2| at both ends, linear along the segment
    lo_t = np.zeros(p.shape[0])
    hi_t = np.ones(p.shape[0])
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = g1 - g0
        for bound, above in ((band, True), (perimeter - band, False)):
            tb = (bound - g0) / slope
            rising = slope > 0
            # keep g > band and g < L - band
            if above:
                lo_t = np.where(rising, np.maximum(lo_t, tb), lo_t)
                hi_t = np.where(slope < 0, np.minimum(hi_t, tb), hi_t)
                flat_out = (slope == 0) & (g0 <= bound)
            else:
                hi_t = np.where(rising, np.minimum(hi_t, tb), hi_t)
                lo_t = np.where(slope < 0, np.maximum(lo_t, tb), lo_t)
                flat_out = (slope == 0) & (g0 >= bound)
            hi_t = np.where(flat_out, -1.0, hi_t)
    good = hi_t - lo_t > 1e-12
    p, lo_t, hi_t = p[good], lo_t[good], hi_t[good]
    a = p[:, 0] + lo_t[:, None] * (p[:, 1] - p[:, 0])
    b = p[:, 0] + hi_t[:, None] * (p[:, 1] - p[:, 0])
    # the unclipped ends exactly as they were (no round-off from the interpolation)
    a = np.where((lo_t == 0.0)[:, None], p[:, 0], a)
    b = np.where((hi_t == 1.0)[:, None], p[:, 1], b)
    return good, np.stack([a, b], axis=1)


def _line_pair_symmetry(
    p: FloatArray, gi: NDArray[np.intp], gj: NDArray[np.intp], first: FloatArray, t: FloatArray, edges: FloatArray
) -> float:
    """max |sin(α1 - α2)| at the ends of segments ``p`` (h, 2, 2) in arc length, finger 1 on
    line ``gi`` and finger 2 on line ``gj``, with those lines' own normals (a point on a joint
    evaluated by s alone would take the next line's). 1-D arrays throughout (the gathers once)."""
    t1x, t1y, t2x, t2y = t[gi, 0], t[gi, 1], t[gj, 0], t[gj, 1]
    ox, oy = first[gj, 0] - first[gi, 0], first[gj, 1] - first[gi, 1]
    worst = 0.0
    for e in (0, 1):
        a, b = p[:, e, 0] - edges[gi], p[:, e, 1] - edges[gj]
        cx, cy = ox + b * t2x - a * t1x, oy + b * t2y - a * t1y
        ell = np.hypot(cx, cy)
        # with n = (ty, -tx): cos β1 = -n1·c, sin β1 = -n1×c, cos β2 = n2·c, sin β2 = n2×c
        cb1 = -(t1y * cx - t1x * cy)
        sb1 = -(t1y * cy + t1x * cx)
        cb2 = t2y * cx - t2x * cy
        sb2 = t2y * cy + t2x * cx
        ok = ell > 0  # ℓ = 0 only at a shared vertex, inside the diagonal band
        f = np.abs(sb1 * cb2 + cb1 * sb2) / np.where(ok, ell * ell, 1.0)
        worst = max(worst, float(np.max(f, initial=0.0, where=ok)))
    return worst


def degenerate_pairs(contour: Contour) -> tuple[NDArray[np.intp], dict[str, NDArray[np.bool_]]]:
    """Runs of pieces, and the pairs of runs on which a curve set's field vanishes identically.

    On two lines κ1 = κ2 = 0, so the critical field -(κ1κ2l² + l(a1κ2 - a2κ1)) ≡ 0; on two
    antiparallel lines n1 × n2 ≡ 0 (every pair is anti-symmetric: a parallel-jaw family); on
    two arcs of one circle the chord makes equal angles with both radii (an isosceles triangle
    with the centre), so α1 ≡ α2: the symmetry field and det J vanish identically.

    Returns
    -------
    starts : (k,) first piece of each run, increasing from 0. On a piecewise contour every
        piece is a run (a line is a POLY row of degree 1); on a B-spline the runs are the
        maximal chains of straight spans (over collinear control points, :data:`_STRAIGHT_TOL`)
        and of curved ones, so there is one run when nothing is straight.
    pairs : set name -> (k, k) bool over the runs (names with no degenerate pair left out).
    """
    from graspcore import pieces as _pieces

    tab = np.asarray(contour.pieces)
    m = tab.shape[0]
    nc = _pieces.poly_terms(tab)
    poly = tab[:, _pieces.KIND] == _pieces.PieceKind.POLY
    high = np.max(np.abs(np.concatenate([tab[:, 3 : 1 + nc], tab[:, 3 + nc : 1 + 2 * nc]], axis=1)), axis=1)
    if contour.is_piecewise:
        starts = np.arange(m)
        line = poly & (high == 0)
        arc = np.flatnonzero(~poly)
        circle = np.zeros((m, m), dtype=bool)
        if arc.size:
            tol = 1e-6 * contour.size
            c = tab[arc, _pieces.ARC_CX : _pieces.ARC_CY + 1]
            r = tab[arc, _pieces.ARC_R]
            near = np.hypot(*(c[:, None, :] - c[None, :, :]).transpose(2, 0, 1)) <= tol
            circle[np.ix_(arc, arc)] = near & (np.abs(r[:, None] - r[None, :]) <= tol)
    else:
        straight = poly & (high <= _STRAIGHT_TOL * contour.size)
        change = np.flatnonzero(straight != np.roll(straight, 1))
        if change.size == 0:
            return np.zeros(1, dtype=np.intp), {}
        starts = np.unique(np.append(change, 0))
        line = np.array([bool(np.all(straight[a:b])) for a, b in zip(starts, np.append(starts[1:], m), strict=True)])
        circle = np.zeros((starts.size, starts.size), dtype=bool)
    out: dict[str, NDArray[np.bool_]] = {}
    both = line[:, None] & line[None, :]
    if both.any() or circle.any():
        out["critical"] = both | circle
    if circle.any():
        out["symmetry"] = circle
    if both.any():
        first, last = _pieces.end_points(tab)
        ends = np.append(starts[1:], m) - 1
        d = last[ends] - first[starts]  # the chord of a straight run is its direction
        d /= np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-300)[:, None]
        cross = d[:, 0, None] * d[None, :, 1] - d[:, 1, None] * d[None, :, 0]
        anti = both & (np.abs(cross) <= 1e-9) & (d @ d.T < 0)
        if anti.any():
            out["anti_symmetry"] = anti
    return starts, out


def degenerate_blocks(
    contour: Contour, found: tuple[NDArray[np.intp], dict[str, NDArray[np.bool_]]] | None = None
) -> tuple[tuple[str, float, float, float, float], ...]:
    """Blocks of C-space (in arc length) where a curve set is not a curve:
    ``(name, s1_lo, s1_hi, s2_lo, s2_hi)``, for each name the degenerate pairs of runs of
    :func:`degenerate_pairs` merged into rectangles of consecutive runs (:func:`_rectangles`),
    so a polygon's critical set (every pair of lines) is one block, not k². The union of a
    name's blocks is that of its pairs' blocks. ``found``: what :func:`degenerate_pairs`
    returned for ``contour``, if the caller has it."""
    starts, pairs = found if found is not None else degenerate_pairs(contour)
    if not pairs:
        return ()
    edges = _run_edges(contour, starts).tolist()
    out: list[tuple[str, float, float, float, float]] = []
    for name in ("critical", "symmetry", "anti_symmetry"):
        if name in pairs:
            for r0, r1, c0, c1 in _rectangles(pairs[name]).tolist():
                out.append((name, edges[r0], edges[r1], edges[c0], edges[c1]))
    return tuple(out)


def _rectangles(mask: NDArray[np.bool_]) -> NDArray[np.intp]:
    """A (k, k) bool matrix as disjoint rectangles ``(r0, r1, c0, c1)`` (half-open index
    ranges, shape (b, 4)) whose union is its True entries: each row's runs of True, and the
    runs equal in consecutive rows stacked into one rectangle. Vectorised, O(k² + b log b)."""
    k = mask.shape[0]
    pad = np.zeros((k, mask.shape[1] + 2), dtype=np.int8)
    pad[:, 1:-1] = mask
    step = np.diff(pad, axis=1)
    row, c0 = np.nonzero(step == 1)  # row-major: the i-th run start pairs with the i-th end
    c1 = np.nonzero(step == -1)[1]
    if row.size == 0:
        return np.zeros((0, 4), dtype=np.intp)
    order = np.lexsort((row, c1, c0))
    row, c0, c1 = row[order], c0[order], c1[order]
    new = np.ones(row.size, dtype=bool)
    new[1:] = (c0[1:] != c0[:-1]) | (c1[1:] != c1[:-1]) | (row[1:] != row[:-1] + 1)
    first = np.flatnonzero(new)
    last = np.append(first[1:], row.size) - 1
    rect = np.stack([row[first], row[last] + 1, c0[first], c1[first]], axis=1).astype(np.intp)
    return rect[np.lexsort((rect[:, 2], rect[:, 0]))]


def run_grid(
    contour: Contour, n: int, starts: NDArray[np.intp]
) -> tuple[GridFields, NDArray[np.bool_], NDArray[np.intp]]:
    """The tracing grid of a contour cut into runs of pieces: every run its own nodes.

    Run r (pieces ``starts[r]`` up to the next start) of length ℓ_r gets
    ``max(1, round(ℓ_r n / L), ceil(turn_r / (π/16)))`` cells of equal arc length, with nodes
    at both of its ends; the node at its end carries the run's own frame there (one-sided: the
    next run starts at the next node, at the same point, where the curvature may jump).

    Returns
    -------
    fields : :class:`~graspcore.cspace.GridFields` on the N nodes (u of an end node is the
        joint's).
    wall : (N,) cell row a (between nodes a and a + 1, wrapping) is the zero-width cell
        between two runs.
    run : (N,) the run of cell row a (that of its first node).
    """
    from graspcore import _kernels
    from graspcore import pieces as _pieces

    tab = np.asarray(contour.pieces)
    m = tab.shape[0]
    k = starts.size
    bounds = np.append(starts, m)
    run_of_piece = np.repeat(np.arange(k), np.diff(bounds))
    lengths = np.bincount(run_of_piece, _pieces.piece_lengths(tab), minlength=k)
    turn = np.bincount(run_of_piece, _piece_turns(tab), minlength=k)
    cells = np.maximum.reduce(
        [np.ones(k), np.rint(lengths * (n / contour.perimeter)), np.ceil(turn / _TURN_PER_CELL - 1e-9)]
    ).astype(np.intp)
    s_start = contour.s_of_u(starts / m)
    s_start[0] = 0.0
    s_end = np.append(s_start[1:], contour.perimeter)
    # arc-length steps within each run, from its start node to its end node
    run = np.repeat(np.arange(k), cells + 1)
    step = np.concatenate([np.arange(c + 1) for c in cells])
    s = s_start[run] + (s_end - s_start)[run] * (step / cells[run])
    is_end = step == cells[run]
    inner = ~is_end & (step > 0)
    u = np.empty(s.size)
    u[inner] = contour.u_of_s(s[inner])
    u[step == 0] = starts / m
    u[is_end] = bounds[1:] / m
    rows = np.empty((s.size, 6))
    rows[~is_end] = _kernels.curve_frames(tab, np.mod(u[~is_end], 1.0))
    # the end of piece i is the start of row m - 1 - i of the reversed table, run backwards
    last = bounds[1:] - 1
    rev = _kernels.curve_frames(_pieces.reversed_pieces(tab), (m - 1 - last) / m)
    rev[:, 2:5] *= -1.0
    rows[is_end] = rev
    t = rows[:, 2:4]
    frame = Frame(
        u=u,
        s=s,
        r=rows[:, 0:2],
        t=t,
        n=np.stack([t[:, 1], -t[:, 0]], axis=1),
        kappa=rows[:, 4],
        dkappa=np.full(s.size, np.nan),
        speed=rows[:, 5],
    )
    return grid_fields_at(contour, frame), is_end, run


def _run_edges(contour: Contour, starts: NDArray[np.intp]) -> FloatArray:
    """Arc lengths (k + 1,) of the runs' starts and of the contour's end (0 and L exactly)."""
    m = contour.n_pieces
    edges = contour.s_of_u(np.append(starts, m) / m)
    edges[0], edges[-1] = 0.0, contour.perimeter
    return edges


def _off_blocks(
    polys: tuple[FloatArray, ...], degenerate: NDArray[np.bool_], contour: Contour, starts: NDArray[np.intp]
) -> tuple[FloatArray, ...]:
    """The polylines with their points on the closed degenerate blocks removed (split there).

    Inside a block nothing is traced; what is left are points on a block's edge, where the
    set continues the band (the field is zero there to round-off, e.g. a fillet's end has the
    tangent of the line it meets).
    """
    if not polys:
        return polys
    edges = _run_edges(contour, starts)
    k = starts.size
    tol = 1e-12 * contour.perimeter
    pts = np.concatenate(polys)

    def runs(x: FloatArray) -> list[NDArray[np.intp]]:
        a = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, k - 1)
        below = np.where(x - edges[a] <= tol, (a - 1) % k, a)  # on a run's start: the previous one too
        above = np.where(edges[a + 1] - x <= tol, (a + 1) % k, a)
        return [a, below, above]

    inside = np.zeros(pts.shape[0], dtype=bool)
    for a in runs(pts[:, 0]):
        for b in runs(pts[:, 1]):
            inside |= degenerate[a, b]
    if not inside.any():
        return polys
    out: list[FloatArray] = []
    at = 0
    for poly in polys:
        mine = inside[at : at + poly.shape[0]]
        at += poly.shape[0]
        if not mine.any():
            out.append(poly)
            continue
        cut = np.flatnonzero(np.diff(np.concatenate([[1], mine.astype(np.int8), [1]])))
        out.extend(poly[a:b] for a, b in zip(cut[::2], cut[1::2], strict=True) if b - a >= 2)
    return tuple(out)


def _piece_turns(tab: FloatArray) -> FloatArray:
    """Total turn ∫|κ| ds of every piece (m,): exact for arcs and lines, on 32 steps otherwise."""
    from graspcore import pieces as _pieces

    m = tab.shape[0]
    out = np.zeros(m)
    arc = tab[:, _pieces.KIND] == _pieces.PieceKind.ARC
    out[arc] = np.abs(tab[arc, _pieces.ARC_DTHETA])
    poly = np.flatnonzero(~arc)
    if poly.size:
        t = (np.arange(33) / 32.0) * (1.0 - 1e-12)
        d = _pieces.evaluate(tab, ((poly[:, None] + t[None, :]) / m).ravel(), order=1)[1]
        ang = np.unwrap(np.arctan2(d[:, 1], d[:, 0]).reshape(poly.size, t.size), axis=1)
        out[poly] = np.sum(np.abs(np.diff(ang, axis=1)), axis=1)
    return out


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
    """The pieces with their points within ``band`` of the diagonal removed (pieces split there).

    One pass over all the pieces' points at once: the kept runs of at least two points, each
    within one piece (a piece with all its points kept comes back whole)."""
    if not pieces:
        return ()
    pts = np.concatenate(pieces)
    pts.flags.writeable = False
    d = np.abs(pts[:, 0] - pts[:, 1])
    keep = np.minimum(d, perimeter - d) >= band
    lens = np.fromiter((p.shape[0] for p in pieces), dtype=np.intp, count=len(pieces))
    new = np.zeros(pts.shape[0] + 1, dtype=bool)
    new[np.cumsum(lens) - lens] = True
    new[-1] = True
    gap = np.ones(pts.shape[0] + 1, dtype=bool)
    gap[1:-1] = ~keep[:-1] | ~keep[1:]
    brk = new | gap  # a run can end before each point: at a piece's start or a dropped point
    at = np.flatnonzero(brk)
    starts, ends = at[:-1], at[1:]
    ok = keep[starts] & (ends - starts >= 2)
    return tuple(pts[a:b] for a, b in zip(starts[ok].tolist(), ends[ok].tolist(), strict=True))


def _zero_set(
    grid: GridFields, name: str, node_frame: FloatArray, hole: NDArray[np.bool_] | None = None
) -> tuple[tuple[FloatArray, ...], float]:
    contour = grid.contour
    fr = grid.frame
    traced = _kernels.zero_set_lines(
        contour.pieces, CURVE_FIELD_IDS[name],
        np.ascontiguousarray(CURVE_FIELDS[name](grid.pairs)), np.ascontiguousarray(grid.pairs.feasible),
        np.ascontiguousarray(fr.u), node_frame, _DIAGONAL_BAND_CELLS, hole,
    )  # fmt: skip
    if traced.u.size == 0:
        return (), 0.0
    band = _DIAGONAL_BAND_CELLS * contour.perimeter / grid.n
    points, starts, ends, worst = _kernels.assemble_curve(
        traced, np.ascontiguousarray(fr.s), contour.perimeter, band, contour.arc_kernel_args
    )
    # a line through a grid node crosses both edges there at the node: one point, not two
    repeat = np.zeros(points.shape[0], dtype=bool)
    repeat[1:] = np.all(points[1:] == points[:-1], axis=1)
    repeat[starts] = False
    if repeat.any():
        before = np.concatenate([[0], np.cumsum(repeat)])
        points, starts, ends = points[~repeat], starts - before[starts], ends - before[ends]
        ok = ends - starts >= 2
        starts, ends = starts[ok], ends[ok]
    points.flags.writeable = False
    return tuple(points[a:b] for a, b in zip(starts.tolist(), ends.tolist(), strict=True)), float(worst)


def zero_set_residual(contour: Contour, name: str, points_s: FloatArray) -> FloatArray:
    """|field| of curve set ``name`` at arc-length points ``(m, 2)`` (for tests and checks)."""
    u = contour.u_of_s(points_s.ravel()).reshape(-1, 2)
    return np.abs(CURVE_FIELDS[name](fields_at(contour, u[:, 0], u[:, 1])))
