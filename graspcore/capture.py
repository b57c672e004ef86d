"""Capture: an object's outline from a photograph, as a contour.

The pipeline is segmentation (a binary mask of the object), the outer boundary of the mask
(``cv2.findContours``), sub-pixel refinement of every boundary point along its normal to the
maximum of the image gradient, and a periodic B-spline fit (:func:`graspcore.contour.fit_points`)
with a given number of control points or one chosen from the fit residual. The refinement runs
twice: first along the normals of the pixel chain, then along those of the fitted spline.

Coordinates
-----------
*Image coordinates* ``(x, y)``: ``x`` is the column and ``y`` the row (downwards); pixel centres
are at whole numbers, so the image covers ``[-0.5, W - 0.5] x [-0.5, H - 0.5]``.
*Plane coordinates* ``(X, Y)``, metres with y up (MATH.md's contour frame):
``X = (x + 0.5) s``, ``Y = (H - 0.5 - y) s`` with ``s`` metres per pixel, so the image covers
``[0, W s] x [0, H s]`` with its lower-left corner at the origin. A contour in plane
coordinates with ``s = 1`` is measured in pixels.

Images are numpy arrays ``(H, W)`` (grey) or ``(H, W, 3|4)`` (RGB[A], alpha ignored) of
``uint8``, ``uint16`` or floats (floats in [0, 1] are taken as 0..255 / 255). Every failure is a
:class:`ContourError` with one sentence ("no object found", "the object touches the image
border", ...).
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from graspcore._types import FloatArray
from graspcore.contour import Contour, FitResult, fit_points
from graspcore.errors import ContourError

if TYPE_CHECKING:
    from graspcore.outline_fit import OutlineFit

F32Array = NDArray[np.float32]
Method = Literal["otsu", "adaptive", "edges", "grabcut"]

METHODS: tuple[Method, ...] = ("otsu", "adaptive", "edges", "grabcut")
MAX_IMAGE_BYTES = 20 * 1024 * 1024
MAX_IMAGE_PIXELS = 40_000_000
MIN_IMAGE_SIDE = 16
DEFAULT_SCALE = 1e-3  # metres per pixel when none is given (1 px = 1 mm)
# Candidate control-point counts for the automatic choice (smallest that fits to the noise floor).
CONTROL_COUNTS = (8, 10, 12, 14, 16, 20, 24, 28, 32, 40, 48, 56, 64, 80, 96, 112, 128)
MIN_CONTROL, MAX_CONTROL = 4, 512
# Sub-pixel refinement: smoothing of the feature image (px), profile half-widths (px), sample step.
EDGE_SIGMA = 1.0
REFINE_HALF_WIDTH = (8.0, 5.0, 2.5)
REFINE_STEP = 0.25
# The automatic count: the residual may exceed the floor (the finest fit's RMS) by this factor + offset.
RESIDUAL_FACTOR = 1.1
RESIDUAL_SLACK_PX = 0.02
# Shadows: background darkened by a factor in this range, colour kept, counts this much.
SHADOW_RANGE = (0.35, 1.06)
SHADOW_WEIGHT = 0.1
# An object's contrast must exceed the background's spread this many times (noise gives ~3).
MIN_SEPARATION = 5.0
# Components smaller than this fraction of the largest are clutter, not candidate objects.
CANDIDATE_FRACTION = 0.08
# ArUco scale markers: the default dictionary and printed side (the black square's outer edge).
MARKER_DICTIONARIES = ("DICT_4X4_50", "DICT_5X5_100", "DICT_6X6_250", "DICT_7X7_1000", "DICT_ARUCO_ORIGINAL")
DEFAULT_MARKER_DICT = "DICT_4X4_50"
DEFAULT_MARKER_SIDE = 0.040  # metres
# A marker is painted out over its square grown by this factor about its centre (its white quiet zone).
MARKER_GROW = 1.5

_PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
_JPEG_MAGIC = b"\xff\xd8\xff"


# =========================================================================== image input
def sniff_media(data: bytes) -> str | None:
    """The kind of an uploaded file, decided by its content.

    Returns
    -------
    "png", "jpeg", "mp4", "avi", "zip", or None for anything else.
    """
    head = bytes(data[:16])
    if head.startswith(_PNG_MAGIC):
        return "png"
    if head.startswith(_JPEG_MAGIC):
        return "jpeg"
    if len(head) >= 12 and head[4:8] == b"ftyp":
        return "mp4"
    if head.startswith(b"RIFF") and head[8:12] == b"AVI ":
        return "avi"
    if head.startswith(b"PK\x03\x04"):
        return "zip"
    return None


def _image_size_from_header(data: bytes, kind: str) -> tuple[int, int] | None:
    """(width, height) read from a PNG IHDR or a JPEG SOF marker, None if not found.

    A PNG's IHDR must be its first chunk, and a JPEG's frame header (SOF) must come before its
    first scan (SOS), so the decoders cannot read an image this finds no size in either.
    """
    if kind == "png":
        if len(data) < 24 or data[12:16] != b"IHDR":
            return None
        w, h = struct.unpack(">II", data[16:24])
        return int(w), int(h)
    i = 2
    n = len(data)
    while i + 9 < n:
        if data[i] != 0xFF:
            i += 1
            continue
        marker = data[i + 1]
        if marker in (0xD8, 0x01) or 0xD0 <= marker <= 0xD7 or marker == 0xFF:
            i += 1 if marker == 0xFF else 2
            continue
        if marker in (0xD9, 0xDA):  # end of image, or a scan before any frame header
            return None
        length = struct.unpack(">H", data[i + 2 : i + 4])[0]
        if length < 2:  # a segment's length counts its own two bytes
            return None
        if marker in (0xC0, 0xC1, 0xC2, 0xC3, 0xC5, 0xC6, 0xC7, 0xC9, 0xCA, 0xCB, 0xCD, 0xCE, 0xCF):
            h, w = struct.unpack(">HH", data[i + 5 : i + 9])
            return int(w), int(h)
        i += 2 + length
    return None


def _check_pixels(w: int, h: int) -> None:
    if w * h > MAX_IMAGE_PIXELS:
        raise ContourError(
            f"the image is too large ({w} x {h} pixels; the limit is {MAX_IMAGE_PIXELS / 1e6:.0f} megapixels)"
        )


def decode_image(data: bytes) -> NDArray[np.uint8]:
    """Decode an uploaded PNG or JPEG (checked by content, at most 20 MiB) to RGB ``(H, W, 3)``.

    The size in pixels is read from the header and checked against ``MAX_IMAGE_PIXELS`` before
    anything is decoded (a small file can hold a huge picture); a file with no size in its
    header is refused undecoded, and the decoded picture is checked again before it is used.

    Raises
    ------
    ContourError
        Too large, not a PNG/JPEG, corrupt, or too small/large in pixels.
    """
    if len(data) > MAX_IMAGE_BYTES:
        raise ContourError(f"the image file is too large ({len(data)} bytes; the limit is {MAX_IMAGE_BYTES})")
    kind = sniff_media(data)
    if kind not in ("png", "jpeg"):
        raise ContourError("not a PNG or JPEG image")
    size = _image_size_from_header(data, kind)
    if size is None:
        raise ContourError(f"the {kind.upper()} image is corrupt or truncated (its header gives no size)")
    _check_pixels(*size)
    buf = np.frombuffer(data, dtype=np.uint8)
    img = cv2.imdecode(buf, cv2.IMREAD_COLOR)
    if img is None:
        raise ContourError(f"the {kind.upper()} image is corrupt or truncated")
    _check_pixels(img.shape[1], img.shape[0])  # the header may not be what the decoder read
    rgb = cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
    check_image(rgb)
    return np.asarray(rgb, dtype=np.uint8)


def check_image(image: ArrayLike) -> NDArray[np.generic]:
    """Validate an image array (see the module docstring) and return it as an ndarray."""
    arr = np.asarray(image)
    if arr.ndim == 3 and arr.shape[2] == 1:
        arr = arr[:, :, 0]
    if arr.ndim not in (2, 3) or (arr.ndim == 3 and arr.shape[2] not in (3, 4)):
        raise ContourError(f"an image must be an (H, W) or (H, W, 3) array, got shape {arr.shape}")
    if arr.dtype.kind not in "uif" or arr.dtype == np.bool_:
        raise ContourError("image pixels must be numbers")
    h, w = arr.shape[:2]
    if min(h, w) < MIN_IMAGE_SIDE:
        raise ContourError(f"the image is too small ({w} x {h} pixels; at least {MIN_IMAGE_SIDE} x {MIN_IMAGE_SIDE})")
    _check_pixels(w, h)
    return arr


def to_float(image: ArrayLike) -> F32Array:
    """An image as float32 ``(H, W, C)`` on the 0..255 scale (C = 1 or 3; alpha dropped)."""
    arr = check_image(image)
    if arr.ndim == 3 and arr.shape[2] == 4:
        arr = arr[:, :, :3]
    if arr.dtype == np.uint8:
        out = arr.astype(np.float32)
    elif arr.dtype == np.uint16:
        out = arr.astype(np.float32) / 257.0
    else:
        out = arr.astype(np.float32)
        finite = np.isfinite(out)
        if not finite.all():
            raise ContourError("the image has pixels that are not finite numbers")
        if out.size and float(out.max()) <= 1.0:
            out = out * 255.0
    if out.ndim == 2:
        out = out[:, :, None]
    return np.ascontiguousarray(out)


def to_rgb8(image: ArrayLike) -> NDArray[np.uint8]:
    """An image as uint8 RGB ``(H, W, 3)`` (grey is repeated, alpha dropped)."""
    f = to_float(image)
    if f.shape[2] == 1:
        f = np.repeat(f, 3, axis=2)
    return np.clip(f + 0.5, 0, 255).astype(np.uint8)


# =========================================================================== coordinates
def image_to_plane(points: ArrayLike, height: int, scale: float = 1.0) -> FloatArray:
    """Image coordinates ``(x, y)`` (m, 2) to plane coordinates (metres, y up); see the module docstring."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    return np.stack([(p[:, 0] + 0.5) * scale, (height - 0.5 - p[:, 1]) * scale], axis=1)


def plane_to_image(points: ArrayLike, height: int, scale: float = 1.0) -> FloatArray:
    """Plane coordinates (m, 2) back to image coordinates ``(x, y)``."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    return np.stack([p[:, 0] / scale - 0.5, height - 0.5 - p[:, 1] / scale], axis=1)


def contour_to_image(contour: Contour, height: int, scale: float = 1.0) -> FloatArray:
    """The control points of a plane contour in image coordinates (n, 2)."""
    return plane_to_image(contour.spline_control_points, height, scale)


def contour_from_image_points(control_points: ArrayLike, height: int, scale: float = 1.0) -> Contour:
    """A plane contour (metres) from control points given in image coordinates."""
    return Contour.from_control_points(image_to_plane(control_points, height, scale))


def scale_from_length(p0: ArrayLike, p1: ArrayLike, length: float) -> float:
    """Metres per pixel from two image points ``length`` metres apart.

    Raises
    ------
    ContourError
        The points coincide or the length is not a positive number.
    """
    d = float(np.hypot(*(np.asarray(p1, dtype=np.float64) - np.asarray(p0, dtype=np.float64))))
    if not math.isfinite(length) or length <= 0:
        raise ContourError("the known length must be a positive number of metres")
    if not d >= 0.5:
        raise ContourError("the two marked points are less than half a pixel apart")
    return float(length / d)


def check_scale(scale: float) -> float:
    """Validate a metres-per-pixel scale (positive, finite, 1e-7 .. 10)."""
    s = float(scale)
    if not math.isfinite(s) or not 1e-7 <= s <= 10.0:
        raise ContourError(f"the scale must be between 1e-7 and 10 metres per pixel, got {scale}")
    return s


# =========================================================================== scale
@dataclass(frozen=True, eq=False)
class Marker:
    """An ArUco marker found in an image.

    Attributes
    ----------
    id : the marker's id in its dictionary.
    dictionary : the dictionary's OpenCV name (e.g. "DICT_4X4_50").
    corners : (4, 2) corners of its black square in image coordinates, sub-pixel, in the
        detector's order (clockwise in the image from the marker's top-left).
    side_px : the mean length of the four sides (pixels).
    """

    id: int
    dictionary: str
    corners: FloatArray
    side_px: float

    @property
    def centre(self) -> FloatArray:
        """(2,) the mean of the corners (image coordinates)."""
        return self.corners.mean(axis=0)

    def region(self, grow: float = MARKER_GROW) -> FloatArray:
        """(4, 2) the square grown by ``grow`` about its centre (image coordinates)."""
        c = self.centre
        return c + grow * (self.corners - c)


@dataclass(frozen=True)
class Scale:
    """The metres per pixel used for a picture and where the number came from.

    Attributes
    ----------
    m_per_px : metres per pixel.
    source : "marker" (measured from an ArUco marker of stated side), "entered" (typed in by
        the user) or "length" (two points the user marked a known length apart).
    marker_side : the marker's stated side in metres (source "marker"), else None.
    marker_id, dictionary : the marker measured (source "marker"), else None.
    """

    m_per_px: float
    source: Literal["marker", "entered", "length"]
    marker_side: float | None = None
    marker_id: int | None = None
    dictionary: str | None = None

    def describe(self) -> str:
        """One phrase: "ArUco marker 40 mm: 0.184 mm/px" or "entered by you: 0.2 mm/px"."""
        mm = f"{self.m_per_px * 1e3:.4g} mm/px"
        if self.source == "marker":
            return f"ArUco marker {(self.marker_side or 0.0) * 1e3:g} mm: {mm}"
        if self.source == "length":
            return f"known length marked by you: {mm}"
        return f"entered by you: {mm}"

    def to_dict(self) -> dict[str, object]:
        """The scale for a JSON document (metres per pixel, its source and the description)."""
        d: dict[str, object] = {"m_per_px": self.m_per_px, "mm_per_px": self.m_per_px * 1e3, "source": self.source}
        if self.source == "marker":
            d.update(marker_side_m=self.marker_side, marker_id=self.marker_id, dictionary=self.dictionary)
        d["text"] = self.describe()
        return d


def _aruco_dictionary(dictionary: str) -> object:
    if dictionary not in MARKER_DICTIONARIES:
        raise ContourError(f"unknown ArUco dictionary {dictionary!r} (use {', '.join(MARKER_DICTIONARIES)})")
    return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary))


def find_markers(image: ArrayLike, dictionary: str = DEFAULT_MARKER_DICT) -> list[Marker]:
    """The ArUco markers of ``dictionary`` in an image, largest first.

    Corners are refined to sub-pixel accuracy (``CORNER_REFINE_SUBPIX``).

    Raises
    ------
    ContourError
        An unknown dictionary name or a bad image.
    """
    dic = _aruco_dictionary(dictionary)
    grey = cv2.cvtColor(to_rgb8(image), cv2.COLOR_RGB2GRAY)
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    detector = cv2.aruco.ArucoDetector(dic, params)  # type: ignore[arg-type]
    corners, ids, _ = detector.detectMarkers(grey)
    if ids is None:
        return []
    out = []
    for c, i in zip(corners, np.asarray(ids).ravel(), strict=True):
        q = np.asarray(c, dtype=np.float64).reshape(4, 2)
        side = float(np.mean(np.hypot(*(np.roll(q, -1, axis=0) - q).T)))
        out.append(Marker(int(i), dictionary, q, side))
    return sorted(out, key=lambda m: -m.side_px)


def check_marker_side(side: float) -> float:
    """Validate a marker side in metres (positive, finite, 1 mm .. 2 m)."""
    s = float(side)
    if not math.isfinite(s) or not 1e-3 <= s <= 2.0:
        raise ContourError(f"the marker side must be between 1 mm and 2 m, got {side * 1e3:g} mm")
    return s


def marker_scale(
    image: ArrayLike, side: float = DEFAULT_MARKER_SIDE, dictionary: str = DEFAULT_MARKER_DICT
) -> Scale | None:
    """The scale measured from the largest ArUco marker in the image, or None if there is none.

    Parameters
    ----------
    image : the photograph.
    side : the printed side of the marker's black square, metres.
    dictionary : the marker's ArUco dictionary (a name in :data:`MARKER_DICTIONARIES`).

    The marker must lie in the object's plane and face the camera: its mean side in pixels
    gives ``side / side_px`` metres per pixel.
    """
    side = check_marker_side(side)
    markers = find_markers(image, dictionary)
    if not markers:
        return None
    m = markers[0]
    return Scale(check_scale(side / m.side_px), "marker", side, m.id, dictionary)


def entered_scale(m_per_px: float) -> Scale:
    """A scale the user typed in (metres per pixel, checked)."""
    return Scale(check_scale(m_per_px), "entered")


def hide_markers(image: ArrayLike, markers: list[Marker]) -> NDArray[np.uint8]:
    """The image (uint8 RGB) with each marker's grown square painted in the median colour of
    a ring around it, so that segmentation neither thresholds against its black squares nor
    takes it for an object."""
    out = to_rgb8(image).copy()
    h, w = out.shape[:2]
    for m in markers:
        inner = np.zeros((h, w), np.uint8)
        outer = np.zeros((h, w), np.uint8)
        cv2.fillConvexPoly(inner, np.round(m.region(MARKER_GROW)).astype(np.int32), (1,))
        cv2.fillConvexPoly(outer, np.round(m.region(MARKER_GROW * 1.25)).astype(np.int32), (1,))
        ring = (outer > 0) & (inner == 0)
        if ring.any():
            out[inner > 0] = np.median(out[ring], axis=0).astype(np.uint8)
    return out


def _marker_mask(markers: list[Marker], shape: tuple[int, int]) -> NDArray[np.bool_]:
    """Pixels of the markers' grown squares, widened by two pixels."""
    m = np.zeros(shape, np.uint8)
    for mk in markers:
        cv2.fillConvexPoly(m, np.round(mk.region(MARKER_GROW)).astype(np.int32), (1,))
    return np.asarray(cv2.dilate(m, np.ones((5, 5), np.uint8)), dtype=bool)


# =========================================================================== segmentation
def _smooth(img: F32Array, sigma: float) -> F32Array:
    out = cv2.GaussianBlur(img, (0, 0), sigmaX=float(sigma), borderType=cv2.BORDER_REPLICATE)
    return np.asarray(out, dtype=np.float32).reshape(img.shape)


def background_model(img: F32Array, margin: int | None = None) -> F32Array:
    """A smooth background image (quadratic in x, y per channel) fitted to the border strip.

    Robust: each of three least-squares passes uses only the strip pixels within 3 robust
    deviations of the previous model (the first model is the strip's median colour).
    """
    h, w, c = img.shape
    b = margin if margin is not None else max(3, round(0.03 * min(h, w)))
    strip = np.zeros((h, w), dtype=bool)
    strip[:b, :] = strip[-b:, :] = True
    strip[:, :b] = strip[:, -b:] = True
    ys, xs = np.nonzero(strip)
    step = max(1, ys.size // 20000)
    ys, xs = ys[::step], xs[::step]
    u, v = xs / max(w - 1, 1) - 0.5, ys / max(h - 1, 1) - 0.5
    basis = np.stack([np.ones_like(u), u, v, u * u, u * v, v * v], axis=1)
    vals = img[ys, xs].reshape(-1, c).astype(np.float64)
    # start from the median colour (robust to an object crossing the border), then refit the
    # quadratic to the pixels close to the current model
    res = np.linalg.norm(vals - np.median(vals, axis=0), axis=1)
    coef = np.zeros((6, c))
    for _ in range(3):
        keep = res < 3.0 * 1.4826 * float(np.median(res)) + 2.0
        if keep.sum() < 12:
            keep[:] = True
        coef = np.linalg.lstsq(basis[keep], vals[keep], rcond=None)[0]
        res = np.linalg.norm(vals - basis @ coef, axis=1)
    gu = (np.arange(w) / max(w - 1, 1) - 0.5).astype(np.float64)
    gv = (np.arange(h) / max(h - 1, 1) - 0.5).astype(np.float64)
    uu, vv = np.meshgrid(gu, gv)
    full = np.stack([np.ones_like(uu), uu, vv, uu * uu, uu * vv, vv * vv], axis=-1)
    return (full @ coef).astype(np.float32)


def contrast_images(image: ArrayLike) -> tuple[F32Array, F32Array]:
    """Colour distance of each pixel from the fitted background, float32 ``(H, W)``: plain,
    and with shadows discounted.

    In the second, a darkening of the background that keeps its colour (a shadow:
    ``I = k bg`` with ``SHADOW_RANGE[0] <= k <= 1``) counts only ``SHADOW_WEIGHT`` of its
    distance: the residual from the best such ``k bg`` is used instead, plus that small term.
    """
    img = to_float(image)
    sm = _smooth(img, max(1.0, min(img.shape[:2]) / 400.0))
    bg = background_model(sm)
    plain = np.sqrt(np.einsum("ijk,ijk->ij", sm - bg, sm - bg))
    bb = np.einsum("ijk,ijk->ij", bg, bg)
    k = np.clip(np.einsum("ijk,ijk->ij", sm, bg) / np.maximum(bb, 1e-6), SHADOW_RANGE[0], SHADOW_RANGE[1])
    resid = sm - k[..., None] * bg
    dark = SHADOW_WEIGHT * np.maximum(1.0 - k, 0.0) * np.sqrt(bb)
    free = np.sqrt(np.einsum("ijk,ijk->ij", resid, resid) + dark**2)
    # a dark background shows no shadows worth removing
    free = np.where(bb < 40.0**2, plain, free)
    return plain.astype(np.float32), free.astype(np.float32)


def contrast_image(image: ArrayLike, shadows: bool = False) -> F32Array:
    """One of :func:`contrast_images` (``shadows``: the shadow-discounting one)."""
    return contrast_images(image)[1 if shadows else 0]


def _to_u8(d: F32Array) -> NDArray[np.uint8]:
    top = float(np.percentile(d, 99.9))
    if not top > 1e-6:
        raise ContourError("no object found (the image is uniform)")
    return np.clip(d * (255.0 / top), 0, 255).astype(np.uint8)


def _u8(a: object) -> NDArray[np.uint8]:
    """An OpenCV result as a uint8 ndarray (for the type checker; no copy)."""
    return np.asarray(a, dtype=np.uint8)


def _fill_holes(mask: NDArray[np.uint8]) -> NDArray[np.uint8]:
    h, w = mask.shape
    pad = np.zeros((h + 2, w + 2), np.uint8)
    pad[1:-1, 1:-1] = mask
    flood = pad.copy()
    ff_mask = np.zeros((h + 4, w + 4), np.uint8)
    cv2.floodFill(flood, ff_mask, (0, 0), (255,))
    holes = cv2.bitwise_not(flood)[1:-1, 1:-1]
    return _u8(cv2.bitwise_or(mask, holes))


def _clean(mask: NDArray[np.uint8], radius: int) -> NDArray[np.uint8]:
    if radius > 0:
        k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))
        mask = _u8(cv2.morphologyEx(mask, cv2.MORPH_OPEN, k))
        mask = _u8(cv2.morphologyEx(mask, cv2.MORPH_CLOSE, k))
    return _fill_holes(mask)


def _normalise_box(box: ArrayLike | None, shape: tuple[int, ...]) -> tuple[int, int, int, int] | None:
    """A box ``(x0, y0, x1, y1)`` in image coordinates, clipped, as integers; None if absent."""
    if box is None:
        return None
    b = np.asarray(box, dtype=np.float64).reshape(-1)
    if b.size != 4 or not np.all(np.isfinite(b)):
        raise ContourError("a box must be four numbers (x0, y0, x1, y1)")
    h, w = shape[:2]
    x0, x1 = sorted((b[0], b[2]))
    y0, y1 = sorted((b[1], b[3]))
    x0, y0 = max(0, math.floor(x0)), max(0, math.floor(y0))
    x1, y1 = min(w - 1, math.ceil(x1)), min(h - 1, math.ceil(y1))
    if x1 - x0 < 8 or y1 - y0 < 8:
        raise ContourError("the box is too small (draw it around the whole object)")
    return int(x0), int(y0), int(x1), int(y1)


def _grabcut(image: ArrayLike, box: tuple[int, int, int, int] | None) -> NDArray[np.uint8]:
    rgb = to_rgb8(image)
    h, w = rgb.shape[:2]
    f = min(1.0, 480.0 / max(h, w))
    small = (
        cv2.resize(rgb, (max(1, round(w * f)), max(1, round(h * f))), interpolation=cv2.INTER_AREA) if f < 1 else rgb
    )
    sh, sw = small.shape[:2]
    if box is None:
        m = max(2, round(0.04 * min(sh, sw)))
        rect = (m, m, sw - 2 * m, sh - 2 * m)
    else:
        x0, y0, x1, y1 = (round(v * f) for v in box)
        rect = (x0, y0, max(2, x1 - x0), max(2, y1 - y0))
    gc = np.zeros((sh, sw), np.uint8)
    bgd = np.zeros((1, 65), np.float64)
    fgd = np.zeros((1, 65), np.float64)
    bgr = cv2.cvtColor(small, cv2.COLOR_RGB2BGR)
    try:
        cv2.grabCut(bgr, gc, rect, bgd, fgd, 5, cv2.GC_INIT_WITH_RECT)
    except cv2.error as exc:
        raise ContourError("GrabCut could not separate an object inside the box") from exc
    fg = np.where((gc == cv2.GC_FGD) | (gc == cv2.GC_PR_FGD), 255, 0).astype(np.uint8)
    if f < 1:
        fg = cv2.resize(fg, (w, h), interpolation=cv2.INTER_LINEAR)
        fg = np.where(fg >= 128, 255, 0).astype(np.uint8)
    return fg


def raw_mask(
    image: ArrayLike, method: Method = "otsu", box: ArrayLike | None = None, shadows: bool = True
) -> NDArray[np.uint8]:
    """The thresholded foreground (uint8 0/255, all components, before the object is chosen).

    ``shadows``: threshold the shadow-discounting distance (see :func:`contrast_images`).
    """
    if method not in METHODS:
        raise ContourError(f"unknown segmentation method {method!r} (use {', '.join(METHODS)})")
    img = check_image(image)
    b = _normalise_box(box, img.shape)
    if method == "grabcut":
        return _clean(_grabcut(img, b), _radius(img.shape))
    return _threshold(contrast_image(img, shadows), method, b)


def _radius(shape: tuple[int, ...]) -> int:
    return max(1, round(min(shape[0], shape[1]) / 320))


def _threshold(d: F32Array, method: Method, b: tuple[int, int, int, int] | None) -> NDArray[np.uint8]:
    """Foreground of a contrast image by Otsu, an adaptive threshold or edges."""
    d8 = _to_u8(d)
    h, w = d8.shape
    radius = _radius(d8.shape)
    level, otsu = cv2.threshold(d8, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    lo, hi = d8[d8 <= level], d8[d8 > level]
    if hi.size == 0 or lo.size == 0 or float(hi.mean() - lo.mean()) < MIN_SEPARATION * max(float(lo.std()), 1.0):
        raise ContourError("no object found (nothing stands out from the background)")
    if method == "otsu":
        m = otsu
    elif method == "adaptive":
        block = max(15, (min(h, w) // 2) | 1)
        m = cv2.adaptiveThreshold(d8, 255, cv2.ADAPTIVE_THRESH_GAUSSIAN_C, cv2.THRESH_BINARY, block, -0.3 * level)
        # pixels standing out from their neighbourhood, and those standing out from the whole image
        m = cv2.bitwise_or(m, np.where(d8 > 1.2 * level, 255, 0).astype(np.uint8))
        m = _fill_holes(_u8(cv2.morphologyEx(m, cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8))))
    else:  # edges
        sm = cv2.GaussianBlur(d8, (0, 0), 1.5)
        edges = cv2.Canny(sm, max(1.0, 1.0 * level), max(2.0, 2.0 * level), L2gradient=True)
        k = 2 * radius + 1
        closed = _u8(cv2.dilate(edges, np.ones((k, k), np.uint8), iterations=2))
        m = cv2.erode(_fill_holes(closed), np.ones((k, k), np.uint8), iterations=2)
    if b is not None:
        keep = np.zeros_like(m)
        keep[b[1] : b[3] + 1, b[0] : b[2] + 1] = 255
        m = cv2.bitwise_and(m, keep)
    return _clean(_u8(m), radius)


@dataclass(frozen=True)
class ObjectCandidate:
    """One object found in a picture (a connected component of the foreground).

    Attributes
    ----------
    number : its number in the listing, 1 for the largest.
    area_px : its area in pixels (holes filled).
    bbox : ``(x0, y0, x1, y1)`` its bounding box in pixels (inclusive, image coordinates).
    centroid : ``(x, y)`` its centre of area (image coordinates).
    """

    number: int
    area_px: int
    bbox: tuple[int, int, int, int]
    centroid: tuple[float, float]

    def contains(self, x: float, y: float) -> bool:
        """Whether the image point ``(x, y)`` is inside the bounding box."""
        x0, y0, x1, y1 = self.bbox
        return x0 - 0.5 <= x <= x1 + 0.5 and y0 - 0.5 <= y <= y1 + 0.5

    def describe(self, scale: float | None = None) -> str:
        """ "2: 12.5 cm², 180 × 95 px at (412, 230)" (the area in cm² when ``scale`` (m/px) is given)."""
        x0, y0, x1, y1 = self.bbox
        area = f"{self.area_px} px" if scale is None else f"{self.area_px * scale * scale * 1e4:.3g} cm²"
        return f"{self.number}: {area}, {x1 - x0 + 1} × {y1 - y0 + 1} px at ({x0}, {y0})"

    def to_dict(self) -> dict[str, object]:
        return {"number": self.number, "area_px": self.area_px, "bbox_px": list(self.bbox)}


class SeveralObjectsError(ContourError):
    """The picture holds several objects and none was chosen; ``objects`` lists them."""

    def __init__(self, objects: tuple[ObjectCandidate, ...]) -> None:
        super().__init__(f"{len(objects)} objects found: choose one (" + "; ".join(o.describe() for o in objects) + ")")
        self.objects = objects


Components = tuple[NDArray[np.int32], list[tuple[int, ObjectCandidate]]]


def _components(
    mask: NDArray[np.uint8], box: tuple[int, int, int, int] | None = None, exclude: NDArray[np.bool_] | None = None
) -> Components:
    """The candidate objects of a foreground mask: components clear of the border and of
    ``exclude`` (the markers), at least ``CANDIDATE_FRACTION`` of the largest, largest first.

    Returns
    -------
    (labels (H, W), [(label, candidate), ...]).

    Raises
    ------
    ContourError
        "no object found" (nothing large enough) or "the object touches the image border"
        (the dominant component touches it and no other is comparable).
    """
    h, w = mask.shape
    count, labels, stats, cents = cv2.connectedComponentsWithStats((mask > 0).astype(np.uint8), connectivity=8)
    labels = np.asarray(labels, dtype=np.int32)
    min_area = max(64, int(2e-4 * h * w))
    hit = set() if exclude is None or not exclude.any() else set(np.unique(labels[exclude]).tolist())
    found: list[tuple[int, int]] = []
    border_area = 0
    for i in range(1, count):
        x, y, bw, bh, area = (int(v) for v in stats[i])
        if area < min_area or i in hit:
            continue
        if x <= 0 or y <= 0 or x + bw >= w or y + bh >= h:
            border_area = max(border_area, area)
        else:
            found.append((area, i))
    if not found:
        if border_area:
            raise ContourError("the object touches the image border (move it fully into view)")
        raise ContourError("no object found")
    found.sort(reverse=True)
    best_area = found[0][0]
    if border_area > 3 * best_area and border_area > 0.02 * h * w and box is None:
        raise ContourError("the object touches the image border (move it fully into view)")
    if best_area > 0.9 * h * w:
        raise ContourError("no object found (the whole image looks like one region)")
    out = []
    for area, i in found:
        if area < CANDIDATE_FRACTION * best_area:
            break
        x, y, bw, bh, _ = (int(v) for v in stats[i])
        cand = ObjectCandidate(
            len(out) + 1, area, (x, y, x + bw - 1, y + bh - 1), (float(cents[i][0]), float(cents[i][1]))
        )
        out.append((i, cand))
    return labels, out


def _pick(comps: Components, number: int | None, ask: bool) -> NDArray[np.bool_]:
    labels, found = comps
    if number is not None:
        if not 1 <= number <= len(found):
            raise ContourError(
                f"there is no object {number}: the picture shows {len(found)} (numbered 1 to {len(found)})"
            )
        return labels == found[number - 1][0]
    if ask and len(found) > 1:
        raise SeveralObjectsError(tuple(c for _, c in found))
    return labels == found[0][0]


def select_object(
    mask: NDArray[np.uint8],
    box: tuple[int, int, int, int] | None = None,
    number: int | None = None,
    ask: bool = False,
    exclude: NDArray[np.bool_] | None = None,
) -> NDArray[np.bool_]:
    """The object among the mask's connected components: object ``number`` of the listing
    (1 = the largest clear of the border), or with ``number`` None the largest one, or with
    ``ask`` a :class:`SeveralObjectsError` when there are several.

    Raises
    ------
    ContourError
        "no object found" (nothing large enough) or "the object touches the image border"
        (the dominant component touches it and no other is comparable); no object ``number``.
    """
    return _pick(_components(mask, box, exclude), number, ask)


def _segment_components(
    img: NDArray[np.generic], method: Method, box: ArrayLike | None, exclude: NDArray[np.bool_] | None
) -> Components:
    b = _normalise_box(box, img.shape)
    if method not in METHODS:
        raise ContourError(f"unknown segmentation method {method!r} (use {', '.join(METHODS)})")
    if method == "grabcut":
        return _components(raw_mask(img, method, box), b, exclude)
    # shadows discounted first; the plain distance if that loses most of the objects (a grey
    # object on a background of its own colour looks like a shadow)
    d_plain, d_free = contrast_images(img)
    try:
        plain: Components | None = _components(_threshold(d_plain, method, b), b, exclude)
    except ContourError:
        plain = None
    try:
        free = _components(_threshold(d_free, method, b), b, exclude)
    except ContourError:
        if plain is None:
            raise
        return plain
    if plain is None:
        return free

    def union(c: Components) -> NDArray[np.bool_]:
        return np.isin(c[0], [i for i, _ in c[1]])

    u_plain = union(plain)
    overlap = np.count_nonzero(union(free) & u_plain)
    return free if overlap >= 0.6 * np.count_nonzero(u_plain) else plain


def find_objects(
    image: ArrayLike,
    method: Method = "otsu",
    box: ArrayLike | None = None,
    dictionary: str | None = DEFAULT_MARKER_DICT,
) -> tuple[ObjectCandidate, ...]:
    """The candidate objects of a picture, largest first (ArUco markers of ``dictionary`` and
    the paper around them are never candidates; ``dictionary`` None looks for none).

    Raises
    ------
    ContourError
        As :func:`segment`.
    """
    img, exclude, _ = _without_markers(check_image(image), dictionary)
    return tuple(c for _, c in _segment_components(img, method, box, exclude)[1])


def _without_markers(
    img: NDArray[np.generic], dictionary: str | None
) -> tuple[NDArray[np.generic], NDArray[np.bool_] | None, list[Marker]]:
    """The image with its markers painted out, the pixels where they were (None if none), and
    the markers (largest first)."""
    markers = [] if dictionary is None else find_markers(img, dictionary)
    if not markers:
        return img, None, markers
    return hide_markers(img, markers), _marker_mask(markers, (int(img.shape[0]), int(img.shape[1]))), markers


def segment(
    image: ArrayLike,
    method: Method = "otsu",
    box: ArrayLike | None = None,
    number: int | None = None,
    ask: bool = False,
    exclude: NDArray[np.bool_] | None = None,
    dictionary: str | None = None,
) -> NDArray[np.bool_]:
    """A boolean mask ``(H, W)`` of the object (one component, holes filled).

    Parameters
    ----------
    image : the photograph (see the module docstring).
    method : "otsu" (global threshold of the colour distance from a fitted background, with
        shadows discounted unless that loses most of the object),
        "adaptive" (local threshold of it), "edges" (Canny, closed and filled) or "grabcut"
        (colour models from a box, :func:`cv2.grabCut`).
    box : optional ``(x0, y0, x1, y1)`` in image coordinates around the object (required in
        spirit for "grabcut"; its default is the image minus a 4 % margin).
    number, ask : which object, see :func:`select_object`.
    exclude : optional (H, W) pixels no object may touch.
    dictionary : ArUco markers of this dictionary are painted out first and never taken for
        the object (None: no markers are looked for).
    """
    img, marks, _ = _without_markers(check_image(image), dictionary)
    if marks is not None:
        exclude = marks if exclude is None else (exclude | marks)
    return _pick(_segment_components(img, method, box, exclude), number, ask)


# =========================================================================== boundary
def mask_boundary(mask: ArrayLike) -> FloatArray:
    """The outer boundary of the largest component of a mask: pixel centres (m, 2) in image
    coordinates, in the order of :func:`cv2.findContours` (one point per boundary pixel)."""
    m = (np.asarray(mask) > 0).astype(np.uint8)
    found, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not found:
        raise ContourError("no object found")
    c = max(found, key=cv2.contourArea)
    pts = c.reshape(-1, 2).astype(np.float64)
    if pts.shape[0] < 8:
        raise ContourError("no object found (the region is only a few pixels)")
    return pts


def polygon_area(points: ArrayLike) -> float:
    """Signed shoelace area of a closed polygon (m, 2) in its own coordinates."""
    p = np.asarray(points, dtype=np.float64)
    q = np.roll(p, -1, axis=0)
    return float(0.5 * np.sum(p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]))


def resample_closed(points: ArrayLike, spacing: float) -> FloatArray:
    """Points spaced ``spacing`` apart (by arc length) along a closed polyline."""
    p = np.asarray(points, dtype=np.float64)
    q = np.vstack([p, p[:1]])
    seg = np.hypot(*np.diff(q, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    total = float(cum[-1])
    m = max(8, round(total / spacing))
    s = np.arange(m) * (total / m)
    return np.stack([np.interp(s, cum, q[:, 0]), np.interp(s, cum, q[:, 1])], axis=1)


def polyline_normals(points: ArrayLike, smooth: float = 2.0) -> FloatArray:
    """Outward unit normals (m, 2) of a closed polyline, after a circular Gaussian smoothing
    of ``smooth`` samples; "outward" follows MATH.md's ``n = (t_y, -t_x)`` for a polygon of
    positive signed area in its own coordinates (flipped otherwise)."""
    p = np.asarray(points, dtype=np.float64)
    m = p.shape[0]
    if smooth > 0:
        half = min(m // 2 - 1, math.ceil(3 * smooth))
        k = np.exp(-0.5 * (np.arange(-half, half + 1) / smooth) ** 2)
        k /= k.sum()
        ext = np.concatenate([p[-half:], p, p[:half]])
        p = np.stack([np.convolve(ext[:, 0], k, mode="valid"), np.convolve(ext[:, 1], k, mode="valid")], axis=1)
    t = np.roll(p, -1, axis=0) - np.roll(p, 1, axis=0)
    t /= np.maximum(np.hypot(t[:, 0], t[:, 1]), 1e-12)[:, None]
    n = np.stack([t[:, 1], -t[:, 0]], axis=1).astype(np.float64)
    return n if polygon_area(points) > 0 else -n


# =========================================================================== edges along normals
def sample_profiles(
    img: F32Array, points: ArrayLike, normals: ArrayLike, offsets: ArrayLike, cubic: bool = True
) -> F32Array:
    """Image values along normals: ``img`` at ``points + t * normals`` for each offset ``t``.

    Parameters
    ----------
    img : (H, W) or (H, W, C) float32.
    points, normals : (m, 2) image coordinates and unit normals.
    offsets : (T,) offsets in pixels.

    Returns
    -------
    (m, T) or (m, T, C) float32 (border pixels are repeated outside the image).
    """
    p = np.asarray(points, dtype=np.float32)
    nrm = np.asarray(normals, dtype=np.float32)
    t = np.asarray(offsets, dtype=np.float32)
    mx = np.ascontiguousarray(p[:, 0, None] + t[None, :] * nrm[:, 0, None])
    my = np.ascontiguousarray(p[:, 1, None] + t[None, :] * nrm[:, 1, None])
    src = img[:, :, 0] if img.ndim == 3 and img.shape[2] == 1 else img
    out = cv2.remap(src, mx, my, cv2.INTER_CUBIC if cubic else cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    return np.asarray(out, dtype=np.float32)


@dataclass(frozen=True)
class EdgeHits:
    """Edges found along normals.

    Attributes
    ----------
    offset : (m,) signed distance (px) from each point to its edge along the normal (0 where none).
    strength : (m,) gradient magnitude at the edge (feature units per pixel; 0 where none).
    valid : (m,) whether an edge was found.
    """

    offset: FloatArray
    strength: FloatArray
    valid: NDArray[np.bool_]


def find_edges(
    profiles: ArrayLike,
    offsets: ArrayLike,
    min_strength: float,
    prior_sigma: float | ArrayLike | None = None,
    polarity: int = -1,
) -> EdgeHits:
    """The edge on each profile: the strongest peak of the derivative of the right sign (the
    peaks at least ``min_strength`` strong, weighted by the prior if one is given).

    Parameters
    ----------
    profiles : (m, T) scalar feature along each normal (sampled at ``offsets``, uniform step).
    offsets : (T,) the offsets (px), increasing.
    min_strength : weakest |derivative| (feature units per px) counted as an edge.
    prior_sigma : if given (a number, or one per profile), candidates are weighted by
        ``exp(-t^2 / (2 prior_sigma^2))`` when choosing (the position itself is not biased).
    polarity : -1 if the feature falls going outward (inside high), +1 if it rises, 0 for either.

    The peak is refined by a parabola through the three samples around it.
    """
    f = np.asarray(profiles, dtype=np.float64)
    t = np.asarray(offsets, dtype=np.float64)
    h = float(t[1] - t[0])
    g = np.empty_like(f)
    g[:, 1:-1] = (f[:, 2:] - f[:, :-2]) / (2 * h)
    g[:, 0] = g[:, -1] = 0.0
    s = np.abs(g) if polarity == 0 else g * float(polarity)
    # candidates: local maxima at least min_strength strong, away from the window's ends
    peak = np.zeros(s.shape, dtype=bool)
    peak[:, 2:-2] = (s[:, 2:-2] > s[:, 1:-3]) & (s[:, 2:-2] >= s[:, 3:-1]) & (s[:, 2:-2] >= min_strength)
    if prior_sigma is None:
        score = np.where(peak, s, -np.inf)
    else:
        sig = np.asarray(prior_sigma, dtype=np.float64).reshape(-1, 1)  # (1, 1) or (m, 1)
        score = np.where(peak, s * np.exp(-0.5 * (t[None, :] / sig) ** 2), -np.inf)
    k = np.argmax(score, axis=1)
    rows = np.arange(f.shape[0])
    s0, s1, s2 = s[rows, k - 1], s[rows, k], s[rows, k + 1]
    den = s0 - 2 * s1 + s2
    delta = np.where(den < 0, 0.5 * (s0 - s2) / np.where(den < 0, den, -1.0), 0.0)
    delta = np.clip(delta, -0.5, 0.5)
    off = t[k] + delta * h
    valid = peak[rows, k]
    return EdgeHits(
        offset=np.where(valid, off, 0.0), strength=np.where(valid, s1, 0.0), valid=np.asarray(valid, dtype=bool)
    )


@dataclass(frozen=True)
class Feature:
    """A scalar image in which the object is bright (~1) and its surroundings dark (~0).

    It is the projection of the (smoothed) colour image onto the object-minus-background colour
    difference, so blur stays linear and the gradient maximum marks the boundary.

    Attributes
    ----------
    image : (H, W) float32.
    contrast : the colour difference object - surroundings (length C), 0..255 units.
    """

    image: F32Array
    contrast: FloatArray


def make_feature(image: ArrayLike, inside: ArrayLike, sigma: float = EDGE_SIGMA) -> Feature:
    """The :class:`Feature` image for an object roughly covered by the mask ``inside``.

    The object colour is the mean over ``inside`` eroded by 3 px, the surroundings' the mean
    over a ring 3..10 px outside it.
    """
    img = to_float(image)
    m = (np.asarray(inside) > 0).astype(np.uint8)
    core = cv2.erode(m, np.ones((7, 7), np.uint8))
    if core.sum() < 16:
        core = m
    ring = _u8(cv2.dilate(m, np.ones((21, 21), np.uint8))) & (1 - _u8(cv2.dilate(m, np.ones((7, 7), np.uint8))))
    if core.sum() == 0 or ring.sum() == 0:
        raise ContourError("no object found")
    fg = img[core > 0].mean(axis=0).astype(np.float64)
    bg = img[ring > 0].mean(axis=0).astype(np.float64)
    return feature_from_colours(img, fg, bg, sigma)


def feature_from_colours(img: F32Array, fg: ArrayLike, bg: ArrayLike, sigma: float = EDGE_SIGMA) -> Feature:
    """The :class:`Feature` of a float image ``(H, W, C)`` for given object and surround colours."""
    c = np.asarray(fg, dtype=np.float64) - np.asarray(bg, dtype=np.float64)
    norm2 = float(c @ c)
    if norm2 < 4.0:  # less than 2 grey levels apart
        raise ContourError("the object cannot be told apart from its background (too little contrast)")
    w = (c / norm2).astype(np.float32)
    off = float(np.asarray(bg, dtype=np.float64) @ c / norm2)
    f = cv2.transform(img, w.reshape(1, -1)) if img.shape[2] > 1 else img[:, :, 0] * w[0]
    f = np.asarray(f, dtype=np.float32).reshape(img.shape[:2]) - np.float32(off)
    if sigma > 0:
        f = cv2.GaussianBlur(f, (0, 0), sigmaX=float(sigma), borderType=cv2.BORDER_REPLICATE)
    return Feature(image=np.ascontiguousarray(f, dtype=np.float32), contrast=c)


def refine_points(
    feature: F32Array,
    points: ArrayLike,
    normals: ArrayLike,
    half_width: float,
    step: float = REFINE_STEP,
    min_strength: float = 0.08,
    prior_sigma: float | None = None,
) -> tuple[FloatArray, NDArray[np.bool_], FloatArray]:
    """Move each point along its normal to the maximum gradient of the feature image
    (falling outward), within ``half_width`` px; ``prior_sigma`` favours nearer edges.

    Returns
    -------
    points : (m, 2) refined image coordinates (unchanged where no edge was found).
    valid : (m,) whether an edge was found.
    strength : (m,) its gradient.
    """
    p = np.asarray(points, dtype=np.float64)
    n = np.asarray(normals, dtype=np.float64)
    t = np.arange(-half_width - step, half_width + 1.5 * step, step)
    hits = find_edges(sample_profiles(feature, p, n, t), t, min_strength, prior_sigma)
    return p + hits.offset[:, None] * n, hits.valid, hits.strength


# =========================================================================== fitting
RESOLUTION_PX = 0.01
"""Resolution (px) of the refined boundary points in the description length that chooses
between a path and the B-spline (:meth:`Capture.outline_scores`): a fit closer than this only
follows the points' own error (a polygon through every point, 0.02 px on the horse sample,
would otherwise win on its residual)."""


@dataclass(frozen=True, eq=False)
class Capture:
    """A captured outline.

    Attributes
    ----------
    contour : the fitted contour in plane coordinates (metres, y up, see the module docstring).
    contour_px : the same contour in pixels (plane coordinates with scale 1).
    points : (m, 2) refined sub-pixel boundary points in image coordinates.
    mask : (H, W) boolean mask of the object.
    scale : metres per pixel.
    shape : image (height, width).
    method : the segmentation method.
    rms_px, max_error_px : fit residuals in pixels (refined points to the spline).
    support : fraction of boundary points where the refinement found an edge.
    markers : the ArUco markers found (and painted out), largest first.
    objects : the candidate objects, largest first; ``number`` is the one captured (1-based).
    """

    contour: Contour
    contour_px: Contour
    points: FloatArray
    mask: NDArray[np.bool_]
    scale: float
    shape: tuple[int, int]
    method: str
    rms_px: float
    max_error_px: float
    support: float
    markers: tuple[Marker, ...] = ()
    objects: tuple[ObjectCandidate, ...] = ()
    number: int = 1

    @property
    def n_control(self) -> int:
        return self.contour.n_control

    def exact_contour(self, tol_px: float = 1.0) -> Contour:
        """The outline as lines and arcs where the boundary says so (a box: its straight sides
        and corners), Béziers elsewhere (see :meth:`outline_fit`)."""
        return self.outline_fit(tol_px).path.to_contour()

    def outline_fit(self, tol_px: float = 1.0) -> OutlineFit:
        """:func:`graspcore.outline_fit.fit_outline` on the refined boundary points, in metres,
        to ``tol_px`` pixels (the refinement's pixel-locked error is not white noise, so the
        tolerance is set in pixels)."""
        from graspcore.outline_fit import fit_outline

        plane = image_to_plane(self.points, self.shape[0], self.scale)
        return fit_outline(plane, tol=tol_px * self.scale)

    def outline_scores(self) -> dict[str, float]:
        """Description lengths (BIC, :func:`graspcore.outline_fit.description_length`) of the
        two models of the refined boundary points: ``"path"``, the :meth:`outline_fit` (lines
        and arcs, with cubic Béziers between corners where no few of them fit), and
        ``"bspline"``, the one B-spline :attr:`contour`; each ``k log m + m log(rms²)`` in
        pixels, with ``k`` its free parameters (2 per point of a segment or control point, +1
        per arc, +4 per Bézier), ``m`` the points, rms floored at :data:`RESOLUTION_PX`.
        Smaller is better."""
        return self._scores(self.outline_fit())

    def _scores(self, fit: OutlineFit) -> dict[str, float]:
        from graspcore.outline_fit import description_length, path_parameters, spline_parameters

        m = int(self.points.shape[0])
        return {
            "path": description_length(m, fit.rms / self.scale, path_parameters(fit.path), RESOLUTION_PX),
            "bspline": description_length(m, self.rms_px, spline_parameters(self.n_control), RESOLUTION_PX),
        }

    def lines_and_arcs(self) -> OutlineFit | None:
        """The outline as a path (metres) when it describes the refined boundary points in
        fewer nats than the B-spline (:meth:`outline_scores`): lines and arcs for a box or a
        machined part, with Béziers between corners where a run needs them. None when the
        B-spline :attr:`contour` is the shorter description: a smooth part (its few control
        points beat the many lines and arcs that would follow it as closely), or an outline
        that only a polygon through every point follows (the staircase of a pixelated
        silhouette)."""
        fit = self.outline_fit()
        scores = self._scores(fit)
        return fit if scores["path"] < scores["bspline"] else None


def _fit_count(plane: FloatArray, n_control: int) -> FitResult:
    return fit_points(plane, n_control=n_control)


def choose_control_count(plane: FloatArray, n_control: int | None = None) -> FitResult:
    """Fit plane points (pixel units) with ``n_control`` control points, or choose the count:
    the smallest of :data:`CONTROL_COUNTS` whose RMS residual is within ``RESIDUAL_FACTOR``
    (+ ``RESIDUAL_SLACK_PX``) of the finest fit's (the noise floor).
    """
    m = plane.shape[0]
    if n_control is not None:
        if not MIN_CONTROL <= n_control <= min(MAX_CONTROL, m // 2):
            raise ContourError(
                f"the number of control points must be between {MIN_CONTROL} and {min(MAX_CONTROL, m // 2)}"
            )
        return _fit_count(plane, int(n_control))
    counts = [c for c in CONTROL_COUNTS if c <= max(8, m // 6)]
    fits: dict[int, FitResult] = {}

    def fit(i: int) -> FitResult | None:
        c = counts[i]
        if c not in fits:
            try:
                fits[c] = _fit_count(plane, c)
            except ContourError:
                return None
        return fits[c]

    top = len(counts) - 1
    floor_fit = fit(top)
    while floor_fit is None and top > 0:
        top -= 1
        floor_fit = fit(top)
    if floor_fit is None:
        raise ContourError("could not fit a simple closed spline to the outline")
    target = RESIDUAL_FACTOR * floor_fit.rms + RESIDUAL_SLACK_PX
    lo, hi = 0, top  # the answer is in [lo, hi]; counts[hi] is known to meet the target
    while lo < hi:
        mid = (lo + hi) // 2
        r = fit(mid)
        if r is not None and r.rms <= target:
            hi = mid
        else:
            lo = mid + 1
    best = fit(hi)
    assert best is not None
    return best


def fit_outline(
    points: ArrayLike, height: int, n_control: int | None = None, scale: float = DEFAULT_SCALE
) -> tuple[Contour, Contour, FitResult]:
    """Fit sub-pixel boundary points (image coordinates) with a periodic cubic B-spline.

    Returns
    -------
    (contour in metres, contour in pixels, the pixel fit).
    """
    plane = image_to_plane(points, height, 1.0)
    fit = choose_control_count(plane, n_control)
    px = fit.contour
    return px.transformed(scale=check_scale(scale)), px, fit


def spline_samples(contour_px: Contour, height: int, spacing: float = 1.0) -> tuple[FloatArray, FloatArray]:
    """Points and outward normals of a pixel contour (plane, scale 1) in image coordinates,
    about ``spacing`` px apart."""
    m = max(32, round(contour_px.perimeter / spacing))
    fr = contour_px.frame(np.arange(m) / m, with_s=False, with_dkappa=False)
    pts = plane_to_image(fr.r, height, 1.0)
    nrm = np.stack([fr.n[:, 0], -fr.n[:, 1]], axis=1).astype(np.float64)
    return pts, nrm


def capture(
    image: ArrayLike,
    method: Method = "otsu",
    n_control: int | None = None,
    scale: float = DEFAULT_SCALE,
    box: ArrayLike | None = None,
    mask: ArrayLike | None = None,
    number: int | None = None,
    dictionary: str | None = DEFAULT_MARKER_DICT,
) -> Capture:
    """Image to contour: segment, trace the outer boundary, refine it to sub-pixel accuracy
    and fit a periodic B-spline.

    ArUco markers of ``dictionary`` are painted out before segmenting: a marker (and the paper
    it is printed on) is never taken for the object. With several objects in the picture,
    ``number`` says which one (1 = the largest, as listed by :func:`find_objects`); without
    it a :class:`SeveralObjectsError` lists them.

    Parameters
    ----------
    image : the photograph (see the module docstring).
    method : segmentation method, see :func:`segment`.
    n_control : control points of the fit; by default chosen from the fit residual.
    scale : metres per pixel.
    box : optional box ``(x0, y0, x1, y1)`` around the object (image coordinates).
    mask : optional object mask to use instead of segmenting.
    number : which object (1 = the largest), when the picture shows several.
    dictionary : the ArUco dictionary of scale markers to paint out (None: none).

    Raises
    ------
    ContourError
        One sentence: no object, the object touches the border, too little contrast, several
        objects and no ``number`` (:class:`SeveralObjectsError`), ...
    """
    img = check_image(image)
    scale = check_scale(scale)
    h = img.shape[0]
    seg_img, exclude, markers = _without_markers(img, dictionary)
    if mask is None:
        comps = _segment_components(seg_img, method, box, exclude)
    else:
        comps = _components((np.asarray(mask) > 0).astype(np.uint8) * 255, None, exclude)
    obj = _pick(comps, number, ask=True)
    objects = tuple(c for _, c in comps[1])
    feat = make_feature(img, obj)
    chain = resample_closed(mask_boundary(obj), 1.0)
    nrm = polyline_normals(chain, smooth=2.0)
    # first pass: along the normals of the mask's boundary, a wide window (the mask may hold a
    # shadow or miss a faint rim), then drop the points far from a first fit
    pts, valid, _ = refine_points(feat.image, chain, nrm, REFINE_HALF_WIDTH[0], prior_sigma=REFINE_HALF_WIDTH[0])
    if valid.mean() < 0.5:
        raise ContourError("the object's outline is too faint to trace (too little contrast at its edge)")
    # early passes use a fixed count from the outline's length (the final fit chooses its own)
    early = n_control or int(np.clip(round(chain.shape[0] / 20), 16, 96))
    px = _robust_fit(pts[valid], h, early)
    # further passes: along the normals of the fitted spline, narrowing windows
    for i, half in enumerate(REFINE_HALF_WIDTH[1:]):
        sp, sn = spline_samples(px, h, 1.0)
        last = i == len(REFINE_HALF_WIDTH) - 2
        pts2, valid2, _ = refine_points(feat.image, sp, sn, half, prior_sigma=None if last else half)
        if valid2.mean() < 0.5:
            break
        px = _robust_fit(pts2[valid2], h, early) if not last else fit_outline(pts2[valid2], h, n_control, 1.0)[1]
        pts, valid = pts2, valid2
    final = pts[valid]
    plane = image_to_plane(final, h, 1.0)
    dist = _distances_to_contour(px, plane)
    return Capture(
        contour=px.transformed(scale=scale),
        contour_px=px,
        points=final,
        mask=np.asarray(obj, dtype=bool),
        scale=scale,
        shape=(int(img.shape[0]), int(img.shape[1])),
        method=method,
        rms_px=float(np.sqrt(np.mean(dist**2))),
        max_error_px=float(dist.max()),
        support=float(valid.mean()),
        markers=tuple(markers),
        objects=objects,
        number=number or 1,
    )


def _robust_fit(points: FloatArray, height: int, n_control: int | None) -> Contour:
    """A pixel contour fitted to ``points`` (image coordinates) without the far outliers."""
    _, px, _ = fit_outline(points, height, n_control, 1.0)
    dist = _distances_to_contour(px, image_to_plane(points, height, 1.0))
    keep = dist <= max(1.5, 4.0 * 1.4826 * float(np.median(dist)))
    if not keep.all() and keep.mean() > 0.5:
        _, px, _ = fit_outline(points[keep], height, n_control, 1.0)
    return px


def _distances_to_contour(contour: Contour, points: FloatArray) -> FloatArray:
    dense = contour.point(np.arange(contour.n_control * 64) / (contour.n_control * 64))
    return polyline_distance(points, dense)


def contour_from_image(image: ArrayLike) -> Contour:
    """Image to contour with every default (Otsu, automatic count, 1 mm per pixel)."""
    return capture(image).contour


# =========================================================================== evaluation
def polyline_distance(points: ArrayLike, polyline: ArrayLike) -> FloatArray:
    """Distance (m,) from each point to a closed polyline (k, 2) (exact, segment by segment)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    a = np.asarray(polyline, dtype=np.float64).reshape(-1, 2)
    b = np.roll(a, -1, axis=0)
    from scipy.spatial import KDTree

    # candidate segments: those that start or end at one of the nearest vertices
    k = min(8, a.shape[0])
    _, idx = KDTree(a).query(p, k=k)
    idx = np.asarray(idx).reshape(p.shape[0], k)
    cand = np.concatenate([idx, (idx - 1) % a.shape[0]], axis=1)
    sa, sb = a[cand], b[cand]
    ab = sb - sa
    ap = p[:, None, :] - sa
    t = np.clip(np.sum(ap * ab, axis=2) / np.maximum(np.sum(ab * ab, axis=2), 1e-300), 0.0, 1.0)
    d = np.hypot(*(sa + t[..., None] * ab - p[:, None, :]).transpose(2, 0, 1))
    return d.min(axis=1)


@dataclass(frozen=True)
class OutlineError:
    """How far an estimated outline is from the truth.

    Attributes
    ----------
    mean, max : symmetric boundary distance (mean of both directions; Hausdorff-like max).
    iou : intersection over union of the enclosed regions.
    """

    mean: float
    max: float
    iou: float


def compare_outlines(estimate: ArrayLike, truth: ArrayLike, spacing: float = 0.1) -> OutlineError:
    """Boundary distance and IoU between two closed outlines given as dense polylines (same units).

    Both are resampled every ``spacing`` units; the mean distance averages the two directions.
    """
    from shapely.geometry import Polygon

    e = np.asarray(estimate, dtype=np.float64)
    g = np.asarray(truth, dtype=np.float64)
    es, gs = resample_closed(e, spacing), resample_closed(g, spacing)
    d1 = polyline_distance(es, g)
    d2 = polyline_distance(gs, e)
    pe, pg = Polygon(e).buffer(0), Polygon(g).buffer(0)
    inter = pe.intersection(pg).area
    union = pe.union(pg).area
    return OutlineError(
        mean=float(0.5 * (d1.mean() + d2.mean())),
        max=float(max(d1.max(), d2.max())),
        iou=float(inter / union) if union > 0 else 0.0,
    )


def dense_outline(contour: Contour, per_segment: int = 64) -> FloatArray:
    """Dense points of a contour (for drawing and :func:`compare_outlines`)."""
    return np.asarray(
        contour.point(np.arange(contour.n_control * per_segment) / (contour.n_control * per_segment)), dtype=np.float64
    )
