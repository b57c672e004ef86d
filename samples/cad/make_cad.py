"""(Re)create the CAD catalogue in this folder: ten real-looking parts as designers export them.

Usage::

    python samples/cad/make_cad.py            # write the files next to this script
    python samples/cad/make_cad.py --check    # rebuild in memory and compare with the files

The parts (millimetres in the files, ``$INSUNITS`` 4 for DXF):

* ``hex_nut.dxf``: a regular hexagon 19 mm across its flats (LWPOLYLINE) with its 10 mm bore
  (a CIRCLE: a hole, which the reader ignores);
* ``gear20.dxf``: a 20-tooth gear of LINEs and ARCs: tip circle r = 30, root circle r = 24,
  straight radial-ish flanks;
* ``l_bracket.dxf``: an L, 60 x 40 with 10 mm legs, its inner corner filleted r = 3;
* ``keyhole.dxf``: a circle r = 10 with a 6 mm wide slot 20 mm down from its centre;
* ``notched_plate.dxf``: a 60 x 40 plate with a 6 mm wide, 10 mm deep square notch in its top;
* ``slotted_plate.dxf``: a 60 x 40 plate with a 3 mm wide, 15 mm deep slot in its top;
* ``c_shape.dxf``: a 40 x 40 C whose mouth is 5 mm wide (a 4 mm disc cannot enter it);
* ``rounded_triangle.dxf``: an equilateral triangle of side 50 with r = 5 fillets;
* ``slot.dxf``: a stadium 40 mm between its arc centres, r = 8;
* ``rounded_rect.svg``: an SVG ``rect`` 80 x 40 with rx = 6 (units mm);
* ``noisy_rect.csv``: 800 samples of an 80 x 40 rectangle with 4 mm chamfers, Gaussian noise
  sigma = 0.05 mm (seed 7), x,y in metres;
* ``circle_360_lines.dxf`` and ``circle.dxf``: a 20 mm diameter circle drawn as 360 LINEs and as
  one CIRCLE (a tessellated export and its exact original).

Only numpy and ezdxf are used; the geometry written is deterministic.
"""

from __future__ import annotations

import argparse
import io
import math
import re
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def _doc():
    import ezdxf

    doc = ezdxf.new("R2010")  # pyright: ignore[reportPrivateImportUsage]
    doc.header["$INSUNITS"] = 4
    return doc


def _text(doc) -> str:
    out = io.StringIO()
    doc.write(out)
    lines = out.getvalue().splitlines()
    # ezdxf stamps each document with GUIDs, save times and its version: pin them, so that the
    # files are byte-identical between runs
    for i, line in enumerate(lines[:-2]):
        if line.strip() in ("$FINGERPRINTGUID", "$VERSIONGUID"):
            lines[i + 2] = "{00000000-0000-0000-0000-000000000000}"
        elif line.strip() in ("$TDCREATE", "$TDUCREATE", "$TDUPDATE", "$TDUUPDATE"):
            lines[i + 2] = "2461000.0"
    lines = [re.sub(r"^\d+\.\d+\.\d+ @ \S+$", "ezdxf", line) for line in lines]
    return "\n".join(lines) + "\n"


def _polyline(points: list[tuple[float, float]], bulges: list[float] | None = None) -> Callable:
    def add(msp) -> None:
        b = bulges or [0.0] * len(points)
        msp.add_lwpolyline(
            [(x, y, 0.0, 0.0, bb) for (x, y), bb in zip(points, b, strict=True)], format="xyseb", close=True
        )

    return add


def hex_nut() -> str:
    doc = _doc()
    msp = doc.modelspace()
    r = 9.5 / math.cos(math.pi / 6)  # circumradius of 19 mm across flats
    pts = [(r * math.cos(math.pi / 6 + k * math.pi / 3), r * math.sin(math.pi / 6 + k * math.pi / 3)) for k in range(6)]
    _polyline(pts)(msp)
    msp.add_circle((0.0, 0.0), 5.0)
    return _text(doc)


def gear20() -> str:
    doc = _doc()
    msp = doc.modelspace()
    n, r_tip, r_root = 20, 30.0, 24.0
    pitch = 2 * math.pi / n
    tip_half, root_half = 0.22 * pitch, 0.26 * pitch  # angular half-widths of tip and root arcs
    for k in range(n):
        c = k * pitch
        t0, t1 = c - tip_half, c + tip_half
        r0, r1 = c + pitch / 2 - root_half, c + pitch / 2 + root_half
        msp.add_arc((0.0, 0.0), r_tip, math.degrees(t0) % 360, math.degrees(t1) % 360 or 360)
        msp.add_line((r_tip * math.cos(t1), r_tip * math.sin(t1)), (r_root * math.cos(r0), r_root * math.sin(r0)))
        msp.add_arc((0.0, 0.0), r_root, math.degrees(r0) % 360, math.degrees(r1) % 360 or 360)
        t2 = c + pitch - tip_half
        msp.add_line((r_root * math.cos(r1), r_root * math.sin(r1)), (r_tip * math.cos(t2), r_tip * math.sin(t2)))
    return _text(doc)


def l_bracket() -> str:
    doc = _doc()
    msp = doc.modelspace()
    f = 3.0  # inner fillet: a concave quarter arc from (10, 13) to (13, 10), centre (13, 13)
    pts = [(0.0, 0.0), (60.0, 0.0), (60.0, 10.0), (10.0 + f, 10.0), (10.0, 10.0 + f), (10.0, 40.0), (0.0, 40.0)]
    bulges = [0.0, 0.0, 0.0, -math.tan(math.pi / 8), 0.0, 0.0, 0.0]
    _polyline(pts, bulges)(msp)
    return _text(doc)


def keyhole() -> str:
    doc = _doc()
    msp = doc.modelspace()
    r, w, depth = 10.0, 3.0, 20.0  # circle radius, slot half-width, slot bottom below the centre
    a = math.asin(w / r)  # the junction corners at angles -90 deg +- a
    y = -r * math.cos(a)
    start, end = -90.0 + math.degrees(a), 270.0 - math.degrees(a)
    msp.add_arc((0.0, 0.0), r, start, end)
    msp.add_line((-w, y), (-w, -depth))
    msp.add_line((-w, -depth), (w, -depth))
    msp.add_line((w, -depth), (w, y))
    return _text(doc)


def _plate_with_gap(width: float, depth: float) -> str:
    doc = _doc()
    msp = doc.modelspace()
    h = width / 2
    pts = [(0.0, 0.0), (60.0, 0.0), (60.0, 40.0), (30.0 + h, 40.0), (30.0 + h, 40.0 - depth)]
    pts += [(30.0 - h, 40.0 - depth), (30.0 - h, 40.0), (0.0, 40.0)]
    _polyline(pts)(msp)
    return _text(doc)


def notched_plate() -> str:
    return _plate_with_gap(6.0, 10.0)


def slotted_plate() -> str:
    return _plate_with_gap(3.0, 15.0)


def c_shape() -> str:
    doc = _doc()
    msp = doc.modelspace()
    # outer 40 x 40, walls 10 thick, the mouth on the right side 5 mm wide, the inside 20 x 20
    pts = [(0.0, 0.0), (40.0, 0.0), (40.0, 17.5), (30.0, 17.5), (30.0, 10.0), (10.0, 10.0)]
    pts += [(10.0, 30.0), (30.0, 30.0), (30.0, 22.5), (40.0, 22.5), (40.0, 40.0), (0.0, 40.0)]
    _polyline(pts)(msp)
    return _text(doc)


def rounded_triangle() -> str:
    doc = _doc()
    msp = doc.modelspace()
    side, rf = 50.0, 5.0
    verts = [(0.0, 0.0), (side, 0.0), (side / 2, side * math.sqrt(3) / 2)]
    d = rf * math.tan(math.radians(60))  # tangent length of a 120-degree turn
    pts: list[tuple[float, float]] = []
    bulges: list[float] = []
    for i, v in enumerate(verts):
        a, c = np.array(verts[i - 1]), np.array(verts[(i + 1) % 3])
        b = np.array(v)
        p_in = b + (a - b) / np.linalg.norm(a - b) * d
        p_out = b + (c - b) / np.linalg.norm(c - b) * d
        pts += [(float(p_in[0]), float(p_in[1])), (float(p_out[0]), float(p_out[1]))]
        bulges += [math.tan(math.radians(120) / 4), 0.0]
    _polyline(pts, bulges)(msp)
    return _text(doc)


def slot() -> str:
    doc = _doc()
    msp = doc.modelspace()
    h, r = 20.0, 8.0
    msp.add_line((-h, -r), (h, -r))
    msp.add_arc((h, 0.0), r, -90.0, 90.0)
    msp.add_line((h, r), (-h, r))
    msp.add_arc((-h, 0.0), r, 90.0, 270.0)
    return _text(doc)


def circle_360_lines() -> str:
    doc = _doc()
    msp = doc.modelspace()
    r = 10.0
    t = np.arange(361) * (2 * math.pi / 360)
    for k in range(360):
        msp.add_line((r * math.cos(t[k]), r * math.sin(t[k])), (r * math.cos(t[k + 1]), r * math.sin(t[k + 1])))
    return _text(doc)


def circle() -> str:
    doc = _doc()
    doc.modelspace().add_circle((0.0, 0.0), 10.0)
    return _text(doc)


def rounded_rect_svg() -> str:
    return (
        '<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="60mm" viewBox="0 0 100 60">\n'
        '  <rect x="10" y="10" width="80" height="40" rx="6" ry="6" fill="none" stroke="black"/>\n'
        "</svg>\n"
    )


def noisy_rect_csv() -> str:
    w, h, c = 0.080, 0.040, 0.004
    corners = np.array(
        [(c, 0), (w - c, 0), (w, c), (w, h - c), (w - c, h), (c, h), (0, h - c), (0, c)], dtype=np.float64
    )
    edges = np.roll(corners, -1, axis=0) - corners
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    s = np.arange(800) * (lengths.sum() / 800)
    cum = np.concatenate([[0.0], np.cumsum(lengths)])
    k = np.searchsorted(cum, s, side="right") - 1
    pts = corners[k] + edges[k] * ((s - cum[k]) / lengths[k])[:, None]
    pts += np.random.default_rng(7).normal(0.0, 0.05e-3, pts.shape)
    return "x,y\n" + "".join(f"{x:.9f},{y:.9f}\n" for x, y in pts)


PARTS: dict[str, Callable[[], str]] = {
    "hex_nut.dxf": hex_nut,
    "gear20.dxf": gear20,
    "l_bracket.dxf": l_bracket,
    "keyhole.dxf": keyhole,
    "notched_plate.dxf": notched_plate,
    "slotted_plate.dxf": slotted_plate,
    "c_shape.dxf": c_shape,
    "rounded_triangle.dxf": rounded_triangle,
    "slot.dxf": slot,
    "rounded_rect.svg": rounded_rect_svg,
    "noisy_rect.csv": noisy_rect_csv,
    "circle_360_lines.dxf": circle_360_lines,
    "circle.dxf": circle,
}


def _geometry(text: str) -> str:
    """What ``--check`` compares: a DXF's ENTITIES section (ezdxf orders its CLASSES section by
    hash, so other sections differ between runs), any other file whole."""
    start = text.find("\nENTITIES\n")
    return text if start < 0 else text[start : text.find("\nENDSEC\n", start)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the files on disk instead of writing")
    args = ap.parse_args(argv)
    bad = []
    for name, make in PARTS.items():
        text = make()
        path = HERE / name
        if args.check:
            if not path.exists() or _geometry(path.read_text()) != _geometry(text):
                bad.append(name)
        else:
            path.write_text(text)
    if bad:
        print("differ from a rebuild: " + ", ".join(bad), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
