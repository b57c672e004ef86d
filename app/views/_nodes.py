"""Small helpers shared by the scene views: diffed node updates and colours."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from app.render import dashed_segments
from app.views.layout import polyline_segments, with_z
from graspcore._types import FloatArray

# Colours (RGB).
CONTOUR_RGB = (20, 20, 24)
CONTROL_RGB = (150, 150, 160)
HANDLE_RGB = (202, 110, 10)  # orange, as shown; the handle meshes get mesh_input_rgb(HANDLE_RGB)
HULL_RGB = (70, 150, 230)
TABLE_RGB = (236, 230, 218)
FINGER_RGB = ((220, 50, 50), (40, 90, 220))
CHORD_RGB = (30, 30, 30)
CONE_OK_RGB = (30, 170, 80)
CONE_BAD_RGB = (230, 120, 20)
OSC_RGB = (150, 60, 170)
SYMMETRY_RGB = (255, 255, 255)
ANTI_SYMMETRY_RGB = (255, 120, 40)
CRITICAL_RGB = (15, 15, 15)
SEED_RGB = {"1": (255, 255, 255), "2a": (255, 150, 40), "2s": (230, 70, 200)}
SELECT_RGB = (255, 40, 40)
SEAM_RGB = (255, 60, 60)
CERT_UNKNOWN_RGB = (0, 220, 255)  # cyan: a certificate's unknown boxes (app.certification)


# How a flat toon3 mesh facing the top-view camera shows each colour channel (input -> screen),
# measured in Chromium: viser's lights brighten mid-tones and cap a channel at about 202, so an
# input of (255, 140, 0) shows as mustard (203, 165, 26). Lines, points and images show exactly.
_MESH_IN = (0.0, 10.0, 30.0, 64.0, 128.0, 140.0, 255.0)
_MESH_OUT = (0.0, 33.0, 66.0, 107.0, 158.0, 165.0, 202.0)


def mesh_shown_rgb(rgb: tuple[int, int, int]) -> tuple[int, int, int]:
    """The colour a flat toon3 mesh given ``rgb`` shows on screen (per channel, measured)."""
    out = np.interp(np.asarray(rgb, dtype=np.float64), _MESH_IN, _MESH_OUT)
    return (round(float(out[0])), round(float(out[1])), round(float(out[2])))


def mesh_input_rgb(shown: tuple[int, int, int]) -> tuple[int, int, int]:
    """The colour to give a flat toon3 mesh so that it shows ``shown`` on screen; a colour brighter
    than a mesh can show is first scaled down (same hue) into the range it can."""
    want = np.asarray(shown, dtype=np.float64)
    top = float(want.max())
    if top > _MESH_OUT[-1]:
        want = want * (_MESH_OUT[-1] / top)
    out = np.interp(want, _MESH_OUT, _MESH_IN)
    return (round(float(out[0])), round(float(out[1])), round(float(out[2])))


class Diff:
    """Remembers the last key drawn per node name so unchanged nodes are not re-sent."""

    def __init__(self) -> None:
        self._keys: dict[str, Any] = {}

    def changed(self, name: str, key: Any) -> bool:
        """True (and remember ``key``) if ``key`` differs from the last one for ``name``."""
        old = self._keys.get(name, _MISSING)
        if old is not _MISSING and _same(old, key):
            return False
        self._keys[name] = key
        return True

    def forget(self, name: str) -> None:
        self._keys.pop(name, None)


_MISSING = object()


def _same(a: Any, b: Any) -> bool:
    if type(a) is not type(b):
        return False
    if isinstance(a, np.ndarray):
        return a.shape == b.shape and bool(np.array_equal(a, b))
    if isinstance(a, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    try:
        return bool(a == b)
    except (TypeError, ValueError):
        return a is b


def segments3(points2: ArrayLike, z: float, closed: bool = False) -> FloatArray:
    """A 2D polyline as (m, 2, 3) segments at height z."""
    p = np.asarray(points2, dtype=np.float64)
    if p.shape[0] < 2:
        return np.zeros((0, 2, 3))
    return with_z(polyline_segments(p, closed).reshape(-1, 2), z).reshape(-1, 2, 3)


def dashes3(points2: ArrayLike, z: float, dash: float, gap: float) -> FloatArray:
    """Dashed 2D polyline as (k, 2, 3) segments at height z."""
    segs = dashed_segments(points2, dash, gap)
    if segs.shape[0] == 0:
        return np.zeros((0, 2, 3))
    return with_z(segs.reshape(-1, 2), z).reshape(-1, 2, 3)


def empty_segments() -> FloatArray:
    """A single degenerate segment (viser needs at least one)."""
    return np.zeros((1, 2, 3))


def rot_z(angle: float) -> tuple[float, float, float, float]:
    """Quaternion (wxyz) of a rotation about +z."""
    return (float(np.cos(angle / 2)), 0.0, 0.0, float(np.sin(angle / 2)))


def disc_mesh(radius: float = 1.0, m: int = 24) -> tuple[FloatArray, NDArray[np.int32]]:
    """A flat disc in the xy plane (vertices (m + 1, 3), faces (m, 3)), facing +z."""
    a = np.linspace(0, 2 * np.pi, m, endpoint=False)
    v = np.zeros((m + 1, 3))
    v[1:, 0] = radius * np.cos(a)
    v[1:, 1] = radius * np.sin(a)
    i = np.arange(m)
    f = np.stack([np.zeros(m, np.int32), 1 + i, 1 + (i + 1) % m], axis=1).astype(np.int32)
    return v, f


def diamond_mesh(radius: float = 1.0) -> tuple[FloatArray, NDArray[np.int32]]:
    """A flat diamond (square rotated 45°) in the xy plane, facing +z."""
    v = np.array([[0, 0, 0], [radius, 0, 0], [0, radius, 0], [-radius, 0, 0], [0, -radius, 0]], dtype=np.float64)
    f = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1]], dtype=np.int32)
    return v, f


def ring_mesh(r_in: float, r_out: float, m: int = 32) -> tuple[FloatArray, NDArray[np.int32]]:
    """A flat annulus in the xy plane, facing +z."""
    a = np.linspace(0, 2 * np.pi, m, endpoint=False)
    inner = np.stack([r_in * np.cos(a), r_in * np.sin(a), np.zeros(m)], axis=1)
    outer = np.stack([r_out * np.cos(a), r_out * np.sin(a), np.zeros(m)], axis=1)
    v = np.vstack([inner, outer])
    i = np.arange(m)
    j = (i + 1) % m
    f = np.vstack([np.stack([i, m + i, m + j], 1), np.stack([i, m + j, j], 1)]).astype(np.int32)
    return v, f


def with_z3(segs2: ArrayLike, z: float) -> FloatArray:
    """Segments (m, 2, 2) to (m, 2, 3) at height z."""
    s = np.asarray(segs2, dtype=np.float64)
    return with_z(s.reshape(-1, 2), z).reshape(-1, 2, 3)
