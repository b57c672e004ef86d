"""DXF reading and writing (ezdxf): entities, bulges, loops, units, round trip."""

from __future__ import annotations

import io
import math

import ezdxf
import numpy as np
import pytest

from graspcore.dxf import looks_like_dxf, parse_dxf_path, path_to_dxf
from graspcore.errors import ContourError
from graspcore.path import Arc, Bezier, Line, Path


def _write(doc: ezdxf.document.Drawing) -> str:
    out = io.StringIO()
    doc.write(out)
    return out.getvalue()


def test_round_trip_rounded_l_shape() -> None:
    path = Path.rounded_polygon(
        [[0, 0], [0.08, 0], [0.08, 0.04], [0.03, 0.04], [0.03, 0.02], [0, 0.02]], [0.003, 0.002, 0.001, 0.002, 0, 0.004]
    )
    text = path_to_dxf(path)
    assert looks_like_dxf(text)
    back = parse_dxf_path(text)
    assert len(back) == len(path)
    assert back.area == pytest.approx(path.area, rel=1e-13)
    assert back.length == pytest.approx(path.length, rel=1e-13)
    assert [type(s) for s in back.segments] == [type(s) for s in path.segments]
    assert np.allclose(back.pieces(), path.pieces(), rtol=0, atol=1e-15) or _same_cyclic(back, path)


def _same_cyclic(a: Path, b: Path) -> bool:
    pa, pb = a.polyline(), b.polyline()
    return pa.shape == pb.shape and any(np.allclose(np.roll(pa, k, axis=0), pb, atol=1e-15) for k in range(len(pa)))


def test_round_trip_bezier_as_spline() -> None:
    segs = [Line((0.0, 0.0), (0.05, 0.0)), Bezier(((0.05, 0.0), (0.07, 0.02), (0.02, 0.05), (0.0, 0.0)))]
    path = Path.from_segments(segs)
    back = parse_dxf_path(path_to_dxf(path, units="m"))
    assert back.area == pytest.approx(path.area, rel=1e-13)
    assert any(isinstance(s, Bezier) for s in back.segments)


def test_lwpolyline_with_bulge_units_and_holes() -> None:
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 5  # centimetres
    msp = doc.modelspace()
    # a 10 x 2 cm plate whose right end is a half circle (bulge 1), with a hole (ignored)
    msp.add_lwpolyline([(0, 0, 0), (10, 0, 1), (10, 2, 0), (0, 2, 0)], format="xyb", close=True)
    msp.add_circle((3, 1), 0.5)
    path = parse_dxf_path(_write(doc))
    assert [type(s) for s in path.segments].count(Arc) == 1
    assert path.area == pytest.approx((10 * 2 + math.pi / 2) * 1e-4, rel=1e-13)


def test_loop_assembled_from_lines_and_arcs_in_any_direction() -> None:
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 4
    msp = doc.modelspace()
    msp.add_line((0, 0), (40, 0))
    msp.add_line((40, 20), (40, 0))  # reversed on purpose
    msp.add_arc((20, 20), 20, 0, 180)  # top half circle from (40, 20) to (0, 20)
    msp.add_line((0, 20), (0, 0))
    path = parse_dxf_path(_write(doc))
    assert path.area == pytest.approx((40 * 20 + math.pi * 400 / 2) * 1e-6, rel=1e-13)
    assert len(path.corners) == 2


def test_circle_ellipse_and_spline_entities() -> None:
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 4
    msp = doc.modelspace()
    msp.add_ellipse((0, 0), major_axis=(30, 0), ratio=0.5)
    path = parse_dxf_path(_write(doc))
    assert path.area == pytest.approx(math.pi * 30 * 15 * 1e-6, rel=1e-7)
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 0  # unitless: millimetres
    doc.modelspace().add_circle((5, 5), 10)
    assert parse_dxf_path(_write(doc)).area == pytest.approx(math.pi * 100e-6, rel=1e-14)


def test_no_closed_loop_is_one_line() -> None:
    doc = ezdxf.new()
    doc.modelspace().add_line((0, 0), (1, 0))
    with pytest.raises(ContourError, match="no closed outline") as info:
        parse_dxf_path(_write(doc))
    assert "\n" not in str(info.value)


def test_garbage_is_refused() -> None:
    with pytest.raises(ContourError, match="DXF"):
        parse_dxf_path("0\nSECTION\n2\nENTITIES\n0\nLINE\n10\nnot a number\n0\nENDSEC\n0\nEOF\n")
