"""DXF outlines (the format engineers export 2D parts in), read and written with ezdxf.

Reading (:func:`parse_dxf_path`) takes LINE, ARC, CIRCLE, LWPOLYLINE and 2D POLYLINE (with
bulges), SPLINE and ELLIPSE entities of the modelspace, assembles closed loops from entities
that meet end to end (to 1e-6 of the drawing's size), and returns the loop enclosing the
largest area (the outer boundary; holes are ignored). Lines and circular arcs are exact;
polynomial splines become their exact Bézier pieces; ellipses and rational splines become
cubic Béziers within 1e-8 of their size. Units come from ``$INSUNITS`` (unitless drawings are
taken as millimetres). ezdxf is imported only when a DXF is read or written. The loaders of
:mod:`graspcore.formats` then heal tessellated arcs (runs of LINEs along a circle) with
:func:`graspcore.heal.heal_path`.
"""

from __future__ import annotations

import io
import itertools
import math
from collections.abc import Sequence

import numpy as np

from graspcore._types import FloatArray
from graspcore.errors import ContourError
from graspcore.path import Arc, Bezier, Line, Path, Segment, arc_through, bspline_beziers, elliptic_arc_beziers

__all__ = ["DXF_UNITS_M", "parse_dxf_path", "path_to_dxf"]

# $INSUNITS codes to metres (0 = unitless: millimetres, the CAD default for parts)
DXF_UNITS_M = {
    0: 1e-3,
    1: 0.0254,
    2: 0.3048,
    4: 1e-3,
    5: 1e-2,
    6: 1.0,
    8: 0.0254e-6,
    9: 0.0254e-3,
    10: 0.9144,
    12: 1e-9,
    13: 1e-6,
    14: 0.1,
}
_MAX_ENTITIES = 100_000


def looks_like_dxf(text: str) -> bool:
    """True if ``text`` starts like an ASCII DXF (group code 0 / SECTION, maybe after 999 comments)."""
    lines = [ln.strip() for ln in text[:2000].splitlines()[:12]]
    i = 0
    while i + 1 < len(lines) and lines[i] == "999":
        i += 2
    return i + 1 < len(lines) and lines[i] == "0" and lines[i + 1].upper() == "SECTION"


def parse_dxf_path(text: str) -> Path:
    """The outer closed loop of an ASCII DXF document, in metres (see module docstring)."""
    import ezdxf
    from ezdxf import recover

    try:
        doc, auditor = recover.read(io.BytesIO(text.encode("utf-8", errors="replace")))
    except (ezdxf.DXFStructureError, ezdxf.DXFError) as exc:  # pyright: ignore[reportPrivateImportUsage]
        raise ContourError(f"DXF: the file is not a readable DXF ({' '.join(str(exc).split())[:160]})") from exc
    if auditor.has_errors:
        raise ContourError(f"DXF: the file has {len(auditor.errors)} unrecoverable errors")
    code = int(doc.header.get("$INSUNITS", 0) or 0)
    if code not in DXF_UNITS_M:
        raise ContourError(f"DXF: unsupported drawing units $INSUNITS = {code}")
    scale = DXF_UNITS_M[code]
    loops: list[list[Segment]] = []
    open_segs: list[Segment] = []
    count = 0
    for e in doc.modelspace():
        count += 1
        if count > _MAX_ENTITIES:
            raise ContourError(f"DXF: too many entities (more than {_MAX_ENTITIES})")
        kind = e.dxftype()
        segs, closed = _entity_segments(e, kind)
        if not segs:
            continue
        if closed:
            loops.append(segs)
        else:
            open_segs.extend(segs)
    loops.extend(_chain(open_segs))
    if not loops:
        raise ContourError("DXF: no closed outline found (LINE, ARC, CIRCLE, LWPOLYLINE, POLYLINE, SPLINE, ELLIPSE)")
    best: Path | None = None
    first_error: ContourError | None = None
    a = np.diag([scale, scale])
    for loop in loops:
        try:
            path = Path.from_segments([s.transformed(a, np.zeros(2)) for s in loop], join_tol=1e-6)  # type: ignore[misc]
        except ContourError as exc:
            first_error = first_error or exc
            continue
        if best is None or path.area > best.area:
            best = path
    if best is None:
        assert first_error is not None
        raise ContourError(f"DXF: {first_error}") from first_error
    return best


def _v2(p: object) -> FloatArray:
    return np.array([float(p[0]), float(p[1])])  # type: ignore[index]


def _ocs_flip(e: object) -> bool:
    """True if the entity's extrusion is (0, 0, -1): its OCS x axis is the WCS -x axis."""
    ext = getattr(e.dxf, "extrusion", None)  # type: ignore[attr-defined]
    return ext is not None and float(ext[2]) < 0


def _mirror(segs: list[Segment]) -> list[Segment]:
    m = np.diag([-1.0, 1.0])
    return [s.transformed(m, np.zeros(2)) for s in segs]  # type: ignore[misc]


def _entity_segments(e: object, kind: str) -> tuple[list[Segment], bool]:
    """Segments of one entity in drawing units, and whether it closes on itself."""
    dxf = e.dxf  # type: ignore[attr-defined]
    if kind == "LINE":
        a, b = _v2(dxf.start), _v2(dxf.end)
        return ([Line((a[0], a[1]), (b[0], b[1]))] if np.any(a != b) else []), False
    if kind == "ARC":
        a0, a1 = float(dxf.start_angle), float(dxf.end_angle)
        sweep = (a1 - a0) % 360.0 or 360.0
        c = _v2(dxf.center)
        arc: list[Segment] = [Arc((c[0], c[1]), float(dxf.radius), math.radians(a0), math.radians(sweep))]
        return (_mirror(arc) if _ocs_flip(e) else arc), False
    if kind == "CIRCLE":
        c = _v2(dxf.center)
        r = float(dxf.radius)
        halves: list[Segment] = [Arc((c[0], c[1]), r, 0.0, math.pi), Arc((c[0], c[1]), r, math.pi, math.pi)]
        return (_mirror(halves) if _ocs_flip(e) else halves), True
    if kind == "LWPOLYLINE":
        pts = [(float(x), float(y), float(b)) for x, y, b in e.get_points("xyb")]  # type: ignore[attr-defined]
        segs = _bulge_chain(pts, bool(e.closed))  # type: ignore[attr-defined]
        return (_mirror(segs) if _ocs_flip(e) else segs), bool(e.closed)  # type: ignore[attr-defined]
    if kind == "POLYLINE":
        if e.is_3d_polyline or e.is_poly_face_mesh or e.is_polygon_mesh:  # type: ignore[attr-defined]
            return [], False
        pts = [
            (float(v.dxf.location[0]), float(v.dxf.location[1]), float(v.dxf.bulge))
            for v in e.vertices  # type: ignore[attr-defined]
        ]
        segs = _bulge_chain(pts, bool(e.is_closed))  # type: ignore[attr-defined]
        return (_mirror(segs) if _ocs_flip(e) else segs), bool(e.is_closed)  # type: ignore[attr-defined]
    if kind == "SPLINE":
        return _spline_segments(e)
    if kind == "ELLIPSE":
        c = _v2(dxf.center)
        major = _v2(dxf.major_axis)
        minor = float(dxf.ratio) * np.array([-major[1], major[0]])
        t0, t1 = float(dxf.start_param), float(dxf.end_param)
        sweep = (t1 - t0) % (2 * math.pi) or 2 * math.pi
        full = abs(sweep - 2 * math.pi) < 1e-12
        axes = np.column_stack([major, minor])
        segs: list[Segment] = list(elliptic_arc_beziers(c, axes, t0, sweep))
        if _ocs_flip(e):
            segs = _mirror(segs)
        return segs, full
    return [], False


def _bulge_chain(pts: Sequence[tuple[float, float, float]], closed: bool) -> list[Segment]:
    out: list[Segment] = []
    k = len(pts)
    for i in range(k if closed else k - 1):
        x0, y0, b = pts[i]
        x1, y1, _ = pts[(i + 1) % k]
        if (x0, y0) == (x1, y1):
            continue
        out.append(arc_through((x0, y0), (x1, y1), b))
    return out


def _spline_segments(e: object) -> tuple[list[Segment], bool]:
    tool = e.construction_tool()  # type: ignore[attr-defined]
    ctrl = np.array([[float(p[0]), float(p[1])] for p in tool.control_points])
    knots = [float(k) for k in tool.knots()]
    deg = int(tool.degree)
    weights = list(tool.weights()) if tool.is_rational else []
    closed = bool(np.allclose(ctrl[0], ctrl[-1])) if ctrl.shape[0] else False
    if weights and not np.allclose(weights, weights[0]):
        return _hermite_cubics(tool), closed
    if deg > 5:
        return _hermite_cubics(tool), closed
    return list(bspline_beziers(ctrl, deg, knots)), closed


def _hermite_cubics(tool: object, tol: float = 1e-8) -> list[Segment]:
    """Cubic Hermite pieces of a rational (or high-degree) spline, subdivided to ``tol`` of its size."""
    knots = list(tool.knots())  # type: ignore[attr-defined]
    lo, hi = float(knots[0]), float(knots[-1])
    pts = np.array([[p[0], p[1]] for p in tool.points(np.linspace(lo, hi, 65))])  # type: ignore[attr-defined]
    size = float(np.hypot(*np.ptp(pts, axis=0))) or 1.0

    def ev(t: float) -> tuple[FloatArray, FloatArray]:
        p, d = tool.derivative(t, n=1)  # type: ignore[attr-defined]
        return np.array([p[0], p[1]]), np.array([d[0], d[1]])

    def piece(a: float, b: float, depth: int) -> list[Segment]:
        (pa, da), (pb, db) = ev(a), ev(b)
        h = b - a
        cand = Bezier(tuple((float(q[0]), float(q[1])) for q in (pa, pa + da * h / 3, pb - db * h / 3, pb)))
        tt = np.linspace(0, 1, 9)[1:-1]
        want = np.array([[q[0], q[1]] for q in tool.points(a + h * tt)])  # type: ignore[attr-defined]
        if depth >= 12 or float(np.max(np.hypot(*(cand.point(tt) - want).T))) <= tol * size:
            return [cand]
        m = 0.5 * (a + b)
        return piece(a, m, depth + 1) + piece(m, b, depth + 1)

    inner = sorted({float(k) for k in knots if lo <= k <= hi})
    out: list[Segment] = []
    for a, b in itertools.pairwise(inner):
        out.extend(piece(a, b, 0))
    return out


def _chain(segs: list[Segment]) -> list[list[Segment]]:
    """Closed loops from open segments that meet end to end (either direction)."""
    if not segs:
        return []
    ends = np.array([[*s.start, *s.end] for s in segs])
    size = float(np.hypot(*np.ptp(ends.reshape(-1, 2), axis=0))) or 1.0
    tol = 1e-6 * size
    unused = set(range(len(segs)))
    loops = []
    while unused:
        i = min(unused)
        unused.remove(i)
        loop = [segs[i]]
        start = segs[i].start
        cur = segs[i].end
        while float(np.hypot(*(cur - start))) > tol:
            found = None
            for j in unused:
                if float(np.hypot(*(segs[j].start - cur))) <= tol:
                    found = (j, segs[j])
                    break
                if float(np.hypot(*(segs[j].end - cur))) <= tol:
                    found = (j, segs[j].reversed())
                    break
            if found is None:
                break
            unused.remove(found[0])
            loop.append(found[1])
            cur = found[1].end
        if float(np.hypot(*(cur - start))) <= tol:
            loops.append(loop)
    return loops


def path_to_dxf(path: Path, units: str = "mm") -> str:
    """An ASCII DXF (R2010) drawing of the path: LINE, ARC and SPLINE entities.

    Parameters
    ----------
    path : the outline, metres.
    units : ``"mm"`` (``$INSUNITS`` 4, the default) or ``"m"`` (6).
    """
    import ezdxf

    code, scale = {"mm": (4, 1e3), "m": (6, 1.0)}[units]
    doc = ezdxf.new("R2010")  # pyright: ignore[reportPrivateImportUsage]
    doc.header["$INSUNITS"] = code
    msp = doc.modelspace()
    for s in path.segments:
        if isinstance(s, Line):
            msp.add_line(tuple(s.start * scale), tuple(s.end * scale))
        elif isinstance(s, Arc):
            a0 = math.degrees(s.theta0)
            a1 = a0 + math.degrees(s.dtheta)
            lo, hi = (a0, a1) if s.dtheta > 0 else (a1, a0)
            msp.add_arc((s.center[0] * scale, s.center[1] * scale), s.radius * scale, lo % 360.0, hi % 360.0 or 360.0)
        else:
            k = s.degree
            msp.add_open_spline(
                [(p[0] * scale, p[1] * scale) for p in s.control], degree=k, knots=[0.0] * (k + 1) + [1.0] * (k + 1)
            )
    out = io.StringIO()
    doc.write(out)
    return out.getvalue()
