"""Tessellation healing: runs of short lines that follow a circle or a line become one arc or line.

CAD and mesh tools often export arcs as polylines (a 20 mm circle as 360 LINEs). Every joint of
such a polyline is a tiny corner, so the analysis finds a corner minimum at each of them and an
edge family on each chord. :func:`heal_path` replaces each such run by the curve it was drawn
from, within a tolerance ``tol`` (metres), and reports what it merged (:class:`HealReport`).

A run is replaced only if the replacement stays within ``tol`` of the run everywhere (both the
run's vertices and every point of its chords; for a chord that is its sagitta), the run turns
consistently (one sense, each step less than half a turn, no back-tracking), and no joint inside
it turns by more than the run's own tessellation implies (so a polyline with 1° steps meeting a
90° corner stops at the corner). The ends of a run are kept exactly, so its neighbours still
join. Bézier pieces are never merged; a run of drawn arcs only is left as drawn. See
``docs/MATH.md`` (Tessellation healing).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from graspcore._types import FloatArray
from graspcore.errors import ContourError
from graspcore.path import Arc, Line, Path, Segment

__all__ = ["DEFAULT_HEAL", "HealReport", "check_heal_tol", "heal_path"]

DEFAULT_HEAL = 1e-6
"""Default healing tolerance, metres (1 µm): see docs/MATH.md, Tessellation healing."""
_MIN_ARC_RUN = 3  # a circle through any three points exists: three chords (four vertices) are evidence
_MIN_LINE_RUN = 2
_ANGLE_EPS = 1e-12  # radians: a step smaller than this is no progress around the centre
_FitResult = tuple[list[Segment], float]  # the replacement and its largest deviation (m)
_Fit = Callable[[Sequence[Segment], float], "_FitResult | None"]


@dataclass(frozen=True)
class HealReport:
    """What :func:`heal_path` merged.

    Attributes
    ----------
    tol : the tolerance used, metres (0: nothing is healed).
    segments_in, segments_out : segment counts before and after.
    lines_merged, arcs_merged : how many of the input's lines and arcs were replaced.
    arcs_made, lines_made : how many arcs and lines replaced them.
    max_deviation : largest distance, metres, from a replaced piece (its vertices and every point
        of its chords) to the healed curve; 0 if nothing was merged.
    """

    tol: float
    segments_in: int
    segments_out: int
    lines_merged: int = 0
    arcs_merged: int = 0
    arcs_made: int = 0
    lines_made: int = 0
    max_deviation: float = 0.0

    @property
    def changed(self) -> bool:
        """True if anything was merged."""
        return self.arcs_made + self.lines_made > 0

    def describe(self) -> str:
        """One line, e.g. ``healed: 360 lines -> 2 arcs (max deviation 0.38 µm)``."""
        if self.tol == 0:
            return f"healing off: {self.segments_in} pieces as drawn"
        if not self.changed:
            return f"healed: nothing to merge within {self.tol * 1e6:g} µm ({self.segments_in} pieces)"
        src = _count(self.lines_merged, "line") if not self.arcs_merged else (
            f"{_count(self.lines_merged, 'line')} and {_count(self.arcs_merged, 'arc')}"
        )  # fmt: skip
        made = [_count(n, w) for n, w in ((self.arcs_made, "arc"), (self.lines_made, "line")) if n]
        return (
            f"healed: {src} -> {' and '.join(made)} (max deviation {self.max_deviation * 1e6:.2g} µm; "
            f"{self.segments_in} -> {self.segments_out} pieces)"
        )


def _count(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


def check_heal_tol(tol: object) -> float:
    """The healing tolerance as a float, metres; a negative, infinite or non-number one is refused."""
    if isinstance(tol, bool) or not isinstance(tol, (int, float, np.floating, np.integer)):
        raise ContourError(f"the healing tolerance must be a number of metres, got {type(tol).__name__}")
    t = float(tol)
    if not (math.isfinite(t) and 0.0 <= t <= 1.0):
        raise ContourError(f"the healing tolerance must be between 0 and 1 m, got {t:g}")
    return t


def heal_path(path: Path, tol: float = DEFAULT_HEAL) -> tuple[Path, HealReport]:
    """Merge tessellated runs of ``path`` into arcs and lines.

    Parameters
    ----------
    path : a validated counter-clockwise path.
    tol : metres, >= 0; 0 returns ``path`` unchanged.

    Returns
    -------
    The healed path (``path`` itself if nothing merged) and the report. Every vertex of
    ``path`` and every point of its replaced chords lies within ``tol`` of the healed path.

    Notes
    -----
    The runs are found greedily: from a joint that no run can cross (a real corner) each run is
    extended as far as it still fits (doubling, then bisection on its length), the longer of the
    line and the circle reading taken. A loop with no real corner that is one circle becomes two
    half arcs (as a DXF CIRCLE reads), split at vertex 0 and the vertex halfway round.
    """
    t = check_heal_tol(tol)
    segs = list(path.segments)
    n = len(segs)
    report = HealReport(t, n, n)
    if t == 0 or n < _MIN_LINE_RUN:
        return path, report
    whole = _whole_circle(segs, t)
    runs: list[tuple[int, int, list[Segment], float]]
    if whole is not None:
        out, dev = whole
        runs = [(0, n, out, dev)]
    else:
        runs = _greedy(segs, t, _start_joint(segs, t))
    if not runs:
        return path, report
    merged = {(i0 + k) % n for i0, cnt, _, _ in runs for k in range(cnt)}
    starts = {i0 % n: (cnt, out) for i0, cnt, out, _ in runs}
    new: list[Segment] = []
    i0 = min(starts) if whole is None else 0
    # walk from a run start so that no run is cut by the wrap-around
    i = i0
    walked = 0
    while walked < n:
        if i in starts:
            cnt, out = starts[i]
            new.extend(out)
            i = (i + cnt) % n
            walked += cnt
        else:
            new.append(segs[i])
            i = (i + 1) % n
            walked += 1
    try:
        healed = Path.from_segments(new)
    except ContourError as exc:  # a merge must never make a valid outline invalid
        raise ContourError(f"internal: tessellation healing produced an invalid outline ({exc})") from exc
    made = [s for _, _, out, _ in runs for s in out]
    report = HealReport(
        tol=t,
        segments_in=n,
        segments_out=len(healed.segments),
        lines_merged=sum(isinstance(segs[k], Line) for k in merged),
        arcs_merged=sum(isinstance(segs[k], Arc) for k in merged),
        arcs_made=sum(isinstance(s, Arc) for s in made),
        lines_made=sum(isinstance(s, Line) for s in made),
        max_deviation=max(dev for *_, dev in runs),
    )
    return healed, report


# ===================================================================== runs
def _greedy(segs: list[Segment], tol: float, start: int) -> list[tuple[int, int, list[Segment], float]]:
    """Runs (first segment index, count, replacement, deviation) found walking once round from ``start``."""
    n = len(segs)
    runs = []
    done = 0
    while done < n:
        i = (start + done) % n
        best: tuple[int, list[Segment], float] | None = None
        for fit in (_line_run, _arc_run):
            found = _longest(segs, i, n - done, tol, fit)
            if found is not None and (best is None or found[0] > best[0]):
                best = found
        if best is None:
            done += 1
            continue
        cnt, out, dev = best
        runs.append((i, cnt, out, dev))
        done += cnt
    return runs


def _longest(segs: list[Segment], i: int, limit: int, tol: float, fit: _Fit) -> tuple[int, list[Segment], float] | None:
    """The longest run from segment ``i`` (at most ``limit`` segments) that ``fit`` accepts."""
    lo = _MIN_LINE_RUN if fit is _line_run else _MIN_ARC_RUN
    if limit < lo:
        return None
    best = fit(_take(segs, i, lo), tol)
    if best is None:
        return None
    good, good_res = lo, best
    bad = None
    k = lo
    while bad is None:  # gallop: double until a length fails or the limit is reached
        k = min(2 * k, limit)
        res = fit(_take(segs, i, k), tol)
        if res is None:
            bad = k
        else:
            good, good_res = k, res
            if k == limit:
                break
    if bad is not None:
        while bad - good > 1:  # bisect between a length that fits and one that does not
            mid = (good + bad) // 2
            res = fit(_take(segs, i, mid), tol)
            if res is None:
                bad = mid
            else:
                good, good_res = mid, res
    return good, good_res[0], good_res[1]


def _take(segs: Sequence[Segment], i: int, k: int) -> list[Segment]:
    n = len(segs)
    return [segs[(i + j) % n] for j in range(k)]


def _start_joint(segs: list[Segment], tol: float) -> int:
    """A joint no run can cross (so the greedy walk never cuts one at its start), else 0."""
    n = len(segs)
    for j in range(n):
        pair = [segs[(j - 1) % n], segs[j]]
        if _line_run(pair, tol) is not None:
            continue
        triples = ([segs[(j - 2) % n], *pair], [*pair, segs[(j + 1) % n]]) if n >= 3 else ()
        if not any(_arc_run(tr, tol) is not None for tr in triples):
            return j
    return 0


# ===================================================================== fits


def _vertices(run: Sequence[Segment]) -> FloatArray:
    """The run's joints: every segment start and the last end, shape (k + 1, 2)."""
    return np.vstack([*(s.start for s in run), run[-1].end])


def _turn(a: Segment, b: Segment) -> float:
    """Signed tangent turn from the end of ``a`` to the start of ``b`` (radians, > 0 left)."""
    ta, tb = a.tangent(1.0)[0], b.tangent(0.0)[0]
    return math.atan2(ta[0] * tb[1] - ta[1] * tb[0], ta[0] * tb[0] + ta[1] * tb[1])


def _line_run(run: Sequence[Segment], tol: float) -> _FitResult | None:
    """One line from the run's first vertex to its last, if every vertex is within ``tol`` of it
    and the vertices advance along it (lines only)."""
    if len(run) < _MIN_LINE_RUN or not all(isinstance(s, Line) for s in run):
        return None
    v = _vertices(run)
    a, b = v[0], v[-1]
    d = b - a
    length = math.hypot(*d)
    if length <= 0:
        return None
    u = d / length
    along = (v - a) @ u
    off = np.abs((v - a) @ np.array([-u[1], u[0]]))
    if float(off.max()) > tol or np.any(np.diff(along) <= 0):
        return None
    return [Line((float(a[0]), float(a[1])), (float(b[0]), float(b[1])))], float(off.max())


def _arc_run(run: Sequence[Segment], tol: float) -> _FitResult | None:
    """One arc through the run's first and last vertex, if the run follows it within ``tol``."""
    if len(run) < _MIN_ARC_RUN or not all(isinstance(s, (Line, Arc)) for s in run):
        return None
    if not any(isinstance(s, Line) for s in run):
        return None  # drawn arcs stay as drawn
    v = _vertices(run)
    p, q = v[0], v[-1]
    fit = _circle_through(v, p, q, run)
    if fit is None:
        return None
    c, r = fit
    checked = _check_run(run, v, c, r, tol)
    if checked is None:
        return None
    sweep, dev = checked
    if abs(sweep) >= 2 * math.pi - 1e-9:
        return None  # a whole turn: only the closed-loop case (_whole_circle) makes one
    th0 = math.atan2(p[1] - c[1], p[0] - c[0])
    return [Arc((float(c[0]), float(c[1])), r, th0, sweep)], dev


def _whole_circle(segs: list[Segment], tol: float) -> tuple[list[Segment], float] | None:
    """A closed loop that is one circle: two half arcs split at vertex 0 and the vertex halfway."""
    n = len(segs)
    if n < 2 * _MIN_ARC_RUN or not all(isinstance(s, (Line, Arc)) for s in segs):
        return None
    if not any(isinstance(s, Line) for s in segs):
        return None
    v = np.vstack([s.start for s in segs])
    k0 = _kasa(v)
    if k0 is None:
        return None
    ang = np.unwrap(np.arctan2(v[:, 1] - k0[1], v[:, 0] - k0[0]))
    half = int(np.argmin(np.abs(ang - ang[0] - math.copysign(math.pi, ang[-1] - ang[0]))))
    if not 1 <= half < n - 1:
        return None
    first, second = segs[:half], segs[half:]
    p, q = v[0], v[half]
    fit = _circle_through(np.vstack([v, v[:1]]), p, q, segs)
    if fit is None:
        return None
    c, r = fit
    out: list[Segment] = []
    dev = 0.0
    for part, a in ((first, p), (second, q)):
        verts = _vertices(part)
        checked = _check_run(part, verts, c, r, tol)
        if checked is None:
            return None
        sweep, d = checked
        out.append(Arc((float(c[0]), float(c[1])), r, math.atan2(a[1] - c[1], a[0] - c[0]), sweep))
        dev = max(dev, d)
    # the two seams (vertex halfway and vertex 0) must be smooth joins of the circle as well
    for a, b in ((segs[half - 1], segs[half]), (segs[-1], segs[0])):
        if _check_run([a, b], _vertices([a, b]), c, r, tol) is None:
            return None
    total = sum(s.dtheta for s in out if isinstance(s, Arc))
    if abs(abs(total) - 2 * math.pi) > 1e-6:
        return None
    return out, dev


def _kasa(pts: FloatArray) -> tuple[float, float, float] | None:
    """Algebraic (Kåsa) circle fit (cx, cy, r) of points (m, 2), or None if they are collinear."""
    mean = pts.mean(axis=0)
    q = pts - mean
    a = np.column_stack([2 * q, np.ones(q.shape[0])])
    rhs = (q * q).sum(axis=1)
    sol, *_ = np.linalg.lstsq(a, rhs, rcond=None)
    r2 = float(sol[2] + sol[:2] @ sol[:2])
    if not (math.isfinite(r2) and r2 > 0):
        return None
    return float(sol[0] + mean[0]), float(sol[1] + mean[1]), math.sqrt(r2)


def _circle_through(
    v: FloatArray, p: FloatArray, q: FloatArray, run: Sequence[Segment]
) -> tuple[FloatArray, float] | None:
    """The circle through ``p`` and ``q`` nearest to the points ``v`` (least squares of the
    geometric distance, Gauss-Newton on the centre's position along the chord's bisector)."""
    pts = np.vstack([v, *(s.point(np.array([0.25, 0.5, 0.75])) for s in run if isinstance(s, Arc))])
    chord = q - p
    h = 0.5 * math.hypot(*chord)
    if h <= 0:
        return None
    mid = 0.5 * (p + q)
    u = np.array([-chord[1], chord[0]]) / (2 * h)  # left of p -> q
    guess = _kasa(pts)
    if guess is None:
        return None
    t = float((np.array(guess[:2]) - mid) @ u)
    size = float(np.ptp(pts, axis=0).max()) or h
    for _ in range(20):
        c = mid + t * u
        r = math.hypot(h, t)
        d = np.hypot(*(pts - c).T)
        if np.any(d <= 0):
            return None
        f = d - r
        # d f_i / d t = -(p_i - c) . u / d_i - t / r
        jac = -((pts - c) @ u) / d - t / r
        den = float(jac @ jac)
        if den <= 0:
            break
        step = -float(jac @ f) / den
        t += step
        if abs(step) <= 1e-15 * max(abs(t), size):
            break
    if not math.isfinite(t) or abs(t) > 1e6 * size:
        return None  # straight within rounding: a line, not an arc
    c = mid + t * u
    return c, math.hypot(h, t)


def _check_run(
    run: Sequence[Segment], v: FloatArray, c: FloatArray, r: float, tol: float
) -> tuple[float, float] | None:
    """Signed sweep and largest deviation of the run from the circle (c, r), or None if the run
    strays beyond ``tol``, turns back, or has a joint turning more than its tessellation implies."""
    d = np.hypot(*(v - c).T)
    dev = float(np.max(np.abs(d - r)))
    if dev > tol:
        return None
    steps = np.empty(len(run))
    for k, s in enumerate(run):
        a0 = math.atan2(v[k, 1] - c[1], v[k, 0] - c[0])
        a1 = math.atan2(v[k + 1, 1] - c[1], v[k + 1, 0] - c[0])
        if isinstance(s, Arc):
            # a drawn arc must lie on the circle and run the same way; its sweep may pass π
            if math.hypot(s.center[0] - c[0], s.center[1] - c[1]) + abs(s.radius - r) > tol:
                return None
            steps[k] = s.dtheta
        else:
            steps[k] = math.remainder(a1 - a0, 2 * math.pi)
            dev = max(dev, _chord_deviation(v[k], v[k + 1], c, r))
    sense = np.sign(steps.sum())
    if sense == 0 or np.any(steps * sense <= _ANGLE_EPS) or dev > tol:
        return None
    lengths = np.array([s.length for s in run])
    for k in range(len(run) - 1):
        a, b = run[k], run[k + 1]
        want = 0.5 * ((steps[k] if isinstance(a, Line) else 0.0) + (steps[k + 1] if isinstance(b, Line) else 0.0))
        slack = max(0.5 * abs(want), 4.0 * tol / float(min(lengths[k], lengths[k + 1])))
        if abs(_turn(a, b) - want) > slack:
            return None  # a real corner inside the run
    return float(steps.sum()), dev


def _chord_deviation(a: FloatArray, b: FloatArray, c: FloatArray, r: float) -> float:
    """Largest distance from the points of the chord a-b to the circle (c, r).

    The distance to the centre is convex along the chord, so |distance - r| peaks at an end or
    where the chord comes nearest the centre (the sagitta, for a chord of the circle)."""
    ab = b - a
    ll = float(ab @ ab)
    out = max(abs(math.hypot(*(a - c)) - r), abs(math.hypot(*(b - c)) - r))
    if ll > 0:
        t = float((c - a) @ ab) / ll
        if 0 < t < 1:
            out = max(out, abs(math.hypot(*(a + t * ab - c)) - r))
    return out
