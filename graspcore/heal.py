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

import itertools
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
_GN_STEPS = 8  # Gauss-Newton steps of the circle fit (2-4 reach round-off on a tessellated arc)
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
    The runs are found greedily, walking once round from joint 0 (again from where the first
    run stopped if a run reached round to joint 0, so that none is cut there): each run is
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
        runs = _greedy(segs, t, 0)
        covered = {(i0 + k) % n for i0, cnt, _, _ in runs for k in range(cnt)}
        if runs and runs[0][0] == 0 and 0 in covered and n - 1 in covered:
            # a run may have been cut at joint 0: walk again from where the first run stopped
            # (a joint that run could not cross)
            runs = _greedy(segs, t, runs[0][1] % n)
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


# ===================================================================== fits


def _vertices(run: Sequence[Segment]) -> FloatArray:
    """The run's joints: every segment start and the last end, shape (k + 1, 2)."""
    return np.vstack([*(s.start for s in run), run[-1].end])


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
    if not _turns_one_way(run, v, tol):
        return None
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


def _turns_one_way(run: Sequence[Segment], v: FloatArray, tol: float) -> bool:
    """A cheap necessary condition of :func:`_check_run`, before any fit: the joints between
    lines that turn by more than its slack 4 tol / (shorter edge) all turn the same way."""
    d = np.diff(v, axis=0)
    length = np.hypot(d[:, 0], d[:, 1])
    turn = np.arctan2(d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0], np.einsum("ij,ij->i", d[:-1], d[1:]))
    lines = np.array([isinstance(a, Line) and isinstance(b, Line) for a, b in itertools.pairwise(run)])
    big = lines & (np.abs(turn) > 4.0 * tol / np.maximum(np.minimum(length[:-1], length[1:]), 1e-300))
    return not (np.any(turn[big] > 0) and np.any(turn[big] < 0))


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
    for _ in range(_GN_STEPS):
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
        if abs(step) <= 1e-13 * max(abs(t), size):  # far below any tolerance that matters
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
    dev = float(np.max(np.abs(np.hypot(*(v - c).T) - r)))
    if dev > tol:
        return None
    is_line = np.array([isinstance(s, Line) for s in run])
    ang = np.arctan2(v[:, 1] - c[1], v[:, 0] - c[0])
    steps = np.remainder(np.diff(ang) + math.pi, 2 * math.pi) - math.pi  # chords: less than half a turn
    a, b = v[:-1], v[1:]
    ab = b - a
    lengths = np.hypot(ab[:, 0], ab[:, 1])
    t_start = ab / np.where(lengths > 0, lengths, 1.0)[:, None]
    t_end = t_start.copy()
    for k in np.flatnonzero(~is_line):
        s = run[int(k)]
        assert isinstance(s, Arc)
        # a drawn arc must lie on the circle and run the same way; its sweep may pass π
        if math.hypot(s.center[0] - c[0], s.center[1] - c[1]) + abs(s.radius - r) > tol:
            return None
        # the angle its ends subtend about c (not its own sweep about its own centre, which may
        # lie up to tol away): the merged arc then ends exactly on the run's last vertex
        steps[k] = s.dtheta + math.remainder(float(ang[k + 1] - ang[k]) - s.dtheta, 2 * math.pi)
        lengths[k] = s.length
        t_start[k], t_end[k] = s.tangent(0.0)[0], s.tangent(1.0)[0]
    # chords: |distance to c - r| peaks at an end or at the foot point nearest c (the sagitta)
    ll = np.where(lengths > 0, np.einsum("ij,ij->i", ab, ab), 1.0)
    foot = np.einsum("ij,ij->i", c - a, ab) / ll
    inside = is_line & (foot > 0) & (foot < 1)
    near = np.hypot(*(a + foot[:, None] * ab - c).T)
    if np.any(inside):
        dev = max(dev, float(np.max(np.abs(near[inside] - r))))
    sense = np.sign(steps.sum())
    if sense == 0 or np.any(steps * sense <= _ANGLE_EPS) or dev > tol:
        return None
    te, ts = t_end[:-1], t_start[1:]
    turn = np.arctan2(te[:, 0] * ts[:, 1] - te[:, 1] * ts[:, 0], np.einsum("ij,ij->i", te, ts))
    want = 0.5 * (np.where(is_line[:-1], steps[:-1], 0.0) + np.where(is_line[1:], steps[1:], 0.0))
    slack = np.maximum(0.5 * np.abs(want), 4.0 * tol / np.minimum(lengths[:-1], lengths[1:]))
    if np.any(np.abs(turn - want) > slack):
        return None  # a real corner inside the run
    return float(steps.sum()), dev
