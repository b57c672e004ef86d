"""Tests of graspcore.formats: reading, sniffing, units, writers, round trips and malformed input."""

from __future__ import annotations

import io
import itertools
import json
import math
from collections.abc import Sequence

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.special import ellipe

from graspcore.contour import Contour, fit_points
from graspcore.errors import ContourError
from graspcore.formats import (
    MAX_POINTS,
    MAX_UPLOAD_BYTES,
    contour_to_json,
    contour_to_svg,
    load_contour,
    parse_contour,
    points_to_csv,
    sniff_format,
)

A, B = 0.05, 0.03  # ellipse semi-axes in metres
AREA = math.pi * A * B
PERIMETER = 4 * A * float(ellipe(1 - (B / A) ** 2))
SVG_NS = 'xmlns="http://www.w3.org/2000/svg"'


def ellipse_points(m: int = 400, a: float = A, b: float = B, cx: float = 0.0, cy: float = 0.0) -> np.ndarray:
    t = np.linspace(0.0, 2.0 * np.pi, m, endpoint=False)
    return np.column_stack([cx + a * np.cos(t), cy + b * np.sin(t)])


def npy_bytes(arr: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, arr, allow_pickle=False)
    return buf.getvalue()


def svg_doc(body: str, root_attrs: str = "") -> bytes:
    return f"<svg {SVG_NS} {root_attrs}>{body}</svg>".encode()


def arc_circle(cx: float, cy: float, r: float, sweep: int = 1, close: bool = True) -> str:
    """Path data of a circle from two SVG arcs (user units)."""
    d = f"M {cx + r},{cy} A {r} {r} 0 0 {sweep} {cx - r},{cy} A {r} {r} 0 0 {sweep} {cx + r},{cy}"
    return d + (" Z" if close else "")


def curve_distance(c1: Contour, c2: Contour, m: int = 4000) -> float:
    """Symmetric max over dense samples of the distance to the other curve's dense samples."""
    from scipy.spatial import KDTree

    p1 = c1.point(np.arange(m) / m)
    p2 = c2.point(np.arange(m) / m)
    d12 = KDTree(p2).query(p1)[0].max()
    d21 = KDTree(p1).query(p2)[0].max()
    return float(max(d12, d21))


@pytest.fixture(scope="module")
def ellipse_contour() -> Contour:
    return fit_points(ellipse_points()).contour


@pytest.fixture(scope="module")
def wobbly_contour() -> Contour:
    t = np.linspace(0.0, 2.0 * np.pi, 23, endpoint=False)
    r = 0.04 * (1.0 + 0.25 * np.cos(3 * t) + 0.1 * np.sin(5 * t))
    return Contour.from_control_points(np.column_stack([r * np.cos(t) + 0.3, r * np.sin(t) - 0.1]))


# ===================================================================== each accepted type
def _json_points() -> tuple[bytes, str]:
    return json.dumps({"kind": "points", "points": ellipse_points().tolist()}).encode(), "e.json"


def _json_bare() -> tuple[bytes, str]:
    return json.dumps(ellipse_points().tolist()).encode(), "e.json"


def _json_bspline() -> tuple[bytes, str]:
    return contour_to_json(fit_points(ellipse_points()).contour).encode(), "e.json"


def _csv(sep: str, header: bool) -> tuple[bytes, str]:
    lines = ["x" + sep + "y"] if header else []
    lines += [f"{float(x)!r}{sep}{float(y)!r}" for x, y in ellipse_points()]
    return ("\n".join(lines) + "\n").encode(), "e.csv"


def _npy() -> tuple[bytes, str]:
    return npy_bytes(ellipse_points()), "e.npy"


def _npy_float32() -> tuple[bytes, str]:
    return npy_bytes(ellipse_points(2000).astype(np.float32)), "e.npy"


def _svg_ellipse() -> tuple[bytes, str]:
    return svg_doc(f'<ellipse cx="100" cy="40" rx="{A * 1e3}" ry="{B * 1e3}"/>'), "e.svg"


def _svg_arcs() -> tuple[bytes, str]:
    a, b = A * 1e3, B * 1e3
    d = f"M {a},0 A {a} {b} 0 0 1 {-a},0 A {a} {b} 0 0 1 {a},0 Z"
    return svg_doc(f'<path d="{d}"/>'), "e.svg"


def _svg_rotated_group() -> tuple[bytes, str]:
    body = (
        '<g transform="translate(30, 20) rotate(35)">'
        f'<g transform="scale(2)"><ellipse cx="0" cy="0" rx="{A * 5e2}" ry="{B * 5e2}"/></g></g>'
    )
    return svg_doc(body), "e.svg"


def _svg_writer() -> tuple[bytes, str]:
    return contour_to_svg(fit_points(ellipse_points()).contour).encode(), "e.svg"


@pytest.mark.parametrize(
    "make",
    [
        _json_points,
        _json_bare,
        _json_bspline,
        lambda: _csv(",", True),
        lambda: _csv(";", False),
        lambda: _csv("\t", True),
        lambda: _csv("   ", False),
        _npy,
        _npy_float32,
        _svg_ellipse,
        _svg_arcs,
        _svg_rotated_group,
        _svg_writer,
    ],
    ids=[
        "json-points",
        "json-bare-list",
        "json-bspline",
        "csv-comma-header",
        "csv-semicolon",
        "csv-tab-header",
        "text-spaces",
        "npy",
        "npy-float32",
        "svg-ellipse",
        "svg-arcs",
        "svg-transformed",
        "svg-writer",
    ],
)
def test_each_format_reads_an_ellipse(make) -> None:
    data, name = make()
    c = parse_contour(data, name)
    assert c.signed_area > 0
    assert c.signed_area == pytest.approx(AREA, rel=1e-4)
    assert c.perimeter == pytest.approx(PERIMETER, rel=1e-4)


def test_circle_from_svg_circle_and_csv() -> None:
    r = 0.02
    c_svg = parse_contour(svg_doc(f'<circle cx="5" cy="5" r="{r * 1e3}"/>'))
    c_csv = parse_contour(points_to_csv(ellipse_points(300, r, r)).encode())
    for c in (c_svg, c_csv):
        assert c.signed_area == pytest.approx(math.pi * r * r, rel=1e-4)
        assert c.perimeter == pytest.approx(2 * math.pi * r, rel=1e-4)


def test_svg_position_and_y_flip() -> None:
    c = parse_contour(svg_doc('<circle cx="100" cy="40" r="10"/>'))
    centre = c.dense_points.mean(axis=0)
    np.testing.assert_allclose(centre, [0.1, -0.04], atol=1e-6)


def test_svg_rect_and_polygon_with_corners() -> None:
    rect = parse_contour(svg_doc('<rect x="0" y="0" width="50" height="30"/>'))
    assert rect.signed_area == pytest.approx(0.05 * 0.03, rel=1e-3)
    tri = parse_contour(svg_doc('<polygon points="0,0 40,0 0,30"/>'))
    assert tri.signed_area == pytest.approx(0.5 * 0.04 * 0.03, rel=2e-3)


def _bezier(points: Sequence[tuple[float, float]], t: np.ndarray) -> np.ndarray:
    """A Bézier curve of any degree by de Casteljau, shape (len(t), 2)."""
    pts = [np.broadcast_to(np.array(p, dtype=float), (t.size, 2)) for p in points]
    while len(pts) > 1:
        pts = [(1 - t)[:, None] * a + t[:, None] * b for a, b in itertools.pairwise(pts)]
    return pts[0]


def test_svg_quadratic_and_cubic_segments() -> None:
    # a rounded shape from quadratic and cubic pieces; reference area from dense de Casteljau samples
    d = "M 10,0 Q 10,10 0,10 C -5,10 -10,5 -10,0 Q -10,-10 0,-10 C 5,-10 10,-5 10,0 Z"
    pieces = [
        [(10, 0), (10, 10), (0, 10)],
        [(0, 10), (-5, 10), (-10, 5), (-10, 0)],
        [(-10, 0), (-10, -10), (0, -10)],
        [(0, -10), (5, -10), (10, -5), (10, 0)],
    ]
    t = np.linspace(0.0, 1.0, 50_000, endpoint=False)
    ref = np.vstack([_bezier(p, t) for p in pieces]) * [1e-3, -1e-3]
    nxt = np.roll(ref, -1, axis=0)
    expected = abs(0.5 * np.sum(ref[:, 0] * nxt[:, 1] - ref[:, 1] * nxt[:, 0]))
    c = parse_contour(svg_doc(f'<path d="{d}"/>'))
    assert c.signed_area == pytest.approx(expected, rel=1e-5)
    assert c.perimeter == pytest.approx(np.sum(np.hypot(*(nxt - ref).T)), rel=1e-5)


# ===================================================================== units
@pytest.mark.parametrize(("units", "factor"), [("m", 1.0), ("cm", 1e-2), ("mm", 1e-3)])
def test_json_units(units: str, factor: float) -> None:
    pts = ellipse_points() / factor
    doc = {"kind": "points", "units": units, "points": pts.tolist()}
    c = parse_contour(json.dumps(doc).encode())
    assert c.signed_area == pytest.approx(AREA, rel=1e-4)
    spline = {"kind": "bspline", "degree": 3, "units": units, "control_points": (ellipse_points(12) / factor).tolist()}
    c2 = parse_contour(json.dumps(spline).encode())
    ref = Contour.from_control_points(ellipse_points(12))
    np.testing.assert_allclose(c2.control_points, ref.control_points, rtol=1e-12, atol=1e-15)


def test_json_default_units_are_metres() -> None:
    c = parse_contour(json.dumps({"kind": "points", "points": ellipse_points().tolist()}).encode())
    assert c.size == pytest.approx(2 * math.hypot(A, B), rel=1e-3)


@pytest.mark.parametrize(
    ("root", "scale_mm"),
    [
        ("", 1.0),  # no size: one user unit is one millimetre
        ('width="200" height="200" viewBox="0 0 100 100"', 1.0),  # unitless size is not physical
        ('width="200px" height="200px" viewBox="0 0 100 100"', 1.0),
        ('width="50mm" height="50mm" viewBox="0 0 100 100"', 0.5),
        ('width="10cm" height="10cm" viewBox="-50 -50 100 100"', 1.0),
        ('width="2in" height="2in" viewBox="0 0 50.8 50.8"', 1.0),
        ('width="4in" viewBox="0 0 50.8 50.8"', 2.0),
    ],
)
def test_svg_units(root: str, scale_mm: float) -> None:
    c = parse_contour(svg_doc('<circle cx="0" cy="0" r="10"/>', root))
    r = 0.010 * scale_mm
    assert c.signed_area == pytest.approx(math.pi * r * r, rel=1e-4)


def test_svg_length_units_inside_elements() -> None:
    c = parse_contour(svg_doc('<circle cx="0" cy="0" r="1cm"/>'))
    assert c.signed_area == pytest.approx(math.pi * 0.01**2, rel=1e-4)


# ===================================================================== orientation
def test_clockwise_points_are_reversed() -> None:
    cw = ellipse_points()[::-1]
    for data in (
        json.dumps(cw.tolist()).encode(),
        points_to_csv(cw).encode(),
        npy_bytes(cw),
    ):
        c = parse_contour(data)
        assert c.input_was_clockwise
        assert c.signed_area == pytest.approx(AREA, rel=1e-4)
    ccw = parse_contour(json.dumps(ellipse_points().tolist()).encode())
    assert not ccw.input_was_clockwise


def test_clockwise_control_points_are_reversed() -> None:
    doc = {"kind": "bspline", "degree": 3, "control_points": ellipse_points(10)[::-1].tolist()}
    c = parse_contour(json.dumps(doc).encode())
    assert c.input_was_clockwise
    assert c.signed_area > 0


def test_svg_orientation_follows_the_flipped_drawing() -> None:
    # drawn counter-clockwise on screen (y down) = clockwise in SVG coordinates = CCW after the flip
    on_screen_ccw = svg_doc(f'<path d="{arc_circle(0, 0, 10, sweep=0)}"/>')
    on_screen_cw = svg_doc(f'<path d="{arc_circle(0, 0, 10, sweep=1)}"/>')
    assert not parse_contour(on_screen_ccw).input_was_clockwise
    assert parse_contour(on_screen_cw).input_was_clockwise


# ===================================================================== choice of shape in SVG
def test_svg_largest_subpath_is_used() -> None:
    small = arc_circle(0, 0, 5)
    big = arc_circle(40, 0, 15)
    hole = arc_circle(40, 0, 5, sweep=0)
    c = parse_contour(svg_doc(f'<path d="{small} {big} {hole}"/>'))
    assert c.signed_area == pytest.approx(math.pi * 0.015**2, rel=1e-4)
    assert c.dense_points[:, 0].min() == pytest.approx(0.025, abs=1e-6)


def test_svg_first_closed_path_wins_over_shapes_and_open_paths() -> None:
    body = f'<circle cx="0" cy="0" r="50"/><path d="M 0,0 L 10,10"/><path d="{arc_circle(0, 0, 10)}"/>'
    c = parse_contour(svg_doc(body))
    assert c.signed_area == pytest.approx(math.pi * 1e-4, rel=1e-4)


def test_svg_path_returning_to_start_counts_as_closed() -> None:
    c = parse_contour(svg_doc(f'<path d="{arc_circle(0, 0, 10, close=False)}"/>'))
    assert c.signed_area == pytest.approx(math.pi * 1e-4, rel=1e-4)


def test_svg_defs_and_hidden_elements_are_ignored() -> None:
    body = (
        '<defs><circle id="c" cx="0" cy="0" r="40"/></defs>'
        f'<path d="{arc_circle(0, 0, 90)}" style="display:none"/>'
        '<use href="#c" transform="translate(100, 0)"/>'
    )
    c = parse_contour(svg_doc(body))
    assert c.signed_area == pytest.approx(math.pi * 0.04**2, rel=1e-4)
    assert c.dense_points.mean(axis=0)[0] == pytest.approx(0.1, abs=1e-6)


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ('<path d="M 0,0 L 10,0 L 10,10"/>', "SVG: the path is not closed"),
        ('<polyline points="0,0 10,0 10,10"/>', "SVG: no path"),
        ('<text x="0" y="0">hello</text>', "SVG: no path"),
        ("", "SVG: no path"),
    ],
)
def test_svg_errors(body: str, message: str) -> None:
    with pytest.raises(ContourError, match=message):
        parse_contour(svg_doc(body))


def test_svg_entities_and_non_svg_roots_are_refused() -> None:
    bomb = b'<?xml version="1.0"?><!DOCTYPE svg [<!ENTITY a "aaaa">]><svg xmlns="http://www.w3.org/2000/svg">&a;</svg>'
    with pytest.raises(ContourError, match="entities"):
        parse_contour(bomb)
    with pytest.raises(ContourError, match="root element"):
        parse_contour(b"<html><body/></html>")
    with pytest.raises(ContourError, match="well-formed"):
        parse_contour(b"<svg><path d='M 0 0'></svg>")


# ===================================================================== CSV details
def test_csv_comments_blank_lines_and_header() -> None:
    body = "\n".join(f"{x},{y}" for x, y in ellipse_points())
    data = f"# outline of an ellipse\n\nx_m, y_m\n{body}\n\n".encode()
    assert parse_contour(data).signed_area == pytest.approx(AREA, rel=1e-4)


@pytest.mark.parametrize(
    ("text", "line"),
    [
        ("x,y\n0,0\n1,0\nfoo,1\n", 4),
        ("0,0\n1,0,2\n", 2),
        ("0,0\n1\n", 2),
        ("0,0\nnan,1\n", 2),
        ("0,0\n1e999,1\n", 2),
        ("x,y\nu,v\n", 2),
        ("0 0\n1 0\n0x10 1\n", 3),
    ],
)
def test_csv_errors_name_the_line(text: str, line: int) -> None:
    with pytest.raises(ContourError, match=f"CSV line {line}"):
        parse_contour(text.encode())


def test_utf8_bom_and_utf16_text() -> None:
    text = points_to_csv(ellipse_points())
    for data in (b"\xef\xbb\xbf" + text.encode(), text.encode("utf-16")):
        assert parse_contour(data).signed_area == pytest.approx(AREA, rel=1e-4)


# ===================================================================== NPY details
def test_npy_integer_array_is_accepted() -> None:
    pts = np.round(ellipse_points(200, 5000, 3000)).astype(np.int64)
    c = parse_contour(npy_bytes(pts))
    assert c.signed_area == pytest.approx(math.pi * 5000 * 3000, rel=1e-3)


@pytest.mark.parametrize(
    ("arr", "message"),
    [
        (np.zeros((10, 3)), r"shape \(m, 2\)"),
        (np.zeros(20), r"shape \(m, 2\)"),
        (np.zeros((5, 2, 2)), r"shape \(m, 2\)"),
        (np.array(["a", "b"] * 10).reshape(10, 2), "real numbers"),
        (np.zeros((10, 2), dtype=np.complex128), "real numbers"),
        (np.zeros(10, dtype=[("x", "f8"), ("y", "f8")]), "real numbers"),
        (np.zeros((10, 2), dtype=bool), "real numbers"),
    ],
)
def test_npy_errors(arr: np.ndarray, message: str) -> None:
    with pytest.raises(ContourError, match=message):
        parse_contour(npy_bytes(arr))


def test_npy_object_array_is_refused_without_unpickling() -> None:
    buf = io.BytesIO()
    np.save(buf, np.array([[object(), 1]] * 5, dtype=object), allow_pickle=True)
    with pytest.raises(ContourError, match="NPY: the array must hold real numbers"):
        parse_contour(buf.getvalue())


def test_npy_truncated_data() -> None:
    data = npy_bytes(ellipse_points())
    with pytest.raises(ContourError, match=r"^NPY"):
        parse_contour(data[: len(data) // 2])
    with pytest.raises(ContourError, match=r"^NPY"):
        parse_contour(data[:20])


# ===================================================================== JSON details
PAIRS = r'JSON: "control_points" must be a list of \[x, y\] pairs'


@pytest.mark.parametrize(
    ("doc", "message"),
    [
        ({"kind": "bspline", "control_points": 5}, PAIRS),
        ({"kind": "bspline", "control_points": [[0, 0], [1]]}, PAIRS),
        ({"kind": "bspline", "control_points": [[0, "1"]]}, "not a number"),
        ({"kind": "bspline", "control_points": [[0, True]]}, "not a number"),
        ({"kind": "bspline", "degree": "3", "control_points": [[0, 0]]}, '"degree" must be a whole number'),
        ({"kind": "bspline", "degree": 3.0, "control_points": [[0, 0]]}, '"degree" must be a whole number'),
        ({"kind": "bspline"}, 'missing "control_points"'),
        ({"kind": "points", "points": {}}, '"points" must be a list'),
        ({"kind": "points", "points": [[0, 0]] * 5, "units": "inch"}, '"units" must be one of'),
        ({"kind": "points", "point": []}, 'unknown key "point"'),
        ({"kind": "circle"}, '"kind" must be "bspline", "points", "polygon", "path" or "pieces"'),
        ({"points": []}, 'missing "kind"'),
        (42, "expected an object"),
        ("points", "expected an object"),
    ],
)
def test_json_errors_say_what_is_wrong(doc: object, message: str) -> None:
    data = json.dumps(doc).encode()
    # a bare number or string does not start with { or [, so it is read as CSV: wrap it in a list
    if isinstance(doc, (int, str)):
        data = b"[" + data + b"]"
        message = "must be a list of"
    with pytest.raises(ContourError, match=message):
        parse_contour(data)


def test_json_nan_infinity_and_huge_numbers() -> None:
    for token in ("NaN", "Infinity", "-Infinity"):
        with pytest.raises(ContourError, match="not allowed"):
            parse_contour(f"[[0, 0], [1, {token}], [1, 1], [0, 1], [0.5, 2]]".encode())
    with pytest.raises(ContourError, match="not a finite number"):
        parse_contour(b"[[0, 0], [1, 1e400], [1, 1], [0, 1], [0.5, 2]]")
    with pytest.raises(ContourError, match="not a finite number"):
        parse_contour(("[[0, 0], [1, " + "9" * 400 + "], [1, 1], [0, 1], [0.5, 2]]").encode())
    with pytest.raises(ContourError, match="too far from the origin"):
        parse_contour(b'{"kind": "bspline", "control_points": [[0, 0], [1e300, 0], [1, 1], [0, 1]]}')


def test_contour_validation_errors_pass_through_unchanged() -> None:
    t = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)
    eight = np.column_stack([np.sin(t), np.sin(t) * np.cos(t) * (1 + 0.5 * np.cos(t))])
    doc = {"kind": "bspline", "degree": 3, "control_points": eight.tolist()}
    with pytest.raises(ContourError) as info:
        parse_contour(json.dumps(doc).encode())
    assert not str(info.value).startswith("JSON")
    doc5 = {"kind": "bspline", "degree": 9, "control_points": ellipse_points(12).tolist()}
    with pytest.raises(ContourError, match=r"^degree must be between"):
        parse_contour(json.dumps(doc5).encode())


def test_self_crossing_points_are_refused_with_location() -> None:
    t = np.linspace(0.0, 2.0 * np.pi, 60, endpoint=False)
    eight = 0.05 * np.column_stack([np.sin(t), np.sin(t) * np.cos(t) * (1 + 0.5 * np.cos(t))])
    with pytest.raises(ContourError, match="crosses itself near") as info:
        parse_contour(json.dumps(eight.tolist()).encode())
    assert info.value.where is not None
    assert math.hypot(*info.value.where) < 1e-3


def test_n_control_is_passed_through() -> None:
    data = json.dumps(ellipse_points().tolist()).encode()
    assert parse_contour(data, n_control=24).n_control == 24
    assert parse_contour(points_to_csv(ellipse_points()).encode(), n_control=10).n_control == 10
    with pytest.raises(ContourError, match="n_control"):
        parse_contour(data, n_control=2)
    with pytest.raises(ContourError, match="n_control"):
        parse_contour(data, n_control=8.5)  # type: ignore[arg-type]


# ===================================================================== content sniffing
def test_content_decides_the_format_not_the_name() -> None:
    json_data = json.dumps(ellipse_points().tolist()).encode()
    csv_data = points_to_csv(ellipse_points()).encode()
    svg_data = svg_doc('<circle cx="0" cy="0" r="10"/>')
    npy_data = npy_bytes(ellipse_points())
    assert sniff_format(json_data, "outline.csv") == "json"
    assert sniff_format(b"  \n {", "x.svg") == "json"
    assert sniff_format(csv_data, "outline.json") == "text"
    assert sniff_format(svg_data, "outline.npy") == "svg"
    assert sniff_format(npy_data, "outline.svg") == "npy"
    for data in (json_data, csv_data, npy_data):
        assert parse_contour(data, "outline.csv").signed_area == pytest.approx(AREA, rel=1e-4)
    assert parse_contour(svg_data, "outline.json").signed_area == pytest.approx(math.pi * 1e-4, rel=1e-4)


def test_name_is_a_hint_in_messages() -> None:
    with pytest.raises(ContourError, match=r"named \.json"):
        parse_contour(b"not json at all", "outline.json")
    with pytest.raises(ContourError, match="NPY"):
        parse_contour(b"\x00\xff\xfe garbage", "outline.npy")


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (b"", "empty"),
        (b"   \n\t ", "empty"),
        (b"\x1f\x8b\x08\x00", "compressed"),
        (b"PK\x03\x04rest", "zip"),
        (b"\x80\x81\xfe\xfd", "neither NPY nor UTF-8"),
    ],
)
def test_sniffing_errors(data: bytes, message: str) -> None:
    with pytest.raises(ContourError, match=message):
        parse_contour(data)


def test_non_bytes_input_is_refused() -> None:
    with pytest.raises(ContourError, match="must be bytes"):
        parse_contour("[[0, 0]]")  # type: ignore[arg-type]


# ===================================================================== size caps
def test_size_cap_in_parse_contour() -> None:
    with pytest.raises(ContourError, match="too large"):
        parse_contour(b" " * (MAX_UPLOAD_BYTES + 1))


def test_size_cap_in_load_contour_checked_before_reading(tmp_path) -> None:
    big = tmp_path / "big.csv"
    with open(big, "wb") as fh:
        fh.truncate(MAX_UPLOAD_BYTES + 1)  # sparse: no need to write 20 MB
    with pytest.raises(ContourError, match="too large"):
        load_contour(big)


def test_point_count_cap() -> None:
    with pytest.raises(ContourError, match="too many points"):
        parse_contour(npy_bytes(np.zeros((MAX_POINTS + 1, 2))))
    with pytest.raises(ContourError, match="too many points"):
        parse_contour(("[" + ",".join(["[0,0]"] * (MAX_POINTS + 1)) + "]").encode())


def test_load_contour_reads_files(tmp_path, ellipse_contour: Contour) -> None:
    path = tmp_path / "shape.data"
    path.write_text(contour_to_json(ellipse_contour))
    c = load_contour(path)
    np.testing.assert_array_equal(c.control_points, ellipse_contour.control_points)
    (tmp_path / "shape.svg").write_text(contour_to_svg(ellipse_contour))
    assert load_contour(str(tmp_path / "shape.svg")).n_control == ellipse_contour.n_control
    with pytest.raises(ContourError, match="cannot read"):
        load_contour(tmp_path / "missing.json")
    with pytest.raises(ContourError, match="cannot read"):
        load_contour(tmp_path)


# ===================================================================== writers and round trips
def test_json_round_trip_is_exact(ellipse_contour: Contour, wobbly_contour: Contour) -> None:
    contours = [ellipse_contour, wobbly_contour, Contour.from_control_points(wobbly_contour.control_points, 5)]
    for c in contours:
        text = contour_to_json(c)
        doc = json.loads(text)
        assert doc["kind"] == "bspline"
        assert doc["degree"] == c.degree
        back = parse_contour(text.encode())
        np.testing.assert_array_equal(back.control_points, c.control_points)
        assert back.degree == c.degree
        assert not back.input_was_clockwise
        assert contour_to_json(back) == text
    assert contour_to_json(contours[0]).startswith('{\n  "kind": "bspline"')


def test_svg_round_trip_degree_3(ellipse_contour: Contour, wobbly_contour: Contour) -> None:
    for c in (ellipse_contour, wobbly_contour, wobbly_contour.transformed(1.0, (-2.0, 5.0), 0.01)):
        svg = contour_to_svg(c)
        assert svg.count("<path") == 1
        assert "Z" in svg
        back = parse_contour(svg.encode(), "x.svg")
        assert back.degree == 3
        assert not back.input_was_clockwise
        assert curve_distance(back, c) <= 1e-6 * c.size
        assert back.signed_area == pytest.approx(c.signed_area, rel=1e-9)


def test_svg_round_trip_with_refit(wobbly_contour: Contour) -> None:
    svg = contour_to_svg(wobbly_contour).encode()
    back = parse_contour(svg, n_control=48)
    assert back.n_control == 48
    assert curve_distance(back, wobbly_contour) <= 1e-3 * wobbly_contour.size


def test_svg_round_trip_other_degree(wobbly_contour: Contour) -> None:
    c5 = Contour.from_control_points(wobbly_contour.control_points, 5)
    svg = contour_to_svg(c5, samples_per_segment=24)
    assert " C " not in svg and "L " in svg
    back = parse_contour(svg.encode(), heal=0)  # the polyline as drawn (healed, its pieces differ in length)
    assert curve_distance(back, c5) <= 2e-3 * c5.size
    assert back.signed_area == pytest.approx(c5.signed_area, rel=1e-3)


def test_svg_writer_document_is_well_formed(ellipse_contour: Contour) -> None:
    import xml.etree.ElementTree as ET

    root = ET.fromstring(contour_to_svg(ellipse_contour))
    assert root.tag == "{http://www.w3.org/2000/svg}svg"
    assert root.get("width", "").endswith("mm")
    box = [float(v) for v in root.get("viewBox", "").split()]
    assert float(root.get("width", "0mm")[:-2]) == pytest.approx(box[2])
    pts_mm = ellipse_contour.dense_points * [1e3, -1e3]
    assert box[0] < pts_mm[:, 0].min() and box[0] + box[2] > pts_mm[:, 0].max()
    assert box[1] < pts_mm[:, 1].min() and box[1] + box[3] > pts_mm[:, 1].max()
    with pytest.raises(ValueError, match="samples_per_segment"):
        contour_to_svg(ellipse_contour, samples_per_segment=1)


def test_points_to_csv_round_trip() -> None:
    pts = ellipse_points(50)
    text = points_to_csv(pts)
    assert text.splitlines()[0] == "x,y"
    rows = np.array([[float(v) for v in line.split(",")] for line in text.splitlines()[1:]])
    np.testing.assert_array_equal(rows, pts)
    assert points_to_csv(pts[:2], header=None).count("\n") == 2
    with pytest.raises(ValueError, match=r"\(m, 2\)"):
        points_to_csv(np.zeros((3, 3)))


# ===================================================================== fuzzing malformed input
def _figure_eight(draw: st.DrawFn) -> tuple[bytes, str | None]:
    m = draw(st.integers(12, 80))
    scale = draw(st.floats(1e-3, 10.0))
    lobe = draw(st.floats(0.2, 1.0))
    angle = draw(st.floats(0.0, 2 * math.pi))
    t = np.linspace(0.0, 2.0 * np.pi, m, endpoint=False)
    x = np.sin(t)
    y = np.sin(t) * np.cos(t) * np.where(np.sin(t) > 0, 1.0, lobe)
    c, s = math.cos(angle), math.sin(angle)
    pts = scale * np.column_stack([c * x - s * y, s * x + c * y])
    kind = draw(st.sampled_from(["json", "csv", "npy"]))
    if kind == "json":
        return json.dumps({"kind": "points", "points": pts.tolist()}).encode(), None
    if kind == "csv":
        return points_to_csv(pts).encode(), "eight.csv"
    return npy_bytes(pts), "eight.npy"


def _truncated_json(draw: st.DrawFn) -> tuple[bytes, str | None]:
    doc = json.dumps({"kind": "points", "points": ellipse_points(12).tolist()}).encode()
    cut = draw(st.integers(0, len(doc) - 1))
    return doc[:cut], draw(st.sampled_from([None, "a.json"]))


def _wrong_shapes(draw: st.DrawFn) -> tuple[bytes, str | None]:
    scalar = st.one_of(st.integers(-5, 5), st.floats(-1, 1), st.text(max_size=3), st.none(), st.booleans())
    item = st.one_of(
        scalar,
        st.lists(st.floats(-1, 1), min_size=0, max_size=1),
        st.lists(st.floats(-1, 1), min_size=3, max_size=4),
        st.lists(st.lists(st.floats(-1, 1), min_size=2, max_size=2), min_size=1, max_size=2),
        st.dictionaries(st.text(max_size=2), scalar, max_size=2),
    )
    good = [[float(x), float(y)] for x, y in ellipse_points(10)]
    bad_index = draw(st.integers(0, len(good) - 1))
    pts = [*good[:bad_index], draw(item), *good[bad_index + 1 :]]
    key = draw(st.sampled_from(["points", "control_points", None]))
    if key is None:
        return json.dumps(pts).encode(), None
    kind = "points" if key == "points" else "bspline"
    return json.dumps({"kind": kind, key: pts}).encode(), None


def _non_finite(draw: st.DrawFn) -> tuple[bytes, str | None]:
    pts = ellipse_points(20)
    i, j = draw(st.integers(0, 19)), draw(st.integers(0, 1))
    kind = draw(st.sampled_from(["json", "json-bspline", "csv", "npy"]))
    value = draw(st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e200, 1e10]))
    if kind == "npy":
        pts[i, j] = value
        return npy_bytes(pts), None
    if kind == "csv":
        rows = [f"{float(x)!r},{float(y)!r}" for x, y in pts]
        token = draw(st.sampled_from(["nan", "inf", "-Infinity", "1e999", "9" * 400, "1e300"]))
        rows[i] = f"{token},{float(pts[i, 1])!r}" if j == 0 else f"{float(pts[i, 0])!r},{token}"
        return "\n".join(rows).encode(), None
    pts_list = pts.tolist()
    pts_list[i][j] = value
    key, kind_name = ("control_points", "bspline") if kind == "json-bspline" else ("points", "points")
    return json.dumps({"kind": kind_name, key: pts_list}).encode(), None


def _too_few(draw: st.DrawFn) -> tuple[bytes, str | None]:
    # a sampled outline of 3 or more distinct points is a polygon (read exactly): fewer are too few
    m = draw(st.integers(0, 2))
    pts = np.array(ellipse_points(max(m, 1))[:m]) if m else np.zeros((0, 2))
    kind = draw(st.sampled_from(["json", "bspline", "csv", "npy", "same"]))
    if kind == "same":  # many copies of one point
        return json.dumps([[0.5, 0.5]] * draw(st.integers(1, 30))).encode(), None
    if kind == "json":
        return json.dumps(pts.tolist()).encode(), None
    if kind == "bspline":
        return json.dumps({"kind": "bspline", "control_points": pts[: min(m, 3)].tolist()}).encode(), None
    if kind == "csv":
        return points_to_csv(pts).encode(), None
    return npy_bytes(pts), None


def _bad_svg(draw: st.DrawFn) -> tuple[bytes, str | None]:
    body = draw(
        st.sampled_from(
            [
                "",
                '<path d="M 0,0 L 10,0 L 10,10"/>',
                '<path d="M 0,0 C 1,2 3,4 10,0 Q 5 5 20 20"/>',
                '<path d="M 0,0 L 10,0 L 0,0 M 20,20 L 30,30"/>',  # closed but no area, then open
                '<path d="M 0,0 L 10,0 L 0,10 L 10,10 Z"/>',  # bow tie
                '<path d="M 0,0 L 10,0 L 20,0 Z"/>',  # no area
                '<path d="M 0,0 Z"/>',
                '<path d="garbage"/>',
                '<path d="M 0,0 A 0 0 0 0 1 10 0 Z"/>',
                '<rect x="0" y="0" width="0" height="10"/>',
                '<circle cx="0" cy="0" r="0"/>',
                '<ellipse cx="0" cy="0" rx="nan" ry="3"/>',
                '<polygon points="0,0 1"/>',
                '<polygon points="0,0 1e400,0 0,1"/>',
                '<line x1="0" y1="0" x2="10" y2="10"/>',
                '<g transform="scale(0)"><circle cx="0" cy="0" r="10"/></g>',
                '<g transform="matrix(1 2 3)"><path d="M 0 0 L 1 0"/></g>',
                "<text>no shapes here</text>",
            ]
        )
    )
    root = draw(st.sampled_from(["", 'viewBox="0 0 0 0"', 'viewBox="a b c d"', 'width="10mm" viewBox="0 0 1 1"']))
    doc = svg_doc(body, root)
    if draw(st.booleans()):
        doc = doc[: draw(st.integers(1, len(doc)))]
    return doc, "x.svg"


def _csv_garbage(draw: st.DrawFn) -> tuple[bytes, str | None]:
    rows = [f"{float(x)!r},{float(y)!r}" for x, y in ellipse_points(12)]
    garbage = draw(
        st.text(alphabet=st.characters(codec="utf-8", exclude_categories=("Cs",)), min_size=1, max_size=10).filter(
            lambda s: any(ch.isalpha() for ch in s) and "#" not in s and "\n" not in s and "\r" not in s
        )
    )
    where = draw(st.integers(1, len(rows)))
    rows.insert(where, draw(st.sampled_from(["{g}", "1,{g}", "{g},2", "1,2,{g}"])).format(g=garbage))
    return "\n".join(rows).encode(), draw(st.sampled_from([None, "a.csv", "a.txt"]))


MALFORMED = st.one_of(
    st.composite(_figure_eight)(),
    st.composite(_truncated_json)(),
    st.composite(_wrong_shapes)(),
    st.composite(_non_finite)(),
    st.composite(_too_few)(),
    st.composite(_bad_svg)(),
    st.composite(_csv_garbage)(),
)


def _accept_or_contour_error(data: bytes, name: str | None) -> None:
    try:
        c = parse_contour(data, name)
    except ContourError as exc:
        assert str(exc), "an error needs a message"
        assert "\n" not in str(exc)
        return
    assert isinstance(c, Contour)
    assert c.signed_area > 0


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(MALFORMED)
def test_malformed_inputs_raise_contour_error(case: tuple[bytes, str | None]) -> None:
    data, name = case
    with pytest.raises(ContourError) as info:
        parse_contour(data, name)
    assert str(info.value) and "\n" not in str(info.value)


@settings(max_examples=200, deadline=None)
@given(
    st.one_of(
        st.binary(max_size=300),
        st.binary(max_size=200).map(lambda b: b"\x93NUMPY" + b),
        st.binary(max_size=200).map(lambda b: b"<svg" + b),
        st.binary(max_size=200).map(lambda b: b"{" + b),
        st.text(alphabet="0123456789.,;e+- \n\t#xy[]{}<>\"'", max_size=300).map(str.encode),
    ),
    st.sampled_from([None, "a.json", "a.svg", "a.csv", "a.npy", "", "../../etc/passwd"]),
)
def test_random_bytes_never_raise_another_exception(data: bytes, name: str | None) -> None:
    _accept_or_contour_error(data, name)


json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=5),
    lambda inner: st.lists(inner, max_size=6) | st.dictionaries(st.text(max_size=8), inner, max_size=4),
    max_leaves=30,
)


@settings(max_examples=200, deadline=None)
@given(
    st.one_of(
        json_values,
        st.fixed_dictionaries({"kind": st.sampled_from(["bspline", "points"])}, optional={"x": json_values}),
        st.fixed_dictionaries(
            {
                "kind": st.just("bspline"),
                "degree": st.one_of(st.integers(-3, 12), json_values),
                "control_points": st.lists(st.lists(st.floats(-1e12, 1e12), min_size=2, max_size=2), max_size=12),
            }
        ),
    )
)
def test_random_json_never_raises_another_exception(value: object) -> None:
    _accept_or_contour_error(json.dumps(value).encode(), None)


def test_deeply_nested_json() -> None:
    with pytest.raises(ContourError):
        parse_contour(b"[" * 100_000 + b"]" * 100_000)


def test_exact_auto_keeps_exact_geometry_exact_and_smooth_inputs_splines() -> None:
    """``exact="auto"`` (the app's uploads): polygons, paths, pieces, SVG and DXF stay exact
    piecewise contours; a JSON B-spline, JSON points, CSV and NPY come back as today with
    ``exact=False`` (a uniform B-spline whose control points the editor drags)."""
    from graspcore.formats import contour_to_json, path_to_svg, points_to_csv
    from graspcore.path import Path
    from tests.graspcore.test_golden import SAMPLES

    rect = [[0.0, 0.0], [0.08, 0.0], [0.08, 0.04], [0.0, 0.04]]
    slot = Path.slot(0.05, 0.01)
    exact_inputs = {
        "polygon.json": json.dumps({"kind": "polygon", "vertices": rect}).encode(),
        "slot.json": contour_to_json(slot.to_contour()).encode(),
        "slot.svg": path_to_svg(slot).encode(),
    }
    for name, data in exact_inputs.items():
        auto = parse_contour(data, name, exact="auto")
        assert auto.is_piecewise, name
        np.testing.assert_array_equal(auto.pieces, parse_contour(data, name).pieces)
    pts = Path.rounded_polygon(rect, 0.005).polyline(400)
    npy = io.BytesIO()
    np.save(npy, pts)
    smooth_inputs = {
        "ellipse.json": (SAMPLES / "ellipse.json").read_bytes(),
        "points.json": json.dumps({"kind": "points", "points": pts.tolist()}).encode(),
        "points.csv": points_to_csv(pts).encode(),
        "points.npy": npy.getvalue(),
    }
    for name, data in smooth_inputs.items():
        auto = parse_contour(data, name, exact="auto")
        assert not auto.is_piecewise, name
        np.testing.assert_array_equal(auto.pieces, parse_contour(data, name, exact=False).pieces)
