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

import itertools
import math
import threading
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import overload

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


class Polylines(Sequence[FloatArray]):
    """Polylines stored flat: a sequence of ``(m_k, 2)`` read-only views of one array.

    ``points`` (N, 2) holds every polyline's points one after the other and ``offsets``
    (n + 1,) where each starts (``offsets[0] == 0``, ``offsets[-1] == N``): polyline k is
    ``points[offsets[k]:offsets[k + 1]]``. A polygon's symmetry set has up to k² 2-point
    pieces; one array of them costs a fraction of a tuple of arrays. Compares equal to any
    sequence of the same polylines (an empty tuple included).
    """

    __slots__ = ("offsets", "points")

    def __init__(self, points: FloatArray, offsets: NDArray[np.intp]) -> None:
        points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        offsets = np.asarray(offsets, dtype=np.intp)
        if offsets.size == 0 or offsets[0] != 0 or offsets[-1] != points.shape[0] or np.any(np.diff(offsets) < 0):
            raise ValueError("Polylines: offsets must rise from 0 to the number of points")
        points.flags.writeable = False
        offsets.flags.writeable = False
        self.points = points
        self.offsets = offsets

    def __len__(self) -> int:
        return self.offsets.size - 1

    @overload
    def __getitem__(self, k: int) -> FloatArray: ...
    @overload
    def __getitem__(self, k: slice) -> tuple[FloatArray, ...]: ...
    def __getitem__(self, k: int | slice) -> FloatArray | tuple[FloatArray, ...]:
        if isinstance(k, slice):
            return tuple(self[i] for i in range(*k.indices(len(self))))
        n = len(self)
        if not -n <= k < n:
            raise IndexError(f"polyline {k} of {n}")
        k %= n
        return self.points[self.offsets[k] : self.offsets[k + 1]]

    def __iter__(self) -> Iterator[FloatArray]:
        o = self.offsets.tolist()
        pts = self.points
        return (pts[a:b] for a, b in itertools.pairwise(o))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Sequence) or isinstance(other, str):
            return NotImplemented
        return len(self) == len(other) and all(np.array_equal(a, b) for a, b in zip(self, other, strict=True))

    __hash__ = None  # type: ignore[assignment]  # mutable-looking, like a list

    def __repr__(self) -> str:
        return f"Polylines({len(self)} polylines, {self.points.shape[0]} points)"

    def __reduce__(self) -> tuple[type[Polylines], tuple[FloatArray, NDArray[np.intp]]]:
        return Polylines, (np.array(self.points), np.array(self.offsets))


class LazyPolylines(Sequence[FloatArray]):
    """A :class:`Polylines` built on first use: ``build(*args) -> (Polylines, worst)``.

    A polygon's symmetry set can hold k² segments (5 M on a 1,600-side gear, 160 MB) and only
    drawing reads it: the analysis keeps this, and the set is built the first time anything
    asks for it (its length, a polyline, its points, an iteration), once (a lock keeps two
    threads from building it twice). Pickles as its recipe (``build`` and ``args``), not as the
    points. Compares like the :class:`Polylines` it stands for.
    """

    __slots__ = ("_args", "_build", "_got", "_lock")

    def __init__(self, build: Callable[..., tuple[Polylines, float]], *args: object) -> None:
        self._build = build
        self._args = args
        self._got: tuple[Polylines, float] | None = None
        self._lock = threading.Lock()

    @property
    def built(self) -> bool:
        """Whether the set has been built (nothing asked for it yet if False)."""
        return self._got is not None

    def _value(self) -> tuple[Polylines, float]:
        got = self._got
        if got is None:
            with self._lock:
                got = self._got
                if got is None:
                    got = self._got = self._build(*self._args)
        return got

    @property
    def polylines(self) -> Polylines:
        """The set itself (built now if it was not)."""
        return self._value()[0]

    @property
    def points(self) -> FloatArray:
        return self.polylines.points

    @property
    def offsets(self) -> NDArray[np.intp]:
        return self.polylines.offsets

    @property
    def max_residual(self) -> float:
        """The worst |field| at the set's points (built now if it was not)."""
        return self._value()[1]

    def __len__(self) -> int:
        return len(self.polylines)

    @overload
    def __getitem__(self, k: int) -> FloatArray: ...
    @overload
    def __getitem__(self, k: slice) -> tuple[FloatArray, ...]: ...
    def __getitem__(self, k: int | slice) -> FloatArray | tuple[FloatArray, ...]:
        return self.polylines[k]

    def __iter__(self) -> Iterator[FloatArray]:
        return iter(self.polylines)

    def __eq__(self, other: object) -> bool:
        return self.polylines == (other.polylines if isinstance(other, LazyPolylines) else other)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"LazyPolylines({self.polylines!r})" if self.built else "LazyPolylines(not built)"

    def __reduce__(self) -> tuple[Callable[..., LazyPolylines], tuple[object, ...]]:
        return LazyPolylines, (self._build, *self._args)


@dataclass(frozen=True, eq=False)
class CurveSets:
    """The three curve sets, each a sequence of polyline pieces (a tuple, or one flat
    :class:`Polylines`).

    Each piece is an ``(m, 2)`` array of exact zero-set points ``(s1, s2)`` in arc length,
    inside ``[0, L]²``; a piece that reaches a seam ends there and the curve continues in
    another piece from the opposite seam. Only feasible grasps are kept.

    ``diagonal_band`` (metres of arc length): the critical set is left out where the fingers are
    closer than this along the contour (|s1 - s2| on the torus), where it is not resolved; views
    mark the band.

    A set may be a :class:`LazyPolylines` (a polygon's symmetry set, built when first read):
    ``traced_residual`` is the worst |field| over the sets built already, :attr:`max_residual`
    over all of them (it builds the lazy ones).
    """

    symmetry: Sequence[FloatArray]
    anti_symmetry: Sequence[FloatArray]
    critical: Sequence[FloatArray]
    traced_residual: float
    # (name, s1_lo, s1_hi, s2_lo, s2_hi) blocks where a set is not a curve (its field vanishes
    # identically there, graspcore.families.mask_degenerate_curves): drawn as bands
    degenerate: tuple[tuple[str, float, float, float, float], ...] = ()
    diagonal_band: float = 0.0

    def by_name(self, name: str) -> Sequence[FloatArray]:
        return getattr(self, name)

    @property
    def max_residual(self) -> float:
        """The worst |field| at the points of the three sets (a lazy set is built to answer)."""
        worst = self.traced_residual
        for name in ("symmetry", "anti_symmetry", "critical"):
            polys = self.by_name(name)
            if isinstance(polys, LazyPolylines):
                worst = max(worst, polys.max_residual)
        return worst


def curve_sets(grid: GridFields) -> CurveSets:
    """Extract and refine the three curve sets from grid fields (see module docstring).

    On a piecewise contour, or a spline with straight spans, the sets are traced on a grid of
    about ``grid.n`` nodes per side with nodes on both sides of every joint between runs of
    pieces (:func:`run_grid`), not on ``grid``.
    """
    contour = grid.contour
    if contour.is_piecewise and _all_lines(contour):
        return _polygon_sets(contour, grid.n)
    starts, pairs = degenerate_pairs(contour)
    wall: NDArray[np.bool_] | None = None
    run: NDArray[np.intp] | None = None
    if contour.is_piecewise or pairs:
        grid, wall, run = run_grid(contour, grid.n, starts)
    fr = grid.frame
    node_frame = np.stack([fr.r[:, 0], fr.r[:, 1], fr.t[:, 0], fr.t[:, 1], fr.kappa], axis=1)
    pieces: dict[str, tuple[FloatArray, ...]] = {}
    worst = 0.0
    band = critical_band(contour)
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
        points, first, last, res = _zero_set_runs(grid, name, node_frame, hole)
        worst = max(worst, res)
        if name == "critical" and name not in pairs:
            # the diagonal band straight from the runs (the same pieces as cutting them out,
            # laying them end to end and cutting again)
            if first.size:
                at = np.repeat(first - (np.cumsum(last - first) - (last - first)), last - first)
                points = points[at + np.arange(at.size)]
            pieces[name] = _outside_band_runs(points, last - first, contour.perimeter, band)
            continue
        polys = tuple(points[a:b] for a, b in zip(first.tolist(), last.tolist(), strict=True))
        if name in pairs:
            polys = _off_blocks(polys, pairs[name], contour, starts)
        pieces[name] = polys if name != "critical" else _outside_band(polys, contour.perimeter, band)
    return CurveSets(
        symmetry=pieces["symmetry"],
        anti_symmetry=pieces["anti_symmetry"],
        critical=pieces["critical"],
        traced_residual=worst,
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


def _polygon_sets(contour: Contour, n: int) -> CurveSets:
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
    returned as a 2-point polyline, exact at both ends. The pairs j > i are tested in the
    compiled kernel (``_polygon_c.polygon_symmetry_points``; the others are their mirrors): O(k²)
    arithmetic at a few ns a pair, output-sensitive memory, and the segments are stored flat
    in one :class:`Polylines` (a gear of 1,600 sides has 5 M of them, 160 MB). Nothing in the
    analysis reads them (the seeds come from the pair conditions, :mod:`graspcore.families`),
    so the set is a :class:`LazyPolylines`: built by :func:`_polygon_symmetry` the first time a
    view or an export reads it, the same segments in the same order.
    """
    from graspcore import pieces as _pieces

    first, last = _pieces.end_points(np.asarray(contour.pieces))
    return CurveSets(
        symmetry=LazyPolylines(_polygon_symmetry, contour, int(n)),
        anti_symmetry=(),
        critical=(),
        traced_residual=0.0,  # nothing traced: the symmetry set's own is built with it
        degenerate=_polygon_blocks(contour, first, last),
        # critical_band's value, from the sides' lengths (piece_lengths integrates lines too)
        diagonal_band=CRITICAL_BAND_SPANS * float(np.min(np.hypot(*(last - first).T))),
    )


def _polygon_symmetry(contour: Contour, n: int) -> tuple[Polylines, float]:
    """The symmetry segments of :func:`_polygon_sets` (for the grid size ``n``, which sets the
    diagonal band) and the worst |sin(α1 - α2)| at their ends."""
    from graspcore import _polygon_c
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
    # the pairs j > i only, compiled: the block (j, i) holds the mirror s1 <-> s2 of the block
    # (i, j)'s segment (the field is exactly symmetric under the finger swap, d -> -d); each row
    # chunk of the numpy search this replaced, its segments then their mirrors (the same order
    # as before), written in place by the kernel
    pts, worst = _polygon_c.polygon_symmetry_points(
        np.ascontiguousarray(first), np.ascontiguousarray(t), nrm, np.ascontiguousarray(span), edges, L, band,
        1e-12 * L, max(1, 1_000_000 // m),
    )  # fmt: skip
    return Polylines(pts, np.arange(0, pts.shape[0] + 1, 2)), float(worst)


def _polygon_blocks(
    contour: Contour, first: FloatArray, last: FloatArray
) -> tuple[tuple[str, float, float, float, float], ...]:
    """:func:`degenerate_blocks` of a contour of lines (its sides from ``first`` to ``last``),
    without the k² matrices of :func:`degenerate_pairs`: the critical field vanishes on every
    pair of sides (one block, [0, L]²), and the antiparallel pairs, the anti-symmetry blocks,
    are found by sorting the sides' directions (O(k log k) plus the pairs). The same test and
    the same rectangles as :func:`degenerate_pairs` and :func:`degenerate_blocks`."""
    m = first.shape[0]
    L = contour.perimeter
    out: list[tuple[str, float, float, float, float]] = [("critical", 0.0, L, 0.0, L)]
    d = last - first
    d /= np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-300)[:, None]
    # |cross| <= 1e-9 with d·d' < 0: directions within asin(1e-9) of opposite; the window of
    # 1e-8 rad round the opposite angle holds them all (the exact test below decides)
    ang = np.arctan2(d[:, 1], d[:, 0])
    order = np.argsort(ang, kind="stable")
    ext = np.concatenate([ang[order] - 2 * np.pi, ang[order], ang[order] + 2 * np.pi])
    ext_idx = np.tile(order, 3)
    opp = ang + np.pi
    opp = np.where(opp > np.pi, opp - 2 * np.pi, opp)
    lo = np.searchsorted(ext, opp - 1e-8, side="left")
    hi = np.searchsorted(ext, opp + 1e-8, side="right")
    cnt = hi - lo
    i = np.repeat(np.arange(m), cnt)
    j = ext_idx[np.repeat(lo - np.cumsum(cnt) + cnt, cnt) + np.arange(int(cnt.sum()))]
    cross = d[i, 0] * d[j, 1] - d[i, 1] * d[j, 0]
    dot = d[i, 0] * d[j, 0] + d[i, 1] * d[j, 1]
    ok = (np.abs(cross) <= 1e-9) & (dot < 0)
    key = np.unique(i[ok].astype(np.int64) * m + j[ok])
    edges = _run_edges(contour, np.arange(m)).tolist()
    for r0, r1, c0, c1 in _rectangles_of((key // m).astype(np.intp), (key % m).astype(np.intp)).tolist():
        out.append(("anti_symmetry", edges[r0], edges[r1], edges[c0], edges[c1]))
    return tuple(out)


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
    row, col = np.nonzero(mask)
    return _rectangles_of(row, col)


def _rectangles_of(row: NDArray[np.intp], col: NDArray[np.intp]) -> NDArray[np.intp]:
    """:func:`_rectangles` of the matrix whose True entries are ``(row, col)`` (each once, in
    row-major order): O(b log b) in the entries, no k² matrix."""
    if row.size == 0:
        return np.zeros((0, 4), dtype=np.intp)
    # each row's runs of consecutive columns
    start = np.ones(row.size, dtype=bool)
    start[1:] = (row[1:] != row[:-1]) | (col[1:] != col[:-1] + 1)
    first = np.flatnonzero(start)
    last = np.append(first[1:], row.size) - 1
    row, c0, c1 = row[first], col[first], col[last] + 1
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
    lens = np.fromiter((p.shape[0] for p in pieces), dtype=np.intp, count=len(pieces))
    return _outside_band_runs(pts, lens, perimeter, band)


def _outside_band_runs(
    pts: FloatArray, lens: NDArray[np.intp], perimeter: float, band: float
) -> tuple[FloatArray, ...]:
    """:func:`_outside_band` of the pieces laid end to end in ``pts`` (lengths ``lens``, each
    at least 1), as views of ``pts`` (made read-only)."""
    if lens.size == 0:
        return ()
    pts.flags.writeable = False
    d = np.abs(pts[:, 0] - pts[:, 1])
    keep = np.minimum(d, perimeter - d) >= band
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
    """The zero set of curve set ``name``: its polylines (views of one read-only array), and
    the largest residual of their points."""
    points, starts, ends, worst = _zero_set_runs(grid, name, node_frame, hole)
    return tuple(points[a:b] for a, b in zip(starts.tolist(), ends.tolist(), strict=True)), worst


def _zero_set_runs(
    grid: GridFields, name: str, node_frame: FloatArray, hole: NDArray[np.bool_] | None = None
) -> tuple[FloatArray, NDArray[np.intp], NDArray[np.intp], float]:
    """:func:`_zero_set` before its polylines are cut out: the points (m, 2), read-only, and
    each polyline's start and end (exclusive), at least two points each."""
    contour = grid.contour
    fr = grid.frame
    traced = _kernels.zero_set_lines(
        contour.pieces, CURVE_FIELD_IDS[name],
        np.ascontiguousarray(CURVE_FIELDS[name](grid.pairs)), np.ascontiguousarray(grid.pairs.feasible),
        np.ascontiguousarray(fr.u), node_frame, _DIAGONAL_BAND_CELLS, hole,
    )  # fmt: skip
    if traced.u.size == 0:
        return np.zeros((0, 2)), np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp), 0.0
    band = _DIAGONAL_BAND_CELLS * contour.perimeter / grid.n
    points, starts, ends, worst = _kernels.assemble_curve(
        traced, np.ascontiguousarray(fr.s), contour.perimeter, band, contour.arc_kernel_args
    )
    # a line through a grid node crosses both edges there at the node: one point, not two
    repeat = np.zeros(points.shape[0], dtype=bool)
    # per column: numpy's axis-1 all() of an (m, 2) comparison costs more than the tracing's assembly
    repeat[1:] = (points[1:, 0] == points[:-1, 0]) & (points[1:, 1] == points[:-1, 1])
    repeat[starts] = False
    if repeat.any():
        before = np.concatenate([[0], np.cumsum(repeat)])
        points, starts, ends = points[~repeat], starts - before[starts], ends - before[ends]
        ok = ends - starts >= 2
        starts, ends = starts[ok], ends[ok]
    points.flags.writeable = False
    return points, starts, ends, float(worst)


def zero_set_residual(contour: Contour, name: str, points_s: FloatArray) -> FloatArray:
    """|field| of curve set ``name`` at arc-length points ``(m, 2)`` (for tests and checks)."""
    u = contour.u_of_s(points_s.ravel()).reshape(-1, 2)
    return np.abs(CURVE_FIELDS[name](fields_at(contour, u[:, 0], u[:, 1])))
