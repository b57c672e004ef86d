"""Sampled outlines as exact paths: corners, straight runs and arcs where the data say so.

:func:`fit_outline` turns an ordered closed list of samples (a scanned part, an image
contour, a CSV export) into a :class:`~graspcore.path.Path`:

1. the noise level σ is estimated from second differences (of densely spaced samples), and
   the tolerance is ``max(6 σ, 1e-4 × size)``, at most ``max(2e-3 × size, 5 σ)``, unless given;
2. a closed Douglas-Peucker simplification to that tolerance gives the polygon the data
   support; a vertex where it turns by more than :data:`CORNER_DEG` between two edges longer
   than 8 tolerances is a corner;
3. between corners, dynamic programming covers the run with the fewest lines and circular
   arcs (each a total-least-squares fit with its ends on the run's ends) whose largest
   residual is within the tolerance;
4. a run that needs more than :data:`MAX_PRIMITIVES` of them is free-form: it becomes cubic
   Béziers (least squares with the end tangents of the data, split at the worst point until
   within the tolerance, G1 at the splits);
5. extra pieces of the greedy cover at tangent joins are merged away, and a path of lines and
   tangent fillets is refined jointly (:mod:`graspcore._outline_refine`: least squares over
   the lines' carriers and the fillets' radii, tangency and parallel groups kept exact).

The residual (rms and largest distance of the samples to the path) is reported. If the fitted
path is not simple (a feature narrower than the tolerance), the tolerance is reduced, and in
the end the samples' own polygon is used: a simple outline is never refused.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from graspcore._outline_refine import refine_lines_arcs
from graspcore._types import FloatArray
from graspcore.contour import as_points
from graspcore.errors import ContourError
from graspcore.path import Arc, Bezier, Line, Path, Segment

__all__ = [
    "CORNER_DEG",
    "MAX_PRIMITIVES",
    "OutlineFit",
    "description_length",
    "fit_outline",
    "path_parameters",
    "spline_parameters",
]

CORNER_DEG = 25.0
"""A simplified vertex turning by more than this (degrees) is a corner."""
MAX_PRIMITIVES = 8
"""Runs needing more lines and arcs than this between two corners are fitted with Béziers."""
_MAX_SAMPLES = 20_000
_MAX_TOL = 2e-3  # the default tolerance never exceeds this fraction of the size


@dataclass(frozen=True, eq=False)
class OutlineFit:
    """A path fitted to samples.

    Attributes
    ----------
    path : the fitted path (CCW).
    rms, max_error : distances (metres) of the samples to the path.
    tol : the tolerance used (metres).
    counts : number of lines, arcs and Béziers, ``{"line": a, "arc": b, "bezier": c}``.
    """

    path: Path
    rms: float
    max_error: float
    tol: float
    counts: dict[str, int]

    def describe(self) -> str:
        """What the path is made of: "4 lines", "6 lines and 2 arcs", "1 line, 1 arc and 3 Béziers"."""
        words = (("line", "lines"), ("arc", "arcs"), ("bezier", "Béziers"))
        parts = [f"{n} {plural if n != 1 else one}" for one, plural in words if (n := self.counts.get(one, 0))]
        parts = [p.replace("1 bezier", "1 Bézier") for p in parts]
        return parts[0] if len(parts) == 1 else ", ".join(parts[:-1]) + " and " + parts[-1]


def path_parameters(path: Path) -> int:
    """Free parameters of a closed path: per segment its start point (2), plus 1 for an arc
    (its bulge) and 4 for a cubic Bézier (its two inner control points); a line adds none."""
    return sum(2 + (1 if isinstance(g, Arc) else 4 if isinstance(g, Bezier) else 0) for g in path.segments)


def spline_parameters(n_control: int) -> int:
    """Free parameters of a closed B-spline with ``n_control`` control points (2 each)."""
    return 2 * int(n_control)


def description_length(n_points: int, rms: float, n_params: int, floor: float) -> float:
    """Description length (BIC) of a model of ``n_points`` samples with residual ``rms``:
    ``k log m + m log(max(rms, floor)²)`` (nats, up to a constant shared by every model of the
    same samples). ``floor`` (same unit as ``rms``) is the resolution of the samples: a
    residual below it is not information, only the model following their error (a polygon
    through every sample would otherwise always win).

    Raises
    ------
    ContourError
        If ``floor`` is not positive or there are no samples.
    """
    if not (n_points > 0 and math.isfinite(floor) and floor > 0):
        raise ContourError("the description length needs samples and a positive resolution")
    r = max(float(rms), float(floor))
    return float(n_params) * math.log(n_points) + n_points * math.log(r * r)


def fit_outline(points: ArrayLike, tol: float | None = None) -> OutlineFit:
    """Fit lines, arcs and Béziers to an ordered closed outline (see the module docstring).

    Parameters
    ----------
    points : (m, 2) samples in order, either orientation, m >= 3; a repeated closing point
        is dropped.
    tol : largest allowed distance of a sample to the path (metres); default from the noise.

    Raises
    ------
    ContourError
        If the samples do not describe a simple closed outline with area.
    """
    pts = as_points(points)
    if pts.shape[0] >= 2 and np.array_equal(pts[0], pts[-1]):
        pts = pts[:-1]
    keep = np.hypot(*(pts - np.roll(pts, 1, axis=0)).T) > 0
    pts = pts[keep] if keep.any() else pts[:1]
    if pts.shape[0] < 3:
        raise ContourError(f"an outline needs at least 3 distinct points, got {pts.shape[0]}")
    clockwise = _check_polygon(pts)
    if clockwise:
        pts = pts[::-1].copy()
    if pts.shape[0] > _MAX_SAMPLES:
        pts = pts[np.linspace(0, pts.shape[0] - 1, _MAX_SAMPLES).astype(np.intp)]
    span = pts.max(axis=0) - pts.min(axis=0)
    size = float(np.hypot(span[0], span[1]))
    if tol is None:
        # noise from second differences, where the samples are dense enough to show it (sparse
        # samples are vertices: their second differences are the shape, not noise)
        spacing = float(np.median(np.hypot(*(np.roll(pts, -1, axis=0) - pts).T)))
        noise = 0.0
        if spacing < 0.02 * size:
            second = np.roll(pts, 1, axis=0) - 2 * pts + np.roll(pts, -1, axis=0)
            noise = float(1.4826 * np.median(np.abs(second)) / math.sqrt(6.0))
        # the cap keeps small features, but never below what the noise itself reaches (beyond
        # ~4 σ over a few hundred samples): a tolerance under it breaks every straight run
        tol = min(max(6.0 * noise, 1e-4 * size), max(_MAX_TOL * size, 5.0 * noise))
    tol = float(tol)
    if not (math.isfinite(tol) and tol > 0):
        raise ContourError("the fit tolerance must be a positive number")
    for attempt in range(4):
        t = tol / (4.0**attempt)
        try:
            prims = _fit(pts, t, size)
        except ContourError:
            continue
        # exact joins first; if they fold a short piece back, the primitives as fitted (C0)
        for build in (_assemble, _chain):
            try:
                path = Path.from_segments(build(prims, pts, t), join_tol=1e-6)
            except ContourError:
                continue
            # each piece was fitted on its own run, its ends pinned: refine all of them at once
            refined = refine_lines_arcs(path, pts) if build is _assemble else None
            return _report(refined if refined is not None else path, pts, t, clockwise)
    # the simplified polygon at a fine tolerance, and only then every sample as a vertex
    for t in (tol / 64.0, 0.0):
        try:
            verts = _closed_dp(pts, t) if t > 0 else np.arange(pts.shape[0])
            return _report(Path.polygon(pts[verts]), pts, t, clockwise)
        except ContourError:
            continue
    return _report(Path.polygon(pts), pts, 0.0, clockwise)


def _check_polygon(pts: FloatArray) -> bool:
    """Refuse samples whose polygon crosses itself or has no area; True if it runs clockwise."""
    import shapely

    span = pts.max(axis=0) - pts.min(axis=0)
    size = float(np.hypot(span[0], span[1]))
    if not 1e-9 < size < 1e9:
        raise ContourError(f"the outline's size {size:.3g} m is outside the supported range 1e-9 .. 1e9 m")
    area = 0.5 * float(np.sum(pts[:, 0] * np.roll(pts[:, 1], -1) - np.roll(pts[:, 0], -1) * pts[:, 1]))
    if abs(area) <= 1e-10 * size * size:  # (the spread only decides the message's wording)
        spread = np.linalg.svd(pts - pts.mean(axis=0), compute_uv=False)
        if spread[1] <= 1e-6 * spread[0]:
            raise ContourError("the outline encloses no area (collinear points)")
    # a closed line string is simple exactly when the ring is, and is built faster
    if not shapely.is_simple(shapely.linestrings(np.vstack([pts, pts[:1]]))):
        from graspcore.contour import _first_crossing

        where = _first_crossing(pts)
        msg = "the outline crosses itself"
        if where is not None:
            msg += f" near ({where[0]:.6g}, {where[1]:.6g})"
        raise ContourError(msg, where=where)
    if abs(area) <= 1e-10 * size * size:
        raise ContourError("the outline encloses no area")
    return area < 0


def _report(path: Path, pts: FloatArray, tol: float, clockwise: bool) -> OutlineFit:
    from dataclasses import replace

    dist = _distances(path, pts)
    counts = {"line": 0, "arc": 0, "bezier": 0}
    for s in path.segments:
        counts["line" if isinstance(s, Line) else "arc" if isinstance(s, Arc) else "bezier"] += 1
    path = replace(path, input_was_clockwise=clockwise)
    return OutlineFit(
        path=path, rms=float(np.sqrt(np.mean(dist**2))), max_error=float(dist.max()), tol=tol, counts=counts
    )


def _distances(path: Path, pts: FloatArray) -> FloatArray:
    """Distance of each sample to the path: exact to lines and arcs, to a polyline of 64
    points per Bézier (compiled: :func:`graspcore._fit_c.path_distances`)."""
    from graspcore import _fit_c

    a_list: list[FloatArray] = []
    b_list: list[FloatArray] = []
    arcs = [s for s in path.segments if isinstance(s, Arc)]
    for s in path.segments:
        if isinstance(s, Line):
            a_list.append(s.start[None, :])
            b_list.append(s.end[None, :])
        elif not isinstance(s, Arc):
            poly = s.point(np.linspace(0.0, 1.0, 65))
            a_list.append(poly[:-1])
            b_list.append(poly[1:])
    a = np.vstack(a_list) if a_list else np.zeros((0, 2))
    ab = (np.vstack(b_list) if b_list else np.zeros((0, 2))) - a
    centre = np.array([s.center for s in arcs]).reshape(-1, 2)
    radius = np.array([s.radius for s in arcs])
    th0 = np.array([s.theta0 for s in arcs])
    sweep = np.array([s.dtheta for s in arcs])
    ends = np.concatenate([np.array([s.start for s in arcs]), np.array([s.end for s in arcs])]).reshape(-1, 2)
    return _fit_c.path_distances(
        np.ascontiguousarray(pts, dtype=np.float64),
        np.ascontiguousarray(a, dtype=np.float64),
        np.ascontiguousarray(ab, dtype=np.float64),
        np.ascontiguousarray(centre, dtype=np.float64),
        np.ascontiguousarray(radius, dtype=np.float64),
        np.ascontiguousarray(th0, dtype=np.float64),
        np.ascontiguousarray(sweep, dtype=np.float64),
        np.ascontiguousarray(ends, dtype=np.float64),
    )


# ===================================================================== the fit
def _fit(pts: FloatArray, tol: float, size: float) -> list[tuple[str, object, int, int]]:
    m = pts.shape[0]
    verts = _closed_dp(pts, tol)
    if verts.size < 3:
        raise ContourError("the outline is degenerate at this tolerance")
    turn = _turns(pts[verts])
    v = pts[verts]
    seg_len = np.hypot(*(np.roll(v, -1, axis=0) - v).T)
    # a turn between two short simplified edges is the noise's or a bend's, not a corner
    long_sides = np.minimum(seg_len, np.roll(seg_len, 1)) > 8.0 * tol
    corner = (np.abs(turn) > math.radians(CORNER_DEG)) & long_sides
    # noise can split one sampled corner over two simplified vertices joined by a short edge
    # (23° + 24° for a 45° chamfer's end): between long edges, together they are a corner, cut
    # at the sample nearest where the two long edges meet (both vertices stay run nodes)
    short = seg_len <= 8.0 * tol  # edge i runs from vertex i to i + 1
    nv = verts.size
    added: list[int] = []
    for i in np.flatnonzero(short & (np.roll(seg_len, 1) > 8.0 * tol) & (np.roll(seg_len, -1) > 8.0 * tol)):
        j = (i + 1) % nv
        if corner[i] or corner[j] or turn[i] * turn[j] <= 0 or abs(turn[i] + turn[j]) <= math.radians(CORNER_DEG):
            continue
        p0, p1, q0, q1 = pts[verts[i - 1]], pts[verts[i]], pts[verts[j]], pts[verts[(j + 1) % nv]]
        into, out = (p1 - p0) / np.hypot(*(p1 - p0)), (q1 - q0) / np.hypot(*(q1 - q0))
        meet = _intersect_lines((p1, into, 0.0), (q0, out, 0.0))
        span = np.arange(verts[i], verts[i] + (verts[j] - verts[i]) % m + 1) % m
        if meet is None or span.size < 3:
            corner[i if abs(turn[i]) >= abs(turn[j]) else j] = True
            continue
        inside = span[1:-1]
        added.append(int(inside[int(np.argmin(np.hypot(*(pts[inside] - meet).T)))]))
    if added:
        flags = dict(zip(verts.tolist(), corner.tolist(), strict=True))
        flags.update(dict.fromkeys(added, True))
        verts = np.array(sorted(flags), dtype=np.intp)
        corner = np.array([flags[int(v)] for v in verts])
    if not corner.any():
        circ = _circle_fit(pts)
        if circ is not None and circ[2] <= tol:
            cx, cy, r = circ[0], circ[1], circ[3]
            halves = [Arc((cx, cy), r, 0.0, math.pi), Arc((cx, cy), r, math.pi, math.pi)]
            return [("free", halves, 0, 0)]
        # cut the loop at the start of its longest simplified edge (a straight run if any)
        seg_len = np.hypot(*(pts[np.roll(verts, -1)] - pts[verts]).T)
        cuts = verts[[int(np.argmax(seg_len))]]
    else:
        cuts = verts[corner]
    prims: list[tuple[str, object, int, int]] = []
    for k in range(cuts.size):
        a, b = int(cuts[k]), int(cuts[(k + 1) % cuts.size])
        idx = np.arange(a, a + ((b - a) % m or m) + 1) % m
        run = pts[idx]
        inner = [(int(v) - a) % m for v in verts if _between(int(v), a, b, m)]
        nodes = [0, *sorted(inner), run.shape[0] - 1]
        fitted = _fit_run(run, nodes, tol)
        if fitted is None:
            prims.append(("free", _bezier_run(run, tol, None, None, closed=False), int(idx[0]), int(idx[-1])))
        else:
            prims.extend((kind, seg, int(idx[i]), int(idx[j])) for kind, seg, i, j in fitted)
    return prims


def _chain(prims: list[tuple[str, object, int, int]], pts: FloatArray, tol: float) -> list[Segment]:
    """The primitives as fitted, end to end through the simplified vertices."""
    out: list[Segment] = []
    for kind, seg, _a, _b in prims:
        if kind == "free":
            out.extend(seg)  # type: ignore[arg-type]
        else:
            out.append(seg)  # type: ignore[arg-type]
    return out


def _between(v: int, a: int, b: int, m: int) -> bool:
    return 0 < (v - a) % m < (b - a) % m or (a == b and v != a)


def _fit_run(run: FloatArray, nodes: list[int], tol: float) -> list[tuple[str, Segment, int, int]] | None:
    """Fewest lines and arcs over the simplified vertices ``nodes`` of ``run``; None if the run
    is free-form (more arcs than lines, beyond a few)."""
    # greedy: from each node, the farthest node that one line or arc still reaches (galloping
    # then bisection: a span that fails is not rescued by a longer one)
    k = len(nodes)
    out: list[tuple[str, Segment, int, int]] = []
    i = 0
    while i < k - 1:

        def fits(j: int, i: int = i) -> Segment | None:
            return _primitive(run[nodes[i] : nodes[j] + 1], tol, single=j == i + 1)

        good_j, good = i + 1, fits(i + 1)
        if good is None:
            return None
        step = 1
        bad_j = None
        while good_j + step <= k - 1:
            seg = fits(good_j + step)
            if seg is None:
                bad_j = good_j + step
                break
            good_j, good = good_j + step, seg
            step *= 2
        if bad_j is None and good_j < k - 1:
            seg = fits(k - 1)
            if seg is None:
                bad_j = k - 1
            else:
                good_j, good = k - 1, seg
        if bad_j is not None:
            lo, hi = good_j, bad_j
            while hi - lo > 1:
                mid = (lo + hi) // 2
                seg = fits(mid)
                if seg is None:
                    hi = mid
                else:
                    lo, good = mid, seg
            good_j = lo
        out.append(("line" if isinstance(good, Line) else "arc", good, nodes[i], nodes[good_j]))
        i = good_j
    n_arc = sum(1 for o in out if o[0] == "arc")
    if len(out) > MAX_PRIMITIVES and n_arc > len(out) - n_arc + 2:
        return None
    return out


def _assemble(prims: list[tuple[str, object, int, int]], pts: FloatArray, tol: float) -> list[Segment]:
    """Exact joins: lines snapped to shared directions (parallel sides stay parallel), line-line
    corners at the lines' intersection, arcs between two lines made tangent fillets."""
    m = pts.shape[0]
    prims = _merge_pieces(prims, pts, tol)
    prims = _merge_collinear(prims, pts, tol)
    prims = _drop_chamfers(prims, pts)
    n = len(prims)
    # total-least-squares lines through their samples
    lines: dict[int, tuple[FloatArray, FloatArray, float]] = {}
    scatter: dict[int, FloatArray] = {}
    for k, (kind, _seg, a, b) in enumerate(prims):
        if kind != "line":
            continue
        idx = np.arange(a, a + ((b - a) % m or m) + 1) % m
        q = pts[idx]
        c = q.mean(axis=0)
        _, _, vt = np.linalg.svd(q - c, full_matrices=False)
        d = vt[0]
        if float(d @ (q[-1] - q[0])) < 0:
            d = -d
        lines[k] = (c, d, float(np.hypot(*(q[-1] - q[0]))))
        scatter[k] = (q - c).T @ (q - c)
    _snap_directions(lines, tol, scatter)
    # the points where consecutive primitives meet
    out: list[Segment | None] = [None] * n
    start: list[FloatArray | None] = [None] * n
    end: list[FloatArray | None] = [None] * n
    for k in range(n):
        kind = prims[k][0]
        if kind == "arc" and (k - 1) % n in lines and (k + 1) % n in lines and n >= 3:
            fil = _fillet(lines[(k - 1) % n], lines[(k + 1) % n], prims[k][1])  # type: ignore[arg-type]
            if fil is not None:
                out[k] = fil
                end[(k - 1) % n] = fil.start
                start[(k + 1) % n] = fil.end
    for k in range(n):
        nxt = (k + 1) % n
        if end[k] is not None or out[k] is not None:
            continue
        if start[nxt] is not None:  # the next primitive is a fillet: it fixed this point
            end[k] = start[nxt]
            continue
        if k in lines and nxt in lines and n >= 2:
            p = _intersect_lines(lines[k], lines[nxt])
            if p is None:
                p = pts[prims[k][3]]
        elif k in lines:
            p = _on_line(lines[k], _seg_start(prims[nxt][1]))
        elif nxt in lines:
            p = _on_line(lines[nxt], _seg_end(prims[k][1]))
        else:
            p = pts[prims[k][3]]
        end[k] = p
        start[nxt] = p
    segs: list[Segment] = []
    for k, (kind, seg, _a, _b) in enumerate(prims):
        if out[k] is not None:
            segs.append(out[k])  # type: ignore[arg-type]
        elif kind == "line":
            p, q = start[k], end[k]
            assert p is not None and q is not None
            if float(np.hypot(*(q - p))) > 0:
                segs.append(Line((float(p[0]), float(p[1])), (float(q[0]), float(q[1]))))
        elif kind == "arc":
            # its ends may have moved onto a neighbouring line's carrier: the arc through them
            p, q = start[k], end[k]
            assert isinstance(seg, Arc)
            segs.append(seg if p is None or q is None else _arc_between(seg, p, q))
        else:
            segs.extend(seg)  # type: ignore[arg-type]
    return segs


def _on_line(line: tuple[FloatArray, FloatArray, float], p: FloatArray) -> FloatArray:
    """The foot of ``p`` on a fitted line (its carrier through the samples' mean)."""
    c, d, _ = line
    return c + d * float((np.asarray(p) - c) @ d)


def _arc_between(arc: Arc, p: FloatArray, q: FloatArray) -> Segment:
    """The arc from ``p`` to ``q`` bulging as ``arc`` does (its sagitta kept), or ``arc`` itself
    when its ends are already there; a line when the chord is too short to bend."""
    if np.array_equal(arc.start, p) and np.array_equal(arc.end, q):
        return arc
    chord = float(np.hypot(*(q - p)))
    if chord == 0:
        return arc
    half = abs(arc.dtheta) / 2.0
    # an arc of sweep Δθ on a chord c: radius c / (2 sin(Δθ/2)), centre on the chord's bisector
    if half < 1e-9 or math.sin(half) == 0:
        return Line(_pt2(p), _pt2(q))
    r = chord / (2.0 * math.sin(half))
    sgn = 1.0 if arc.dtheta > 0 else -1.0
    mid = 0.5 * (p + q)
    u = (q - p) / chord
    left = np.array([-u[1], u[0]])
    centre = mid + sgn * left * (r * math.cos(half))
    th0 = math.atan2(p[1] - centre[1], p[0] - centre[0])
    return Arc(_pt2(centre), r, th0, arc.dtheta)


def _merge_pieces(prims: list[tuple[str, object, int, int]], pts: FloatArray, tol: float) -> list:
    """Undo the greedy cover's extra pieces where lines meet arcs smoothly.

    The cover runs each piece as far as it fits, so at a tangent join a line may reach into
    the arc by a few samples, leaving an arc split in two or a stub of line (a sampled slot
    read as 2 lines and 3 arcs). Two neighbours whose samples together fit one line or arc
    within ``tol`` become one; a piece shorter than one of its neighbours is dropped when the
    three's samples split, at some sample, into two pieces within ``tol``.
    """
    m = pts.shape[0]
    out = list(prims)

    def span(a: int, b: int) -> np.ndarray:
        return np.arange(a, a + ((b - a) % m or m) + 1) % m

    def one(a: int, b: int) -> tuple[str, Segment, int, int] | None:
        seg = _primitive(pts[span(a, b)], tol, single=False)
        return None if seg is None else ("line" if isinstance(seg, Line) else "arc", seg, a, b)

    changed = True
    while changed and len(out) > 3:
        changed = False
        for k in range(len(out)):
            nxt = (k + 1) % len(out)
            if out[k][0] == "free" or out[nxt][0] == "free":
                continue
            merged = one(out[k][2], out[nxt][3])
            if merged is not None:
                out = [merged, *out[1:k]] if nxt == 0 else [*out[:k], merged, *out[nxt + 1 :]]
                changed = True
                break
        if changed or len(out) > 64:
            continue
        for k in range(len(out)):
            prv, nxt = (k - 1) % len(out), (k + 1) % len(out)
            trio = (out[prv], out[k], out[nxt])
            if any(p[0] == "free" for p in trio) or len({prv, k, nxt}) < 3:
                continue
            length = [float(getattr(p[1], "length", 0.0)) for p in trio]
            if not length[1] < max(length[0], length[2]):
                continue
            a, b = trio[0][2], trio[2][3]
            lo, hi = trio[0][3], trio[1][3]  # the split sample runs over the middle piece
            cand = span(lo, hi)
            # the second piece shortens as the split moves on and the first grows: bisect for
            # the first split where the second fits, then the first must fit up to there
            i, j = 0, cand.size - 1
            if one(int(cand[j]), b) is None:
                continue
            while j - i > 1:
                mid = (i + j) // 2
                i, j = (i, mid) if one(int(cand[mid]), b) is not None else (mid, j)
            first, second = one(a, int(cand[j])), one(int(cand[j]), b)
            if first is None or second is None:
                continue
            best = (first, second)
            rest = [out[(nxt + 1 + i) % len(out)] for i in range(len(out) - 3)]
            out = [best[0], best[1], *rest]
            changed = True
            break
    return out


def _merge_collinear(prims: list[tuple[str, object, int, int]], pts: FloatArray, tol: float) -> list:
    """Consecutive lines whose samples together fit one line within ``tol`` become one."""
    m = pts.shape[0]
    out = list(prims)
    changed = True
    while changed and len(out) > 3:
        changed = False
        for k in range(len(out)):
            nxt = (k + 1) % len(out)
            if out[k][0] != "line" or out[nxt][0] != "line":
                continue
            a, b = out[k][2], out[nxt][3]
            idx = np.arange(a, a + ((b - a) % m or m) + 1) % m
            q = pts[idx]
            c = q.mean(axis=0)
            _, _sv, vt = np.linalg.svd(q - c, full_matrices=False)
            if float(np.max(np.abs((q - c) @ vt[1]))) <= tol:
                merged = ("line", Line(_pt2(q[0]), _pt2(q[-1])), a, b)
                out = [merged, *out[1:k]] if nxt == 0 else [*out[:k], merged, *out[nxt + 1 :]]
                changed = True
                break
    return out


def _drop_chamfers(prims: list, pts: FloatArray) -> list:
    """A line of a few samples between two longer lines is a sampled corner, not an edge: drop
    it so that the neighbours meet at their intersection."""
    spacing = float(np.median(np.hypot(*np.diff(pts, axis=0).T)))
    out = list(prims)
    k = 0
    while k < len(out) and len(out) > 3:
        kind, seg, _a, _b = out[k]
        prv, nxt = out[k - 1], out[(k + 1) % len(out)]
        short = kind == "line" and seg.length < 4.0 * spacing
        if short and prv[0] == "line" and nxt[0] == "line" and min(prv[1].length, nxt[1].length) > 2.0 * seg.length:
            del out[k]
            continue
        k += 1
    return out


def _pt2(p: FloatArray) -> tuple[float, float]:
    return float(p[0]), float(p[1])


def _seg_start(seg: object) -> FloatArray:
    return (seg[0] if isinstance(seg, list) else seg).start  # type: ignore[union-attr]


def _seg_end(seg: object) -> FloatArray:
    return (seg[-1] if isinstance(seg, list) else seg).end  # type: ignore[union-attr]


def _snap_directions(
    lines: dict[int, tuple[FloatArray, FloatArray, float]], tol: float, scatter: dict[int, FloatArray]
) -> None:
    """Directions that agree mod π/2 within what the noise allows share one frame.

    Lines whose directions differ by less than their angular uncertainty (2 tol / length each)
    from parallel, or from perpendicular, are one group; the group's direction is the least-
    squares one: the principal axis of the sum of the lines' scatter matrices (each about its
    own mean, the perpendicular ones turned by 90°), so the shared direction minimises the sum
    of squared distances of all their samples to their lines. Each line keeps its mean.
    """
    # short lines (a sampled corner's chamfer) keep their own direction: theirs is poorly known
    keys = sorted((k for k in lines if lines[k][2] > 20.0 * tol), key=lambda k: -lines[k][2])
    groups: list[list[tuple[int, bool]]] = []  # (line, turned by 90°)
    for k in keys:
        _, d, length = lines[k]
        for g in groups:
            _, d0, l0 = lines[g[0][0]]
            rel = math.atan2(d[1], d[0]) - math.atan2(d0[1], d0[0])
            slack = 2.0 * tol / length + 2.0 * tol / l0
            if abs(math.remainder(rel, math.pi)) <= slack:
                g.append((k, False))
                break
            if abs(math.remainder(rel - math.pi / 2, math.pi)) <= slack:
                g.append((k, True))
                break
        else:
            groups.append([(k, False)])
    turn = np.array([[0.0, 1.0], [-1.0, 0.0]])  # rotates by -90°: a perpendicular line onto the first
    for g in groups:
        if len(g) < 2:
            continue
        total = np.zeros((2, 2))
        for k, perp in g:
            sk = scatter[k]
            total += turn @ sk @ turn.T if perp else sk
        w, v = np.linalg.eigh(total)
        u = v[:, int(np.argmax(w))]
        for k, perp in g:
            c, d, length = lines[k]
            e = turn.T @ u if perp else u
            lines[k] = (c, e if float(d @ e) >= 0 else -e, length)


def _intersect_lines(
    a: tuple[FloatArray, FloatArray, float], b: tuple[FloatArray, FloatArray, float]
) -> FloatArray | None:
    (p, d, _), (q, e, _) = a, b
    den = d[0] * e[1] - d[1] * e[0]
    if abs(den) < 1e-9:
        return None
    w = q - p
    t = (w[0] * e[1] - w[1] * e[0]) / den
    return p + t * d


def _fillet(a: tuple[FloatArray, FloatArray, float], b: tuple[FloatArray, FloatArray, float], arc: Arc) -> Arc | None:
    """The arc tangent to lines ``a`` (arriving) and ``b`` (leaving) near the fitted ``arc``."""
    (p, d, _), (q, e, _) = a, b
    sgn = 1.0 if arc.dtheta > 0 else -1.0  # convex fillets' centres lie left of both lines
    na, nb = sgn * np.array([-d[1], d[0]]), sgn * np.array([-e[1], e[0]])
    cross = d[0] * e[1] - d[1] * e[0]
    if abs(cross) < 1e-9:
        # antiparallel sides (a slot's end): the radius is half their distance
        if float(d @ e) > 0:
            return None
        r = abs(float((q - p) @ na)) / 2.0
        mid_line = p + na * r
        c0 = np.array(arc.center)
        centre = mid_line + d * float((c0 - mid_line) @ d)
    else:
        r = arc.radius
        centre = _intersect_lines((p + na * r, d, 0.0), (q + nb * r, e, 0.0))
        if centre is None:
            return None
    t0 = centre - na * r
    t1 = centre - nb * r
    # tangent points must lie on the run (not behind the lines' other ends)
    th0 = math.atan2(t0[1] - centre[1], t0[0] - centre[0])
    th1 = math.atan2(t1[1] - centre[1], t1[0] - centre[0])
    sweep = (th1 - th0) % (2 * math.pi) if sgn > 0 else -((th0 - th1) % (2 * math.pi))
    if abs(sweep) < 1e-12 or abs(abs(sweep) - abs(arc.dtheta)) > 0.5 + 0.5 * abs(arc.dtheta):
        return None
    if abs(r - arc.radius) > 0.5 * arc.radius:
        return None
    return Arc((float(centre[0]), float(centre[1])), float(r), th0, sweep)


def _primitive(part: FloatArray, tol: float, single: bool) -> Segment | None:
    """A line or an arc from ``part[0]`` to ``part[-1]`` within ``tol`` of every point, or None.

    In order: the chord, if every sample is within ``tol`` of it (or ``single`` and only the
    two ends); the chord too if the samples' total-least-squares line is within ``tol`` (the
    end samples carry noise: the exact joins put a line's ends on its neighbours); else the
    circle through both ends whose centre on the chord's bisector fits the samples in least
    squares (``2 y h = x² + y² - (c/2)²`` in the chord's frame), if within ``tol`` of every
    sample, not flatter than 1e3 chords in radius, and passing through them (9 probes along
    it within ``tol`` plus the largest sample gap). Compiled (:func:`graspcore._fit_c.primitive`).
    """
    from graspcore import _fit_c

    got = _fit_c.primitive(np.ascontiguousarray(part, dtype=np.float64), float(tol), bool(single))
    if not got:
        return None
    a, b = part[0], part[-1]
    if got[0] == 0:
        return Line((float(a[0]), float(a[1])), (float(b[0]), float(b[1])))
    _, cx, cy, r, th0, sweep = got
    return Arc((cx, cy), r, th0, sweep)


def _circle_fit(pts: FloatArray) -> tuple[float, float, float, float] | None:
    """Algebraic (Kåsa) circle fit: (cx, cy, max |distance - r|, r), or None if degenerate."""
    mean = pts.mean(axis=0)
    q = pts - mean
    a = np.column_stack([2 * q, np.ones(q.shape[0])])
    rhs = (q * q).sum(axis=1)
    try:
        sol, *_ = np.linalg.lstsq(a, rhs, rcond=None)
    except np.linalg.LinAlgError:
        return None
    c = sol[:2]
    r2 = float(sol[2] + c @ c)
    if r2 <= 0:
        return None
    r = math.sqrt(r2)
    err = float(np.max(np.abs(np.hypot(*(q - c).T) - r)))
    return float(c[0] + mean[0]), float(c[1] + mean[1]), err, r


def _turns(v: FloatArray) -> FloatArray:
    d_in = v - np.roll(v, 1, axis=0)
    d_out = np.roll(v, -1, axis=0) - v
    cross = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0]
    dot = np.einsum("ij,ij->i", d_in, d_out)
    return np.arctan2(cross, dot)


def _closed_dp(pts: FloatArray, tol: float) -> np.ndarray:
    """Douglas-Peucker of a closed polyline: indices of the kept samples, in order."""
    m = pts.shape[0]
    # start at the sample farthest from the centroid and its farthest partner: both are kept
    i0 = int(np.argmax(np.hypot(*(pts - pts.mean(axis=0)).T)))
    i1 = int(np.argmax(np.hypot(*(pts - pts[i0]).T)))
    a, b = min(i0, i1), max(i0, i1)
    first = _dp(pts, list(range(a, b + 1)), tol)
    second = _dp(pts, [*range(b, m), *range(0, a + 1)], tol)
    idx = first + second[1:-1]
    return np.array(sorted(set(idx)), dtype=np.intp)


def _dp(pts: FloatArray, order: list[int], tol: float) -> list[int]:
    """Douglas-Peucker of the samples ``pts[order]`` (an open run): the kept indices of
    ``order``, its ends included (compiled: :func:`graspcore._fit_c.douglas_peucker`)."""
    from graspcore import _fit_c

    keep = _fit_c.douglas_peucker(np.ascontiguousarray(pts[order], dtype=np.float64), float(tol))
    return [order[i] for i in np.flatnonzero(keep).tolist()]


# ===================================================================== Béziers
def _bezier_run(
    run: FloatArray, tol: float, t_start: FloatArray | None, t_end: FloatArray | None, closed: bool
) -> list[Segment]:
    """Schneider's fit: cubic Béziers through the run's ends, split at the worst sample."""
    if t_start is None:
        t_start = _end_tangent(run, 0, closed)
    if t_end is None:
        t_end = -_end_tangent(run[::-1], 0, closed)
    return _schneider(run, t_start, t_end, tol, 0)


def _end_tangent(run: FloatArray, i: int, closed: bool) -> FloatArray:
    k = min(run.shape[0] - 1, 3)
    v = run[1 : k + 1].mean(axis=0) - run[-k - 1 : -1].mean(axis=0) if closed and run.shape[0] > 3 else run[k] - run[0]
    n = math.hypot(*v)
    return v / n if n > 0 else np.array([1.0, 0.0])


def _schneider(run: FloatArray, t0: FloatArray, t1: FloatArray, tol: float, depth: int) -> list[Segment]:
    a, b = run[0], run[-1]
    if run.shape[0] <= 2 or depth > 12:
        return [_line_bez(a, b)]
    chord = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(run, axis=0).T))])
    u = chord / chord[-1]
    ctrl = _lsq_cubic(run, u, t0, t1)
    for _ in range(3):  # reparametrise by Newton (closest points)
        u = _newton_params(ctrl, run, u)
        ctrl = _lsq_cubic(run, u, t0, t1)
    bez = Bezier(tuple((float(p[0]), float(p[1])) for p in ctrl))
    err = np.hypot(*(bez.point(u) - run).T)
    worst = int(np.argmax(err[1:-1])) + 1 if run.shape[0] > 2 else 0
    if float(err.max()) <= tol:
        return [bez]
    # split at the worst sample with a shared tangent (G1)
    tm = run[min(worst + 1, run.shape[0] - 1)] - run[max(worst - 1, 0)]
    tm = tm / max(math.hypot(*tm), 1e-300)
    return _schneider(run[: worst + 1], t0, tm, tol, depth + 1) + _schneider(run[worst:], tm, t1, tol, depth + 1)


def _line_bez(a: FloatArray, b: FloatArray) -> Segment:
    return Line((float(a[0]), float(a[1])), (float(b[0]), float(b[1])))


def _lsq_cubic(run: FloatArray, u: FloatArray, t0: FloatArray, t1: FloatArray) -> FloatArray:
    """Handle lengths α0, α1 of the cubic with ends run[0], run[-1] and end tangents t0, t1."""
    a, b = run[0], run[-1]
    b0 = (1 - u) ** 3
    b1 = 3 * u * (1 - u) ** 2
    b2 = 3 * u * u * (1 - u)
    b3 = u**3
    a0 = b1[:, None] * t0[None]
    a1 = -b2[:, None] * t1[None]
    rhs = run - (b0 + b1)[:, None] * a[None] - (b2 + b3)[:, None] * b[None]
    c00, c01, c11 = float(np.sum(a0 * a0)), float(np.sum(a0 * a1)), float(np.sum(a1 * a1))
    x0, x1 = float(np.sum(a0 * rhs)), float(np.sum(a1 * rhs))
    det = c00 * c11 - c01 * c01
    length = math.hypot(*(b - a))
    if abs(det) > 1e-12 * max(c00 * c11, 1e-300):
        al0, al1 = (x0 * c11 - x1 * c01) / det, (c00 * x1 - c01 * x0) / det
    else:
        al0 = al1 = length / 3
    if not (al0 > 1e-6 * length and al1 > 1e-6 * length):
        al0 = al1 = length / 3
    return np.array([a, a + al0 * t0, b - al1 * t1, b])


def _newton_params(ctrl: FloatArray, run: FloatArray, u: FloatArray) -> FloatArray:
    bez = Bezier(tuple((float(p[0]), float(p[1])) for p in ctrl))
    p = bez.point(u)
    d1 = bez.derivative(u)
    c = bez.power
    d2c = c[2:] * np.array([2.0, 6.0])[:, None]
    d2 = d2c[0][None] + u[:, None] * d2c[1][None]
    diff = p - run
    num = np.einsum("ij,ij->i", diff, d1)
    den = np.einsum("ij,ij->i", d1, d1) + np.einsum("ij,ij->i", diff, d2)
    step = np.where(np.abs(den) > 0, num / np.where(den != 0, den, 1.0), 0.0)
    out = np.clip(u - step, 0.0, 1.0)
    out[0], out[-1] = 0.0, 1.0
    return np.maximum.accumulate(out)
