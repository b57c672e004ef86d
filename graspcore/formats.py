"""Reading and writing contour files: JSON, SVG, CSV/plain text and NPY.

Reading (:func:`parse_contour`, :func:`load_contour`) decides the format from the *content*
(see :func:`sniff_format`); a file name is only a hint. Every failure is reported as one
:class:`~graspcore.errors.ContourError` with a one-line message; no input is ever evaluated
(no ``eval``, no pickles) and no file is opened because of a name found inside the data.

Accepted inputs
---------------
JSON
    ``{"kind": "bspline", "degree": 3, "control_points": [[x, y], ...]}`` (the canonical form of
    ``docs/MATH.md``, used as is), ``{"kind": "points", "points": [[x, y], ...]}`` or a bare
    list ``[[x, y], ...]`` (a sampled outline, fitted with :func:`~graspcore.contour.fit_points`).
    Exact piecewise outlines: ``{"kind": "polygon", "vertices": [[x, y], ...], "radii": r}``
    (3 or more vertices; optional fillet radius per vertex or one for all) and
    ``{"kind": "path", "segments": [{"line": [[x, y], [x, y]]}, {"arc": {"center": [x, y],
    "radius": r, "start_deg": a, "end_deg": b}}, {"bezier": [[x, y], ...]}, {"bspline":
    {"degree": k, "control_points": [...], "knots": [...]}}]}`` (see :mod:`graspcore.path`).
    An optional ``"units"`` key (``"m"``, the default, ``"mm"`` or ``"cm"``) scales to metres.
    Other keys than these and the descriptive ``name``, ``description`` and ``source`` are
    refused, so that a misspelt ``"units"`` cannot be ignored silently.
DXF
    LINE, ARC, CIRCLE, LWPOLYLINE/POLYLINE (bulges), SPLINE and ELLIPSE entities assembled
    into closed loops, the largest used, units from ``$INSUNITS`` (:mod:`graspcore.dxf`).
SVG
    The first ``<path>`` with a closed subpath (or, if there is none, the first closed polygon,
    rect, circle or ellipse), transforms applied; see :func:`parse_svg_contour` for the units.
CSV / text
    Rows of two numbers in metres separated by commas, semicolons, tabs or spaces; one header
    line of non-numbers, blank lines and ``#`` comment lines are skipped.
NPY
    A ``numpy.save`` file holding a numeric array of shape ``(m, 2)`` in metres (an outline).

Exact geometry (DXF, SVG paths, JSON ``polygon`` and ``path``) is healed as it is read: runs of
short lines within ``heal`` metres (default 1 µm) of a circle or a line become one arc or line
(:func:`graspcore.heal.heal_path`; ``heal=0`` keeps the file as drawn), and
:func:`parse_contour_report` / :func:`load_contour_report` return what was merged.

Writing: :func:`contour_to_json` (canonical form, exact round trip), :func:`contour_to_svg`
(exact cubic Béziers for degree 3) and :func:`points_to_csv`.
"""

from __future__ import annotations

import codecs
import io
import json
import math
import os
import re
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike

from graspcore._types import FloatArray
from graspcore.contour import Contour, fit_points
from graspcore.errors import ContourError
from graspcore.heal import DEFAULT_HEAL, HealReport, check_heal_tol, heal_path
from graspcore.path import Path

if TYPE_CHECKING:
    import svgelements as se  # imported where SVG is parsed: `import graspcore` stays light

__all__ = [
    "MAX_POINTS",
    "MAX_UPLOAD_BYTES",
    "SVG_SAMPLES",
    "bspline_of",
    "contour_to_json",
    "contour_to_svg",
    "load_contour",
    "load_contour_report",
    "parse_contour",
    "parse_contour_report",
    "parse_svg_contour",
    "path_to_svg",
    "points_to_csv",
    "sniff_format",
]

Format = Literal["npy", "json", "svg", "dxf", "text"]

# Descriptive keys that files may carry (the samples do); their values are not interpreted.
_METADATA_KEYS = ("name", "description", "source")
MAX_UPLOAD_BYTES = 20 * 1024 * 1024
"""Largest accepted input, in bytes."""
MAX_POINTS = 200_000
"""Largest accepted number of points (rows, control points or SVG path segments)."""
SVG_SAMPLES = 2000
"""Approximate number of arc-length samples taken along an SVG outline before fitting."""

_MAX_COORD = 1e9  # metres; the same bound as Contour's size check
_MAX_SVG_TAGS = 200_000  # "<" in an SVG document, checked before parsing (each element costs memory)
_MAX_SVG_ELEMENTS = 20_000  # elements with <use> references expanded (svgelements: ~0.1 ms each)
_UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3}
# absolute CSS units in millimetres (px and unitless lengths are *not* physical here)
_SVG_UNITS_MM = {"mm": 1.0, "cm": 10.0, "q": 0.25, "in": 25.4, "pt": 25.4 / 72.0, "pc": 25.4 / 6.0}
_LABELS = {"npy": "NPY", "json": "JSON", "svg": "SVG", "dxf": "DXF", "text": "CSV"}
_NUMBER = re.compile(r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?")
_SEPARATORS = re.compile(r"[,;\s]+")
_LENGTH = re.compile(r"\s*([+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?)\s*([a-zA-Z%]*)\s*")


# ===================================================================== reading
def sniff_format(data: bytes, filename: str | None = None) -> Format:
    """Decide the format of ``data`` from its content.

    Parameters
    ----------
    data
        The file content.
    filename
        Optional original name. Its extension is only a tie-break hint: it is used to explain
        a failure (e.g. a ``.npy`` name on something that is not NPY), never to override the
        content.

    Returns
    -------
    ``"npy"`` (magic ``b"\\x93NUMPY"``), ``"json"`` (first non-space character ``{`` or ``[``),
    ``"svg"`` (``<``) or ``"text"`` (anything else: CSV or whitespace-separated numbers).

    Raises
    ------
    ContourError
        If the data is empty, compressed, an archive, or not text in a known encoding.
    """
    return _sniff(data, filename)[0]


def parse_contour(
    data: bytes,
    filename: str | None = None,
    *,
    n_control: int | None = None,
    exact: bool | Literal["auto"] = True,
    heal: float = DEFAULT_HEAL,
) -> Contour:
    """Build a contour from the bytes of a JSON, SVG, CSV/text or NPY file.

    Parameters
    ----------
    data
        File content, at most :data:`MAX_UPLOAD_BYTES` bytes. The format is sniffed from the
        content (:func:`sniff_format`); ``filename`` is only a hint for error messages.
    filename
        Optional original file name (never opened).
    n_control
        Number of control points for fitted outlines (points, CSV, NPY, SVG); by default
        :func:`~graspcore.contour.fit_points` chooses. Ignored for a JSON ``"bspline"``, which
        is used exactly, and for an SVG that is already an exact uniform cubic B-spline with
        a different number of segments it forces a refit.

    exact
        True (the default): polygons, paths, SVG, DXF and sampled outlines with straight runs
        come back as exact piecewise contours. False: every input comes back as a uniform
        B-spline (a piecewise one is sampled, corners kept, and fitted as SVG geometry was
        before piecewise contours existed), for callers that edit control points. ``"auto"``:
        exact for the inputs that are exact geometry (JSON ``polygon``, ``path`` and ``pieces``,
        SVG, DXF), a B-spline as with False for the smooth and sampled ones (JSON ``bspline``
        and ``points``, CSV/text, NPY), so an editor of control points gets those.
    heal
        Tessellation healing tolerance in metres (default :data:`~graspcore.heal.DEFAULT_HEAL`,
        1 µm): in exact geometry (DXF, SVG paths, JSON ``polygon`` and ``path``) runs of short
        lines within ``heal`` of a circle or a line become one arc or line
        (:func:`~graspcore.heal.heal_path`); 0 keeps the file as drawn. Sampled outlines
        (points, CSV, NPY) are fitted, not healed. :func:`parse_contour_report` also returns
        what was merged.

    Returns
    -------
    Contour
        A valid counter-clockwise contour in metres; ``input_was_clockwise`` tells whether the
        input had to be reversed.

    Raises
    ------
    ContourError
        For any unreadable or unusable input. Errors from contour validation (self-crossings,
        cusps, ...) are passed on unchanged; others are prefixed with the format name.
    """
    return parse_contour_report(data, filename, n_control=n_control, exact=exact, heal=heal)[0]


def parse_contour_report(
    data: bytes,
    filename: str | None = None,
    *,
    n_control: int | None = None,
    exact: bool | Literal["auto"] = True,
    heal: float = DEFAULT_HEAL,
) -> tuple[Contour, HealReport | None]:
    """:func:`parse_contour` and what healing merged (None for a sampled outline, which is fitted)."""
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise ContourError(f"contour data must be bytes, got {type(data).__name__}")
    raw = bytes(data)
    if len(raw) > MAX_UPLOAD_BYTES:
        raise ContourError(f"file is too large ({len(raw)} bytes; the limit is {MAX_UPLOAD_BYTES} bytes)")
    if n_control is not None and (isinstance(n_control, bool) or not isinstance(n_control, (int, np.integer))):
        raise ContourError("n_control must be a whole number")
    ncp = None if n_control is None else int(n_control)
    tol = check_heal_tol(heal)
    fmt, text = _sniff(raw, filename)
    if exact == "auto":
        exact = _exact_geometry(fmt, text)
    if not exact:
        contour, report = parse_contour_report(raw, filename, n_control=ncp, heal=tol)
        return (bspline_of(contour, ncp) if contour.is_piecewise else contour), report
    label = _LABELS[fmt]
    try:
        if fmt == "npy":
            return _parse_npy(raw, ncp), None
        if fmt == "json":
            return _parse_json(text, ncp, tol)
        if fmt == "svg":
            return _parse_svg(raw, ncp, tol)
        if fmt == "dxf":
            from graspcore.dxf import parse_dxf_path

            return _healed(parse_dxf_path(text), tol)
        return _parse_text(text, ncp, _extension(filename)), None
    except ContourError:
        raise
    except RecursionError as exc:
        raise ContourError(f"{label}: the data is nested too deeply") from exc
    except MemoryError as exc:
        raise ContourError(f"{label}: the data is too large to process") from exc
    except Exception as exc:
        raise ContourError(f"{label}: could not read the data ({_one_line(exc)})") from exc


def load_contour(path: str | os.PathLike[str], *, n_control: int | None = None, heal: float = DEFAULT_HEAL) -> Contour:
    """Read a contour file; see :func:`parse_contour`.

    Parameters
    ----------
    path
        File to read. Its size is checked against :data:`MAX_UPLOAD_BYTES` before reading.
    n_control, heal
        Passed to :func:`parse_contour` (``heal``: tessellation healing tolerance, metres; 0
        keeps the file as drawn).

    Raises
    ------
    ContourError
        If the file cannot be read, is too large, or does not describe a valid contour.
    """
    return load_contour_report(path, n_control=n_control, heal=heal)[0]


def load_contour_report(
    path: str | os.PathLike[str], *, n_control: int | None = None, heal: float = DEFAULT_HEAL
) -> tuple[Contour, HealReport | None]:
    """:func:`load_contour` and what healing merged (see :func:`parse_contour_report`)."""
    name = os.fspath(path)
    try:
        size = os.stat(name).st_size
        if size > MAX_UPLOAD_BYTES:
            raise ContourError(f"file is too large ({size} bytes; the limit is {MAX_UPLOAD_BYTES} bytes)")
        with open(name, "rb") as fh:
            data = fh.read(MAX_UPLOAD_BYTES + 1)
    except OSError as exc:
        raise ContourError(f"cannot read {name}: {exc.strerror or _one_line(exc)}") from exc
    return parse_contour_report(data, os.path.basename(name), n_control=n_control, heal=heal)


def _healed(path: Path, tol: float) -> tuple[Contour, HealReport]:
    """The exact contour of ``path`` after tessellation healing within ``tol`` metres."""
    healed, report = heal_path(path, tol)
    return _path_contour(healed), report


_EXACT_KINDS = frozenset({"polygon", "path", "pieces"})


def _exact_geometry(fmt: Format, text: str) -> bool:
    """Whether an input of this format is exact geometry (``parse_contour(..., exact="auto")``):
    SVG, DXF and the piecewise JSON kinds (a bare list of points is sampled); an unreadable JSON
    counts as exact (its error is the same either way)."""
    if fmt in ("svg", "dxf"):
        return True
    if fmt != "json":
        return False
    try:
        obj = json.loads(text)
    except (ValueError, RecursionError):
        return True
    if isinstance(obj, dict):
        return obj.get("kind") in _EXACT_KINDS
    return not isinstance(obj, list)


def _sniff(data: bytes, filename: str | None) -> tuple[Format, str]:
    ext = _extension(filename)
    if data.startswith(b"\x93NUMPY"):
        return "npy", ""
    if data.startswith(b"\x1f\x8b"):
        raise ContourError("compressed (gzip / .svgz) files are not supported: decompress first")
    if data.startswith(b"PK\x03\x04"):
        raise ContourError("zip archives (.npz) are not supported: save one (m, 2) array with numpy.save")
    try:
        if data.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
            text = data.decode("utf-16")
        else:
            text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        if ext == ".npy":
            raise ContourError("NPY: the file does not start with the NPY magic bytes") from exc
        raise ContourError(f"the file is neither NPY nor UTF-8 text (undecodable byte at offset {exc.start})") from exc
    head = text.lstrip()
    if not head:
        raise ContourError("the file is empty")
    if head[0] in "{[":
        return "json", text
    if head[0] == "<":
        return "svg", text
    from graspcore.dxf import looks_like_dxf

    if looks_like_dxf(head):
        return "dxf", text
    return "text", text


def _extension(filename: str | None) -> str:
    if not filename:
        return ""
    return os.path.splitext(str(filename))[1].lower()


def _one_line(exc: BaseException) -> str:
    msg = " ".join(str(exc).split()) or type(exc).__name__
    return msg if len(msg) <= 200 else msg[:197] + "..."


def _check_points(pts: FloatArray, label: str) -> FloatArray:
    """Common checks on a sampled outline or control polygon in metres, shape (m, 2)."""
    if pts.shape[0] > MAX_POINTS:
        raise ContourError(f"{label}: too many points ({pts.shape[0]}; the limit is {MAX_POINTS})")
    if not np.all(np.isfinite(pts)):
        bad = int(np.argwhere(~np.isfinite(pts))[0, 0])
        raise ContourError(f"{label}: point {bad} is not a finite number (NaN or infinity)")
    if pts.size and float(np.max(np.abs(pts))) > _MAX_COORD:
        bad = int(np.argmax(np.max(np.abs(pts), axis=1)))
        raise ContourError(f"{label}: point {bad} is too far from the origin (more than {_MAX_COORD:.0e} m)")
    return pts


def _fit(pts: FloatArray, n_control: int | None, label: str) -> Contour:
    """Fit a sampled outline (metres); a self-crossing outline is refused before fitting."""
    _check_points(pts, label)
    where = _polygon_crossing(pts)
    if where is not None:
        raise ContourError(f"{label}: the outline crosses itself near ({where[0]:.6g}, {where[1]:.6g})", where=where)
    if n_control is None:
        return _fit_sampled(pts)
    return fit_points(pts, n_control=n_control).contour


# resolution of sampled coordinates in the description length, as a fraction of the size:
# exported coordinates carry 6-9 significant digits; a fit closer than this follows rounding
_RESOLUTION = 1e-7


def _fit_sampled(pts: FloatArray) -> Contour:
    """The path of graspcore.outline_fit (lines and arcs, Béziers between corners where a run
    needs them) or the one C² B-spline of :func:`fit_points`, whichever describes the samples
    in fewer nats (:func:`graspcore.outline_fit.description_length`: its free parameters and
    its residual together, the residual floored at 1e-7 of the size)."""
    from graspcore.contour import _spline_fit
    from graspcore.outline_fit import description_length, fit_outline, path_parameters, spline_parameters

    fit = fit_outline(pts)
    try:
        smooth = _spline_fit(pts, None, 3, 0.0, 1e-4)  # fit_points' defaults, its contour unbuilt
    except ContourError:
        return _path_contour(fit.path)
    m = int(pts.shape[0])
    floor = _RESOLUTION * float(np.hypot(*(pts.max(axis=0) - pts.min(axis=0))))
    path_dl = description_length(m, fit.rms, path_parameters(fit.path), floor)
    spline_dl = description_length(m, smooth.rms, spline_parameters(smooth.n_control), floor)
    if path_dl <= spline_dl:
        return _path_contour(fit.path)  # the spline's contour is not needed, valid or not
    try:
        return smooth.result().contour
    except ContourError:  # the chosen count's final solve is not a valid contour
        return _path_contour(fit.path)


_EXACT_COUNTS = (8, 16, 32, 64, 128, 256, 512)


def _fit_geometry(pts: FloatArray, n_control: int | None, label: str, tol: float = 1e-4) -> Contour:
    """Fit noise-free samples of an exact outline (SVG geometry).

    :func:`~graspcore.contour.fit_points` stops adding control points once the residual stops
    falling quickly (its guard against fitting noise). Exact geometry has no noise, so here the
    smallest count in 8, 16, 32, ... 512 whose largest residual is below ``tol`` times the size
    is used, or the count with the smallest residual if none is (shapes with sharp corners).
    """
    if n_control is not None:
        return _fit(pts, n_control, label)
    _check_points(pts, label)
    where = _polygon_crossing(pts)
    if where is not None:
        raise ContourError(f"{label}: the outline crosses itself near ({where[0]:.6g}, {where[1]:.6g})", where=where)
    size = float(np.hypot(*(pts.max(axis=0) - pts.min(axis=0))))
    best: tuple[float, Contour] | None = None
    first_error: ContourError | None = None
    for count in _EXACT_COUNTS:
        if count > max(pts.shape[0] // 2, 4):
            break
        try:
            res = fit_points(pts, n_control=count)
        except ContourError as exc:
            first_error = first_error or exc
            continue
        if res.max_error <= tol * size:
            return res.contour
        if best is None or res.max_error < best[0]:
            best = (res.max_error, res.contour)
    if best is not None:
        return best[1]
    if first_error is not None:
        raise first_error
    return fit_points(pts).contour


def _polygon_crossing(pts: FloatArray) -> tuple[float, float] | None:
    """A self-intersection of the closed polygon ``pts`` (m, 2), or None if it is simple."""
    import shapely

    if pts.shape[0] < 3:
        return None
    if not shapely.is_simple(shapely.LinearRing(pts)):
        reason = shapely.is_valid_reason(shapely.Polygon(pts))
        found = re.search(r"\[\s*(\S+)\s+(\S+)\s*\]", reason)
        if found:
            try:
                return float(found.group(1)), float(found.group(2))
            except ValueError:
                pass
        return float(pts[0, 0]), float(pts[0, 1])
    return None


# --------------------------------------------------------------------- JSON
def _reject_constant(name: str) -> float:
    raise ContourError(f"JSON: {name} is not allowed (coordinates must be finite numbers)")


def _parse_json(text: str, n_control: int | None, heal: float) -> tuple[Contour, HealReport | None]:
    try:
        obj = json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        raise ContourError(f"JSON: {exc.msg} at line {exc.lineno}, column {exc.colno}") from exc
    if isinstance(obj, list):
        return _fit(_pairs(obj, "the top-level array"), n_control, "JSON"), None
    if not isinstance(obj, dict):
        raise ContourError('JSON: expected an object with a "kind" key or a list of [x, y] pairs')
    kind = obj.get("kind")
    if kind is None:
        raise ContourError('JSON: missing "kind" (expected "bspline", "points", "polygon", "path" or "pieces")')
    if kind in ("polygon", "path"):
        return _healed(_json_path(obj), heal)
    if kind == "pieces":
        unknown = sorted(str(k) for k in obj if k not in {"kind", "pieces", *_METADATA_KEYS})
        if unknown:
            raise ContourError(f'JSON: unknown key "{unknown[0]}" for kind "pieces"')
        rows = obj.get("pieces")
        if not isinstance(rows, list) or len(rows) > MAX_POINTS:
            raise ContourError('JSON: "pieces" must be a list of rows of 14 numbers')
        return Contour.from_pieces(rows), None
    if kind == "bspline":
        allowed, key = {"kind", "degree", "control_points", "units", *_METADATA_KEYS}, "control_points"
    elif kind == "points":
        allowed, key = {"kind", "points", "units", *_METADATA_KEYS}, "points"
    else:
        raise ContourError(
            f'JSON: "kind" must be "bspline", "points", "polygon", "path" or "pieces", got {_short(kind)}'
        )
    unknown = sorted(str(k) for k in obj if k not in allowed)
    if unknown:
        raise ContourError(
            f'JSON: unknown key "{unknown[0]}" for kind "{kind}" (allowed: {", ".join(sorted(allowed))})'
        )
    if key not in obj:
        raise ContourError(f'JSON: missing "{key}" for kind "{kind}"')
    units = obj.get("units", "m")
    if not isinstance(units, str) or units not in _UNITS:
        raise ContourError(f'JSON: "units" must be one of "m", "mm", "cm", got {_short(units)}')
    pts = _pairs(obj[key], f'"{key}"') * _UNITS[units]
    if kind == "points":
        return _fit(pts, n_control, "JSON"), None
    degree = obj.get("degree", 3)
    if isinstance(degree, bool) or not isinstance(degree, int):
        raise ContourError(f'JSON: "degree" must be a whole number, got {_short(degree)}')
    _check_points(pts, "JSON")
    return Contour.from_control_points(pts, degree), None


def _json_path(obj: dict[str, object]) -> Path:
    """The exact path of a JSON ``"polygon"`` or ``"path"`` object (units applied)."""
    kind = obj["kind"]
    allowed = {"kind", "units", *_METADATA_KEYS} | ({"vertices", "radii"} if kind == "polygon" else {"segments"})
    unknown = sorted(str(k) for k in obj if k not in allowed)
    if unknown:
        raise ContourError(
            f'JSON: unknown key "{unknown[0]}" for kind "{kind}" (allowed: {", ".join(sorted(allowed))})'
        )
    units = obj.get("units", "m")
    if not isinstance(units, str) or units not in _UNITS:
        raise ContourError(f'JSON: "units" must be one of "m", "mm", "cm", got {_short(units)}')
    scale = _UNITS[units]
    try:
        if kind == "path":
            segs = obj.get("segments")
            if isinstance(segs, list) and len(segs) > MAX_POINTS:
                raise ContourError(f"too many segments ({len(segs)}; the limit is {MAX_POINTS})")
            return Path.from_dict(obj, scale)
        if "vertices" not in obj:
            raise ContourError('missing "vertices" for kind "polygon"')
        verts = _pairs(obj["vertices"], '"vertices"') * scale
        _check_points(verts, "JSON")
        radii = obj.get("radii", 0.0)
        if isinstance(radii, list):
            if len(radii) != len(verts) or not all(
                isinstance(r, (int, float)) and not isinstance(r, bool) for r in radii
            ):
                raise ContourError('"radii" must be one number or one number per vertex')
            rr = np.array(radii, dtype=np.float64) * scale
        elif isinstance(radii, (int, float)) and not isinstance(radii, bool):
            rr = np.full(len(verts), float(radii) * scale)
        else:
            raise ContourError('"radii" must be one number or one number per vertex')
        if np.any(rr != 0):
            return Path.rounded_polygon(verts, rr)
        return Path.polygon(verts)
    except ContourError as exc:
        msg = str(exc)
        raise ContourError(msg if msg.startswith("JSON") else f"JSON: {msg}", where=exc.where) from exc


def bspline_of(contour: Contour, n_control: int | None = None) -> Contour:
    """A uniform cubic B-spline fitted to a piecewise contour: about :data:`SVG_SAMPLES` samples
    equally spaced along each piece, every piece start (corner) kept, fitted like SVG geometry."""
    from graspcore.families import path_of

    segs = path_of(contour).segments
    lengths = np.array([s.length for s in segs])
    total = float(lengths.sum())
    chunks = []
    for seg, length in zip(segs, lengths, strict=True):
        count = max(1, round(SVG_SAMPLES * length / total))
        chunks.append(seg.point(np.arange(count) / count))
    flip = contour.input_was_clockwise
    out = _fit_geometry(np.vstack(chunks), n_control, "outline")
    if flip and not out.input_was_clockwise:
        from dataclasses import replace

        out = replace(out, input_was_clockwise=True)
    return out


def _path_contour(path: Path) -> Contour:
    """The exact piecewise contour of a validated path."""
    return path.to_contour()


def _short(value: object) -> str:
    text = json.dumps(value) if isinstance(value, (str, int, float, bool, type(None))) else type(value).__name__
    return text if len(text) <= 40 else text[:37] + "..."


def _pairs(value: object, what: str) -> FloatArray:
    """Strictly convert a JSON value to an (m, 2) float array of [x, y] pairs."""
    head = f"JSON: {what} must be a list of [x, y] pairs"
    if not isinstance(value, list):
        raise ContourError(f"{head}, got {_short(value)}")
    if len(value) > MAX_POINTS:
        raise ContourError(f"JSON: {what} has too many points ({len(value)}; the limit is {MAX_POINTS})")
    out = np.empty((len(value), 2))
    for i, item in enumerate(value):
        if not isinstance(item, list) or len(item) != 2:
            desc = f"a list of {len(item)} values" if isinstance(item, list) else _short(item)
            raise ContourError(f"{head}; item {i} is {desc}, not a pair")
        for c, v in enumerate(item):
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ContourError(f"{head}; item {i} holds {_short(v)}, not a number")
            try:
                f = float(v)
            except OverflowError:
                f = math.inf
            if not math.isfinite(f):
                raise ContourError(f"JSON: {what}: item {i} is not a finite number (NaN, infinity or too large)")
            out[i, c] = f
    return out


# --------------------------------------------------------------------- CSV / text
# a body of rows "x<sep>y" only (no blank lines, comments or other characters) is read in one
# pass; anything else goes through the line-by-line reader, which says what is wrong where.
# Over the characters of numbers and separators, Python's float() accepts exactly _NUMBER
# (no inf, nan or underscores can be spelt with them), so float() is the fields' check too
_NUMBER_CHARS = "0123456789+-.eE"
_ONLY_SEPARATORS = str.maketrans(",;\t\r", "    ")
_DROP_TABLE_CHARS = str.maketrans("", "", _NUMBER_CHARS + ",;\t\r\n ")


def _fast_rows(text: str) -> FloatArray | None:
    """The rows of :func:`_parse_text` when the text is a plain table (an optional first line
    of non-numbers, then two numbers a line), else None: the same floats (Python's ``float`` of
    each field) and the same header rule."""
    body = text
    first, _, rest = text.partition("\n")
    head = first.strip()
    if head and not head[0].isdigit() and head[0] not in "+-.,;":
        fields = [f for f in _SEPARATORS.split(head) if f]
        if head.startswith("#") or any(_NUMBER.fullmatch(f) is not None for f in fields):
            return None
        body = rest
    if not body or body.translate(_DROP_TABLE_CHARS):
        return None
    lines = body.translate(_ONLY_SEPARATORS).split("\n")
    if lines[-1] == "":
        lines.pop()  # the last line's newline
    if len(lines) > MAX_POINTS:
        return None
    rows = [line.split() for line in lines]
    if any(len(r) != 2 for r in rows):
        return None
    try:
        out = np.array([(float(x), float(y)) for x, y in rows], dtype=np.float64).reshape(-1, 2)
    except ValueError:
        return None
    return out if bool(np.all(np.isfinite(out))) else None


def _parse_text(text: str, n_control: int | None, ext: str) -> Contour:
    fast = _fast_rows(text)
    if fast is not None:
        return _fit(fast, n_control, "CSV")
    hint = ""
    if ext in (".json", ".svg", ".npy"):
        hint = f" (the file is named {ext} but its content does not look like {_LABELS[ext[1:]]})"
    rows: list[tuple[float, float]] = []
    header_seen = False
    for lineno, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        fields = [f for f in _SEPARATORS.split(stripped) if f]
        numeric = [_NUMBER.fullmatch(f) is not None for f in fields]
        if not any(numeric) and not rows and not header_seen:
            header_seen = True  # one header line of non-numbers
            continue
        if len(fields) != 2 or not all(numeric):
            shown = stripped if len(stripped) <= 40 else stripped[:37] + "..."
            raise ContourError(f"CSV line {lineno}: expected two numbers, got {shown!r}{hint}")
        x, y = float(fields[0]), float(fields[1])
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ContourError(f"CSV line {lineno}: number too large")
        rows.append((x, y))
        if len(rows) > MAX_POINTS:
            raise ContourError(f"CSV: too many points (more than {MAX_POINTS})")
    if not rows:
        raise ContourError(f"CSV: no rows of two numbers found{hint}")
    return _fit(np.array(rows, dtype=np.float64), n_control, "CSV")


# --------------------------------------------------------------------- NPY
def _parse_npy(data: bytes, n_control: int | None) -> Contour:
    fmt = np.lib.format
    buf = io.BytesIO(data)
    try:
        version = fmt.read_magic(buf)
        if version == (1, 0):
            shape, _, dtype = fmt.read_array_header_1_0(buf)
        else:
            shape, _, dtype = fmt.read_array_header_2_0(buf)
    except (ValueError, SyntaxError, TypeError) as exc:
        raise ContourError(f"NPY: bad header ({_one_line(exc)})") from exc
    if dtype.hasobject or dtype.fields is not None or dtype.kind not in "fiu":
        raise ContourError(f"NPY: the array must hold real numbers, got dtype {dtype}")
    if len(shape) != 2 or shape[1] != 2:
        raise ContourError(f"NPY: the array must have shape (m, 2), got {tuple(shape)}")
    if shape[0] > MAX_POINTS:
        raise ContourError(f"NPY: too many points ({shape[0]}; the limit is {MAX_POINTS})")
    arr = np.load(io.BytesIO(data), allow_pickle=False)
    if not isinstance(arr, np.ndarray):
        raise ContourError("NPY: the file does not hold a single array")
    pts = np.asarray(arr, dtype=np.float64).reshape(-1, 2)
    return _fit(pts, n_control, "NPY")


# --------------------------------------------------------------------- SVG
def parse_svg_contour(data: bytes, *, n_control: int | None = None, heal: float = DEFAULT_HEAL) -> Contour:
    """Read the outline of an SVG document.

    Which shape: the first ``<path>`` (in document order, after ``<use>`` expansion; hidden
    elements and ``<defs>`` ignored) that has a closed subpath; if no path has one, the first
    closed ``<polygon>``, ``<rect>``, ``<circle>`` or ``<ellipse>``. When the chosen element
    has several closed subpaths (e.g. an outline with holes), the one enclosing the **largest
    area** is used and the others are ignored. A subpath is closed if it ends with ``Z`` or
    returns to its start point.

    Units: **one user unit is one millimetre**, except that when the root ``<svg>`` has a
    ``viewBox`` and a ``width`` / ``height`` in absolute units (mm, cm, in, pt, pc, Q), the
    implied scale (e.g. ``width="50mm" viewBox="0 0 100 100"``: 0.5 mm per unit) is applied.
    Unitless or ``px`` sizes are not taken as physical. The viewBox offset is ignored: positions
    stay in user coordinates. SVG's y axis points down, so y is negated.

    Geometry: transforms are applied; lines, quadratic and cubic Béziers and elliptical arcs are
    sampled at about :data:`SVG_SAMPLES` points spaced by arc length (every segment start, i.e.
    every corner, is kept) and fitted with :func:`~graspcore.contour.fit_points`, using the
    smallest number of control points (8, 16, 32, ... 512) that meets a residual of 1e-4 times
    the size, or the most accurate one for shapes with sharp corners (which no C² curve
    follows exactly). A path made only of cubic Béziers that is exactly a uniform cubic
    B-spline (as written by :func:`contour_to_svg`) is converted back exactly instead, unless
    ``n_control`` asks for a different number of control points.

    Parameters
    ----------
    data
        The SVG document (XML bytes). Documents declaring entities are refused.
    n_control
        Number of control points of the fit (default: automatic).
    heal
        Tessellation healing tolerance of the exact path, metres (see :func:`parse_contour`).

    Raises
    ------
    ContourError
        If the XML is malformed, there is no usable shape, the shape is open or invalid.
    """
    return _parse_svg(data, n_control, check_heal_tol(heal))[0]


def _parse_svg(data: bytes, n_control: int | None, heal: float) -> tuple[Contour, HealReport | None]:
    """:func:`parse_svg_contour` and what healing merged (None for a fitted B-spline)."""
    import svgelements as se

    if b"<!ENTITY" in data:
        raise ContourError("SVG: documents that declare XML entities are not accepted")
    if data.count(b"<") > _MAX_SVG_TAGS:
        raise ContourError(f"SVG: too many elements (more than {_MAX_SVG_TAGS // 2})")
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise ContourError(f"SVG: not well-formed XML ({_one_line(exc)})") from exc
    tag = root.tag.rsplit("}", 1)[-1] if isinstance(root.tag, str) else ""
    if tag != "svg":
        raise ContourError(f"SVG: the root element is <{tag}>, not <svg>")
    _check_svg_expansion(root)
    scale_mm = _svg_root_scale(root)
    for attr in ("width", "height", "viewBox", "preserveAspectRatio", "x", "y"):
        root.attrib.pop(attr, None)
    # ppi = 25.4 makes svgelements' output unit one millimetre for lengths such as "3mm"
    doc = se.SVG.parse(io.BytesIO(ET.tostring(root)), reify=True, ppi=25.4)
    elements = list(doc.elements())
    paths = [e for e in elements if isinstance(e, se.Path)]
    shapes = [e for e in elements if isinstance(e, (se.Polygon, se.Rect, se.Circle, se.Ellipse))]
    if not paths and not shapes:
        raise ContourError("SVG: no path, polygon, rect, circle or ellipse found")
    n_segments = 0
    for element in [*paths, *shapes]:
        path = abs(se.Path(element))
        best: tuple[float, list[se.PathSegment]] | None = None
        for sub in path.as_subpaths():
            segs = [s for s in sub if not isinstance(s, se.Move)]
            n_segments += len(segs)
            if n_segments > MAX_POINTS:
                raise ContourError(f"SVG: too many path segments (more than {MAX_POINTS})")
            if not segs or not _svg_closed(segs):
                continue
            area = abs(_shoelace(_svg_sample(segs, 8)[0]))
            if best is None or area > best[0]:
                best = (area, segs)
        if best is not None:
            return _svg_contour(best[1], scale_mm * 1e-3, n_control, heal)
    raise ContourError("SVG: the path is not closed")


def _check_svg_expansion(root: ET.Element) -> None:
    """Refuse ``<use>`` references that loop or expand to more than :data:`_MAX_SVG_ELEMENTS`.

    svgelements copies the referenced element for every ``<use>``, so nested references grow
    exponentially: eight levels of four ``<use>`` each (770 bytes) took 42 s and 800 MB. The
    expanded size is counted here first, without recursion (documents may nest deeply).
    """
    ids: dict[str, ET.Element] = {}
    for el in root.iter():
        key = el.get("id")
        if key is not None:
            ids.setdefault(key, el)

    def target(el: ET.Element) -> ET.Element | None:
        if not isinstance(el.tag, str) or el.tag.rsplit("}", 1)[-1] != "use":
            return None
        href = el.get("href") or el.get("{http://www.w3.org/1999/xlink}href") or ""
        return ids.get(href[1:]) if href.startswith("#") else None

    size: dict[int, int] = {}
    active: set[int] = set()
    stack: list[tuple[ET.Element, bool]] = [(root, False)]
    while stack:
        el, done = stack.pop()
        key = id(el)
        ref = target(el)
        if done:
            active.discard(key)
            n = 1 + sum(size[id(c)] for c in el) + (size[id(ref)] if ref is not None else 0)
            if n > _MAX_SVG_ELEMENTS:
                raise ContourError(f"SVG: <use> references expand to too many elements (more than {_MAX_SVG_ELEMENTS})")
            size[key] = n
            continue
        if key in size:
            continue
        if key in active:
            raise ContourError("SVG: <use> references form a loop")
        active.add(key)
        stack.append((el, True))
        stack.extend((c, False) for c in el)
        if ref is not None:
            stack.append((ref, False))


def _svg_root_scale(root: ET.Element) -> float:
    """Millimetres per user unit implied by the root's width/height and viewBox (default 1)."""
    vb = root.get("viewBox")
    if vb is None:
        return 1.0
    try:
        box = [float(v) for v in vb.replace(",", " ").split()]
    except ValueError as exc:
        raise ContourError(f"SVG: bad viewBox {vb[:40]!r}") from exc
    if len(box) != 4 or not all(math.isfinite(v) for v in box) or box[2] <= 0 or box[3] <= 0:
        raise ContourError(f"SVG: bad viewBox {vb[:40]!r}")
    scales = []
    for attr, extent in (("width", box[2]), ("height", box[3])):
        value = root.get(attr)
        found = _LENGTH.fullmatch(value) if value is not None else None
        if found is None:
            continue
        unit = found.group(2).lower()
        if unit in _SVG_UNITS_MM:
            length_mm = float(found.group(1)) * _SVG_UNITS_MM[unit]
            if math.isfinite(length_mm) and length_mm > 0:
                scales.append(length_mm / extent)
    return min(scales) if scales else 1.0


def _svg_closed(segs: Sequence[se.PathSegment]) -> bool:
    import svgelements as se

    if isinstance(segs[-1], se.Close):
        return True
    start = np.array(_xy(segs[0].start))
    end = np.array(_xy(segs[-1].end))
    ends = np.array([_xy(s.end) for s in segs])
    extent = float(np.hypot(*(ends.max(axis=0) - ends.min(axis=0)))) if len(segs) > 1 else 0.0
    return extent > 0 and float(np.hypot(*(end - start))) <= 1e-6 * extent


def _xy(p: se.Point | None) -> tuple[float, float]:
    x, y = (None, None) if p is None else (p.x, p.y)
    if x is None or y is None:
        raise ContourError("SVG: a path segment has no end point")
    return float(x), float(y)


def _shoelace(pts: FloatArray) -> float:
    if pts.shape[0] < 3:
        return 0.0
    nxt = np.roll(pts, -1, axis=0)
    return 0.5 * float(np.sum(pts[:, 0] * nxt[:, 1] - pts[:, 1] * nxt[:, 0]))


def _svg_sample(segs: Sequence[se.PathSegment], dense: int) -> tuple[FloatArray, list[FloatArray]]:
    """Dense samples of a closed chain of segments and per-segment (t, chord length) tables."""
    tt = np.linspace(0.0, 1.0, dense + 1)
    chunks = []
    tables = []
    for seg in segs:
        p = np.asarray(seg.npoint(tt), dtype=np.float64)
        chunks.append(p[:-1])
        tables.append(np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))]))
    return np.vstack(chunks), tables


def _svg_contour(
    segs: list[se.PathSegment], scale: float, n_control: int | None, heal: float
) -> tuple[Contour, HealReport | None]:
    """Contour (metres, y up) from a closed chain of svgelements segments in user units, and
    what healing merged in an exact path (None for a B-spline)."""
    exact = _svg_exact_bspline(segs, scale, n_control)
    if exact is not None:
        return exact, None
    if n_control is None:
        return _healed(svg_segments_path(segs, scale), heal)
    dense = int(np.clip(40_000 // max(len(segs), 1), 4, 64))
    _, tables = _svg_sample(segs, dense)
    lengths = np.array([t[-1] for t in tables])
    total = float(lengths.sum())
    if not math.isfinite(total) or total <= 0:
        raise ContourError("SVG: the outline has zero length")
    tt = np.linspace(0.0, 1.0, dense + 1)
    chunks = []
    for seg, table, length in zip(segs, tables, lengths, strict=True):
        if length <= 1e-12 * total:
            continue
        count = max(1, round(SVG_SAMPLES * length / total))
        # equal arc-length steps inside the segment, starting at its first point (a corner)
        t = np.interp(np.arange(count) * (length / count), table, tt)
        chunks.append(np.asarray(seg.npoint(t), dtype=np.float64).reshape(-1, 2))
    pts = np.vstack(chunks)
    pts = np.column_stack([pts[:, 0] * scale, -pts[:, 1] * scale])
    return _fit_geometry(pts, n_control, "SVG"), None


def svg_segments_path(segs: Sequence[se.PathSegment], scale: float) -> Path:
    """The exact path (metres, y up) of a closed chain of svgelements segments in user units.

    Lines stay lines, quadratic and cubic Béziers stay Béziers, circular arcs stay arcs (an
    elliptical arc, which no piece represents exactly, becomes cubic Béziers within 1e-8 of
    its size), and a closing ``Z`` adds the closing line where it has length.
    """
    import svgelements as se

    from graspcore.path import Arc, Bezier, Line, Segment, elliptic_arc_beziers

    flip = np.array([[scale, 0.0], [0.0, -scale]])
    zero = np.zeros(2)
    out: list[Segment] = []
    for seg in segs:
        a = np.array(_xy(seg.start))
        b = np.array(_xy(seg.end))
        if isinstance(seg, (se.Line, se.Close)):
            if np.any(a != b):
                out.append(Line((float(a[0]), float(a[1])), (float(b[0]), float(b[1]))).transformed(flip, zero))
        elif isinstance(seg, se.QuadraticBezier):
            ctrl = (a, np.array(_xy(seg.control)), b)
            out.append(Bezier(tuple((float(p[0]), float(p[1])) for p in ctrl)).transformed(flip, zero))
        elif isinstance(seg, se.CubicBezier):
            ctrl = (a, np.array(_xy(seg.control1)), np.array(_xy(seg.control2)), b)
            out.append(Bezier(tuple((float(p[0]), float(p[1])) for p in ctrl)).transformed(flip, zero))
        elif isinstance(seg, se.Arc):
            c = np.array(_xy(seg.center))
            ax = np.array(_xy(seg.prx)) - c
            ay = np.array(_xy(seg.pry)) - c
            axes = np.column_stack([ax, ay])
            start_t, sweep_or_none = seg.get_start_t(), seg.sweep
            t0 = float(start_t) if start_t is not None else 0.0
            sweep = float(sweep_or_none) if sweep_or_none is not None else 0.0  # none: a line
            rx, ry = math.hypot(*ax), math.hypot(*ay)
            if rx <= 0 or ry <= 0 or not math.isfinite(sweep) or sweep == 0:
                if np.any(a != b):
                    out.append(Line((float(a[0]), float(a[1])), (float(b[0]), float(b[1]))).transformed(flip, zero))
                continue
            # the axes come from the decimal end points: their rounding is relative to the
            # coordinates, not to the radius (a 0.01 mm fillet 300 mm from the origin)
            reach = max(rx, ry, float(np.max(np.abs(c))))
            if abs(rx - ry) <= 1e-12 * reach and abs(float(ax @ ay)) <= 1e-12 * reach * max(rx, ry):
                orient = 1.0 if ax[0] * ay[1] - ax[1] * ay[0] > 0 else -1.0
                th0 = math.atan2(a[1] - c[1], a[0] - c[0])
                moved = Arc((float(c[0]), float(c[1])), rx, th0, orient * sweep).transformed(flip, zero)
                out.extend(moved.segments if isinstance(moved, Path) else (moved,))  # flip: a similarity
            else:
                out.extend(bz.transformed(flip, zero) for bz in elliptic_arc_beziers(c, axes, t0, sweep))
        elif np.any(a != b):
            raise ContourError(f"SVG: unsupported path segment {type(seg).__name__}")
    return Path.from_segments(out, join_tol=1e-6)


def _svg_exact_bspline(segs: list[se.PathSegment], scale: float, n_control: int | None) -> Contour | None:
    """The uniform cubic B-spline whose Bézier form ``segs`` is, or None if it is not one."""
    import svgelements as se

    body = list(segs)
    if body and isinstance(body[-1], se.Close):
        last = body.pop()
        if _xy(last.start) != _xy(last.end):
            return None
    n = len(body)
    if n < 4 or (n_control is not None and n_control != n):
        return None
    cubics = [s for s in body if isinstance(s, se.CubicBezier)]
    if len(cubics) != n:
        return None
    b = np.array(
        [[_xy(s.start), _xy(s.control1), _xy(s.control2), _xy(s.end)] for s in cubics],
        dtype=np.float64,
    )
    b[..., 0] *= scale
    b[..., 1] *= -scale
    if not np.all(np.isfinite(b)):
        return None
    # segment j: B1 = (2 P_{j+1} + P_{j+2}) / 3, B2 = (P_{j+1} + 2 P_{j+2}) / 3
    p_next = 2.0 * b[:, 1] - b[:, 2]  # P_{j+1}
    p_next2 = 2.0 * b[:, 2] - b[:, 1]  # P_{j+2}
    ctrl = np.roll(p_next, 1, axis=0)  # ctrl[j] = P_j
    size = float(np.hypot(*(b.reshape(-1, 2).max(axis=0) - b.reshape(-1, 2).min(axis=0))))
    tol = 1e-9 * size
    b0 = (ctrl + 4.0 * p_next + p_next2) / 6.0
    if size <= 0 or np.max(np.abs(np.roll(p_next, -1, axis=0) - p_next2)) > tol or np.max(np.abs(b0 - b[:, 0])) > tol:
        return None
    _check_points(ctrl, "SVG")
    return Contour.from_control_points(ctrl, 3)


# ===================================================================== writing
def contour_to_json(contour: Contour) -> str:
    """The canonical JSON form of ``docs/MATH.md`` (indent 2, metres).

    Floats are written with Python's shortest round-trip repr, so
    ``contour_to_json(parse_contour(contour_to_json(c).encode()))`` equals ``contour_to_json(c)``.
    """
    return json.dumps(contour.to_dict(), indent=2, allow_nan=False)


def contour_to_svg(contour: Contour, samples_per_segment: int = 16) -> str:
    """An SVG document drawing the contour as one closed path, in millimetres.

    Degree 3 is written exactly: each uniform cubic B-spline segment ``P_j .. P_{j+3}`` is the
    cubic Bézier ``((P_j + 4 P_{j+1} + P_{j+2}) / 6, (2 P_{j+1} + P_{j+2}) / 3,
    (P_{j+1} + 2 P_{j+2}) / 3, (P_{j+1} + 4 P_{j+2} + P_{j+3}) / 6)``, and :func:`parse_contour`
    recovers the same control points. Other degrees are written as a polyline with
    ``samples_per_segment`` points per spline segment (reading it back is a fit).

    The y axis is flipped (SVG y points down); one user unit is one millimetre, the root has
    ``width`` / ``height`` in mm equal to the ``viewBox``, which frames the shape with a 5 %
    margin.

    Parameters
    ----------
    contour
        The contour to draw.
    samples_per_segment
        Polyline points per spline segment for degrees other than 3 (at least 2).
    """
    if isinstance(samples_per_segment, bool) or not isinstance(samples_per_segment, int) or samples_per_segment < 2:
        raise ValueError("samples_per_segment must be a whole number >= 2")
    if contour.is_piecewise:
        from graspcore.families import path_of

        return path_to_svg(path_of(contour))
    flip = np.array([1e3, -1e3])
    ctrl = np.asarray(contour.control_points) * flip
    n = ctrl.shape[0]
    if contour.degree == 3:
        p0, p1, p2, p3 = (np.roll(ctrl, -i, axis=0) for i in range(4))
        b0 = (p0 + 4.0 * p1 + p2) / 6.0
        b1 = (2.0 * p1 + p2) / 3.0
        b2 = (p1 + 2.0 * p2) / 3.0
        b3 = (p1 + 4.0 * p2 + p3) / 6.0
        parts = [f"M {_num(b0[0, 0])},{_num(b0[0, 1])}"]
        for j in range(n):
            parts.append(
                f"C {_num(b1[j, 0])},{_num(b1[j, 1])} {_num(b2[j, 0])},{_num(b2[j, 1])} "
                f"{_num(b3[j, 0])},{_num(b3[j, 1])}"
            )
    else:
        pts = contour.point(np.arange(n * samples_per_segment) / (n * samples_per_segment)) * flip
        parts = [f"M {_num(pts[0, 0])},{_num(pts[0, 1])}"]
        parts.extend(f"L {_num(x)},{_num(y)}" for x, y in pts[1:])
    parts.append("Z")
    dense = np.asarray(contour.dense_points) * flip
    return _svg_document(parts, dense, f"degree {contour.degree}, {n} control points")


def path_to_svg(path: Path) -> str:
    """An SVG document of a piecewise path as it is (millimetres, y flipped): lines as ``L``,
    arcs as ``A``, quadratic and cubic Béziers as ``Q`` and ``C`` (degrees 4 and 5 as cubics
    within 1e-9 of the size); :func:`parse_contour` reads back the same segments."""
    from graspcore.path import Arc, Bezier, Line

    def xy(p: FloatArray) -> str:
        return f"{_num(p[0] * 1e3)},{_num(-p[1] * 1e3)}"

    segs = path.segments
    parts = [f"M {xy(segs[0].start)}"]
    for seg in segs:
        if isinstance(seg, Line):
            parts.append(f"L {xy(seg.end)}")
        elif isinstance(seg, Arc):
            r = _num(seg.radius * 1e3)
            # y is flipped: a CCW arc is drawn clockwise on screen, sweep flag 0
            large = 1 if abs(seg.dtheta) > math.pi else 0
            sweep = 0 if seg.dtheta > 0 else 1
            if abs(abs(seg.dtheta) - 2 * math.pi) < 1e-12:
                mid = seg.point(0.5)[0]
                parts.append(f"A {r} {r} 0 0 {sweep} {xy(mid)}")
                large = 0
            parts.append(f"A {r} {r} 0 {large} {sweep} {xy(seg.end)}")
        elif isinstance(seg, Bezier) and seg.degree == 2:
            parts.append(f"Q {xy(np.array(seg.control[1]))} {xy(seg.end)}")
        elif isinstance(seg, Bezier) and seg.degree == 3:
            parts.append(f"C {xy(np.array(seg.control[1]))} {xy(np.array(seg.control[2]))} {xy(seg.end)}")
        else:
            # degree 4-5 (or a line stored as a Bézier): cubic Hermite pieces
            for k in range(16):
                t0, t1 = k / 16, (k + 1) / 16
                p0, p1 = seg.point(t0)[0], seg.point(t1)[0]
                d0 = seg.derivative(t0)[0] * (t1 - t0) / 3  # type: ignore[union-attr]
                d1 = seg.derivative(t1)[0] * (t1 - t0) / 3  # type: ignore[union-attr]
                parts.append(f"C {xy(p0 + d0)} {xy(p1 - d1)} {xy(p1)}")
    parts.append("Z")
    return _svg_document(parts, path.polyline() * np.array([1e3, -1e3]), f"{len(segs)} segments")


def _num(v: float) -> str:
    """Shortest exact decimal for a float, as SVG accepts it."""
    f = float(v)
    if f == 0.0:
        return "0"
    return repr(f)


def points_to_csv(points: ArrayLike, header: str | None = "x,y") -> str:
    """Rows ``x,y`` (exact float repr), one per point, readable by :func:`parse_contour`.

    Parameters
    ----------
    points
        Array of shape (m, 2).
    header
        First line, or None for none (it must not look like numbers if it is to be read back).
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"points must be an (m, 2) array, got shape {pts.shape}")
    lines = [] if header is None else [header]
    lines.extend(f"{float(x)!r},{float(y)!r}" for x, y in pts)
    return "\n".join(lines) + "\n"


def _svg_document(parts: Sequence[str], pts: FloatArray, what: str) -> str:
    """An SVG document (mm, y down) of one closed path ``parts``; ``pts`` (n, 2) sample the path
    in the same units, for the view box (5 % margin) and the stroke width."""
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    margin = 0.05 * float(max(hi - lo))
    lo, hi = lo - margin, hi + margin
    width, height = float(hi[0] - lo[0]), float(hi[1] - lo[1])
    stroke = _num(0.005 * max(width, height))
    d = "\n    ".join(parts)
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{_num(width)}mm" height="{_num(height)}mm" '
        f'viewBox="{_num(lo[0])} {_num(lo[1])} {_num(width)} {_num(height)}">\n'
        f"  <title>grasp-explorer contour ({what}, units mm)</title>\n"
        f'  <path fill="none" stroke="black" stroke-width="{stroke}" d="{d}"/>\n'
        "</svg>\n"
    )
