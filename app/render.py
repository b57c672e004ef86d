"""Pure numpy/cv2 rendering: heat-map colours, the legend and the paper-style PNG export.

Nothing here knows about viser. Images for the scene follow ``scene.add_image``'s
convention: row 0 is drawn at the bottom (local -y), so ``rgb[j, i]`` is the grasp
``(s1_i, s2_j)`` and s2 grows upwards. :func:`paper_png` flips to the usual top-down order.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from graspcore._types import FloatArray
from graspcore.figures import S_DEGENERATE, S_HALF  # S drawn as the figures draw it

ImageU8 = NDArray[np.uint8]

# Iso-lines of S drawn faintly on the heat map (the paper's fig. 7 is a contour plot).
ISO_LEVELS = (0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 5.0)
INFEASIBLE_RGB = (58, 58, 64)
REGION_TINT = np.array([255, 255, 255])
REGION_ALPHA = 0.42
LEGEND_TICKS = (0.0, 0.1, 0.3, 0.6, 1.0, 1.5, 3.0)
JPEG_QUALITY = 80


def mu_text(mu: float) -> str:
    """μ as a readout prints it: two decimals, more where the value has them (up to four), so
    that a tour's μ = 0.523 is not shown as 0.52, outside the window it was chosen in."""
    text = f"{float(mu):.4f}".rstrip("0")
    head, _, tail = text.partition(".")
    return f"{head}.{tail.ljust(2, '0')}"


@lru_cache(maxsize=1)
def colormap_lut() -> ImageU8:
    """The 256-entry RGB colour table (viridis, from OpenCV), shape (256, 3)."""
    grey = np.arange(256, dtype=np.uint8)[:, None]
    bgr = cv2.applyColorMap(grey, cv2.COLORMAP_VIRIDIS)[:, 0, :]
    return np.ascontiguousarray(bgr[:, ::-1]).astype(np.uint8)


def s_to_unit(friction: ArrayLike) -> FloatArray:
    """Display coordinate in [0, 1) of S values, ``(2/π) atan(S / S_HALF)``; NaN if infeasible."""
    s = np.asarray(friction, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        v = (2.0 / np.pi) * np.arctan(np.maximum(s, 0.0) / S_HALF)
    return np.where(np.isfinite(s), v, np.nan)


def _edges(index: NDArray[np.integer]) -> NDArray[np.bool_]:
    """Pixels whose integer class differs from the next pixel along either axis (torus wrap)."""
    return (index != np.roll(index, -1, axis=0)) | (index != np.roll(index, -1, axis=1))


@lru_cache(maxsize=1)
def _variant_table() -> ImageU8:
    """(1024, 3) colours: the colour table, then darkened on iso lines, tinted in the region,
    and both (rows ``256 · (line + 2 · inside) + index``), read-only."""
    base = colormap_lut().astype(np.int64)
    line = base * 184 >> 8
    a = round(REGION_ALPHA * 256)
    tint = REGION_TINT.astype(np.int64) * a
    variants = [base, line, (base * (256 - a) + tint) >> 8, (line * (256 - a) + tint) >> 8]
    table = np.concatenate(variants).astype(np.uint8)
    table.flags.writeable = False
    return table


def heat_rgb(friction: ArrayLike, mu: float | None = None, iso: bool = True) -> ImageU8:
    """Colour an S grid for ``scene.add_image``.

    Parameters
    ----------
    friction : (n, n) S with axis 0 = s1, axis 1 = s2 (+inf where infeasible).
    mu : shade the force-closure region {S < μ} (and outline it); None for no region.
    iso : darken the iso-lines at :data:`ISO_LEVELS`.

    Returns
    -------
    (n, n, 3) uint8 with ``rgb[j, i]`` the colour of ``(s1_i, s2_j)`` (row 0 = bottom).
    """
    s = np.ascontiguousarray(np.asarray(friction, dtype=np.float64).T)
    feasible = s < S_DEGENERATE  # not NaN, not +inf, not on the boundary to round-off
    s0 = np.where(feasible, s, 0.0)
    v = np.arctan(np.maximum(s0, 0.0) * (1.0 / S_HALF)) * (255.0 * 2.0 / np.pi)
    # one gather from a table of the four variants (plain, iso line, in the region, both),
    # instead of blending every pixel of the image for each overlay
    cls = np.rint(v).astype(np.intp)
    if iso:
        level = np.searchsorted(np.asarray(ISO_LEVELS), s0).astype(np.int8)
        level[~feasible] = -1
        cls += 256 * (_edges(level) & feasible)
    inside = None
    if mu is not None:
        inside = feasible & (s < mu)
        cls += 512 * inside
    rgb = _variant_table()[cls]
    if inside is not None:
        rgb[_edges(inside.view(np.int8)) & inside] = 255
    rgb[~feasible] = INFEASIBLE_RGB
    return np.ascontiguousarray(rgb)


def epsilon_rgb(eps: ArrayLike, scale: float | None = None) -> ImageU8:
    """Colour an ε grid (the C-space shaded by grasp quality) for ``scene.add_image``.

    Parameters
    ----------
    eps : (n, n) Ferrari–Canny ε (L1), axis 0 = s1, 0 where there is no force closure.
    scale : the ε drawn in the colour table's top colour (default: the map's largest ε).

    Returns
    -------
    (n, n, 3) uint8, ``rgb[j, i]`` the colour of ``(s1_i, s2_j)`` (row 0 = bottom): the S map's
    colour table run backwards (the best grasps in its low-S colour), and no force closure in
    the infeasible colour.
    """
    e = np.ascontiguousarray(np.asarray(eps, dtype=np.float64).T)
    top = float(np.max(e)) if scale is None else float(scale)
    closed = np.isfinite(e) & (e > 0)
    v = np.where(closed, np.clip(e / top if top > 0 else 0.0, 0.0, 1.0), 0.0)
    rgb = colormap_lut()[np.rint(255.0 * (1.0 - v)).astype(np.intp)].copy()
    rgb[~closed] = INFEASIBLE_RGB
    return np.ascontiguousarray(rgb)


def encode_jpeg(rgb: ImageU8, quality: int = JPEG_QUALITY) -> bytes:
    """JPEG bytes of an RGB image (row 0 first)."""
    ok, buf = cv2.imencode(".jpg", np.ascontiguousarray(rgb[:, :, ::-1]), [int(cv2.IMWRITE_JPEG_QUALITY), quality])
    if not ok:
        raise RuntimeError("JPEG encoding failed")
    return buf.tobytes()


def encode_png(rgb: ImageU8) -> bytes:
    """PNG bytes of an RGB image (row 0 first)."""
    ok, buf = cv2.imencode(".png", np.ascontiguousarray(rgb[:, :, ::-1]))
    if not ok:
        raise RuntimeError("PNG encoding failed")
    return buf.tobytes()


def legend_rgb(height: int = 256, width: int = 8) -> ImageU8:
    """Vertical colour bar for ``scene.add_image`` (row 0 = S = 0 at the bottom)."""
    v = (np.arange(height) + 0.5) / height
    idx = np.rint(v * 255).astype(np.intp)
    return np.ascontiguousarray(np.repeat(colormap_lut()[idx][:, None, :], width, axis=1))


def legend_positions(values: Sequence[float] = LEGEND_TICKS) -> list[tuple[float, float]]:
    """(S, height fraction in [0, 1]) of legend ticks."""
    return [(float(x), float(s_to_unit(np.array([x]))[0])) for x in values]


def dashed_segments(p: ArrayLike, dash: float, gap: float, step: float | None = None) -> FloatArray:
    """Dashes along a polyline (m, 2), as segments (k, 2, 2) in the polyline's units.

    The polyline is resampled every ``step`` (default ``dash / 4``) along its length; a
    piece is kept when its midpoint's length modulo ``dash + gap`` falls inside the dash.
    ``gap = 0`` gives the resampled solid line.
    """
    q = np.asarray(p, dtype=np.float64)
    if q.shape[0] < 2:
        return np.zeros((0, 2, 2))
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(q, axis=0).T))])
    total = float(cum[-1])
    if not total > 0:
        return np.zeros((0, 2, 2))
    h = step if step is not None else dash / 4
    t = np.linspace(0.0, total, max(int(np.ceil(total / h)), 1) + 1)
    pts = np.stack([np.interp(t, cum, q[:, 0]), np.interp(t, cum, q[:, 1])], axis=1)
    segs = np.stack([pts[:-1], pts[1:]], axis=1)
    if gap <= 0:
        return segs
    keep = np.mod(0.5 * (t[:-1] + t[1:]), dash + gap) < dash
    return segs[keep]


@dataclass(frozen=True)
class PaperSeed:
    """A seed as the PNG export draws it: position, type ("1", "2s", "2a") and kind."""

    s: tuple[float, float]
    type: str
    kind: str


# Dash patterns (dash, gap) in units of the plot side, as in the paper's fig. 11.
SYMMETRY_DASH = (0.008, 0.008)
ANTI_SYMMETRY_DASH = (0.03, 0.012)


def paper_png(
    friction: ArrayLike,
    perimeter: float,
    curves: Mapping[str, Sequence[FloatArray]],
    seeds: Sequence[PaperSeed],
    mu: float | None = None,
    size: int = 900,
    title: str = "C-space diagram",
) -> bytes:
    """The C-space diagram as a PNG in the style of the paper's figs. 7 and 11.

    A light grey contour map of S, the region {S < μ} hatched, the symmetry set (short
    dashes), anti-symmetry set (long dashes) and critical set (solid), type 1 seeds as large
    blobs and type 2 as small ones (saddles open), on a white page with labelled axes.

    Parameters
    ----------
    friction : (n, n) S, axis 0 = s1, axis 1 = s2.
    perimeter : L (the axes run 0 .. L).
    curves : ``{"symmetry": pieces, "anti_symmetry": pieces, "critical": pieces}``, each
        piece an (m, 2) array of (s1, s2).
    seeds : seeds to mark (both (s1, s2) and the mirror (s2, s1) are drawn).
    mu : friction coefficient for the hatched region, or None.
    size : side of the plot square in pixels (the page adds margins).
    """
    margin_l, margin_b, margin_t, margin_r = 90, 80, 60, 30
    w_page, h_page = size + margin_l + margin_r, size + margin_t + margin_b
    page = np.full((h_page, w_page, 3), 255, np.uint8)
    s = np.asarray(friction, dtype=np.float64)
    feasible = s < S_DEGENERATE
    v = np.nan_to_num(s_to_unit(s))
    grey = np.where(feasible, 255 - 95 * v, 200.0)
    # top-down image: row 0 = s2 = L
    img = np.flipud(grey.T)
    img = cv2.resize(img.astype(np.float32), (size, size), interpolation=cv2.INTER_NEAREST)
    big = cv2.resize(s.T[::-1].astype(np.float32), (size, size), interpolation=cv2.INTER_NEAREST)
    finite_big = np.isfinite(big)
    level = np.where(finite_big, np.searchsorted(np.asarray(ISO_LEVELS), np.where(finite_big, big, 0.0)), -1)
    img[_edges(level) & finite_big] = 120
    if mu is not None:
        inside = finite_big & (big < mu)
        yy, xx = np.mgrid[0:size, 0:size]
        hatch = ((xx + yy) % 10) < 2
        img[inside & hatch] = 150
        img[_edges(inside.view(np.int8)) & inside] = 60
    page[margin_t : margin_t + size, margin_l : margin_l + size] = img.astype(np.uint8)[:, :, None]

    def to_px(pts: FloatArray) -> FloatArray:
        x = margin_l + pts[:, 0] / perimeter * size
        y = margin_t + (1.0 - pts[:, 1] / perimeter) * size
        return np.stack([x, y], axis=1)

    styles = {
        "critical": (0.0, 0.0, 2),
        "symmetry": (*SYMMETRY_DASH, 2),
        "anti_symmetry": (*ANTI_SYMMETRY_DASH, 2),
    }
    for name, (dash, gap, thick) in styles.items():
        for piece in curves.get(name, ()):
            px = to_px(np.asarray(piece, dtype=np.float64))
            segs = dashed_segments(px, dash * size, gap * size, step=2.0) if gap > 0 else _polyline(px)
            for a, b in segs:
                cv2.line(page, _pt(a), _pt(b), (0, 0, 0), thick, cv2.LINE_AA)
    for seed in seeds:
        for pair in ((seed.s[0], seed.s[1]), (seed.s[1], seed.s[0])):
            c = _pt(to_px(np.array([pair]))[0])
            r = 9 if seed.type == "1" else 5
            filled = seed.kind != "saddle"
            cv2.circle(page, c, r, (0, 0, 0), -1 if filled else 2, cv2.LINE_AA)
    # frame, ticks, labels
    cv2.rectangle(page, (margin_l, margin_t), (margin_l + size, margin_t + size), (0, 0, 0), 2)
    font = cv2.FONT_HERSHEY_SIMPLEX
    for k in range(5):
        f = k / 4
        x = round(margin_l + f * size)
        y = round(margin_t + (1 - f) * size)
        cv2.line(page, (x, margin_t + size), (x, margin_t + size + 8), (0, 0, 0), 2)
        cv2.line(page, (margin_l - 8, y), (margin_l, y), (0, 0, 0), 2)
        label = _tick_label(k)
        (tw, th), _ = cv2.getTextSize(label, font, 0.6, 1)
        cv2.putText(page, label, (x - tw // 2, margin_t + size + 28), font, 0.6, (0, 0, 0), 1, cv2.LINE_AA)
        cv2.putText(page, label, (margin_l - 14 - tw, y + th // 2), font, 0.6, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(page, "s1 (finger 1)", (margin_l + size // 2 - 70, h_page - 18), font, 0.75, (0, 0, 0), 2, cv2.LINE_AA)
    ylab = np.full((40, 200, 3), 255, np.uint8)
    cv2.putText(ylab, "s2 (finger 2)", (8, 28), font, 0.75, (0, 0, 0), 2, cv2.LINE_AA)
    ylab = cv2.rotate(ylab, cv2.ROTATE_90_COUNTERCLOCKWISE)
    y0 = margin_t + size // 2 - 100
    page[y0 : y0 + 200, 4:44] = np.minimum(page[y0 : y0 + 200, 4:44], ylab)
    text = f"{title}   L = {perimeter:.4g} m" + (f"   mu = {mu:.2f}" if mu is not None else "")
    cv2.putText(page, text, (margin_l, 38), font, 0.7, (0, 0, 0), 2, cv2.LINE_AA)
    return encode_png(page)


def _tick_label(k: int) -> str:
    return ("0", "L/4", "L/2", "3L/4", "L")[k]


def _polyline(px: FloatArray) -> FloatArray:
    return np.stack([px[:-1], px[1:]], axis=1)


def _pt(p: FloatArray) -> tuple[int, int]:
    return round(float(p[0])), round(float(p[1]))
