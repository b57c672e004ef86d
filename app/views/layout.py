"""Where things sit in the 3D scene: pure view transforms, no geometry.

The scene is viewed from +z with +y up. The table (the object in metres, scaled to fit)
is on the left, the C-space square on the right: finger 1's arc length ``s1`` runs along
+x and finger 2's ``s2`` along +y, both from 0 to the perimeter ``L``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from graspcore._types import FloatArray
from graspcore.contour import Contour

# Table: a square of side TABLE_SIZE centred at TABLE_CENTRE; the object fills OBJECT_FILL of it.
TABLE_CENTRE = np.array([-0.72, 0.0])
TABLE_SIZE = 1.25
OBJECT_FILL = 0.78
# C-space square: lower-left corner and side.
CSPACE_ORIGIN = np.array([0.18, -0.5])
CSPACE_SIZE = 1.0
# Legend bar right of the C-space square.
LEGEND_X = 1.28
LEGEND_WIDTH = 0.045
# World box (lower-left, upper-right) holding the table, the C-space square, their labels and the
# legend of the C-space's and the table's marks below both (it reaches y = -1.04). The top view
# fits its width to the canvas (the box is wider than the canvas is, relative to its height).
CONTENT_BOX = ((-1.40, -1.06), (1.46, 0.76))
# Label font heights (world units). The top view shows CONTENT_BOX's 2.86 units across the
# canvas, so the smallest supported window (1024 x 700: a canvas about 690 px wide beside the
# panel, ~240 px per unit) draws these at 10 px or more; larger windows draw them larger.
MIN_LABEL_PX = 10.0
SMALLEST_CANVAS_PX = 690.0  # the canvas width measured in Chromium at 1024 x 700
FONT_TICK = 0.044
FONT_AXIS = 0.046
FONT_TITLE = 0.044
FONT_BAR = 0.042
FONT_LEGEND = 0.042
# A label's box height per unit of font height: line box (ascent + descent, ~1.15 em) plus the
# renderer's background padding (0.2 of a line).
LABEL_BOX = 1.4
# Tick labels sit this far from the square: clear of the seed markers drawn on the seams
# (radius at most 0.024 with a 1.3x rim).
TICK_GAP = 0.036
# The 3D extras sit below the main views.
LANDSCAPE_CENTRE = np.array([0.68, -1.75])
TORUS_CENTRE = np.array([-0.72, -1.75])
# Heights of overlays above z = 0 (the table top / heat-map plane).
Z_HEAT = 0.0
Z_CURVES = 0.004
Z_SEEDS = 0.01
Z_SELECTION = 0.014
Z_CONTOUR = 0.006
Z_HANDLES = 0.02


@dataclass(frozen=True)
class TableFrame:
    """Similarity map from object coordinates (metres) to table world coordinates.

    ``world = (p - centre) * scale + TABLE_CENTRE``. It is chosen once per document (a sample,
    an upload, a reset) and kept fixed while editing so the picture does not jump.
    """

    centre: tuple[float, float]
    scale: float

    @classmethod
    def fit(cls, contour: Contour) -> TableFrame:
        """Frame that centres ``contour`` on the table and fills ``OBJECT_FILL`` of it."""
        ctrl = contour.control_points  # None for an exact piecewise contour
        pts = np.asarray(contour.dense_points) if ctrl is None else np.vstack([contour.dense_points, ctrl])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        extent = float(max(hi[0] - lo[0], hi[1] - lo[1], 1e-12))
        mid = 0.5 * (lo + hi)
        return cls(centre=(float(mid[0]), float(mid[1])), scale=OBJECT_FILL * TABLE_SIZE / extent)

    def to_world(self, p: ArrayLike) -> FloatArray:
        """Object points (m, 2) to table world points (m, 2)."""
        q = np.asarray(p, dtype=np.float64)
        return (q - np.asarray(self.centre)) * self.scale + TABLE_CENTRE

    def from_world(self, q: ArrayLike) -> FloatArray:
        """Table world points (m, 2) to object points (m, 2)."""
        w = np.asarray(q, dtype=np.float64)
        return (w - TABLE_CENTRE) / self.scale + np.asarray(self.centre)

    def length_to_world(self, d: float) -> float:
        """A length in metres as a world length."""
        return d * self.scale


def on_table(q: ArrayLike) -> bool:
    """Whether a world point (2,) lies on the table."""
    w = np.asarray(q, dtype=np.float64) - TABLE_CENTRE
    return bool(np.all(np.abs(w) <= TABLE_SIZE / 2))


def s_to_cspace(s: ArrayLike, perimeter: float) -> FloatArray:
    """Arc-length pairs (m, 2) ``(s1, s2)`` to world points (m, 2) in the C-space square."""
    return CSPACE_ORIGIN + np.asarray(s, dtype=np.float64) * (CSPACE_SIZE / perimeter)


def cspace_to_s(q: ArrayLike, perimeter: float) -> FloatArray | None:
    """World point (2,) to ``(s1, s2)``, or None outside the C-space square."""
    f = (np.asarray(q, dtype=np.float64) - CSPACE_ORIGIN) / CSPACE_SIZE
    if np.any(f < 0) or np.any(f > 1):
        return None
    return np.minimum(f, np.nextafter(1.0, 0.0)) * perimeter


def ray_to_plane(origin: ArrayLike, direction: ArrayLike, z: float = 0.0) -> FloatArray | None:
    """Intersection (2,) of a ray with the plane ``z = const``, or None if it misses."""
    o = np.asarray(origin, dtype=np.float64)
    d = np.asarray(direction, dtype=np.float64)
    if abs(d[2]) < 1e-12:
        return None
    t = (z - o[2]) / d[2]
    if t < 0:
        return None
    return (o + t * d)[:2]


def with_z(p: ArrayLike, z: float) -> FloatArray:
    """Append a constant z to points (m, 2) -> (m, 3)."""
    q = np.asarray(p, dtype=np.float64)
    return np.concatenate([q, np.full((q.shape[0], 1), z)], axis=1)


def polyline_segments(p: ArrayLike, closed: bool = False) -> FloatArray:
    """Consecutive point pairs of a polyline (m, k) as segments (m - 1 or m, 2, k)."""
    q = np.asarray(p, dtype=np.float64)
    nxt = np.roll(q, -1, axis=0) if closed else q[1:]
    cur = q if closed else q[:-1]
    return np.stack([cur, nxt], axis=1)


def circle_points(centre: ArrayLike, radius: float, m: int = 96) -> FloatArray:
    """Points (m, 2) of a circle (for drawing only)."""
    a = np.linspace(0.0, 2 * np.pi, m, endpoint=False)
    c = np.asarray(centre, dtype=np.float64)
    return c + radius * np.stack([np.cos(a), np.sin(a)], axis=1)


def table_box() -> tuple[FloatArray, FloatArray]:
    """The table square as (lower-left, upper-right) world corners."""
    half = TABLE_SIZE / 2
    return TABLE_CENTRE - half, TABLE_CENTRE + half


def clip_segments(segs: ArrayLike, lo: ArrayLike, hi: ArrayLike) -> FloatArray:
    """Line segments (k, 2, d) clipped to the box ``lo <= (x, y) <= hi`` (Liang-Barsky on x, y;
    any further coordinate is interpolated). Segments outside are dropped: the result is
    (k', 2, d), k' <= k."""
    s = np.asarray(segs, dtype=np.float64)
    if s.shape[0] == 0:
        return s.reshape(0, 2, s.shape[-1] if s.ndim == 3 else 2)
    a, d = s[:, 0], s[:, 1] - s[:, 0]
    lo_, hi_ = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    t0, t1 = np.zeros(len(s)), np.ones(len(s))
    keep = np.ones(len(s), dtype=bool)
    for ax in range(2):
        for p, q in ((-d[:, ax], a[:, ax] - lo_[ax]), (d[:, ax], hi_[ax] - a[:, ax])):
            par = p == 0
            keep &= ~(par & (q < 0))
            with np.errstate(divide="ignore", invalid="ignore"):
                r = np.where(par, 0.0, q / np.where(par, 1.0, p))
            t0 = np.where(~par & (p < 0), np.maximum(t0, r), t0)
            t1 = np.where(~par & (p > 0), np.minimum(t1, r), t1)
    keep &= t0 < t1
    out = np.stack([a + t0[:, None] * d, a + t1[:, None] * d], axis=1)
    return out[keep]


# The safe-range marks (figs. 3 and 4) are drawn at least this long (world units, about 14 px on
# the smallest window): the screwdriver's ±1.4 mm ranges are 6 px long and 3 px wide at true scale.
MIN_SAFE_MARK = 0.06
# The safe box in C-space is drawn at least this wide, so it shows around the selection's ring
# (outer radius 0.024) and cross-hair (arms 0.03).
MIN_SAFE_BOX = 0.085


def enlarged_span(lo: float, hi: float, minimum: float) -> tuple[float, float, bool]:
    """The span ``[lo, hi]`` widened about its midpoint to at least ``minimum``; and whether it was.

    Used for drawing only: the readout prints the true range.
    """
    if hi - lo >= minimum:
        return lo, hi, False
    mid = 0.5 * (lo + hi)
    return mid - minimum / 2, mid + minimum / 2, True


def zoom_window(s: ArrayLike, perimeter: float, half: float) -> tuple[FloatArray, float]:
    """The C-space window a zoomed view shows around the grasp ``s`` (s1, s2): its world centre
    (2,) and half side (world units), for a half side ``half`` given as a fraction of L."""
    centre = s_to_cspace(np.asarray(s, dtype=np.float64)[None], perimeter)[0]
    return centre, float(half) * CSPACE_SIZE


def zoom_mark_scale(half_world: float) -> float:
    """The marks' scale in a view zoomed to a window of half side ``half_world``: their world
    size shrinks with the view's height (so they keep about their screen size), never grows."""
    whole = CONTENT_BOX[1][1] - CONTENT_BOX[0][1]
    return float(min(1.0, 2.0 * half_world / whole * ZOOM_MARKS))


# a zoomed view draws the marks this many times their usual screen size (legible, still small)
ZOOM_MARKS = 2.0
