"""Exact piecewise outlines: line segments, circular arcs and polynomial (Bézier) pieces.

A :class:`Path` is a closed, simple, counter-clockwise chain of segments joined end to end
(C0). Where the tangent jumps the path has a *corner*: convex if it turns left (the normal
cone of outward normals between the two edge normals), concave if it turns right. A path
converts exactly to the piece table the kernels evaluate (:meth:`Path.pieces`):

``pieces`` is float64 ``(m, 14)``; row ``i`` covers the global parameter ``u`` in
``[i/m, (i+1)/m)`` with local ``t = u m - i``.

- POLY (column 0 = 0): columns 1..6 are the power-basis coefficients a0..a5 of x(t),
  columns 7..12 those of y(t), column 13 = 0 (a line is degree 1, a cubic Bézier exact).
- ARC (column 0 = 1): columns 1..5 are cx, cy, r > 0, θ0 and the signed sweep Δθ; the point
  is ``c + r (cos(θ0 + t Δθ), sin(θ0 + t Δθ))``; Δθ > 0 is convex on a CCW path, < 0 concave.

Disc fingers of radius ρ are point fingers on the ρ-offset (:meth:`Path.offset`,
:func:`dilate`), the outer boundary of the part dilated by the disc (part ⊕ disc): lines move
out by ρ, arcs change radius by ±ρ, convex corners become arcs of radius ρ centred on the
corner, and the offset is cut where its pieces cross: at concave corners, and where the disc
bridges a notch, a slot or a mouth (the part's inside beyond is unreachable and dropped). This
is exact for lines and arcs; polynomial pieces are offset by cubic Hermite pieces within 1e-7
of the size. :class:`OffsetPath` records where the disc touches the part along each piece.
"""

from __future__ import annotations

import itertools
import math
import threading
from collections import OrderedDict
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from graspcore._types import FloatArray
from graspcore.errors import ContourError

if TYPE_CHECKING:
    from graspcore.contour import Contour

__all__ = [
    "ARC",
    "POLY",
    "Arc",
    "Bezier",
    "Corner",
    "Line",
    "OffsetPath",
    "Path",
    "Segment",
    "dilate",
]

POLY = 0.0
ARC = 1.0
PIECE_COLUMNS = 14
_MAX_POLY_DEGREE = 5
# Relative tolerances (fractions of the path size).
_JOIN_TOL = 1e-9  # consecutive segments must meet this closely
_ZERO_LENGTH = 1e-12  # segments shorter than this are dropped
_SMOOTH_TURN = 1e-9  # radians: a smaller tangent turn is a smooth join, not a corner
_CUSP_TURN = math.pi - 1e-9  # a turn this close to π reverses the direction
_MAX_OFFSET_RATIO = 1e4


def _pt(p: ArrayLike) -> tuple[float, float]:
    a = np.asarray(p, dtype=np.float64).reshape(-1)
    if a.size != 2:
        raise ContourError(f"a point must have two coordinates, got {a.size}")
    return float(a[0]), float(a[1])


# ===================================================================== segments
@dataclass(frozen=True)
class Line:
    """The straight segment from ``p0`` to ``p1`` (metres)."""

    p0: tuple[float, float]
    p1: tuple[float, float]

    @property
    def start(self) -> FloatArray:
        return np.array(self.p0)

    @property
    def end(self) -> FloatArray:
        return np.array(self.p1)

    @property
    def length(self) -> float:
        return math.hypot(self.p1[0] - self.p0[0], self.p1[1] - self.p0[1])

    def point(self, t: ArrayLike) -> FloatArray:
        """Points at local parameters ``t`` in [0, 1], shape (m, 2)."""
        tt = np.atleast_1d(np.asarray(t, dtype=np.float64))[:, None]
        return self.start[None, :] * (1.0 - tt) + self.end[None, :] * tt

    def tangent(self, t: ArrayLike) -> FloatArray:
        """Unit tangents (direction of travel) at ``t``, shape (m, 2)."""
        d = (self.end - self.start) / self.length
        return np.tile(d, (np.atleast_1d(np.asarray(t)).size, 1))

    def reversed(self) -> Line:
        return Line(self.p1, self.p0)

    def transformed(self, a: FloatArray, b: FloatArray) -> Line:
        """Image under ``x -> a x + b`` (a: (2, 2), b: (2,))."""
        return Line(_pt(a @ self.start + b), _pt(a @ self.end + b))

    def piece(self) -> FloatArray:
        row = np.zeros(PIECE_COLUMNS)
        row[0] = POLY
        row[1], row[2] = self.p0[0], self.p1[0] - self.p0[0]
        row[7], row[8] = self.p0[1], self.p1[1] - self.p0[1]
        return row

    def sample(self, per_turn: int = 0) -> FloatArray:
        """Points for polygonal checks and drawing, end point excluded, shape (k, 2)."""
        return self.start[None, :]

    def to_dict(self) -> dict[str, object]:
        return {"line": [list(self.p0), list(self.p1)]}


@dataclass(frozen=True)
class Arc:
    """The circular arc ``c + r (cos θ, sin θ)``, θ from ``theta0`` to ``theta0 + dtheta``.

    ``dtheta`` is signed: > 0 runs counter-clockwise around the centre (convex on a CCW path),
    < 0 clockwise (concave). Angles in radians.
    """

    center: tuple[float, float]
    radius: float
    theta0: float
    dtheta: float

    @property
    def start(self) -> FloatArray:
        return self.point(0.0)[0]

    @property
    def end(self) -> FloatArray:
        return self.point(1.0)[0]

    @property
    def length(self) -> float:
        return abs(self.radius * self.dtheta)

    def point(self, t: ArrayLike) -> FloatArray:
        th = self.theta0 + np.atleast_1d(np.asarray(t, dtype=np.float64)) * self.dtheta
        return np.column_stack([self.center[0] + self.radius * np.cos(th), self.center[1] + self.radius * np.sin(th)])

    def tangent(self, t: ArrayLike) -> FloatArray:
        th = self.theta0 + np.atleast_1d(np.asarray(t, dtype=np.float64)) * self.dtheta
        sgn = 1.0 if self.dtheta > 0 else -1.0
        return sgn * np.column_stack([-np.sin(th), np.cos(th)])

    def reversed(self) -> Arc:
        return Arc(self.center, self.radius, self.theta0 + self.dtheta, -self.dtheta)

    def transformed(self, a: FloatArray, b: FloatArray) -> Arc | Bezier | Path:
        """Image under ``x -> a x + b``: an arc for a similarity, else cubic Béziers (ellipse)."""
        det = float(np.linalg.det(a))
        scale = math.sqrt(abs(det))
        if np.allclose(a.T @ a, scale * scale * np.eye(2), rtol=1e-12, atol=1e-12 * scale * scale):
            c = a @ np.array(self.center) + b
            p0 = a @ self.start + b
            th0 = math.atan2(p0[1] - c[1], p0[0] - c[0])
            return Arc(_pt(c), self.radius * scale, th0, self.dtheta if det > 0 else -self.dtheta)
        raise ContourError("internal: an arc under a non-similarity must be converted with arc_to_beziers")

    def piece(self) -> FloatArray:
        row = np.zeros(PIECE_COLUMNS)
        row[0] = ARC
        row[1], row[2], row[3], row[4], row[5] = self.center[0], self.center[1], self.radius, self.theta0, self.dtheta
        return row

    def sample(self, per_turn: int = 256) -> FloatArray:
        k = max(2, math.ceil(abs(self.dtheta) / (2 * math.pi) * per_turn))
        return self.point(np.arange(k) / k)

    def to_dict(self) -> dict[str, object]:
        a0 = math.degrees(self.theta0)
        return {
            "arc": {
                "center": list(self.center),
                "radius": self.radius,
                "start_deg": a0,
                "end_deg": a0 + math.degrees(self.dtheta),
            }
        }


@dataclass(frozen=True)
class Bezier:
    """A polynomial piece as Bézier control points, degree 1 to 5 (cubic is the usual)."""

    control: tuple[tuple[float, float], ...]

    @property
    def degree(self) -> int:
        return len(self.control) - 1

    @property
    def start(self) -> FloatArray:
        return np.array(self.control[0])

    @property
    def end(self) -> FloatArray:
        return np.array(self.control[-1])

    @cached_property
    def power(self) -> FloatArray:
        """Power-basis coefficients, shape (degree + 1, 2): ``r(t) = sum_k power[k] t^k``."""
        # in Python floats, term by term in the order (and with the IEEE operations) of the
        # former per-row numpy sums: the same bits, without ~30 small-array operations a piece
        p = self.control
        n = len(p) - 1
        rows = []
        for k in range(n + 1):
            ax = ay = 0.0
            for i in range(k + 1):
                w = float((-1) ** (k - i) * math.comb(k, i))
                ax += w * p[i][0]
                ay += w * p[i][1]
            c = float(math.comb(n, k))
            rows.append((c * ax, c * ay))
        return np.array(rows, dtype=np.float64)

    @cached_property
    def _dpower(self) -> FloatArray:
        """Power-basis coefficients of the derivative, shape (degree, 2)."""
        c = self.power
        return c[1:] * np.arange(1, c.shape[0])[:, None]

    def point(self, t: ArrayLike) -> FloatArray:
        tt = np.atleast_1d(np.asarray(t, dtype=np.float64))
        return _horner2(self.power, tt)

    def derivative(self, t: ArrayLike) -> FloatArray:
        tt = np.atleast_1d(np.asarray(t, dtype=np.float64))
        d = self._dpower
        if d.shape[0] == 0:
            return np.zeros((tt.size, 2))
        return _horner2(d, tt)

    @cached_property
    def _end_tangents(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The unit tangents at t = 0 and t = 1 (:meth:`tangent`'s), for the corner scan."""
        # both ends in one call: tangent() is elementwise in t, so these are its single-t values
        (a0, a1), (b0, b1) = self.tangent(_ENDS).tolist()
        return (a0, a1), (b0, b1)

    @cached_property
    def _area_term(self) -> float:
        """This piece's term ``1/2 ∫ (x dy - y dx)`` of the enclosed area (:func:`_signed_area`)."""
        c = self.power
        d = c[1:] * np.arange(1, c.shape[0])[:, None]
        # ∫0^1 t^(i+j) dt = 1 / (i + j + 1)
        i = np.arange(c.shape[0])[:, None]
        j = np.arange(d.shape[0])[None, :]
        w = 1.0 / (i + j + 1.0)
        return 0.5 * float(np.sum(w * (np.outer(c[:, 0], d[:, 1]) - np.outer(c[:, 1], d[:, 0]))))

    @cached_property
    def tangent_range(self) -> tuple[float, float]:
        """(start, width) of an angle range (rad) holding every tangent direction of the piece: the
        hodograph's control vectors' span when they lie in an open half-plane (the hodograph is
        in their convex hull), else the whole circle ``(0, 2π)``. Kept on the Bézier, which a
        drag's unmoved spans share (:func:`graspcore.families._bezier_of_row` interns them)."""
        # in Python floats (the differences are the IEEE subtractions np.diff made): a drag's
        # ~60 new pieces a shape each paid a dozen small-array operations for three vectors
        c = self.control
        d = [(x1 - x0, y1 - y0) for (x0, y0), (x1, y1) in itertools.pairwise(c)]
        d = [v for v in d if v[0] != 0 or v[1] != 0]  # every non-zero one, however short: its hull holds r'(t)
        if not d:
            return 0.0, 2 * math.pi
        ref = math.atan2(d[0][1], d[0][0])
        rel = [math.remainder(math.atan2(v[1], v[0]) - ref, 2 * math.pi) for v in d]
        lo, hi = min(rel), max(rel)
        if hi - lo >= math.pi - 1e-6:
            return 0.0, 2 * math.pi
        return ref + lo, hi - lo

    def tangent(self, t: ArrayLike) -> FloatArray:
        """Unit tangents; at an end where the derivative vanishes, the first non-zero one."""
        tt = np.atleast_1d(np.asarray(t, dtype=np.float64))
        d = self.derivative(tt)
        sp = np.hypot(d[:, 0], d[:, 1])
        scale = max(float(np.max(np.abs(np.array(self.control)))), 1e-300)
        bad = sp <= 1e-14 * scale
        if np.any(bad):
            # a degenerate end handle: the direction is that of the next distinct control point
            p = np.array(self.control)
            for i in np.flatnonzero(bad):
                order = range(1, len(p)) if tt[i] < 0.5 else range(len(p) - 2, -1, -1)
                ref = p[0] if tt[i] < 0.5 else p[-1]
                for j in order:
                    v = p[j] - ref if tt[i] < 0.5 else ref - p[j]
                    if math.hypot(*v) > 1e-14 * scale:
                        d[i] = v
                        break
            sp = np.hypot(d[:, 0], d[:, 1])
        return d / np.where(sp > 0, sp, 1.0)[:, None]

    @cached_property
    def length(self) -> float:
        from graspcore.pieces import gauss_legendre

        nodes, weights = gauss_legendre(24)
        k = 8
        # the k sub-intervals' nodes in one evaluation; the sums as one per sub-interval
        t = ((np.arange(k)[:, None] + 0.5 * (nodes[None, :] + 1.0)) / k).ravel()
        d = self.derivative(t)
        speed = np.hypot(d[:, 0], d[:, 1]).reshape(k, nodes.size)
        total = 0.0
        for j in range(k):
            total += float(np.sum(weights * speed[j])) * 0.5 / k
        return total

    def reversed(self) -> Bezier:
        return Bezier(tuple(self.control[::-1]))

    def transformed(self, a: FloatArray, b: FloatArray) -> Bezier:
        p = np.array(self.control) @ a.T + b
        return Bezier(tuple(_pt(q) for q in p))

    def piece(self) -> FloatArray:
        row = np.zeros(PIECE_COLUMNS)
        row[0] = POLY
        c = self.power
        row[1 : 1 + c.shape[0]] = c[:, 0]
        row[7 : 7 + c.shape[0]] = c[:, 1]
        return row

    def sample(self, per_turn: int = 0) -> FloatArray:
        return self.point(np.arange(32) / 32)

    def to_dict(self) -> dict[str, object]:
        return {"bezier": [list(p) for p in self.control]}


Segment = Line | Arc | Bezier


def bezier(control: ArrayLike) -> Bezier:
    """A Bézier segment from control points (k + 1, 2), degree 1 to 5 (2 and more: curved)."""
    p = np.asarray(control, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or not 2 <= p.shape[0] <= _MAX_POLY_DEGREE + 1:
        raise ContourError(f"a Bézier needs 2 to {_MAX_POLY_DEGREE + 1} control points [x, y], got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ContourError("a Bézier control point is not a finite number")
    return Bezier(tuple(_pt(q) for q in p))


def arc_from_degrees(center: ArrayLike, radius: float, start_deg: float, end_deg: float) -> Arc:
    """An arc from its centre, radius and start/end angles in degrees (end < start: clockwise)."""
    c = _pt(center)
    r = float(radius)
    if not (math.isfinite(r) and r > 0):
        raise ContourError(f"an arc radius must be a positive number, got {radius!r}")
    a0, a1 = float(start_deg), float(end_deg)
    if not (math.isfinite(a0) and math.isfinite(a1)) or a0 == a1:
        raise ContourError("an arc needs finite start and end angles that differ")
    if abs(a1 - a0) > 360.0 + 1e-9:
        raise ContourError("an arc may sweep at most 360 degrees")
    return Arc(c, r, math.radians(a0), math.radians(a1 - a0))


def arc_through(p0: ArrayLike, p1: ArrayLike, bulge: float) -> Line | Arc:
    """The DXF bulge arc from ``p0`` to ``p1``: ``bulge = tan(Δθ / 4)``, > 0 counter-clockwise."""
    a, b = np.array(_pt(p0)), np.array(_pt(p1))
    if bulge == 0 or not math.isfinite(bulge):
        return Line(_pt(a), _pt(b))
    chord = b - a
    d = math.hypot(*chord)
    if d == 0:
        return Line(_pt(a), _pt(b))
    dtheta = 4.0 * math.atan(bulge)
    r = d / (2.0 * abs(math.sin(dtheta / 2.0)))
    mid = 0.5 * (a + b)
    # the centre is on the chord's perpendicular, left of the chord for a CCW (bulge > 0) arc
    h = r * math.cos(dtheta / 2.0) * (1.0 if dtheta > 0 else -1.0)
    left = np.array([-chord[1], chord[0]]) / d
    c = mid + left * h
    th0 = math.atan2(a[1] - c[1], a[0] - c[0])
    return Arc(_pt(c), r, th0, dtheta)


def elliptic_arc_beziers(
    center: ArrayLike, axes: FloatArray, theta0: float, dtheta: float, max_sweep: float = math.pi / 16
) -> list[Bezier]:
    """Cubic Béziers for the elliptical arc ``c + axes @ (cos θ, sin θ)`` (axes: (2, 2) columns).

    Each sub-arc of at most ``max_sweep`` is the affine image of the standard circular cubic
    (handles 4/3 tan(Δ/4)); its radial error is below 1e-8 of the larger semi-axis at π/16.
    """
    c = np.array(_pt(center))
    k = max(1, math.ceil(abs(dtheta) / max_sweep))
    step = dtheta / k
    h = 4.0 / 3.0 * math.tan(step / 4.0)
    out = []
    for j in range(k):
        a0 = theta0 + j * step
        a1 = a0 + step
        u0 = np.array([math.cos(a0), math.sin(a0)])
        u1 = np.array([math.cos(a1), math.sin(a1)])
        d0 = np.array([-u0[1], u0[0]])
        d1 = np.array([-u1[1], u1[0]])
        pts = [u0, u0 + h * d0, u1 - h * d1, u1]
        out.append(Bezier(tuple(_pt(c + axes @ p) for p in pts)))
    return out


# ===================================================================== corners
@dataclass(frozen=True)
class Corner:
    """A tangent discontinuity between segment ``index - 1`` and segment ``index``.

    Attributes
    ----------
    index : the segment that starts at the corner (the corner is at its start).
    point : (2,) the corner.
    turn : signed tangent turn in radians, in (-π, π); > 0 convex, < 0 concave.
    normal_in, normal_out : (2,) outward unit normals of the incoming and outgoing segments.
        At a convex corner the normal cone is every direction from ``normal_in``
        counter-clockwise to ``normal_out`` (an angle ``turn``).
    """

    index: int
    point: FloatArray
    turn: float
    normal_in: FloatArray
    normal_out: FloatArray

    @property
    def convex(self) -> bool:
        return self.turn > 0

    def cone_angle(self, direction: ArrayLike) -> FloatArray:
        """Angle (radians, >= 0) from unit ``direction`` (m, 2) to the normal cone: 0 inside.

        For a concave corner the cone is empty of interior; the angle is to the nearer normal.
        """
        d = np.atleast_2d(np.asarray(direction, dtype=np.float64))
        a_in = math.atan2(self.normal_in[1], self.normal_in[0])
        phi = np.arctan2(d[:, 1], d[:, 0])
        rel = np.mod(phi - a_in, 2 * math.pi)  # in [0, 2π)
        width = max(self.turn, 0.0)
        inside = rel <= width
        to_in = np.minimum(rel, 2 * math.pi - rel)
        to_out = np.abs(np.mod(rel - width + math.pi, 2 * math.pi) - math.pi)
        return np.where(inside, 0.0, np.minimum(to_in, to_out))


def _end_tangent(seg: Segment, t: float) -> tuple[float, float]:
    """A segment's unit tangent at local parameter ``t``; a line's without numpy arrays
    (:meth:`Line.tangent`'s arithmetic: the corners of a 1,600-edge polygon in 3 ms, not 30)."""
    if isinstance(seg, Line):
        ln = seg.length
        return ((seg.p1[0] - seg.p0[0]) / ln, (seg.p1[1] - seg.p0[1]) / ln)
    if isinstance(seg, Bezier) and t in (0.0, 1.0):
        return seg._end_tangents[int(t)]  # memoised: a drag's offset reuses most of its Béziers
    d = seg.tangent(t)[0]
    return (float(d[0]), float(d[1]))


def _normal(t: FloatArray | tuple[float, float]) -> FloatArray:
    return np.array([t[1], -t[0]])


def _cross2(a: FloatArray, b: FloatArray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


# ===================================================================== path
@dataclass(frozen=True, eq=False)
class Path:
    """A closed, simple, counter-clockwise chain of segments (metres).

    Build one with :meth:`from_segments`, :meth:`polygon`, :meth:`rounded_polygon`,
    :meth:`slot` or :meth:`from_dict`; each validates and raises :class:`ContourError` with a
    one-line reason.

    Attributes
    ----------
    segments : the segments in order, each starting where the previous one ends.
    input_was_clockwise : True if the input ran clockwise and was reversed.
    """

    segments: tuple[Segment, ...]
    input_was_clockwise: bool = False
    _validated: bool = field(default=False, repr=False)

    # ----------------------------------------------------------------- construction
    @classmethod
    def from_segments(cls, segments: Iterable[Segment], join_tol: float = _JOIN_TOL) -> Path:
        """Validate a closed chain of segments and orient it counter-clockwise.

        Parameters
        ----------
        segments : in order; segment ``i`` must end where ``i + 1`` starts (the last where the
            first starts) within ``join_tol`` times the size.
        join_tol : relative closing tolerance.
        """
        segs = [s for s in segments]
        if not segs:
            raise ContourError("a path needs at least one segment")
        for s in segs:
            if not isinstance(s, (Line, Arc, Bezier)):
                raise ContourError(f"not a path segment: {type(s).__name__}")
            _check_finite(s)
        pts = np.vstack([np.vstack([s.start, s.end]) for s in segs])
        size = _extent(pts)
        if not 1e-9 < size < 1e9:
            raise ContourError(f"the outline's size {size:.3g} m is outside the supported range 1e-9 .. 1e9 m")
        far = float(np.max(np.abs(pts)))
        if far > _MAX_OFFSET_RATIO * size:
            raise ContourError(
                f"the outline lies {far:.3g} m from the origin, more than {_MAX_OFFSET_RATIO:.0e} times its size "
                f"({size:.3g} m): move it closer to the origin"
            )
        segs = [s for s in segs if s.length > _ZERO_LENGTH * size]
        if not segs:
            raise ContourError("the outline has zero length")
        for i, s in enumerate(segs):
            nxt = segs[(i + 1) % len(segs)]
            gap = float(np.hypot(*(s.end - nxt.start)))
            if gap > join_tol * size:
                x, y = s.end
                raise ContourError(
                    f"the path is not closed: segment {i} ends at ({x:.6g}, {y:.6g}) but the next starts "
                    f"{gap:.3g} m away",
                    where=(float(x), float(y)),
                )
        segs = _close_gaps(segs)
        _prime_beziers(segs)  # the properties read below, a degree at a time (the same floats)
        area = _signed_area(segs)
        if abs(area) <= 1e-10 * size * size:
            probe = cls(segments=tuple(segs))
            spread = np.linalg.svd(probe.polyline() - probe.polyline().mean(axis=0), compute_uv=False)
            if spread[1] > 1e-6 * spread[0]:
                probe._check_simple()  # lobes of opposite sign cancel: say where it crosses
            raise ContourError("the outline encloses no area")
        clockwise = area < 0
        if clockwise:
            segs = [s.reversed() for s in segs[::-1]]
        path = cls(segments=tuple(segs), input_was_clockwise=bool(clockwise), _validated=True)
        path._check_cusps()
        path._check_simple()
        return path

    @classmethod
    def _from_offset(cls, segments: list[Segment], join_tol: float) -> Path:
        """The path of an offset loop :func:`dilate` built from a validated part: only what
        the construction cannot guarantee is checked. Its segments are lines, arcs and
        Béziers of finite coordinates within ρ (at most 100 sizes) of the part, so of a size
        and distance from the origin in range; the loop search closed them at vertices within
        1e-8 of the size and kept the loop of largest positive area (counter-clockwise); its
        pieces cut at every mutual crossing of the candidates cannot cross (the offset's
        contour checks its dense points again, :meth:`_offset_contour`). Checked: the joins
        (to ``join_tol``), the zero-length pieces (a segment :meth:`from_segments` would drop
        is reported as lost) and the cusps (a gap exactly 2ρ wide, which :func:`dilate` meets by
        growing ρ). The result is :meth:`from_segments`'s, segment for segment."""
        segs = list(segments)
        ends = np.array([_start_xy(s) + _end_xy(s) for s in segs], dtype=np.float64)  # (n, 4)
        size = _extent(ends.reshape(-1, 2))
        gap = np.hypot(*(ends[:, 2:] - np.roll(ends[:, :2], -1, axis=0)).T)
        if np.any(gap > join_tol * size):
            i = int(np.argmax(gap > join_tol * size))
            x, y = float(ends[i, 2]), float(ends[i, 3])
            raise ContourError(
                f"the path is not closed: segment {i} ends at ({x:.6g}, {y:.6g}) but the next starts "
                f"{float(gap[i]):.3g} m away",
                where=(x, y),
            )
        _prime_beziers(segs)  # the lengths below (those new since the loop search's priming)
        if any(s.length <= _ZERO_LENGTH * size for s in segs):
            raise ContourError("internal: an offset segment has zero length")
        segs = _close_gaps(segs)
        _prime_beziers(segs)  # the Béziers _close_gaps made
        path = cls(segments=tuple(segs), _validated=True)
        path._check_cusps()
        return path

    @classmethod
    def polygon(cls, vertices: ArrayLike) -> Path:
        """The polygon through ``vertices`` (k >= 3, shape (k, 2)), either orientation.

        A repeated closing vertex and repeated consecutive vertices are dropped; collinear
        vertices are kept (they are smooth joins, not corners).
        """
        v = _vertices(vertices)
        return cls.from_segments([Line(_pt(v[i]), _pt(v[(i + 1) % len(v)])) for i in range(len(v))])

    @classmethod
    def rounded_polygon(cls, vertices: ArrayLike, radii: float | ArrayLike) -> Path:
        """The polygon with each vertex ``i`` filleted by a tangent arc of radius ``radii[i]``.

        Radius 0 keeps a sharp corner. Convex vertices get convex arcs, concave (reflex) ones
        concave arcs. A fillet that does not fit (its tangent points pass each other on an
        edge) is refused; the message numbers the input's vertices from 1.
        """
        v = _vertices(vertices)
        k = len(v)
        if 0.5 * float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])) < 0:
            v = v[::-1].copy()
            rr = np.broadcast_to(np.asarray(radii, dtype=np.float64), (k,))[::-1].copy()
            clockwise = True
        else:
            rr = np.broadcast_to(np.asarray(radii, dtype=np.float64), (k,)).copy()
            clockwise = False
        if not np.all(np.isfinite(rr)) or np.any(rr < 0):
            raise ContourError("fillet radii must be finite and >= 0")

        def label(i: int) -> int:  # the vertex's number in the input, counting from 1
            return k - i if clockwise else i + 1

        # tangent distance from each vertex along its two edges, and the arc there
        cut = np.zeros(k)
        arcs: list[Arc | None] = [None] * k
        for i in range(k):
            a, b, c = v[i - 1], v[i], v[(i + 1) % k]
            t_in = (b - a) / math.hypot(*(b - a))
            t_out = (c - b) / math.hypot(*(c - b))
            turn = math.atan2(_cross2(t_in, t_out), float(t_in @ t_out))
            if rr[i] == 0 or abs(turn) < _SMOOTH_TURN:
                continue
            if abs(turn) > _CUSP_TURN:
                raise ContourError(f"vertex {label(i)} turns the outline back on itself: it cannot be filleted")
            d = rr[i] * math.tan(abs(turn) / 2.0)
            cut[i] = d
            p_in = b - t_in * d
            side = 1.0 if turn > 0 else -1.0
            centre = p_in + side * np.array([-t_in[1], t_in[0]]) * rr[i]
            th0 = math.atan2(p_in[1] - centre[1], p_in[0] - centre[0])
            arcs[i] = Arc(_pt(centre), float(rr[i]), th0, turn)
        segs: list[Segment] = []
        for i in range(k):
            a, b = v[i], v[(i + 1) % k]
            edge = math.hypot(*(b - a))
            if cut[i] + cut[(i + 1) % k] > edge * (1 + 1e-12):
                raise ContourError(
                    f"the fillets at vertices {label(i)} and {label((i + 1) % k)} do not fit on the edge between them "
                    f"({edge:.6g} m long, {cut[i] + cut[(i + 1) % k]:.6g} m needed)"
                )
            arc = arcs[i]
            if arc is not None:
                segs.append(arc)
            t = (b - a) / edge
            p0, p1 = a + t * cut[i], b - t * cut[(i + 1) % k]
            if math.hypot(*(p1 - p0)) > _ZERO_LENGTH * edge:
                segs.append(Line(_pt(p0), _pt(p1)))
        if clockwise:
            segs = [s.reversed() for s in segs[::-1]]
        return cls.from_segments(segs)

    @classmethod
    def slot(cls, length: float, radius: float, center: ArrayLike = (0.0, 0.0), angle: float = 0.0) -> Path:
        """A stadium: two parallel sides of ``length`` capped by half circles of ``radius``."""
        if not (length >= 0 and radius > 0):
            raise ContourError("a slot needs length >= 0 and radius > 0")
        h = 0.5 * length
        segs: list[Segment] = []
        if h > 0:
            segs.append(Line((-h, -radius), (h, -radius)))
        segs.append(Arc((h, 0.0), radius, -math.pi / 2, math.pi))
        if h > 0:
            segs.append(Line((h, radius), (-h, radius)))
        segs.append(Arc((-h, 0.0), radius, math.pi / 2, math.pi))
        c, s = math.cos(angle), math.sin(angle)
        rot = np.array([[c, -s], [s, c]])
        off = np.array(_pt(center))
        return cls.from_segments([seg.transformed(rot, off) for seg in segs])  # type: ignore[misc]

    @classmethod
    def circle(cls, radius: float, center: ArrayLike = (0.0, 0.0)) -> Path:
        """A circle as two half arcs (so that diametral pairs lie on different pieces)."""
        c = _pt(center)
        return cls.from_segments([Arc(c, float(radius), 0.0, math.pi), Arc(c, float(radius), math.pi, math.pi)])

    # ----------------------------------------------------------------- validation
    def _check_cusps(self) -> None:
        for c in self.corners:
            if abs(c.turn) > _CUSP_TURN:
                x, y = c.point
                raise ContourError(
                    f"the outline turns back on itself (a cusp) at ({x:.6g}, {y:.6g})", where=(float(x), float(y))
                )

    def _check_simple(self) -> None:
        import shapely

        ring = self.polyline()
        if shapely.is_simple(shapely.LinearRing(ring)):
            return
        from graspcore.contour import _first_crossing

        where = _first_crossing(ring)
        msg = "the outline crosses itself"
        if where is not None:
            msg += f" near ({where[0]:.6g}, {where[1]:.6g})"
        raise ContourError(msg, where=where)

    # ----------------------------------------------------------------- geometry
    def __len__(self) -> int:
        return len(self.segments)

    @cached_property
    def size(self) -> float:
        """Bounding-box diagonal of :meth:`polyline` (metres)."""
        return _extent(self.polyline())

    @cached_property
    def area(self) -> float:
        """Exact enclosed area (> 0: counter-clockwise)."""
        return _signed_area(list(self.segments))

    @cached_property
    def length(self) -> float:
        """Perimeter: the sum of the segment lengths."""
        return float(sum(s.length for s in self.segments))

    def polyline(self, per_turn: int = 256) -> FloatArray:
        """Closed polyline (first point not repeated) through every segment start, (k, 2),
        read-only; the default one is kept (:attr:`size`, the simplicity test and the
        centroid of the pair search each read it)."""
        if per_turn == 256:
            kept = self.__dict__.get("_kept_polyline")
            if kept is None:
                kept = self.__dict__["_kept_polyline"] = self._polyline(per_turn)
            return kept
        return self._polyline(per_turn)

    def _polyline(self, per_turn: int) -> FloatArray:
        if self._all_lines:  # a line's sample is its start: one array of them (the same floats)
            arr = np.array([s.p0 for s in self.segments], dtype=np.float64)  # type: ignore[union-attr]
        else:
            arr = np.vstack(_samples(self.segments, per_turn))
        arr.flags.writeable = False
        return arr

    @cached_property
    def _all_lines(self) -> bool:
        return all(type(s) is Line for s in self.segments)

    @cached_property
    def corners(self) -> tuple[Corner, ...]:
        """The tangent discontinuities, in order (smooth joins are not corners)."""
        if self._all_lines:
            return self._polygon_corners()
        out = []
        segs = self.segments
        _prime_end_tangents(segs)
        t_out = np.array([_end_tangent(s, 0.0) for s in segs], dtype=np.float64)
        t_in = np.roll(np.array([_end_tangent(s, 1.0) for s in segs], dtype=np.float64), 1, axis=0)  # the previous'
        # cross and dot written out, elementwise: the same IEEE operations as _cross2 and a 2-vector @
        cross = t_in[:, 0] * t_out[:, 1] - t_in[:, 1] * t_out[:, 0]
        dot = t_in[:, 0] * t_out[:, 0] + t_in[:, 1] * t_out[:, 1]
        for i, (c, e) in enumerate(zip(cross.tolist(), dot.tolist(), strict=True)):
            turn = math.atan2(c, e)
            if abs(turn) > _SMOOTH_TURN:
                ti, to = t_in[i].tolist(), t_out[i].tolist()
                out.append(Corner(i, segs[i].start.copy(), turn, _normal(ti), _normal(to)))
        return tuple(out)

    def _polygon_corners(self) -> tuple[Corner, ...]:
        """:attr:`corners` of a path of lines: the loop's floats (math.hypot and math.atan2 per
        side and corner, the tangents' products elementwise), the arrays built at once."""
        segs = self.segments
        p0 = np.array([s.p0 for s in segs], dtype=np.float64)  # type: ignore[union-attr]
        d = np.array([s.p1 for s in segs], dtype=np.float64) - p0  # type: ignore[union-attr]
        ln = np.array([math.hypot(x, y) for x, y in d.tolist()])
        t_out = d / ln[:, None]
        t_in = np.roll(t_out, 1, axis=0)  # the previous side's
        cross = t_in[:, 0] * t_out[:, 1] - t_in[:, 1] * t_out[:, 0]
        dot = t_in[:, 0] * t_out[:, 0] + t_in[:, 1] * t_out[:, 1]
        turn = [math.atan2(c, e) for c, e in zip(cross.tolist(), dot.tolist(), strict=True)]
        n_in = np.stack([t_in[:, 1], -t_in[:, 0]], axis=1)
        n_out = np.stack([t_out[:, 1], -t_out[:, 0]], axis=1)
        out = []
        for i, (tr, pt, ni, no) in enumerate(zip(turn, list(p0), list(n_in), list(n_out), strict=True)):
            if abs(tr) > _SMOOTH_TURN:
                c = object.__new__(Corner)  # a frozen dataclass: its __init__ sets through object.__setattr__
                c.__dict__.update(index=i, point=pt, turn=tr, normal_in=ni, normal_out=no)
                out.append(c)
        return tuple(out)

    def pieces(self) -> FloatArray:
        """The piece table (m, 14) of the module docstring, one row per segment, read-only."""
        segs = self.segments
        rows = np.zeros((len(segs), PIECE_COLUMNS))  # each row s.piece(), a kind at a time
        lines, arcs, curves = _by_kind(segs)
        if lines:
            ends = np.array([(*s.p0, *s.p1) for s in (segs[k] for k in lines)])  # type: ignore[union-attr]
            rows[lines, 0] = POLY
            rows[lines, 1], rows[lines, 2] = ends[:, 0], ends[:, 2] - ends[:, 0]
            rows[lines, 7], rows[lines, 8] = ends[:, 1], ends[:, 3] - ends[:, 1]
        for k in arcs:
            rows[k] = segs[k].piece()
        for q, idx in curves.items():
            c = np.stack([segs[k].power for k in idx])  # type: ignore[union-attr]
            rows[idx, 0] = POLY
            rows[idx, 1 : 1 + q] = c[:, :, 0]
            rows[idx, 7 : 7 + q] = c[:, :, 1]
        rows.flags.writeable = False
        return rows

    @cached_property
    def piece_lengths(self) -> FloatArray:
        """Arc length of each segment, shape (m,)."""
        return np.array([s.length for s in self.segments])

    @cached_property
    def piece_starts(self) -> FloatArray:
        """Arc length at the start of each segment, shape (m,) (the first is 0)."""
        return np.concatenate([[0.0], np.cumsum(self.piece_lengths)[:-1]])

    @classmethod
    def from_pieces(cls, pieces: ArrayLike) -> Path:
        """The path of a piece table (m, 14) (module docstring): POLY rows of degree 1 become
        lines, higher ones Béziers, ARC rows arcs; validated like :meth:`from_segments`."""
        tab = np.asarray(pieces, dtype=np.float64)
        if tab.ndim != 2 or tab.shape[1] < PIECE_COLUMNS or tab.shape[0] == 0:
            raise ContourError(f"a piece table must have shape (m, {PIECE_COLUMNS}), got {tab.shape}")
        terms = (tab.shape[1] - 2) // 2
        segs: list[Segment] = []
        for row in tab:
            if row[0] == ARC:
                segs.append(Arc((float(row[1]), float(row[2])), float(row[3]), float(row[4]), float(row[5])))
                continue
            coef = np.column_stack([row[1 : 1 + terms], row[1 + terms : 1 + 2 * terms]])
            nz = np.flatnonzero(np.any(coef != 0, axis=1))
            deg = max(1, int(nz[-1]) if nz.size else 1)
            if deg == 1:
                segs.append(Line(_pt(coef[0]), _pt(coef[0] + coef[1])))
            else:
                segs.append(Bezier(tuple(_pt(p) for p in _power_to_bezier(coef[: deg + 1]))))
        return cls.from_segments(segs)

    def to_contour(self) -> Contour:
        """The :class:`~graspcore.contour.Contour` the analysis runs on (exact pieces)."""
        from dataclasses import replace

        from graspcore.contour import Contour

        contour = Contour.from_pieces(self.pieces())
        return replace(contour, input_was_clockwise=self.input_was_clockwise) if self.input_was_clockwise else contour

    def _offset_contour(self) -> Contour:
        """:meth:`to_contour` of an offset :func:`dilate` built and validated: the table is not
        checked again (:func:`graspcore.pieces.check_pieces`, whose Gauss-Legendre lengths of
        every polynomial piece were 28 of a dragged B-spline offset's 235 ms), since
        :meth:`from_segments` found it finite, closed (its joins made exact), counter-clockwise,
        of a size in range and free of zero-length pieces; the contour's own checks (distance
        from the origin, regularity, simplicity on its dense points) still run."""
        from graspcore.contour import Contour, _check_offset

        if not self._validated or self.input_was_clockwise:
            return self.to_contour()
        tab = np.array(self.pieces(), dtype=np.float64)
        tab.flags.writeable = False
        contour = Contour(control_points=None, degree=0, piece_table=tab)
        _check_offset(np.asarray(contour.dense_points), contour.size, "the contour")
        contour._check_regular()
        contour._check_simple()
        return contour

    def transformed(self, rotation: float = 0.0, translation: ArrayLike = (0.0, 0.0), scale: float = 1.0) -> Path:
        """``x -> scale R(rotation) x + translation`` (scale > 0)."""
        c, s = math.cos(rotation), math.sin(rotation)
        a = scale * np.array([[c, -s], [s, c]])
        b = np.array(_pt(translation))
        return Path.from_segments([seg.transformed(a, b) for seg in self.segments])  # type: ignore[misc]

    def to_dict(self) -> dict[str, object]:
        """The canonical JSON form ``{"kind": "path", "segments": [...]}`` (metres)."""
        return {"kind": "path", "segments": [s.to_dict() for s in self.segments]}

    @classmethod
    def from_dict(cls, obj: dict[str, object], scale: float = 1.0) -> Path:
        """Inverse of :meth:`to_dict`; ``scale`` converts the file's units to metres."""
        raw = obj.get("segments")
        if not isinstance(raw, list) or not raw:
            raise ContourError('"segments" must be a non-empty list')
        segs: list[Segment] = []
        for i, item in enumerate(raw):
            try:
                segs.extend(_segment_from_json(item, scale))
            except ContourError as exc:
                raise ContourError(f"segment {i}: {exc}") from exc
        return cls.from_segments(segs)

    # ----------------------------------------------------------------- offset
    def offset(self, rho: float) -> Path:
        """The outward ρ-offset: the outer boundary of the part dilated by a disc of radius ρ,
        the path a disc finger's centre follows (see module docs and :func:`dilate`).

        Raises
        ------
        ContourError
            If ρ is negative or not a number, or more than 100 times the part's size.
        """
        rho = float(rho)
        if not (math.isfinite(rho) and rho >= 0):
            raise ContourError(f"the finger radius must be a finite number >= 0, got {rho!r}")
        if rho == 0:
            return self
        return dilate(self, rho).path


# ===================================================================== helpers
def _vertices(vertices: ArrayLike) -> FloatArray:
    try:
        v = np.array(vertices, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ContourError("polygon vertices must be a (k, 2) array of numbers") from exc
    if v.ndim != 2 or v.shape[1] != 2:
        raise ContourError(f"polygon vertices must be a (k, 2) array, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ContourError("a polygon vertex is not a finite number (NaN or infinity)")
    if v.shape[0] >= 2 and np.array_equal(v[0], v[-1]):
        v = v[:-1]
    if v.shape[0]:
        size = _extent(v)
        keep = np.hypot(*(v - np.roll(v, 1, axis=0)).T) > _ZERO_LENGTH * max(size, 1e-300)
        v = v[keep] if keep.any() else v[:1]
    if v.shape[0] < 3:
        raise ContourError(f"a polygon needs at least 3 distinct vertices, got {v.shape[0]}")
    return v


def _start_xy(s: Segment) -> tuple[float, float]:
    """``s.start`` as a tuple (the same floats, without an array for a line or a Bézier)."""
    if isinstance(s, Line):
        return s.p0
    if isinstance(s, Bezier):
        return s.control[0]
    x, y = s.start
    return (float(x), float(y))


def _end_xy(s: Segment) -> tuple[float, float]:
    """``s.end`` as a tuple (see :func:`_start_xy`)."""
    if isinstance(s, Line):
        return s.p1
    if isinstance(s, Bezier):
        return s.control[-1]
    x, y = s.end
    return (float(x), float(y))


def _same_bits(a: tuple[float, float], b: tuple[float, float]) -> bool:
    """The two points are the same floats, zeros of one sign (``==`` takes -0.0 for 0.0)."""
    return a == b and all(math.copysign(1.0, x) == math.copysign(1.0, y) for x, y in zip(a, b, strict=True))


def _close_gaps(segs: list[Segment]) -> list[Segment]:
    """Make accepted small gaps exact: a line's end moves onto its neighbour's (lines absorb
    the round-off of arcs and curves written in decimal, e.g. SVG ``A`` commands)."""
    out = list(segs)
    k = len(out)
    for i in range(k):
        j = (i + 1) % k
        a, b = out[i], out[j]
        if _end_xy(a) == _start_xy(b):  # np.array_equal of the ends, without the arrays
            continue
        end, start = _end_xy(a), _start_xy(b)  # tuples of the same floats as a.end, b.start
        if isinstance(b, Line) and j != i:
            out[j] = Line(_pt(end), b.p1)
        elif isinstance(a, Line):
            out[i] = Line(a.p0, _pt(start))
        elif isinstance(a, Bezier):
            # kept on ``a`` (a pure function of it and the new end): the consecutive Hermite
            # pieces of an offset meet within round-off, and a drag's unmoved spans come back
            # with their closed pieces, primed, instead of new Béziers to prime
            end_to = _pt(start)
            memo = a.__dict__.get("_closed_to")
            if memo is not None and _same_bits(memo[0], end_to):
                out[i] = memo[1]
            else:
                out[i] = Bezier((*a.control[:-1], end_to))
                a.__dict__["_closed_to"] = (end_to, out[i])
        elif isinstance(b, Bezier):
            out[j] = Bezier((_pt(end), *b.control[1:]))
        elif isinstance(a, Arc):
            # arc to arc: end the sweep at the angle of the next start (radii agree to round-off)
            ang = math.atan2(start[1] - a.center[1], start[0] - a.center[0])
            sweep = a.dtheta + math.remainder(ang - (a.theta0 + a.dtheta), 2 * math.pi)
            out[i] = Arc(a.center, a.radius, a.theta0, sweep)
    return out


def _check_finite(s: Segment) -> None:
    vals = s.piece()
    if not np.all(np.isfinite(vals)):
        raise ContourError(f"a {type(s).__name__.lower()} segment has a coordinate that is not a finite number")


def _extent(pts: FloatArray) -> float:
    with np.errstate(over="ignore", invalid="ignore"):
        span = pts.max(axis=0) - pts.min(axis=0)
        size = float(np.hypot(span[0], span[1]))
    return size if math.isfinite(size) else math.inf


def _signed_area(segs: Sequence[Segment]) -> float:
    """Exact ``1/2 ∮ (x dy - y dx)`` over the segments."""
    total = 0.0
    for s in segs:
        if isinstance(s, Line):
            total += 0.5 * (s.p0[0] * s.p1[1] - s.p0[1] * s.p1[0])
        elif isinstance(s, Arc):
            cx, cy = s.center
            r, a0 = s.radius, s.theta0
            a1 = a0 + s.dtheta
            total += 0.5 * (
                r * r * s.dtheta + r * (cx * (math.sin(a1) - math.sin(a0)) - cy * (math.cos(a1) - math.cos(a0)))
            )
        else:
            total += s._area_term
    return total


def _num(value: object, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ContourError(f"{what} must be a number")
    v = float(value)
    if not math.isfinite(v):
        raise ContourError(f"{what} must be finite")
    return v


def _xy(value: object, what: str, scale: float) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ContourError(f"{what} must be a pair [x, y]")
    return _num(value[0], what) * scale, _num(value[1], what) * scale


def _segment_from_json(item: object, scale: float) -> list[Segment]:
    """One JSON segment object (see :meth:`Path.to_dict`) as segments in metres."""
    if not isinstance(item, dict) or len(item) != 1:
        raise ContourError('each segment must be an object with one key: "line", "arc", "bezier" or "bspline"')
    (key, value), *_ = item.items()
    if key == "line":
        if not isinstance(value, list) or len(value) != 2:
            raise ContourError('"line" must be [[x, y], [x, y]]')
        return [Line(_xy(value[0], "a line end", scale), _xy(value[1], "a line end", scale))]
    if key == "arc":
        if not isinstance(value, dict):
            raise ContourError('"arc" must be an object with center, radius, start_deg, end_deg')
        unknown = sorted(set(value) - {"center", "radius", "start_deg", "end_deg"})
        missing = sorted({"center", "radius", "start_deg", "end_deg"} - set(value))
        if unknown or missing:
            raise ContourError(f'"arc": {"unknown" if unknown else "missing"} key "{(unknown or missing)[0]}"')
        return [
            arc_from_degrees(
                _xy(value["center"], "the arc centre", scale),
                _num(value["radius"], "the arc radius") * scale,
                _num(value["start_deg"], "start_deg"),
                _num(value["end_deg"], "end_deg"),
            )
        ]
    if key == "bezier":
        if not isinstance(value, list):
            raise ContourError('"bezier" must be a list of 2 to 6 control points')
        return [bezier([_xy(p, "a Bézier control point", scale) for p in value])]
    if key == "bspline":
        if not isinstance(value, dict):
            raise ContourError('"bspline" must be an object with degree, control_points and knots')
        unknown = sorted(set(value) - {"degree", "control_points", "knots"})
        if unknown:
            raise ContourError(f'"bspline": unknown key "{unknown[0]}"')
        deg = value.get("degree", 3)
        if isinstance(deg, bool) or not isinstance(deg, int):
            raise ContourError('"bspline": "degree" must be a whole number')
        pts = value.get("control_points")
        if not isinstance(pts, list):
            raise ContourError('"bspline": "control_points" must be a list of [x, y]')
        ctrl = np.array([_xy(p, "a control point", scale) for p in pts])
        knots = value.get("knots")
        kn = None if knots is None else [_num(k, "a knot") for k in knots] if isinstance(knots, list) else None
        if knots is not None and kn is None:
            raise ContourError('"bspline": "knots" must be a list of numbers')
        return list(bspline_beziers(ctrl, deg, kn))
    raise ContourError(f'unknown segment kind "{str(key)[:20]}" (expected line, arc, bezier or bspline)')


def bspline_beziers(control: ArrayLike, degree: int, knots: Sequence[float] | None = None) -> list[Bezier]:
    """Exact Bézier pieces of an open (non-periodic) B-spline, one per non-empty knot span.

    Parameters
    ----------
    control : (n, 2) control points.
    degree : 1 to 5.
    knots : n + degree + 1 non-decreasing knots; default clamped uniform.
    """
    ctrl = np.asarray(control, dtype=np.float64)
    k = int(degree)
    if not 1 <= k <= _MAX_POLY_DEGREE:
        raise ContourError(f"a B-spline degree must be between 1 and {_MAX_POLY_DEGREE}, got {k}")
    n = ctrl.shape[0] if ctrl.ndim == 2 else 0
    if ctrl.ndim != 2 or ctrl.shape[1] != 2 or n < k + 1:
        raise ContourError(f"a degree-{k} B-spline needs at least {k + 1} control points [x, y]")
    if not np.all(np.isfinite(ctrl)):
        raise ContourError("a B-spline control point is not a finite number")
    if knots is None:
        inner = np.linspace(0.0, 1.0, n - k + 1)
        kv = np.concatenate([np.zeros(k), inner, np.ones(k)])
    else:
        kv = np.asarray(knots, dtype=np.float64)
        if kv.size != n + k + 1:
            raise ContourError(
                f"a B-spline with {n} control points of degree {k} needs {n + k + 1} knots, got {kv.size}"
            )
        if not np.all(np.isfinite(kv)) or np.any(np.diff(kv) < 0):
            raise ContourError("B-spline knots must be finite and non-decreasing")
    from scipy.interpolate import BSpline

    spline = BSpline(kv, ctrl, k)
    out = []
    lo_all, hi_all = kv[k], kv[n]
    if not hi_all > lo_all:
        raise ContourError("the B-spline's knots span no parameter range")
    for j in range(k, n):
        a, b = kv[j], kv[j + 1]
        if b <= a:
            continue
        # Taylor coefficients of the span in t = (x - a) / (b - a): exact for a polynomial
        mid = a
        coeffs = np.array([spline(mid, nu=d) * (b - a) ** d / math.factorial(d) for d in range(k + 1)])
        # power basis -> Bézier control points: P_i = sum_{j<=i} C(i,j)/C(k,j) c_j
        bez = np.zeros((k + 1, 2))
        for i in range(k + 1):
            for jj in range(i + 1):
                bez[i] += math.comb(i, jj) / math.comb(k, jj) * coeffs[jj]
        out.append(Bezier(tuple(_pt(p) for p in bez)))
    return out


# ===================================================================== offset
def _power_to_bezier(coef: FloatArray) -> FloatArray:
    """Bézier control points (k + 1, 2) of the power-basis coefficients (k + 1, 2)."""
    return np.array(_power_to_bezier_points(coef), dtype=np.float64)


def _power_to_bezier_points(coef: FloatArray) -> list[tuple[float, float]]:
    """:func:`_power_to_bezier` as a list of (x, y) floats: the sums in Python floats, in the
    order and with the IEEE operations of the former per-point numpy sums (the same bits)."""
    k = coef.shape[0] - 1
    cs = coef.tolist()
    out = []
    for i in range(k + 1):
        bx = by = 0.0
        for j in range(i + 1):
            w = math.comb(i, j) / math.comb(k, j)
            bx += w * cs[j][0]
            by += w * cs[j][1]
        out.append((bx, by))
    return out


def _offset_segment(s: Segment, rho: float, size: float) -> list[Segment]:
    """The outward offset of one segment of a CCW path (may be empty for a collapsed arc)."""
    if isinstance(s, Line):
        n = _normal(s.tangent(0.0)[0]) * rho
        return [Line(_pt(s.start + n), _pt(s.end + n))]
    if isinstance(s, Arc):
        r = s.radius + rho if s.dtheta > 0 else s.radius - rho
        if r <= 1e-12 * size:
            return []
        return [Arc(s.center, r, s.theta0, s.dtheta)]
    return _offset_bezier(s, rho, size)


def _offset_bezier(
    s: Bezier, rho: float, size: float, depth: int = 0, t0: float = 0.0, t1: float = 1.0
) -> list[Segment]:
    """Cubic Hermite pieces of the offset of a polynomial piece, subdivided to 1e-7 of the size.

    Each node of the subdivision (its Hermite piece and that piece's error) is a pure function
    of the segment, ρ and the node's interval, kept in :data:`_BEZIER_OFFSETS`; only the test
    ``error <= 1e-7 size`` reads the size. So a drag, which moves one control point of a
    B-spline (four spans) and with it the bounding box's size, rebuilds only the moved spans'
    nodes (and those a changed size newly splits): the result is the one built from scratch,
    bit for bit."""
    cand, err = _offset_node(s, rho, depth, t0, t1)
    if err <= 1e-7 * size or depth >= 10:
        return [cand]
    mid = 0.5 * (t0 + t1)
    return _offset_bezier(s, rho, size, depth + 1, t0, mid) + _offset_bezier(s, rho, size, depth + 1, mid, t1)


def _offset_node(s: Bezier, rho: float, depth: int, t0: float, t1: float) -> tuple[Bezier, float]:
    """The Hermite piece of the offset of ``s`` on ``[t0, t1]`` and its largest distance from the
    offset at 15 interior points (cached: the app's lanes build offsets on several threads)."""
    key = (s.control, rho, depth, t0, t1)
    with _BEZIER_OFFSETS_LOCK:
        got = _BEZIER_OFFSETS.get(key)
        if got is not None:
            _BEZIER_OFFSETS.move_to_end(key)
            return got

    def off(t: FloatArray) -> tuple[FloatArray, FloatArray]:
        tt = t0 + (t1 - t0) * np.atleast_1d(t)
        p = s.point(tt)
        d = s.derivative(tt) * (t1 - t0)
        sp = np.hypot(d[:, 0], d[:, 1])
        tan = d / np.where(sp > 0, sp, 1.0)[:, None]
        nrm = np.column_stack([tan[:, 1], -tan[:, 0]])
        # derivative of the offset: r' + ρ n' = r' (1 + ρ κ) with κ = r' × r'' / |r'|³
        dd = _second(s, tt) * (t1 - t0) ** 2
        kappa = (d[:, 0] * dd[:, 1] - d[:, 1] * dd[:, 0]) / np.where(sp > 0, sp**3, 1.0)
        return p + rho * nrm, d * (1.0 + rho * kappa)[:, None]

    ends, ders = off(np.array([0.0, 1.0]))
    cand = Bezier(tuple(_pt(q) for q in (ends[0], ends[0] + ders[0] / 3.0, ends[1] - ders[1] / 3.0, ends[1])))
    cand.__dict__["_span"] = (t0, t1)  # the part's parameters it offsets (_exact_offset_points)
    tt = np.linspace(0.0, 1.0, 17)[1:-1]
    want, _ = off(tt)
    got = (cand, float(np.max(np.hypot(*(cand.point(tt) - want).T))))
    with _BEZIER_OFFSETS_LOCK:
        _BEZIER_OFFSETS[key] = got
        while len(_BEZIER_OFFSETS) > _BEZIER_OFFSETS_KEPT:
            _BEZIER_OFFSETS.popitem(last=False)
    return got


# the subdivision nodes of the offsets of the last few thousand Bézier segments (about two
# drags of a 1,000-span spline)
_BEZIER_OFFSETS: OrderedDict[tuple[tuple[tuple[float, float], ...], float, int, float, float], tuple[Bezier, float]] = (
    OrderedDict()
)
_BEZIER_OFFSETS_KEPT = 4096
_BEZIER_OFFSETS_LOCK = threading.Lock()
_LEAVES_KEPT = 8  # radii whose leaves a Bézier keeps (path._offset_beziers)


def _offset_beziers(segs: Sequence[Bezier], rho: float, size: float) -> list[list[Segment]]:
    """:func:`_offset_bezier` of every segment at once: the subdivision walked level by level,
    each level's uncached nodes of one degree evaluated in one pass of array arithmetic (the
    same operations, in the same order, as :func:`_offset_node`'s, so the same pieces bit for
    bit); a few array passes per level instead of two per node.

    Each segment also keeps its leaves per ρ (in its ``__dict__``, beside its cached
    properties: a drag's unmoved spans come back as the same interned Béziers,
    :func:`graspcore.families.path_of`) with the interval of thresholds ``1e-7 size`` they
    hold for: above the largest error of a leaf that met it, below the smallest error of a node
    that was split. Inside it the walk would end at the same leaves, so it is skipped: one
    lookup per span instead of one per node."""
    thr = 1e-7 * size
    out: list[list[Segment] | None] = [None] * len(segs)
    for k, s in enumerate(segs):
        kept = s.__dict__.get("_offset_leaves")
        got = kept.get(rho) if kept is not None else None
        if got is not None and got[0] <= thr < got[1]:
            out[k] = got[2]
    todo = [k for k, o in enumerate(out) if o is None]
    leaves: dict[int, list[tuple[float, Bezier]]] = {k: [] for k in todo}
    lo = dict.fromkeys(todo, -math.inf)  # the largest error of a leaf that met the threshold
    hi = dict.fromkeys(todo, math.inf)  # the smallest error of a node that was split
    frontier = [(k, 0, 0.0, 1.0) for k in todo]
    while frontier:
        nodes = _offset_nodes(segs, frontier, rho)
        deeper: list[tuple[int, int, float, float]] = []
        for (k, depth, t0, t1), (cand, err) in zip(frontier, nodes, strict=True):
            if err <= thr or depth >= 10:
                leaves[k].append((t0, cand))
                if depth < 10:
                    lo[k] = max(lo[k], err)
            else:
                hi[k] = min(hi[k], err)
                mid = 0.5 * (t0 + t1)
                deeper += [(k, depth + 1, t0, mid), (k, depth + 1, mid, t1)]
        frontier = deeper
    for k in todo:
        # in the order of t: the recursion's (left half first)
        got_k: list[Segment] = [cand for _, cand in sorted(leaves[k], key=lambda x: x[0])]
        out[k] = got_k
        with _BEZIER_OFFSETS_LOCK:  # the app's lanes offset on several threads
            kept = segs[k].__dict__.setdefault("_offset_leaves", {})
            kept[rho] = (lo[k], hi[k], got_k)
            while len(kept) > _LEAVES_KEPT:  # a radius slider's sweep: the latest radii only
                del kept[next(iter(kept))]
    return out  # type: ignore[return-value]


def _offset_nodes(
    segs: Sequence[Bezier], nodes: Sequence[tuple[int, int, float, float]], rho: float
) -> list[tuple[Bezier, float]]:
    """:func:`_offset_node` of the nodes ``(segment index, depth, t0, t1)``, the uncached ones
    computed together per degree and cached."""
    out: list[tuple[Bezier, float] | None] = [None] * len(nodes)
    keys = [(segs[k].control, rho, depth, t0, t1) for k, depth, t0, t1 in nodes]
    with _BEZIER_OFFSETS_LOCK:
        for i, key in enumerate(keys):
            got = _BEZIER_OFFSETS.get(key)
            if got is not None:
                _BEZIER_OFFSETS.move_to_end(key)
                out[i] = got
    missing = [i for i, o in enumerate(out) if o is None]
    by_degree: dict[int, list[int]] = {}
    for i in missing:
        by_degree.setdefault(segs[nodes[i][0]].degree, []).append(i)
    for idx in by_degree.values():
        power = np.stack([segs[nodes[i][0]].power for i in idx])
        t0 = np.array([nodes[i][2] for i in idx])
        t1 = np.array([nodes[i][3] for i in idx])
        for i, got in zip(idx, _hermite_offsets(power, t0, t1, rho), strict=True):
            got[0].__dict__["_span"] = (nodes[i][2], nodes[i][3])  # see _exact_offset_points
            out[i] = got
    with _BEZIER_OFFSETS_LOCK:
        for i in missing:
            _BEZIER_OFFSETS[keys[i]] = out[i]  # type: ignore[assignment]
        while len(_BEZIER_OFFSETS) > _BEZIER_OFFSETS_KEPT:
            _BEZIER_OFFSETS.popitem(last=False)
    return out  # type: ignore[return-value]


def _horner_rows(c: FloatArray, t: FloatArray) -> FloatArray:
    """:func:`_horner2` per row: points (k, r, 2) of polynomials ``c`` (k, q, 2) at ``t`` (k, r)."""
    acc = np.empty((t.shape[0], t.shape[1], 2))
    acc[:] = c[:, -1][:, None, :]
    tc = t[:, :, None]
    for j in range(c.shape[1] - 2, -1, -1):
        acc = acc * tc + c[:, j][:, None, :]
    return acc


def _hermite_offsets(power: FloatArray, t0: FloatArray, t1: FloatArray, rho: float) -> list[tuple[Bezier, float]]:
    """The Hermite pieces and errors of :func:`_offset_node` for k nodes of one degree:
    power-basis coefficients ``power`` (k, n + 1, 2) and intervals ``[t0, t1]`` (k,)."""
    ctrl, cpow, err = _hermite_arrays(power, t0, t1, rho)
    rows, errs = ctrl.tolist(), err.tolist()
    out = []
    for k, (row, e) in enumerate(zip(rows, errs, strict=True)):
        b = Bezier(tuple((float(x), float(y)) for x, y in row))
        b.__dict__["power"] = cpow[k]  # Bezier.power's sums, done for all at once
        out.append((b, e))
    return out


_ERROR_TS = np.linspace(0.0, 1.0, 17)[1:-1]  # the 15 interior points of the Hermite error test


def _hermite_arrays(
    power: FloatArray, t0: FloatArray, t1: FloatArray, rho: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`_hermite_arrays_numpy` compiled (:func:`graspcore._offset_c.hermite_frames` and
    ``hermite_pieces``, the same operations; numpy's own ``sp**3`` between them): the same floats."""
    from graspcore import _offset_c

    t = np.concatenate([[0.0, 1.0], _ERROR_TS])
    p, d, dd, sp = _offset_c.hermite_frames(
        np.ascontiguousarray(power, dtype=np.float64), np.ascontiguousarray(t0), np.ascontiguousarray(t1), t
    )
    sp3 = np.where(sp > 0, sp**3, 1.0)
    return _offset_c.hermite_pieces(p, d, dd, sp, sp3, float(rho), _ERROR_TS)


def _hermite_arrays_numpy(
    power: FloatArray, t0: FloatArray, t1: FloatArray, rho: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The Hermite cubics' control points (k, 4, 2), power bases (k, 4, 2) and largest distances
    (k,) from the offset at 15 interior points, in array passes (the reference of the compiled
    :func:`_hermite_arrays`; :func:`_offset_node`'s operations)."""
    n1 = power.shape[1]
    dpower = power[:, 1:] * np.arange(1, n1)[None, :, None]
    w = t1 - t0

    def off(t: FloatArray) -> tuple[FloatArray, FloatArray]:
        tt = t0[:, None] + w[:, None] * t[None, :]
        p = _horner_rows(power, tt)
        d = _horner_rows(dpower, tt) * w[:, None, None]
        sp = np.hypot(d[..., 0], d[..., 1])
        tan = d / np.where(sp > 0, sp, 1.0)[..., None]
        nrm = np.stack([tan[..., 1], -tan[..., 0]], axis=-1)
        if n1 < 3:
            dd = np.zeros(d.shape)
        else:
            e = np.arange(2, n1)
            dd = _horner_rows(power[:, 2:] * (e * (e - 1))[None, :, None], tt) * (w**2)[:, None, None]
        kappa = (d[..., 0] * dd[..., 1] - d[..., 1] * dd[..., 0]) / np.where(sp > 0, sp**3, 1.0)
        return p + rho * nrm, d * (1.0 + rho * kappa)[..., None]

    # the ends and the 15 interior points of the error test in one evaluation (elementwise:
    # the same floats as two)
    tt = _ERROR_TS
    pts, ders = off(np.concatenate([[0.0, 1.0], tt]))
    ends, want = pts[:, :2], pts[:, 2:]
    ctrl = np.stack([ends[:, 0], ends[:, 0] + ders[:, 0] / 3.0, ends[:, 1] - ders[:, 1] / 3.0, ends[:, 1]], axis=1)
    # the cubic's power basis as Bezier.power builds it (the same sums in the same order)
    cpow = np.zeros((ctrl.shape[0], 4, 2))
    for k in range(4):
        acc = np.zeros((ctrl.shape[0], 2))
        for i in range(k + 1):
            acc += (-1) ** (k - i) * math.comb(k, i) * ctrl[:, i]
        cpow[:, k] = math.comb(3, k) * acc
    diff = _horner_rows(cpow, np.broadcast_to(tt, (ctrl.shape[0], tt.size))) - want
    err = np.max(np.hypot(diff[..., 0], diff[..., 1]), axis=1)
    return ctrl, cpow, err


def _second(s: Bezier, t: FloatArray) -> FloatArray:
    c = s.power
    if c.shape[0] < 3:
        return np.zeros((t.size, 2))
    e = np.arange(2, c.shape[0])
    d2 = c[2:] * (e * (e - 1))[:, None]
    return _horner2(d2, t)


_ENDS = np.array([0.0, 1.0])  # a piece's two ends, for Bezier._end_tangents


def _horner2(c: FloatArray, t: FloatArray) -> FloatArray:
    """Points (n, 2) of the polynomial with power coefficients ``c`` (q, 2) at ``t`` (n,)."""
    acc = np.empty((t.size, 2))
    acc[:] = c[-1]
    tc = t[:, None]
    for k in range(c.shape[0] - 2, -1, -1):
        acc = acc * tc + c[k]
    return acc


# ===================================================================== dilation
# The ρ-offset is the outer boundary of part ⊕ disc. Its points are at distance exactly ρ from
# the part, with the nearest part point either inside a segment (the point is on that
# segment's offset) or a convex corner (on the arc of radius ρ about it). So the boundary lies
# on the union of these *candidate* curves; it is the union of the candidate pieces between
# their mutual crossings that are at distance >= ρ from the part, and of those the loop of
# largest area (the loops of bridged notches and cavities are holes of the dilation).
_DIST_TOL = 1e-9  # relative: an exact candidate piece this close to ρ from the part is kept
_APPROX_TOL = 3e-7  # the same for cubic Hermite offsets (within 1e-7 of the size of the offset)
_NODE_TOL = 1e-8  # relative: piece ends this close are one vertex of the loop


@dataclass(frozen=True, eq=False)
class OffsetPath:
    """The ρ-offset of a part and, per offset piece, where the disc touches the part.

    Attributes
    ----------
    path : the offset, the outer boundary of part ⊕ disc (closed, simple, CCW), ``m`` segments.
    part : the part's path.
    rho : the disc radius ρ (metres, > 0) the offset is of.
    source : (m,) int, the part's segment the disc touches along offset segment ``k``; for a
        corner arc, the segment that starts at the corner (``Corner.index``).
    at_corner : (m,) bool, offset segment ``k`` is an arc of radius ρ about a convex corner of
        the part (its centre, ``part.segments[source[k]].start``, is the contact point).
    wedged : (m,) bool, offset segment ``k`` starts at a concave corner of the offset where two
        of its candidate pieces cross: the disc is wedged there, touching the part at two
        points (the contacts of the end of segment ``k - 1`` and of the start of segment ``k``).
        Where the disc bridges a notch, a slot or a mouth, the two contacts are far apart.

    Notes
    -----
    A centre ``c`` on offset segment ``k`` touches the part at ``c - ρ n(c)``, ``n`` the
    offset's outward unit normal: exact on lines and arcs (on a corner arc it is the corner),
    within the Hermite tolerance (1e-7 of the size) on the offsets of polynomial pieces.
    """

    path: Path
    part: Path
    rho: float
    source: np.ndarray
    at_corner: np.ndarray
    wedged: np.ndarray

    def contact_points(self, k: ArrayLike, t: ArrayLike) -> FloatArray:
        """Contact points on the part (n, 2) of the disc centred at local parameter ``t`` (n,)
        of offset segment ``k`` (n,) (the same ``t`` as the piece table's row ``k``)."""
        kk = np.atleast_1d(np.asarray(k, dtype=np.intp))
        tt = np.broadcast_to(np.atleast_1d(np.asarray(t, dtype=np.float64)), kk.shape)
        out = np.empty((kk.size, 2))
        for i, (ki, ti) in enumerate(zip(kk.tolist(), tt.tolist(), strict=True)):
            seg = self.path.segments[ki]
            if self.at_corner[ki]:
                out[i] = self.part.segments[int(self.source[ki])].start
                continue
            tan = seg.tangent(ti)[0]
            out[i] = seg.point(ti)[0] - self.rho * _normal(tan)
        return out


def dilate(path: Path, rho: float) -> OffsetPath:
    """The ρ-offset of ``path`` with the disc's contacts (see :class:`OffsetPath`).

    In the degenerate case of a gap exactly 2ρ wide (the arcs over it touch: a cusp) the
    offset is that of ρ(1 + 1e-9), which ``OffsetPath.rho`` records.

    Raises
    ------
    ContourError
        If ρ is not a finite number > 0 or is more than 100 times the part's size.
    """
    rho = float(rho)
    if not (math.isfinite(rho) and rho > 0):
        raise ContourError(f"the finger radius must be a finite number > 0, got {rho!r}")
    size = path.size
    if rho > 100.0 * size:
        raise ContourError(f"the finger radius {rho:.6g} m is more than 100 times the part's size ({size:.6g} m)")
    try:
        return _dilate(path, rho, size)
    except ContourError as first:
        # a gap exactly 2ρ wide: the arcs over it touch, a cusp no path can have; a disc
        # larger by 1e-9 (then 1e-7) of ρ bridges it (recorded in ``rho``)
        for grow in (1e-9, 1e-7):
            try:
                return _dilate(path, rho * (1.0 + grow), size)
            except ContourError:
                continue
        raise first


def _dilate(path: Path, rho: float, size: float) -> OffsetPath:
    _prime_beziers(path.segments)  # a dragged B-spline's path is new Béziers every time
    cands = _candidates(path, rho, size)
    params: list[list[float]] = [[0.0, 1.0] for _ in cands]
    for i, j, ti, tj in _crossings([c.seg for c in cands], size):
        params[i].append(ti)
        params[j].append(tj)
    for i, ti, tj in _self_crossings(cands):
        params[i] += [ti, tj]
    # split every candidate at its crossings; keep the pieces ρ from the part
    pieces: list[_Piece] = []
    for ci, (c, ts) in enumerate(zip(cands, params, strict=True)):
        cuts = _unique_params(ts)
        for a, b in itertools.pairwise(cuts):
            seg = c.seg if (a == 0.0 and b == 1.0) else _sub(c.seg, a, b)
            pieces.append(_Piece(ci, a, b, seg))
    if not pieces:
        raise ContourError("internal: the offset has no pieces")
    mids = _midpoints([p.seg for p in pieces])
    tol = np.array([(_APPROX_TOL if cands[p.cand].approx else _DIST_TOL) * size for p in pieces])
    near = _nearer_than(path, mids, rho - tol, size)
    _recheck_near_misses(path, rho, size, cands, pieces, mids, near)
    kept = [p for p, n in zip(pieces, near.tolist(), strict=True) if not n]
    _prime_beziers([p.seg for p in kept])  # the loop search reads their areas and end tangents
    loop = _outer_loop(kept, size)
    loop = _merge_runs(loop, cands)
    # start where the candidates start (the corner arc or the offset of segment 0)
    first = min(range(len(loop)), key=lambda i: (loop[i].cand, loop[i].t0))
    loop = loop[first:] + loop[:first]
    loop = [p for p in loop if p.seg.length > 1e-11 * size]
    segs = [p.seg for p in loop]
    try:
        out = Path._from_offset(segs, join_tol=1e-7)
    except ContourError as exc:
        raise ContourError(f"internal: the offset outline with finger radius {rho:.6g} m is not valid ({exc})") from exc
    if len(out.segments) != len(loop) or out.input_was_clockwise:
        raise ContourError(f"internal: the offset outline with finger radius {rho:.6g} m lost a segment")
    n = len(loop)
    wedged = np.zeros(n, dtype=bool)
    for k in range(n):
        prev, cur = loop[k - 1], loop[k]
        if prev.cand != cur.cand and (prev.t1 < 1.0 or cur.t0 > 0.0):
            wedged[k] = True
    return OffsetPath(
        path=out,
        part=path,
        rho=rho,
        source=np.array([cands[p.cand].source for p in loop], dtype=np.intp),
        at_corner=np.array([cands[p.cand].corner for p in loop], dtype=bool),
        wedged=wedged,
    )


def _self_crossings(cands: Sequence[_Candidate]) -> list[tuple[int, float, float]]:
    """The loops ``(i, s, t)``, ``0 < s < t < 1``, of the Hermite cubics among the candidates
    (``b(s) = b(t)``): a swallowtail of the offset smaller than one Hermite piece, where the
    part's curvature dips below -1/ρ inside a span, is such a loop (the crossing search pairs
    distinct pieces only).

    With ``b(t) = a t³ + b t² + c t + d``, ``(b(s) - b(t)) / (s - t) = a (σ² - π) + b σ + c = 0``
    for ``σ = s + t`` and ``π = s t``: the cross product with ``a`` gives
    ``σ = -(a × c) / (a × b)``, the dot product ``π = σ² + (b σ + c)·a / |a|²``; ``s`` and ``t``
    are the roots of ``x² - σ x + π``. A cubic has at most one loop."""
    idx: list[int] = []
    cubics: list[FloatArray] = []
    for k, c in enumerate(cands):
        if c.approx and isinstance(c.seg, Bezier) and c.seg.degree == 3:
            idx.append(k)
            cubics.append(c.seg.power)
    if not idx:
        return []
    pw = np.stack(cubics)  # (k, 4, 2): d, c, b, a
    c1, b2, a3 = pw[:, 1], pw[:, 2], pw[:, 3]

    def cross(u: FloatArray, v: FloatArray) -> FloatArray:
        return u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]

    ab, ac, aa = cross(a3, b2), cross(a3, c1), np.einsum("ij,ij->i", a3, a3)
    with np.errstate(divide="ignore", invalid="ignore"):
        sig = -ac / ab
        pi = sig * sig + np.einsum("ij,ij->i", b2 * sig[:, None] + c1, a3) / aa
        disc = sig * sig - 4.0 * pi
        root = np.sqrt(disc)
        lo, hi = 0.5 * (sig - root), 0.5 * (sig + root)
    ok = np.isfinite(lo) & np.isfinite(hi) & (disc > 0) & (lo > 1e-12) & (hi < 1.0 - 1e-12)
    return [(idx[k], float(lo[k]), float(hi[k])) for k in np.flatnonzero(ok).tolist()]


def _recheck_near_misses(
    path: Path,
    rho: float,
    size: float,
    cands: Sequence[_Candidate],
    pieces: Sequence[_Piece],
    mids: FloatArray,
    near: np.ndarray,
) -> None:
    """Decide again, on the exact offset, the Hermite pieces the loose test kept but that are
    nearer the part than ρ by more than the exact tolerance (``near`` (n,) updated in place).

    A Hermite piece's midpoint is within 1e-7 of the size of the offset, so the test of
    :func:`_dilate` allows it 3e-7: a piece that far inside the dilation is kept. Where the
    part's concave bend is just sharper than the disc (κ slightly below -1/ρ) the offset has a
    swallowtail only ~1e-8 of the size deep; its inner branches pass that test and the loop
    search, keeping them, leaves the swallowtail in the outline (it crosses itself). So the
    pieces in that band are judged at the exact offset point ``r(t) + ρ n(t)`` of the part's
    parameter of their midpoint, to the exact tolerance: a piece on the outline is then at ρ
    to round-off, one inside the swallowtail is not. Only pieces cut at a crossing are judged
    again (the inner branch meets the outline where the outer branches cross; the uncut pieces
    are most of a drag's, and judging them too was a quarter of its offset's CPU time). Other
    pieces are not touched, so the
    outlines without such a near miss are unchanged bit for bit."""
    # only pieces cut at a crossing: a swallowtail's inner branch ends where its outer ones cross
    cut = np.array([cands[p.cand].approx and (p.t0 > 0.0 or p.t1 < 1.0) for p in pieces], dtype=bool)
    idx = np.nonzero(cut & ~near)[0]
    if idx.size == 0:
        return
    strict = _nearer_than(path, mids[idx], np.full(idx.size, rho - _DIST_TOL * size), size)
    idx = idx[strict]
    if idx.size == 0:
        return
    exact = _exact_offset_points(path, rho, cands, [pieces[i] for i in idx.tolist()])
    near[idx] = _nearer_than(path, exact, np.full(idx.size, rho - _DIST_TOL * size), size)


def _exact_offset_points(path: Path, rho: float, cands: Sequence[_Candidate], pieces: Sequence[_Piece]) -> FloatArray:
    """The exact offset points ``r(t) + ρ n(t)`` (n, 2) of the pieces' midpoints: a Hermite
    candidate offsets the part's segment ``source`` on its span ``[t0, t1]`` (its ``_span``)
    with matched parameters at the ends, so the piece's middle ``u`` maps to
    ``t0 + (t1 - t0) u``."""
    out = np.empty((len(pieces), 2))
    for k, p in enumerate(pieces):
        c = cands[p.cand]
        s = path.segments[c.source]
        t0, t1 = c.seg.__dict__["_span"]
        t = np.array([t0 + (t1 - t0) * 0.5 * (p.t0 + p.t1)])
        tan = s.tangent(t)[0]
        out[k] = s.point(t)[0] + rho * _normal(tan)
    return out


@dataclass(frozen=True)
class _Candidate:
    seg: Segment
    source: int  # the part's segment (for a corner arc: the segment starting at the corner)
    corner: bool  # an arc of radius ρ about a convex corner
    approx: bool  # a cubic Hermite offset of a polynomial piece


@dataclass(frozen=True)
class _Piece:
    cand: int
    t0: float
    t1: float
    seg: Segment


def _candidates(path: Path, rho: float, size: float) -> list[_Candidate]:
    """Every piece's offset (a concave arc of radius <= ρ has none: its offset points are
    nearer other points of the arc) and an arc of radius ρ about every convex corner."""
    corners = {c.index: c for c in path.corners}
    out: list[_Candidate] = []
    # the polynomial pieces' offsets all at once (one subdivision walk, array passes)
    beziers = iter(_offset_beziers([s for s in path.segments if isinstance(s, Bezier)], rho, size))
    for i, s in enumerate(path.segments):
        c = corners.get(i)
        if c is not None and c.convex:
            th0 = math.atan2(c.normal_in[1], c.normal_in[0])
            out.append(_Candidate(Arc(_pt(c.point), rho, th0, c.turn), i, True, False))
        for o in next(beziers) if isinstance(s, Bezier) else _offset_segment(s, rho, size):
            out.append(_Candidate(o, i, False, isinstance(s, Bezier)))
    return out


def _unique_params(ts: list[float]) -> list[float]:
    if len(ts) == 2:
        return [0.0, 1.0]  # no crossing: what the sort below makes of [0, 1]
    arr = np.sort(np.clip(np.array(ts), 0.0, 1.0))
    keep = [0.0]
    for t in arr[1:]:
        if t - keep[-1] > 1e-12:
            keep.append(float(t))
    if keep[-1] < 1.0:
        if 1.0 - keep[-1] <= 1e-12 and len(keep) > 1:
            keep[-1] = 1.0
        else:
            keep.append(1.0)
    return keep


# ----------------------------------------------------------------- crossings
def _bbox(s: Segment) -> FloatArray:
    if isinstance(s, Line):
        p = np.array([s.p0, s.p1])
    elif isinstance(s, Arc):
        # the ends and the circle's extreme points that the sweep passes
        lo, hi = min(s.theta0, s.theta0 + s.dtheta), max(s.theta0, s.theta0 + s.dtheta)
        angs = [lo, hi] + [
            k * math.pi / 2 for k in range(math.ceil(lo / (math.pi / 2)), math.floor(hi / (math.pi / 2)) + 1)
        ]
        cx, cy = s.center
        p = np.array([[cx + s.radius * math.cos(a), cy + s.radius * math.sin(a)] for a in angs])
    else:
        p = np.array(s.control)
    return np.concatenate([p.min(axis=0), p.max(axis=0)])


def _crossings(segs: Sequence[Segment], size: float) -> list[tuple[int, int, float, float]]:
    """Every crossing (i, j, t_i, t_j), i < j, of the segments, at interior parameters of at
    least one of them (shared end points are not crossings)."""
    from graspcore import _offset_c

    table = _segment_table(segs)
    boxes = _boxes(segs, table)
    pad = 1e-9 * size
    lo, hi = boxes[:, :2] - pad, boxes[:, 2:] + pad
    # the pairs of overlapping boxes by a sweep (those of the n² table, in its order)
    pairs = _offset_c.overlapping_pairs(np.ascontiguousarray(lo), np.ascontiguousarray(hi))
    ii, jj = pairs[:, 0], pairs[:, 1]
    # the pairs with a polynomial piece in one compiled pass (_offset_c.curve_crossings, the
    # arithmetic of _curve_crossings), the closed forms of lines and arcs here
    curved = np.array([isinstance(s, Bezier) for s in segs], dtype=bool)
    either = curved[ii] | curved[jj]
    found: list[tuple[int, int, float, float]] = []
    for i, j in zip(ii[~either].tolist(), jj[~either].tolist(), strict=True):
        found += [(i, j, ta, tb) for ta, tb in _pair_crossings(segs[i], segs[j], size)]
    if either.any():
        pairs = np.ascontiguousarray(pairs[either])
        k, ta, tb = _offset_c.curve_crossings(table, pairs, float(size))
        found += list(zip(pairs[k, 0].tolist(), pairs[k, 1].tolist(), ta.tolist(), tb.tolist(), strict=True))
    out = []
    for i, j, ta, tb in found:
        end_a = ta <= 1e-12 or ta >= 1 - 1e-12
        end_b = tb <= 1e-12 or tb >= 1 - 1e-12
        if not (end_a and end_b):
            out.append((i, j, ta, tb))
    return out


def _prime_beziers(segs: Sequence[Segment]) -> None:
    """Fill the cached properties of the Béziers among ``segs`` that :meth:`Path.from_segments`
    reads (``power``, ``_dpower``, ``length``, ``_end_tangents``, ``_area_term``), those of one
    degree in a few array passes instead of a dozen per piece: the same operations in the same
    order as the properties (the same floats, bit for bit). A piece with a vanishing end
    derivative is left to :meth:`Bezier.tangent`'s fallback."""
    from graspcore.pieces import gauss_legendre

    by_degree: dict[int, list[Bezier]] = {}
    for s in segs:
        if isinstance(s, Bezier) and not ("length" in s.__dict__ and "_end_tangents" in s.__dict__):
            by_degree.setdefault(len(s.control), []).append(s)
    if not by_degree:
        return
    nodes, weights = gauss_legendre(24)
    sub = 8
    tq = ((np.arange(sub)[:, None] + 0.5 * (nodes[None, :] + 1.0)) / sub).ravel()
    for q, group in by_degree.items():
        n = q - 1
        p = np.array([b.control for b in group], dtype=np.float64)  # (B, q, 2)
        power = np.zeros((len(group), q, 2))
        for k in range(q):
            acc = np.zeros((len(group), 2))
            for i in range(k + 1):
                acc += (-1) ** (k - i) * math.comb(k, i) * p[:, i]
            power[:, k] = math.comb(n, k) * acc
        dpower = power[:, 1:] * np.arange(1, q)[None, :, None]

        def horner(c: FloatArray, t: FloatArray) -> FloatArray:  # _horner2 per piece
            acc = np.empty((c.shape[0], t.size, 2))
            acc[:] = c[:, -1][:, None, :]
            for k in range(c.shape[1] - 2, -1, -1):
                acc = acc * t[None, :, None] + c[:, k][:, None, :]
            return acc

        d = horner(dpower, tq)
        speed = np.hypot(d[..., 0], d[..., 1]).reshape(len(group), sub, nodes.size)
        sums = np.sum(weights * speed, axis=2)  # (B, sub): each the sum of one sub-interval
        length = np.zeros(len(group))
        for j in range(sub):
            length += sums[:, j] * 0.5 / sub
        regular, tan = _batch_end_tangents(dpower, p)
        i_ = np.arange(q)[:, None]
        j_ = np.arange(n)[None, :]
        w = 1.0 / (i_ + j_ + 1.0)
        cross = power[:, :, 0][:, :, None] * dpower[:, :, 1][:, None, :] - (
            power[:, :, 1][:, :, None] * dpower[:, :, 0][:, None, :]
        )
        area = 0.5 * np.sum(w[None] * cross, axis=(1, 2))
        for k, b in enumerate(group):
            memo = b.__dict__
            memo["power"] = power[k]
            memo["_dpower"] = dpower[k]
            memo["length"] = float(length[k])
            memo["_area_term"] = float(area[k])
        _keep_end_tangents(group, regular, tan)


def _batch_end_tangents(dpower: FloatArray, control: FloatArray) -> tuple[np.ndarray, FloatArray]:
    """:meth:`Bezier.tangent` at t = 0 and 1 of B pieces of one degree at once, the same
    operations elementwise (the same floats): ``dpower`` (B, q - 1, 2) the derivatives' power
    coefficients, ``control`` (B, q, 2) the control points. Returns (B,) bool, the pieces whose
    end derivatives do not vanish (the others need the method's fallback), and the tangents
    (B, 2, 2), ``[:, 0]`` at t = 0."""
    ends = np.empty((dpower.shape[0], 2, 2))  # _horner2 at t = (0, 1), per piece
    ends[:] = dpower[:, -1][:, None, :]
    for k in range(dpower.shape[1] - 2, -1, -1):
        ends = ends * _ENDS[None, :, None] + dpower[:, k][:, None, :]
    sp = np.hypot(ends[..., 0], ends[..., 1])
    scale = np.maximum(np.max(np.abs(control), axis=(1, 2)), 1e-300)
    regular = np.all(sp > 1e-14 * scale[:, None], axis=1)
    return regular, ends / np.where(sp > 0, sp, 1.0)[..., None]


def _keep_end_tangents(group: Sequence[Bezier], regular: np.ndarray, tan: FloatArray) -> None:
    """Store :func:`_batch_end_tangents`' tangents as the regular pieces' ``_end_tangents``."""
    for b, ok, t in zip(group, regular.tolist(), tan.tolist(), strict=True):
        if ok:
            b.__dict__["_end_tangents"] = (tuple(t[0]), tuple(t[1]))


def _prime_end_tangents(segs: Sequence[Segment]) -> None:
    """Fill ``_end_tangents`` of the Béziers among ``segs`` without it, a degree at a time
    (:func:`_batch_end_tangents`, the same floats as the property): the corner scan of an
    offset rebuilt from its table (the analysis process) meets ~60 new Béziers a drag shape."""
    by_degree: dict[int, list[Bezier]] = {}
    for s in segs:
        if type(s) is Bezier and "_end_tangents" not in s.__dict__:
            by_degree.setdefault(len(s.control), []).append(s)
    for q, group in by_degree.items():
        if q < 2:
            continue
        power = np.array([b.power for b in group])  # (B, q, 2)
        dpower = power[:, 1:] * np.arange(1, q)[None, :, None]
        regular, tan = _batch_end_tangents(dpower, np.array([b.control for b in group], dtype=np.float64))
        _keep_end_tangents(group, regular, tan)


def _boxes(segs: Sequence[Segment], table: FloatArray) -> FloatArray:
    """:func:`_bbox` of every segment (n, 4): lines' from the table's coordinates at once,
    Béziers' from their control points a degree at a time (the min and max of the ends or the
    control points), arcs' one by one."""
    out = np.empty((len(segs), 4))
    kind = table[:, 0]
    line = kind == 0.0
    x, y = table[line][:, [1, 3]], table[line][:, [2, 4]]
    out[line] = np.column_stack([x.min(axis=1), y.min(axis=1), x.max(axis=1), y.max(axis=1)])
    for k in np.flatnonzero(kind == 1.0).tolist():
        out[k] = _bbox(segs[k])
    _, _, curves = _by_kind(segs)
    for idx in curves.values():  # a Bézier's box is its control points': one degree at once
        p = np.array([segs[k].control for k in idx], dtype=np.float64)  # type: ignore[union-attr]
        out[idx, :2], out[idx, 2:] = p.min(axis=1), p.max(axis=1)
    return out


def _segment_table(segs: Sequence[Segment]) -> FloatArray:
    """The segments as rows (n, 16) for :mod:`graspcore._offset_c`: column 0 the kind (0 line,
    1 arc, 2 polynomial); a line's x0, y0, x1, y1; an arc's cx, cy, r, θ0, Δθ; a polynomial's
    number q of power-basis coefficients, then x's in columns 2..7 and y's in 8..13."""
    tab = np.zeros((len(segs), 16))
    lines, arcs, curves = _by_kind(segs)
    if lines:
        tab[lines, 1:5] = [(*s.p0, *s.p1) for s in (segs[k] for k in lines)]  # type: ignore[union-attr]
    for k in arcs:
        a = segs[k]
        tab[k, :6] = (1.0, a.center[0], a.center[1], a.radius, a.theta0, a.dtheta)  # type: ignore[union-attr]
    for q, idx in curves.items():  # the power bases of one degree at once (the same floats)
        c = np.stack([segs[k].power for k in idx])  # type: ignore[union-attr]
        tab[idx, 0], tab[idx, 1] = 2.0, q
        tab[idx, 2 : 2 + q] = c[:, :, 0]
        tab[idx, 8 : 8 + q] = c[:, :, 1]
    return tab


def _by_kind(segs: Sequence[Segment]) -> tuple[list[int], list[int], dict[int, list[int]]]:
    """The indices of the lines, of the arcs and, per number of control points, of the Béziers."""
    lines: list[int] = []
    arcs: list[int] = []
    curves: dict[int, list[int]] = {}
    for k, s in enumerate(segs):
        t = type(s)
        if t is Line:
            lines.append(k)
        elif t is Arc:
            arcs.append(k)
        else:
            curves.setdefault(len(s.control), []).append(k)  # type: ignore[union-attr]
    return lines, arcs, curves


def _samples(segs: Sequence[Segment], per_turn: int) -> list[FloatArray]:
    """``s.sample(per_turn)`` of every segment, the Béziers' 32 points a degree at a time
    (:func:`_horner2`'s operations at ``arange(32) / 32``: the same floats)."""
    out: list[FloatArray] = [s.sample(per_turn) if type(s) is not Bezier else np.empty(0) for s in segs]
    _, _, curves = _by_kind(segs)
    t = (np.arange(32) / 32)[None, :, None]
    for idx in curves.values():
        c = np.stack([segs[k].power for k in idx])  # type: ignore[union-attr]
        acc = np.empty((len(idx), 32, 2))
        acc[:] = c[:, -1][:, None, :]
        for j in range(c.shape[1] - 2, -1, -1):
            acc = acc * t + c[:, j][:, None, :]
        for i, k in enumerate(idx):
            out[k] = acc[i]
    return out


def _midpoints(segs: Sequence[Segment]) -> FloatArray:
    """``s.point(0.5)`` of every segment (n, 2): lines' and Béziers' a kind (and degree) at a
    time, in the operations of :meth:`Line.point` and :func:`_horner2` (the same floats), arcs
    one by one."""
    out = np.empty((len(segs), 2))
    lines, arcs, curves = _by_kind(segs)
    if lines:
        ends = np.array([(*s.p0, *s.p1) for s in (segs[k] for k in lines)])  # type: ignore[union-attr]
        out[lines] = ends[:, :2] * (1.0 - 0.5) + ends[:, 2:] * 0.5
    for k in arcs:
        out[k] = segs[k].point(0.5)[0]
    for idx in curves.values():
        c = np.stack([segs[k].power for k in idx])  # type: ignore[union-attr]
        acc = c[:, -1].copy()
        for j in range(c.shape[1] - 2, -1, -1):
            acc = acc * 0.5 + c[:, j]
        out[idx] = acc
    return out


def _pair_crossings(a: Segment, b: Segment, size: float) -> list[tuple[float, float]]:
    """Parameters of the points shared by two segments (closed form for lines and arcs)."""
    if isinstance(a, Line) and isinstance(b, Line):
        return _line_line(a, b)
    if isinstance(a, Line) and isinstance(b, Arc):
        return _line_arc(a, b)
    if isinstance(a, Arc) and isinstance(b, Line):
        return [(ta, tb) for tb, ta in _line_arc(b, a)]
    if isinstance(a, Arc) and isinstance(b, Arc):
        return _arc_arc(a, b, size)
    return _curve_crossings(a, b, size)


def _in01(t: float) -> bool:
    return -1e-10 <= t <= 1 + 1e-10


def _line_line(a: Line, b: Line) -> list[tuple[float, float]]:
    d1, d2 = a.end - a.start, b.end - b.start
    den = _cross2(d1, d2)
    if abs(den) <= 1e-14 * math.hypot(*d1) * math.hypot(*d2):
        return []  # parallel (collinear overlaps join at shared ends or are dropped as inside)
    w = b.start - a.start
    ta, tb = _cross2(w, d2) / den, _cross2(w, d1) / den
    return [(min(max(ta, 0.0), 1.0), min(max(tb, 0.0), 1.0))] if _in01(ta) and _in01(tb) else []


def _arc_param(arc: Arc, p: FloatArray) -> float | None:
    """The local parameter of point ``p`` (on the arc's circle) if it lies on the arc."""
    ang = math.atan2(p[1] - arc.center[1], p[0] - arc.center[0])
    rel = (ang - arc.theta0) * (1.0 if arc.dtheta > 0 else -1.0)
    rel = math.fmod(rel, 2 * math.pi)
    if rel < 0:
        rel += 2 * math.pi
    sweep = abs(arc.dtheta)
    eps = 1e-10 * max(sweep, 1e-300)
    if rel <= sweep + eps:
        return min(rel / sweep, 1.0)
    if rel >= 2 * math.pi - eps:
        return 0.0
    return None


def _line_arc(a: Line, b: Arc) -> list[tuple[float, float]]:
    d = a.end - a.start
    f = a.start - np.array(b.center)
    qa, qb, qc = float(d @ d), 2.0 * float(f @ d), float(f @ f) - b.radius * b.radius
    disc = qb * qb - 4 * qa * qc
    if disc < 0:
        # a tangent within round-off still touches
        if disc < -1e-12 * qb * qb:
            return []
        disc = 0.0
    sq = math.sqrt(disc)
    # the numerically stable roots
    q = -0.5 * (qb + math.copysign(sq, qb)) if qb != 0 else -0.5 * sq
    roots = [q / qa, qc / q] if q != 0 else [0.0]
    out = []
    for t in roots:
        if not _in01(t):
            continue
        t = min(max(t, 0.0), 1.0)
        s = _arc_param(b, a.start + t * d)
        if s is not None:
            out.append((t, s))
    return out


def _arc_arc(a: Arc, b: Arc, size: float) -> list[tuple[float, float]]:
    ca, cb = np.array(a.center), np.array(b.center)
    d = cb - ca
    dist = math.hypot(*d)
    ra, rb = a.radius, b.radius
    if dist <= 1e-14 * size:
        return []  # concentric: no crossing (coincident arcs meet at shared ends)
    if dist > ra + rb + 1e-13 * size or dist < abs(ra - rb) - 1e-13 * size:
        return []
    x = (dist * dist + ra * ra - rb * rb) / (2 * dist)
    h2 = ra * ra - x * x
    h = math.sqrt(max(h2, 0.0))
    e = d / dist
    perp = np.array([-e[1], e[0]])
    base = ca + x * e
    pts = [base + h * perp, base - h * perp] if h > 0 else [base]
    out = []
    for p in pts:
        sa, sb = _arc_param(a, p), _arc_param(b, p)
        if sa is not None and sb is not None:
            out.append((sa, sb))
    return out


def _curve_crossings(a: Segment, b: Segment, size: float) -> list[tuple[float, float]]:
    """Crossings involving a polynomial piece: polylines of 32 chords, then Newton (the chord
    pairs at an end the two share are skipped: a smooth join, not a crossing)."""
    k = 32
    grid = np.linspace(0.0, 1.0, k + 1)
    pa, pb = a.point(grid), b.point(grid)
    d1 = (pa[1:] - pa[:-1])[:, None, :]
    d2 = (pb[1:] - pb[:-1])[None, :, :]
    w = pb[:-1][None, :, :] - pa[:-1][:, None, :]
    den = d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        s1 = (w[..., 0] * d2[..., 1] - w[..., 1] * d2[..., 0]) / den
        s2 = (w[..., 0] * d1[..., 1] - w[..., 1] * d1[..., 0]) / den
    m = 1e-6
    hit = (den != 0) & (s1 >= -m) & (s1 <= 1 + m) & (s2 >= -m) & (s2 <= 1 + m)
    near = 1e-9 * size
    for ia, ib in ((0, 0), (0, k), (k, 0), (k, k)):
        if float(np.hypot(*(pa[ia] - pb[ib]))) <= near:
            hit[min(ia, k - 1), min(ib, k - 1)] = False
    ea, eb = _evaluator(a), _evaluator(b)
    out: list[tuple[float, float]] = []
    for i, j in zip(*np.nonzero(hit), strict=True):
        ta, tb = (i + float(s1[i, j])) / k, (j + float(s2[i, j])) / k
        if any(abs(ta - u) < 1.5 / k and abs(tb - v) < 1.5 / k for u, v in out):
            continue  # the neighbouring chord pair of a crossing found already
        for _ in range(30):  # Newton on a(ta) - b(tb) = 0
            xa, ya, dxa, dya = ea(ta)
            xb, yb, dxb, dyb = eb(tb)
            fx, fy = xa - xb, ya - yb
            det = -dxa * dyb + dxb * dya
            if det == 0:
                break
            sa = (-fx * -dyb - -dxb * -fy) / det
            sb = (dxa * -fy - dya * -fx) / det
            ta, tb = ta + sa, tb + sb
            if max(abs(sa), abs(sb)) < 1e-15 or not (-0.5 < ta < 1.5 and -0.5 < tb < 1.5):
                break
        if not (_in01(ta) and _in01(tb)):
            continue
        ta, tb = min(max(ta, 0.0), 1.0), min(max(tb, 0.0), 1.0)
        xa, ya, _, _ = ea(ta)
        xb, yb, _, _ = eb(tb)
        if math.hypot(xa - xb, ya - yb) > 1e-10 * size:
            continue
        if any(abs(ta - u) < 1e-9 and abs(tb - v) < 1e-9 for u, v in out):
            continue
        out.append((ta, tb))
    return out


def _evaluator(s: Segment) -> Callable[[float], tuple[float, float, float, float]]:
    """``t -> (x, y, dx/dt, dy/dt)`` of a segment in plain floats (Newton's inner loop)."""
    if isinstance(s, Line):
        (x0, y0), (x1, y1) = s.p0, s.p1
        return lambda t: (x0 + t * (x1 - x0), y0 + t * (y1 - y0), x1 - x0, y1 - y0)
    if isinstance(s, Arc):
        (cx, cy), r, th0, dth = s.center, s.radius, s.theta0, s.dtheta

        def arc(t: float) -> tuple[float, float, float, float]:
            c, sn = math.cos(th0 + t * dth), math.sin(th0 + t * dth)
            return cx + r * c, cy + r * sn, -r * dth * sn, r * dth * c

        return arc
    cx_ = [float(v) for v in s.power[:, 0]]
    cy_ = [float(v) for v in s.power[:, 1]]
    n = len(cx_)

    def poly(t: float) -> tuple[float, float, float, float]:
        x, y, dx, dy = cx_[-1], cy_[-1], 0.0, 0.0
        for q in range(n - 2, -1, -1):
            dx, dy = dx * t + x, dy * t + y
            x, y = x * t + cx_[q], y * t + cy_[q]
        return x, y, dx, dy

    return poly


# ----------------------------------------------------------------- distance to the part
def _nearer_than(path: Path, q: FloatArray, limit: FloatArray, size: float) -> np.ndarray:
    """Whether each point ``q`` (n, 2) is nearer the path than ``limit`` (n,): the decisions
    of ``_distance_to(path, q) < limit``, compiled (:func:`graspcore._offset_c.nearer_than`),
    each point's scan skipping the segments whose bounding box (padded by 1e-9 of the size,
    far above round-off) is at least its limit away and stopping at the first nearer one."""
    from graspcore import _offset_c

    segs = path.segments
    table = _segment_table(segs)
    boxes = _boxes(segs, table)
    pad = 1e-9 * size
    boxes[:, :2] -= pad
    boxes[:, 2:] += pad
    return _offset_c.nearer_than(table, boxes, np.ascontiguousarray(q, dtype=np.float64), np.ascontiguousarray(limit))


def _distance_to(path: Path, q: FloatArray) -> FloatArray:
    """Distance (n,) from points ``q`` (n, 2) to the path (exact for lines and arcs; Newton
    from the nearest of 64 samples on polynomial pieces)."""
    best = np.full(q.shape[0], np.inf)
    lines = [s for s in path.segments if isinstance(s, Line)]
    arcs = [s for s in path.segments if isinstance(s, Arc)]
    curves = [s for s in path.segments if isinstance(s, Bezier)]
    chunk = max(1, 2_000_000 // max(len(lines) + len(arcs), 1))
    for lo in range(0, q.shape[0], chunk):
        qq = q[lo : lo + chunk]
        d = np.full(qq.shape[0], np.inf)
        if lines:
            p0 = np.array([s.p0 for s in lines])
            dv = np.array([s.p1 for s in lines]) - p0
            w = qq[:, None, :] - p0[None, :, :]
            t = np.clip(np.einsum("nlk,lk->nl", w, dv) / np.einsum("lk,lk->l", dv, dv), 0.0, 1.0)
            r = w - t[..., None] * dv[None, :, :]
            d = np.minimum(d, np.min(np.hypot(r[..., 0], r[..., 1]), axis=1))
        if arcs:
            c = np.array([s.center for s in arcs])
            rad = np.array([s.radius for s in arcs])
            th0 = np.array([s.theta0 for s in arcs])
            dth = np.array([s.dtheta for s in arcs])
            w = qq[:, None, :] - c[None, :, :]
            rr = np.hypot(w[..., 0], w[..., 1])
            ang = np.arctan2(w[..., 1], w[..., 0])
            rel = np.mod((ang - th0) * np.sign(dth), 2 * math.pi)
            inside = rel <= np.abs(dth)
            ends = [c + rad[:, None] * np.column_stack([np.cos(a), np.sin(a)]) for a in (th0, th0 + dth)]
            de = np.minimum(*(np.hypot(*(qq[:, None, :] - e[None, :, :]).transpose(2, 0, 1)) for e in ends))
            d = np.minimum(d, np.min(np.where(inside, np.abs(rr - rad), de), axis=1))
        best[lo : lo + chunk] = d
    # the polynomial pieces of one degree together (chunks of about 4M samples): the same
    # nearest sample and Newton steps, per piece and point, as one piece at a time
    by_degree: dict[int, list[Bezier]] = {}
    for s in curves:
        by_degree.setdefault(s.power.shape[0], []).append(s)
    for group in by_degree.values():
        per = max(1, 4_000_000 // max(65 * q.shape[0], 1))
        for lo in range(0, len(group), per):
            best = np.minimum(best, _distance_to_curves(group[lo : lo + per], q))
    return best


def _distance_to_curves(curves: list[Bezier], q: FloatArray) -> FloatArray:
    """Least distance (n,) from points ``q`` (n, 2) to polynomial pieces of one degree: from the
    nearest of 65 samples of each piece, 12 Newton steps on (r(t) - q) . r'(t) = 0."""
    c = np.stack([s.power for s in curves])  # (C, k, 2)
    k = c.shape[1]
    d1c = c[:, 1:] * np.arange(1, k)[None, :, None]
    e = np.arange(2, k)
    d2c = c[:, 2:] * (e * (e - 1))[None, :, None]

    def horner(cc: FloatArray, t: FloatArray) -> FloatArray:
        # t (C, m) -> (C, m, 2), the operations of Bezier.point for each piece
        acc = np.empty((*t.shape, 2))
        acc[:] = cc[:, None, -1]
        tt = t[:, :, None]
        for j in range(cc.shape[1] - 2, -1, -1):
            acc = acc * tt + cc[:, None, j]
        return acc

    grid = np.linspace(0.0, 1.0, 65)
    pts = horner(c, np.broadcast_to(grid, (c.shape[0], grid.size)))  # (C, 65, 2)
    dd = np.hypot(q[None, :, None, 0] - pts[:, None, :, 0], q[None, :, None, 1] - pts[:, None, :, 1])  # (C, n, 65)
    t = grid[np.argmin(dd, axis=2)]  # (C, n)
    qq = q[None, :, :]
    for _ in range(12):  # Newton on (r(t) - q) . r'(t) = 0
        r = horner(c, t) - qq
        d1 = horner(d1c, t) if d1c.shape[1] else np.zeros_like(r)
        d2 = horner(d2c, t) if d2c.shape[1] else np.zeros_like(r)
        g = r[..., 0] * d1[..., 0] + r[..., 1] * d1[..., 1]
        h = (d1[..., 0] * d1[..., 0] + d1[..., 1] * d1[..., 1]) + (r[..., 0] * d2[..., 0] + r[..., 1] * d2[..., 1])
        step = np.where(h > 0, -g / np.where(h > 0, h, 1.0), 0.0)
        t = np.clip(t + step, 0.0, 1.0)
    rn = horner(c, t) - qq
    dn = np.hypot(rn[..., 0], rn[..., 1])
    return np.min(np.minimum(dn, np.min(dd, axis=2)), axis=0)


# ----------------------------------------------------------------- loops
def _outer_loop(pieces: list[_Piece], size: float) -> list[_Piece]:
    """The closed chain of largest (positive) area among the pieces; at a vertex with several
    ways on, the rightmost turn (the boundary of the union, with the region on its left)."""
    if not pieces:
        raise ContourError("internal: no offset piece is at the finger radius from the part")
    ends = np.array([_start_xy(p.seg) + _end_xy(p.seg) for p in pieces], dtype=np.float64).reshape(-1, 2)
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import KDTree

    # vertices: the piece ends joined within the node tolerance, one label per connected set
    near = KDTree(ends).query_pairs(_NODE_TOL * size, output_type="ndarray")
    m = len(ends)
    linked = coo_matrix((np.ones(near.shape[0]), (near[:, 0], near[:, 1])), shape=(m, m))
    node = connected_components(linked, directed=False)[1].tolist()
    start_node = node[0::2]
    end_node = node[1::2]
    outgoing: dict[int, list[int]] = {}
    for k, v in enumerate(start_node):
        outgoing.setdefault(v, []).append(k)
    used = [False] * len(pieces)
    loops: list[list[int]] = []
    for k0 in range(len(pieces)):
        if used[k0]:
            continue
        chain = [k0]
        used[k0] = True
        k = k0
        closed = False
        while True:
            v = end_node[k]
            if v == start_node[k0]:
                closed = True
                break
            options = [j for j in outgoing.get(v, []) if not used[j]]
            if not options:
                # a chain that began on a dangling piece (the inner branch of a swallowtail
                # smaller than the Hermite tolerance, cut where the branches cross) comes back
                # to a vertex it passed, not to its start: the loop from there on is closed
                back = [i for i in range(1, len(chain)) if start_node[chain[i]] == v]
                if back:
                    loops.append(chain[back[0] :])
                break
            if len(options) > 1:
                t_in = pieces[k].seg.tangent(1.0)[0]

                def turn(j: int, t_in: FloatArray = t_in) -> float:
                    t_out = pieces[j].seg.tangent(0.0)[0]
                    return math.atan2(_cross2(t_in, t_out), float(t_in @ t_out))

                options.sort(key=turn)
            k = options[0]
            used[k] = True
            chain.append(k)
        if closed:
            loops.append(chain)
    if not loops:
        raise ContourError("internal: the offset pieces do not close into a loop")
    areas = [_signed_area([pieces[k].seg for k in chain]) for chain in loops]
    best = int(np.argmax(areas))
    if areas[best] <= 0:
        raise ContourError("internal: the offset outline has no positive loop")
    return [pieces[k] for k in loops[best]]


def _merge_runs(loop: list[_Piece], cands: Sequence[_Candidate]) -> list[_Piece]:
    """Join consecutive pieces of one candidate split at a point where nothing else is kept."""

    def joined(q: _Piece, p: _Piece) -> _Piece:
        a, b = q.seg, p.seg
        if isinstance(a, Line) and isinstance(b, Line):
            seg: Segment = Line(a.p0, b.p1)
        elif isinstance(a, Arc) and isinstance(b, Arc):
            seg = Arc(a.center, a.radius, a.theta0, a.dtheta + b.dtheta)
        else:
            whole = cands[q.cand].seg
            seg = whole if (q.t0 == 0.0 and p.t1 == 1.0) else _sub(whole, q.t0, p.t1)
        return _Piece(q.cand, q.t0, p.t1, seg)

    out: list[_Piece] = []
    for p in loop:
        if out and out[-1].cand == p.cand and out[-1].t1 == p.t0:
            out[-1] = joined(out[-1], p)
        else:
            out.append(p)
    if len(out) > 1 and out[-1].cand == out[0].cand and out[-1].t1 == out[0].t0:
        out[0] = joined(out.pop(), out[0])
    return out


def _sub(s: Segment, t0: float, t1: float) -> Segment:
    """The part of ``s`` between local parameters ``t0 < t1``."""
    if isinstance(s, Line):
        p = s.point(np.array([t0, t1]))
        return Line(_pt(p[0]), _pt(p[1]))
    if isinstance(s, Arc):
        return Arc(s.center, s.radius, s.theta0 + t0 * s.dtheta, (t1 - t0) * s.dtheta)
    # de Casteljau-free: re-expand the power basis on [t0, t1]
    c = s.power
    n = c.shape[0] - 1
    h = t1 - t0
    new = np.zeros_like(c)
    for j in range(n + 1):
        for k in range(j, n + 1):
            new[j] += c[k] * math.comb(k, j) * t0 ** (k - j)
        new[j] *= h**j
    bez = np.zeros_like(c)
    for i in range(n + 1):
        for jj in range(i + 1):
            bez[i] += math.comb(i, jj) / math.comb(n, jj) * new[jj]
    return Bezier(tuple(_pt(p) for p in bez))


def _deriv(s: Segment, t: float) -> FloatArray:
    if isinstance(s, Line):
        return s.end - s.start
    if isinstance(s, Arc):
        th = s.theta0 + t * s.dtheta
        return s.radius * s.dtheta * np.array([-math.sin(th), math.cos(th)])
    return s.derivative(t)[0]
