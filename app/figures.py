"""Plots and publication figures, drawn with numpy and OpenCV only (no viser, no matplotlib).

- :func:`bifurcation_rgb`: the morph's bifurcation diagram (S of every branch against the
  blend λ, coloured by seed type, births and deaths marked).
- :func:`sweep_rgb`: the friction sweep (number of regions against μ, births marked).
- :func:`cspace_figure_png`: the C-space diagram as black contour lines of S (the paper's
  fig. 7), optionally with the curve sets and seeds (fig. 11).
- :func:`grasp_figure_png`: the grasp on the contour (fingers, chord, friction cones, the
  finger safe ranges of figs. 3 and 4).

Every function takes ``scale`` (2 by default): line widths, fonts and pixel sizes are
multiplied by it, so the figures are crisp on high-density screens and in print. Images are
RGB, row 0 at the top. The C-space styles (dash patterns, seed blobs) are those of
:func:`app.render.paper_png`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import contourpy
import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from app.render import ANTI_SYMMETRY_DASH, SYMMETRY_DASH, PaperSeed, dashed_segments, encode_png
from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.grasp import Grasp
from graspcore.morph import MorphResult
from graspcore.sweep import FrictionSweep

ImageU8 = NDArray[np.uint8]
Colour = tuple[int, int, int]

# Seed types on white paper (the scene's colours, darkened where they would vanish on white).
TYPE_RGB: dict[str, Colour] = {"1": (40, 40, 40), "2s": (200, 40, 170), "2a": (225, 105, 0)}
EVENT_RGB: Colour = (20, 20, 20)
MARKER_RGB: Colour = (220, 30, 30)
GRID_RGB: Colour = (225, 225, 225)
FONT = cv2.FONT_HERSHEY_SIMPLEX
# Contour levels of S for the fig. 7 style plot; every HEAVY_EVERY-th one is drawn heavier.
FIG7_LEVELS = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.5, 2.0, 3.0)
HEAVY_LEVELS = (0.5, 1.0, 2.0)
S_CLIP = 1e3  # S beyond this (and +inf, infeasible) is drawn as this for marching squares


# ---------------------------------------------------------------------------- a small plot kit
@dataclass
class _Plot:
    """A white page with one rectangular plot area and data-to-pixel transforms.

    Data are drawn into ``area`` (clipped to it), the frame, ticks and labels on ``page``;
    :meth:`finish` pastes the area into the page.
    """

    width: int
    height: int
    x_range: tuple[float, float]
    y_range: tuple[float, float]
    scale: float = 2.0
    margins: tuple[int, int, int, int] = (62, 14, 40, 44)  # left, right, top, bottom (at scale 1)

    def __post_init__(self) -> None:
        k = self.scale
        self.W, self.H = round(self.width * k), round(self.height * k)
        ml, mr, mt, mb = (round(m * k) for m in self.margins)
        self.left, self.top = ml, mt
        self.aw, self.ah = self.W - ml - mr, self.H - mt - mb
        self.page = np.full((self.H, self.W, 3), 255, np.uint8)
        self.area = np.full((self.ah, self.aw, 3), 255, np.uint8)

    def lw(self, w: float) -> int:
        return max(1, round(w * self.scale))

    def to_area(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Data to area pixels (m, 2)."""
        x0, x1 = self.x_range
        y0, y1 = self.y_range
        px = (np.asarray(x, dtype=np.float64) - x0) / (x1 - x0) * self.aw
        py = (1.0 - (np.asarray(y, dtype=np.float64) - y0) / (y1 - y0)) * self.ah
        return np.stack([np.atleast_1d(px), np.atleast_1d(py)], axis=1)

    def polyline(self, pts: FloatArray, colour: Colour, width: float, dash: tuple[float, float] | None = None) -> None:
        """A polyline in area pixels; ``dash`` = (dash, gap) in pixels at scale 1."""
        if pts.shape[0] < 2:
            return
        finite = np.all(np.isfinite(pts), axis=1)
        # split at non-finite points
        breaks = np.flatnonzero(~finite)
        start = 0
        for stop in [*breaks.tolist(), pts.shape[0]]:
            piece = pts[start:stop]
            start = stop + 1
            if piece.shape[0] < 2:
                continue
            if dash is None:
                _lines(self.area, piece, colour, self.lw(width))
            else:
                segs = dashed_segments(piece, dash[0] * self.scale, dash[1] * self.scale, step=self.scale)
                for a, b in segs:
                    _lines(self.area, np.stack([a, b]), colour, self.lw(width))

    def disc(self, p: FloatArray, radius: float, colour: Colour, filled: bool = True, width: float = 1.5) -> None:
        c = _fixed(p)
        r = round(radius * self.scale * 16)
        cv2.circle(self.area, c, r, colour, -1 if filled else self.lw(width), cv2.LINE_AA, 4)

    def cross(self, p: FloatArray, radius: float, colour: Colour, width: float = 2.0) -> None:
        r = radius * self.scale
        for d in ((1, 1), (1, -1)):
            a = p + r * np.array(d, dtype=np.float64)
            b = p - r * np.array(d, dtype=np.float64)
            _lines(self.area, np.stack([a, b]), colour, self.lw(width))

    def text(self, where: str, xy: tuple[float, float], text: str, size: float = 0.45, colour: Colour = (0, 0, 0),
             anchor: str = "left", thick: float = 1.0) -> None:  # fmt: skip
        """Text on the page (``where="page"``, page pixels) or in the area (area pixels)."""
        img = self.page if where == "page" else self.area
        fs = size * self.scale
        th = self.lw(thick)
        (tw, tht), _ = cv2.getTextSize(text, FONT, fs, th)
        x, y = xy
        if anchor == "center":
            x -= tw / 2
        elif anchor == "right":
            x -= tw
        cv2.putText(img, text, (round(x), round(y + tht / 2)), FONT, fs, colour, th, cv2.LINE_AA)

    def axes(self, xlabel: str, ylabel: str, xticks: Sequence[tuple[float, str]], yticks: Sequence[tuple[float, str]],
             title: str = "", grid: bool = True) -> None:  # fmt: skip
        """Grid lines in the area; frame, ticks and labels on the page."""
        if grid:
            for v, _ in xticks:
                p = self.to_area([v, v], list(self.y_range))
                _lines(self.area, p, GRID_RGB, self.lw(1))
            for v, _ in yticks:
                p = self.to_area(list(self.x_range), [v, v])
                _lines(self.area, p, GRID_RGB, self.lw(1))
        self._pending = (xlabel, ylabel, list(xticks), list(yticks), title)

    def finish(self) -> ImageU8:
        """Paste the area, draw the frame and labels, return the page."""
        self.page[self.top : self.top + self.ah, self.left : self.left + self.aw] = self.area
        corner = (self.left + self.aw, self.top + self.ah)
        cv2.rectangle(self.page, (self.left, self.top), corner, (0, 0, 0), self.lw(1))
        pending = getattr(self, "_pending", None)
        if pending is not None:
            xlabel, ylabel, xticks, yticks, title = pending
            tick = round(4 * self.scale)
            for v, lab in xticks:
                x = self.left + self.to_area([v], [self.y_range[0]])[0, 0]
                yb = self.top + self.ah
                cv2.line(self.page, (round(x), yb), (round(x), yb + tick), (0, 0, 0), self.lw(1), cv2.LINE_AA)
                self.text("page", (x, yb + tick + 8 * self.scale), lab, 0.38, anchor="center")
            for v, lab in yticks:
                y = self.top + self.to_area([self.x_range[0]], [v])[0, 1]
                a, b = (self.left - tick, round(y)), (self.left, round(y))
                cv2.line(self.page, a, b, (0, 0, 0), self.lw(1), cv2.LINE_AA)
                self.text("page", (self.left - tick - 3 * self.scale, y), lab, 0.38, anchor="right")
            self.text("page", (self.left + self.aw / 2, self.H - 9 * self.scale), xlabel, 0.45, anchor="center")
            if ylabel:
                lab = np.full((round(24 * self.scale), round(160 * self.scale), 3), 255, np.uint8)
                fs, th = 0.45 * self.scale, self.lw(1)
                (tw, _), _ = cv2.getTextSize(ylabel, FONT, fs, th)
                cv2.putText(lab, ylabel, ((lab.shape[1] - tw) // 2, round(16 * self.scale)), FONT, fs, (0, 0, 0), th,
                            cv2.LINE_AA)  # fmt: skip
                lab = cv2.rotate(lab, cv2.ROTATE_90_COUNTERCLOCKWISE)
                y0 = max(0, self.top + self.ah // 2 - lab.shape[0] // 2)
                y1 = min(self.H, y0 + lab.shape[0])
                w = min(lab.shape[1], self.W)
                self.page[y0:y1, 0:w] = np.minimum(self.page[y0:y1, 0:w], lab[: y1 - y0, :w])
            if title:
                self.text("page", (self.left, 12 * self.scale), title, 0.45, thick=1.0)
        return self.page

    def key(self, items: Sequence[tuple[str, Colour, str]], x: float | None = None, y: float | None = None) -> None:
        """A one-line key on the page above the plot area: (label, colour, style) with style
        "line", "dash", "disc", "cross" or "text"."""
        k = self.scale
        cx = self.left if x is None else x
        cy = 28 * k if y is None else y
        for label, rgb, style in items:
            if style in ("line", "dash"):
                seg = np.array([[cx, cy], [cx + 12 * k, cy]])
                if style == "line":
                    _lines(self.page, seg, rgb, self.lw(2.2))
                else:
                    for a, b in dashed_segments(seg, 5 * k, 3 * k, step=k):
                        _lines(self.page, np.stack([a, b]), rgb, self.lw(1.6))
                cx += 15 * k
            elif style == "disc":
                cv2.circle(self.page, _fixed(np.array([cx + 4 * k, cy])), round(3.5 * k * 16), rgb, -1, cv2.LINE_AA, 4)
                cx += 11 * k
            elif style == "cross":
                for d in ((1, 1), (1, -1)):
                    a = np.array([cx + 4 * k, cy]) + 3.5 * k * np.array(d, dtype=np.float64)
                    b = np.array([cx + 4 * k, cy]) - 3.5 * k * np.array(d, dtype=np.float64)
                    _lines(self.page, np.stack([a, b]), rgb, self.lw(1.8))
                cx += 11 * k
            fs, th = 0.31 * k, self.lw(1)
            (tw, _), _ = cv2.getTextSize(label, FONT, fs, th)
            self.text("page", (cx, cy), label, 0.31, (60, 60, 60))
            cx += tw + 7 * k


def _fixed(p: FloatArray) -> tuple[int, int]:
    return round(float(p[0]) * 16), round(float(p[1]) * 16)


def _lines(img: ImageU8, pts: FloatArray, colour: Colour, width: int) -> None:
    """Anti-aliased polyline with sub-pixel vertices (shift 4)."""
    q = np.rint(np.asarray(pts, dtype=np.float64) * 16).astype(np.int32).reshape(-1, 1, 2)
    cv2.polylines(img, [q], False, colour, width, cv2.LINE_AA, 4)


def _nice_ticks(lo: float, hi: float, target: int = 5) -> list[float]:
    span = hi - lo
    if not span > 0:
        return [lo]
    raw = span / target
    mag = 10 ** np.floor(np.log10(raw))
    step = float(min((m * mag for m in (1, 2, 2.5, 5, 10)), key=lambda s: abs(span / s - target)))
    first = np.ceil(lo / step - 1e-9) * step
    return [float(v) for v in np.arange(first, hi + 1e-9 * span, step)]


def _fmt(v: float) -> str:
    if abs(v) < 1e-12:
        return "0"
    return f"{v:.2f}".rstrip("0").rstrip(".") if abs(v) < 100 else f"{v:.0f}"


# ---------------------------------------------------------------------------- bifurcation diagram
def bifurcation_rgb(
    result: MorphResult,
    lam: float | None = None,
    width: int = 320,
    height: int = 220,
    scale: float = 2.0,
    s_max: float | None = None,
    show_regular: bool = False,
    title: str = "S of every seed along the blend",
) -> ImageU8:
    """The bifurcation diagram of a morph: S against λ for every branch.

    Type 1 dark grey, 2s magenta, 2a orange; minima solid and thick, saddles dashed, regular
    points (not seeds; shown with ``show_regular``) thin and faint. Births are discs, deaths
    crosses, transitions open circles; ``lam`` draws the current blend as a red line with
    the seeds there marked.
    """
    lo, hi = result.lam_range
    shown = [br for br in result.branches if show_regular or any(k != "regular" for k in br.kind)]
    top = s_max
    if top is None:
        vals = [
            float(s)
            for br in shown
            for s, k, x in zip(br.friction, br.kind, br.lam, strict=True)
            if (show_regular or k != "regular") and lo <= x <= hi and np.isfinite(s)
        ]
        top = max(0.2, min(1.5, 1.12 * max(vals))) if vals else 1.0
    plot = _Plot(width, height, (lo, hi), (0.0, top), scale)
    yt = _nice_ticks(0.0, top, 4)
    plot.axes("blend lambda", "S", [(v, _fmt(v)) for v in _nice_ticks(lo, hi, 5)], [(v, _fmt(v)) for v in yt], title)
    for br in shown:
        rgb = TYPE_RGB.get(br.type, (0, 0, 0))
        pts = plot.to_area(br.lam, np.minimum(br.friction, 10 * top))
        # one polyline per run of equal kind
        start = 0
        kinds = list(br.kind)
        for i in range(1, len(kinds) + 1):
            if i == len(kinds) or kinds[i] != kinds[start]:
                seg = pts[start : min(i + 1, len(kinds))]
                k = kinds[start]
                if k == "min":
                    plot.polyline(seg, rgb, 2.2)
                elif k == "saddle":
                    plot.polyline(seg, rgb, 1.4, dash=(5.0, 3.0))
                elif show_regular:
                    faint = tuple(int(255 - 0.35 * (255 - c)) for c in rgb)
                    plot.polyline(seg, faint, 1.0)  # type: ignore[arg-type]
                start = i
    for ev in result.events:
        if not show_regular and all(k == "regular" for k in ev.kinds):
            continue
        p = plot.to_area([ev.lam], [min(ev.friction, top)])[0]
        rgb = TYPE_RGB.get(ev.seed_type, EVENT_RGB)
        if ev.type == "birth":
            plot.disc(p, 4.5, (0, 0, 0))
            plot.disc(p, 3.0, rgb)
        elif ev.type == "death":
            plot.cross(p, 4.5, (0, 0, 0), 2.2)
        else:
            plot.disc(p, 4.0, (0, 0, 0), filled=False, width=1.5)
    if lam is not None and lo <= lam <= hi:
        plot.polyline(plot.to_area([lam, lam], [0.0, top]), MARKER_RGB, 1.2)
        for br, _, s, k in result.seeds_at(lam):
            if k == "regular" and not show_regular:
                continue
            if not br.type:
                continue
            p = plot.to_area([lam], [min(s, top)])[0]
            plot.disc(p, 3.2, MARKER_RGB)
        plot.text("area", (plot.aw - 6 * scale, 10 * scale), f"lambda = {lam:.2f}", 0.4, MARKER_RGB, anchor="right")
    plot.key(
        [
            ("1", TYPE_RGB["1"], "line"),
            ("2s", TYPE_RGB["2s"], "line"),
            ("2a", TYPE_RGB["2a"], "line"),
            ("saddle", (90, 90, 90), "dash"),
            ("birth", (0, 0, 0), "disc"),
            ("death", (0, 0, 0), "cross"),
        ]
    )
    return plot.finish()


# ---------------------------------------------------------------------------- friction sweep
def sweep_rgb(
    sweep: FrictionSweep,
    mu: float | None = None,
    width: int = 320,
    height: int = 200,
    scale: float = 2.0,
    title: str = "Regions of {S < mu} against mu",
) -> ImageU8:
    """The friction sweep: the exact number of distinct regions (a step function with its steps
    at the exact S of the births and merges), births of type 2 minima (dashed, coloured) and the
    merges (short grey ticks)."""
    x1 = float(sweep.mu[-1]) if sweep.mu.size else 1.0
    xs, ys = sweep.steps(x1)
    ymax = int(max(4, int(ys.max(initial=0)) + 1))
    plot = _Plot(width, height, (0.0, x1), (0.0, ymax * 1.15), scale)
    plot.axes(
        "mu",
        "regions",
        [(v, _fmt(v)) for v in _nice_ticks(0.0, x1, 5)],
        [(float(v), str(int(v))) for v in _nice_ticks(0.0, ymax, 4) if float(v).is_integer()],
        title,
    )
    for b, t in zip(sweep.births, sweep.birth_types, strict=True):
        if t == "1" or b > x1:
            continue
        plot.polyline(plot.to_area([b, b], [0.0, ymax * 1.15]), TYPE_RGB.get(t, (0, 0, 0)), 1.2, dash=(4.0, 3.0))
    for s in sweep.merges if sweep.tree is not None else sweep.saddles:
        if s <= x1:
            plot.polyline(plot.to_area([s, s], [0.0, 0.25]), (150, 150, 150), 1.0)
    sx = np.append(np.repeat(xs, 2)[1:], x1)
    sy = np.repeat(ys.astype(np.float64), 2)
    plot.polyline(plot.to_area(sx, np.minimum(sy, ymax * 1.15)), (0, 0, 0), 2.0)
    for b, t in zip(sweep.births, sweep.birth_types, strict=True):
        if t == "1" or b > x1:
            continue
        k = int(np.searchsorted(xs, b, side="right")) - 1
        p = plot.to_area([b], [float(ys[max(k, 0)])])[0]
        plot.disc(p, 4.0, (0, 0, 0))
        plot.disc(p, 2.6, TYPE_RGB.get(t, (0, 0, 0)))
        plot.text("area", (p[0] + 5 * scale, p[1] - 8 * scale), f"{b:.3f}", 0.34, TYPE_RGB.get(t, (0, 0, 0)))
    if mu is not None:
        plot.polyline(plot.to_area([mu, mu], [0.0, ymax * 1.15]), MARKER_RGB, 1.2)
        plot.text("area", (plot.aw - 6 * scale, 10 * scale), f"mu = {mu:.2f}", 0.4, MARKER_RGB, anchor="right")
    plot.key(
        [
            ("regions (exact)", (0, 0, 0), "line"),
            ("merge", (150, 150, 150), "line"),
            ("2s", TYPE_RGB["2s"], "dash"),
            ("2a", TYPE_RGB["2a"], "dash"),
        ]
    )
    return plot.finish()


# ---------------------------------------------------------------------------- paper figures
def s_contour_lines(friction: ArrayLike, perimeter: float, levels: Sequence[float]) -> dict[float, list[FloatArray]]:
    """Marching-squares contour lines of S on the torus: per level, pieces of (s1, s2) points.

    The grid is extended by one wrapped row and column so that the lines reach s = L.
    """
    s = np.asarray(friction, dtype=np.float64)
    n = s.shape[0]
    z = np.where(np.isfinite(s), np.minimum(s, S_CLIP), S_CLIP)
    z = np.pad(z, ((0, 1), (0, 1)), mode="wrap")
    g = np.arange(n + 1) * (perimeter / n)
    # contourpy wants z[row = y, column = x]: x = s1 (axis 0 of S), y = s2
    gen = contourpy.contour_generator(g, g, z.T, line_type=contourpy.LineType.Separate)
    out: dict[float, list[FloatArray]] = {}
    for lev in levels:
        lines = gen.lines(float(lev))
        out[float(lev)] = [np.asarray(p, dtype=np.float64) for p in lines if len(p) >= 2]  # type: ignore[arg-type]
    return out


def cspace_figure_png(
    friction: ArrayLike,
    perimeter: float,
    levels: Sequence[float] = FIG7_LEVELS,
    curves: Mapping[str, Sequence[FloatArray]] | None = None,
    seeds: Sequence[PaperSeed] = (),
    size: int = 520,
    scale: float = 2.0,
    title: str = "C-space diagram: contours of S",
) -> bytes:
    """The C-space diagram as a black-on-white contour plot of S (fig. 7), PNG bytes.

    With ``curves`` (``{"symmetry": pieces, "anti_symmetry": pieces, "critical": pieces}``
    in (s1, s2)) the contour lines are drawn light grey under the curve sets, short dashes,
    long dashes and solid as in fig. 11, and ``seeds`` as blobs: type 1 large, type 2 small,
    saddles open.
    """
    margins = (70, 20, 40, 56)
    plot = _Plot(size + margins[0] + margins[1], size + margins[2] + margins[3], (0.0, perimeter), (0.0, perimeter),
                 scale, margins)  # fmt: skip
    s = np.asarray(friction, dtype=np.float64)
    infeasible = ~np.isfinite(s)
    if infeasible.any():  # infeasible grasps (a finger pulls): very light grey
        mask = cv2.resize(np.flipud(infeasible.T).astype(np.uint8), (plot.aw, plot.ah), interpolation=cv2.INTER_NEAREST)
        plot.area[mask > 0] = (242, 242, 242)
    lines = s_contour_lines(s, perimeter, levels)
    over = curves is not None
    for lev, pieces in lines.items():
        heavy = lev in HEAVY_LEVELS
        rgb: Colour = (175, 175, 175) if over else (0, 0, 0)
        for p in pieces:
            plot.polyline(plot.to_area(p[:, 0], p[:, 1]), rgb, (1.5 if heavy else 0.8) if not over else 0.7)
    if curves is not None:
        styles = {"critical": None, "symmetry": SYMMETRY_DASH, "anti_symmetry": ANTI_SYMMETRY_DASH}
        for name, dash in styles.items():
            for piece in curves.get(name, ()):
                q = np.asarray(piece, dtype=np.float64)
                px = plot.to_area(q[:, 0], q[:, 1])
                d = None if dash is None else (dash[0] * size, dash[1] * size)
                plot.polyline(px, (0, 0, 0), 1.6, dash=d)
    for sd in seeds:
        for a, b in ((sd.s[0], sd.s[1]), (sd.s[1], sd.s[0])):
            p = plot.to_area([a], [b])[0]
            r = 6.0 if sd.type == "1" else 3.6
            if sd.kind == "saddle":
                plot.disc(p, r, (255, 255, 255))
                plot.disc(p, r, (0, 0, 0), filled=False, width=1.4)
            else:
                plot.disc(p, r, (0, 0, 0))
    ticks = [(k / 4 * perimeter, lab) for k, lab in enumerate(("0", "L/4", "L/2", "3L/4", "L"))]
    level_note = "levels " + ", ".join(_fmt(v) for v in levels)
    plot.axes("s1 (finger 1)", "s2 (finger 2)", ticks, ticks, f"{title}   L = {perimeter * 1e3:.1f} mm", grid=False)
    page = plot.finish()
    plot.text("page", (plot.left, 28 * scale), level_note, 0.3, (90, 90, 90))
    return encode_png(page)


def grasp_figure_png(
    contour: Contour,
    grasp: Grasp | None,
    mu: float,
    seeds: Sequence[Any] = (),
    interval: ArrayLike | None = None,
    size: int = 520,
    scale: float = 2.0,
    title: str = "Grasp on the contour",
) -> bytes:
    """The object outline with its seed grasps and one grasp in detail, PNG bytes.

    ``seeds`` (graspcore Seeds): every minimum's chord thin grey, numbered by rank. ``grasp``:
    fingers (discs), chord, friction cones of half-angle atan μ about the inward normals, and
    with ``interval`` (the static safe range, ``[[lo1, hi1], [lo2, hi2]]`` in arc length) the
    finger rectangles of figs. 3 and 4 as thick arcs along the contour.
    """
    pts = np.asarray(contour.dense_points)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    extent = float(max(hi[0] - lo[0], hi[1] - lo[1]))
    mid = 0.5 * (lo + hi)
    pad = 0.12 * extent
    half = 0.5 * extent + pad
    margins = (16, 16, 36, 24)
    plot = _Plot(size + margins[0] + margins[1], size + margins[2] + margins[3],
                 (float(mid[0] - half), float(mid[0] + half)), (float(mid[1] - half), float(mid[1] + half)),
                 scale, margins)  # fmt: skip
    closed = np.vstack([pts, pts[:1]])
    plot.polyline(plot.to_area(closed[:, 0], closed[:, 1]), (0, 0, 0), 1.8)
    for sd in seeds:
        if getattr(sd, "kind", "min") != "min":
            continue
        g = sd.grasp
        p = plot.to_area(g.points[:, 0], g.points[:, 1])
        plot.polyline(p, (150, 150, 150), 0.9, dash=(4.0, 3.0))
        m = p[0] + 0.18 * (p[1] - p[0])  # near finger 1: chords through one centre keep apart
        plot.text("area", (m[0] + 4 * scale, m[1] - 6 * scale), f"#{sd.rank + 1}", 0.34, (110, 110, 110))
    if grasp is not None:
        g = grasp
        p = plot.to_area(g.points[:, 0], g.points[:, 1])
        plot.polyline(p, (0, 0, 0), 1.4)
        cone = float(np.arctan(max(mu, 0.0)))
        length = 0.16 * extent
        holds = g.feasible and g.friction < mu
        cone_rgb: Colour = (30, 140, 60) if holds else (200, 90, 10)
        for i in range(2):
            inward = -g.normals[i]
            for sgn in (-1.0, 1.0):
                c, s_ = np.cos(sgn * cone), np.sin(sgn * cone)
                d = np.array([c * inward[0] - s_ * inward[1], s_ * inward[0] + c * inward[1]])
                seg = np.stack([g.points[i], g.points[i] + length * d])
                plot.polyline(plot.to_area(seg[:, 0], seg[:, 1]), cone_rgb, 1.2)
        iv = None if interval is None else np.asarray(interval, dtype=np.float64).reshape(2, 2)
        if iv is not None and np.all(np.isfinite(iv)):
            for i in range(2):
                s_arc = np.linspace(g.s[i] + iv[i, 0], g.s[i] + iv[i, 1], 40)
                arc = contour.point(contour.u_of_s(np.mod(s_arc, contour.perimeter)))
                plot.polyline(plot.to_area(arc[:, 0], arc[:, 1]), (40, 90, 220), 4.0)
        for i, rgb in enumerate(((220, 50, 50), (40, 90, 220))):
            plot.disc(p[i], 5.0, (0, 0, 0))
            plot.disc(p[i], 3.8, rgb)
        note = (
            f"S = {g.friction:.3f}  mu = {mu:.2f} ({'holds' if holds else 'does not hold'})  "
            f"alpha = {g.alpha_deg[0]:+.1f}, {g.alpha_deg[1]:+.1f} deg"
        )
        plot.text("area", (8 * scale, plot.ah - 10 * scale), note, 0.36)
    bar = _nice_ticks(0.0, 0.3 * extent, 2)[-1] if extent > 0 else 0.0
    if bar > 0:
        a = plot.to_area([mid[0] + half - pad * 0.3 - bar, mid[0] + half - pad * 0.3], [mid[1] + half - pad * 0.4] * 2)
        plot.polyline(a, (0, 0, 0), 2.0)
        plot.text("area", ((a[0, 0] + a[1, 0]) / 2, a[0, 1] + 9 * scale), f"{bar * 1e3:g} mm", 0.34, anchor="center")
    plot.axes("", "", [], [], title, grid=False)
    return encode_png(plot.finish())
