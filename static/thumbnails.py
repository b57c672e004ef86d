"""Thumbnails of the lesson index: the object on its table beside its C-space diagram.

Loaded by the exporter (``app/export_static/site.py``) from this folder; it needs numpy and
OpenCV only. :func:`thumbnail` takes plain arrays (what a lesson's poster holds) and returns an
RGB image, row 0 at the top.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

WIDTH, HEIGHT = 480, 240
TABLE_RGB = (236, 230, 218)
OBJECT_RGB = (196, 150, 98)
OUTLINE_RGB = (20, 20, 24)
FINGER_RGB = ((220, 50, 50), (40, 90, 220))
SEED_RGB = {"1": (255, 255, 255), "2a": (255, 150, 40), "2s": (230, 70, 200)}
BADGE_RGB = (232, 89, 12)
SHIFT = 4  # sub-pixel bits of OpenCV's anti-aliased drawing


def _fixed(points: NDArray[np.float64]) -> NDArray[np.int32]:
    return np.round(points * (1 << SHIFT)).astype(np.int32).reshape(-1, 1, 2)


def thumbnail(
    heat: NDArray[np.uint8],
    outline: NDArray[np.float64],
    fingers: NDArray[np.float64] | None = None,
    seeds: tuple[tuple[float, float, str], ...] = (),
    badge: str = "",
) -> NDArray[np.uint8]:
    """A (HEIGHT, WIDTH, 3) thumbnail.

    Parameters
    ----------
    heat : (n, n, 3) the heat map as the explorer draws it: ``heat[j, i]`` is the colour of
        (s1_i, s2_j), row 0 at s2 = 0.
    outline : (m, 2) the object's outline in its own coordinates (any units, y up).
    fingers : (2, 2) the selected grasp's contact points in the same coordinates, or None.
    seeds : seed markers as (s1 / L, s2 / L, type) in [0, 1).
    badge : a word printed in the top-left corner.
    """
    img = np.empty((HEIGHT, WIDTH, 3), np.uint8)
    img[:] = TABLE_RGB
    half = WIDTH // 2
    pad = 14
    # left half: the object, fitted into the square cell, y up
    pts = np.asarray(outline, dtype=np.float64)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    scale = (min(half, HEIGHT) - 2 * pad) / max(float(np.max(hi - lo)), 1e-12)
    centre = np.array([half / 2, HEIGHT / 2])

    def to_px(p: NDArray[np.float64]) -> NDArray[np.float64]:
        q = (np.asarray(p, dtype=np.float64) - 0.5 * (lo + hi)) * scale
        return np.stack([centre[0] + q[:, 0], centre[1] - q[:, 1]], axis=1)

    ring = _fixed(to_px(pts))
    cv2.fillPoly(img, [ring], OBJECT_RGB, lineType=cv2.LINE_AA, shift=SHIFT)
    cv2.polylines(img, [ring], True, OUTLINE_RGB, 2, lineType=cv2.LINE_AA, shift=SHIFT)
    if fingers is not None:
        f = to_px(np.asarray(fingers, dtype=np.float64))
        (ax, ay), (bx, by) = (tuple(int(v) for v in p) for p in _fixed(f)[:, 0])
        cv2.line(img, (ax, ay), (bx, by), (30, 30, 30), 2, cv2.LINE_AA, SHIFT)
        for i in range(2):
            c = tuple(int(v) for v in _fixed(f[i : i + 1])[0, 0])
            cv2.circle(img, c, 7 << SHIFT, FINGER_RGB[i], -1, cv2.LINE_AA, SHIFT)
    # right half: the C-space square, s1 to the right, s2 up
    side = HEIGHT - 2 * pad
    x0, y0 = half + (half - side) // 2, pad
    square = cv2.resize(np.ascontiguousarray(heat[::-1]), (side, side), interpolation=cv2.INTER_AREA)
    img[y0 : y0 + side, x0 : x0 + side] = square
    cv2.rectangle(img, (x0, y0), (x0 + side - 1, y0 + side - 1), (255, 60, 60), 1)
    for s1, s2, typ in seeds:
        for a, b in ((s1, s2), (s2, s1)):
            c = (int((x0 + a * side) * (1 << SHIFT)), int((y0 + (1 - b) * side) * (1 << SHIFT)))
            r = 5 if typ == "1" else 4
            cv2.circle(img, c, (r + 1) << SHIFT, (0, 0, 0), -1, cv2.LINE_AA, SHIFT)
            cv2.circle(img, c, r << SHIFT, SEED_RGB.get(typ, (200, 200, 200)), -1, cv2.LINE_AA, SHIFT)
    if badge:
        (tw, th), _ = cv2.getTextSize(badge, cv2.FONT_HERSHEY_SIMPLEX, 0.5, 1)
        cv2.rectangle(img, (6, 6), (6 + tw + 10, 6 + th + 10), BADGE_RGB, -1)
        cv2.putText(img, badge, (11, 11 + th), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
    return img


def encode(img: NDArray[np.uint8], quality: int = 85) -> bytes:
    """JPEG bytes of an RGB image."""
    ok, buf = cv2.imencode(".jpg", np.ascontiguousarray(img[:, :, ::-1]), [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise ValueError("could not encode the thumbnail")
    return buf.tobytes()
