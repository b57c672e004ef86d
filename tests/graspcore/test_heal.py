"""Tessellation healing (graspcore.heal): runs of short lines become the arcs and lines they were drawn from."""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path as FsPath

import numpy as np
import pytest
import shapely

from graspcore.analysis import analyze
from graspcore.batch.rows import read_part
from graspcore.cli import main
from graspcore.errors import ContourError
from graspcore.families import path_of
from graspcore.formats import load_contour, load_contour_report, parse_contour, parse_contour_report
from graspcore.heal import DEFAULT_HEAL, heal_path
from graspcore.path import Arc, Line, Path, Segment

CAD = FsPath(__file__).resolve().parents[2] / "samples" / "cad"
R = 0.01  # the catalogue's circle: 20 mm diameter


# ===================================================================== helpers
def _polyline(pts: np.ndarray) -> list[Segment]:
    """The open chain of lines through ``pts`` (k, 2)."""
    return [Line((float(a[0]), float(a[1])), (float(b[0]), float(b[1]))) for a, b in itertools.pairwise(pts)]


def _arc_points(c: tuple[float, float], r: float, a0: float, a1: float, k: int) -> np.ndarray:
    """k + 1 points on the circle (c, r) from angle a0 to a1 (radians), ends included."""
    t = np.linspace(a0, a1, k + 1)
    return np.column_stack([c[0] + r * np.cos(t), c[1] + r * np.sin(t)])


def _distances_to_path(p: np.ndarray, path: Path) -> np.ndarray:
    """Exact distances from the points p (m, 2) to the path's lines and arcs, shape (m,)."""
    best = np.full(p.shape[0], np.inf)
    for s in path.segments:
        if isinstance(s, Line):
            a, b = s.start, s.end
            ab = b - a
            t = np.clip((p - a) @ ab / (ab @ ab), 0.0, 1.0)
            d = np.hypot(*(a + t[:, None] * ab - p).T)
        elif isinstance(s, Arc):
            q = p - np.array(s.center)
            ang = np.arctan2(q[:, 1], q[:, 0])
            rel = np.mod(ang - s.theta0, 2 * math.pi) if s.dtheta > 0 else np.mod(s.theta0 - ang, 2 * math.pi)
            ends = np.minimum(np.hypot(*(p - s.start).T), np.hypot(*(p - s.end).T))
            d = np.where(rel <= abs(s.dtheta), np.abs(np.hypot(*q.T) - s.radius), ends)
        else:  # pragma: no cover - the tests heal lines and arcs only
            raise AssertionError(type(s))
        best = np.minimum(best, d)
    return best


def _assert_within(original: Path, healed: Path, tol: float) -> None:
    """Every original vertex within tol of the healed path (exactly), and dense points of the healed
    path within tol of the original polyline (shapely, an independent reference)."""
    verts = np.vstack([s.start for s in original.segments])
    far = float(np.max(_distances_to_path(verts, healed)))
    assert far <= tol * (1 + 1e-9)
    ring = shapely.LinearRing(verts)
    dense = healed.polyline(per_turn=20_000)
    back = float(np.max(shapely.distance(shapely.points(dense), ring)))
    assert back <= tol * (1 + 1e-6)


# ===================================================================== the catalogue's circle
def test_circle_of_360_lines_reads_as_the_circle() -> None:
    lines, report = load_contour_report(CAD / "circle_360_lines.dxf")
    circle = load_contour(CAD / "circle.dxf")
    assert report is not None and report.tol == DEFAULT_HEAL == 1e-6
    assert (report.lines_merged, report.arcs_made, report.lines_made, report.segments_out) == (360, 2, 0, 2)
    assert report.describe().startswith("healed: 360 lines -> 2 arcs (max deviation 0.38 µm")
    # the chords' sagitta r (1 - cos 0.5°) is the largest deviation; the vertices are on the circle
    assert report.max_deviation == pytest.approx(R * (1 - math.cos(math.radians(0.5))), rel=1e-6)
    assert lines.n_pieces == 2
    assert lines.perimeter == pytest.approx(2 * math.pi * R, rel=1e-9)
    arcs = path_of(lines).segments
    assert all(isinstance(a, Arc) and abs(a.radius - R) <= 1e-15 and math.hypot(*a.center) <= 1e-15 for a in arcs)
    assert not path_of(lines).corners
    a, b = analyze(lines, grid=64), analyze(circle, grid=64)
    assert len(a.seeds) == len(b.seeds) == 1 and a.regions(0.05) == b.regions(0.05) == 1
    assert a.seeds[0].display_kind == b.seeds[0].display_kind == "family"
    np.testing.assert_allclose(a.seeds[0].grasp.s, b.seeds[0].grasp.s, atol=1e-12)


def test_heal_zero_keeps_the_file_as_drawn() -> None:
    c, report = load_contour_report(CAD / "circle_360_lines.dxf", heal=0)
    assert c.n_pieces == 360 and report is not None and not report.changed
    assert report.describe() == "healing off: 360 pieces as drawn"
    assert read_part(str(CAD / "circle_360_lines.dxf"), heal=0)[0].n_pieces == 360
    assert read_part(str(CAD / "circle_360_lines.dxf"))[0].n_pieces == 2


@pytest.mark.parametrize(
    "name",
    ["gear20.dxf", "hex_nut.dxf", "l_bracket.dxf", "keyhole.dxf", "slot.dxf", "rounded_triangle.dxf", "circle.dxf"],
)
def test_exact_parts_are_unchanged(name: str) -> None:
    healed, report = load_contour_report(CAD / name)
    drawn = load_contour(CAD / name, heal=0)
    assert report is not None and not report.changed
    np.testing.assert_array_equal(healed.pieces, drawn.pieces)


def test_regular_polygons_never_become_circles() -> None:
    """A hexagon's vertices lie on a circle, but its sides are far from it (sagitta 13 % of r)."""
    hexagon = path_of(load_contour(CAD / "hex_nut.dxf", heal=0))
    healed, report = heal_path(hexagon, 1e-4)  # 0.1 mm, far more than the default
    assert healed is hexagon and not report.changed
    k = 72  # a 72-gon of r = 10 mm: sagitta 9.5 µm; 10 µm heals it, 5 µm does not
    ring = Path.polygon(_arc_points((0.0, 0.0), R, 0.0, 2 * math.pi, k)[:-1])
    assert heal_path(ring, 5e-6)[0] is ring
    healed, report = heal_path(ring, 1e-5)
    assert len(healed.segments) == 2 and report.max_deviation == pytest.approx(R * (1 - math.cos(math.pi / k)))
    _assert_within(ring, healed, 1e-5)


# ===================================================================== corners stay corners
def test_a_corner_between_two_tessellated_arcs_stays_a_corner() -> None:
    a = 0.01  # a lens: two quarter circles of r = a√2 meeting at 90° corners at (0, ±a)
    r = a * math.sqrt(2)
    right = _arc_points((-a, 0.0), r, -math.pi / 4, math.pi / 4, 90)  # 1° steps
    left = _arc_points((a, 0.0), r, 3 * math.pi / 4, 5 * math.pi / 4, 90)
    right[0], right[-1], left[0], left[-1] = (0.0, -a), (0.0, a), (0.0, a), (0.0, -a)
    lens = Path.from_segments(_polyline(right) + _polyline(left))
    healed, report = heal_path(lens)
    assert (report.lines_merged, report.arcs_made, len(healed.segments)) == (180, 2, 2)
    corners = healed.corners
    assert len(corners) == 2
    for corner in corners:
        assert corner.turn == pytest.approx(math.pi / 2, abs=1e-12)
        # the ends are kept (to the last bit or two: an arc's ends are c + r (cos, sin))
        assert abs(abs(corner.point[1]) - a) <= 1e-15 * a and abs(corner.point[0]) <= 1e-15 * a
    for arc, cx in zip(healed.segments, (-a, a), strict=True):
        assert isinstance(arc, Arc)
        assert arc.radius == pytest.approx(r, rel=1e-12) and arc.center[0] == pytest.approx(cx, rel=1e-12)
        assert arc.dtheta == pytest.approx(math.pi / 2, rel=1e-12)
    _assert_within(lens, healed, DEFAULT_HEAL)


def test_a_1_degree_polyline_meeting_a_corner_of_short_lines() -> None:
    """A quarter circle of 1° chords, then a square corner drawn as two short lines along the
    axes: the run stops at the quarter's end, the corner and the axes' lines stay."""
    arc = _arc_points((0.0, 0.0), R, 0.0, math.pi / 2, 90)
    arc[0], arc[-1] = (R, 0.0), (0.0, R)
    tail = np.array([[0.0, R], [0.0, R / 2], [0.0, 0.0], [R / 2, 0.0], [R, 0.0]])
    quarter = Path.from_segments(_polyline(arc) + _polyline(tail))
    healed, report = heal_path(quarter)
    kinds = [type(s).__name__ for s in healed.segments]
    assert kinds == ["Arc", "Line", "Line"] and report.lines_made == 2 and report.arcs_made == 1
    assert sorted(round(c.turn / (math.pi / 2), 12) for c in healed.corners) == [1.0, 1.0, 1.0]
    _assert_within(quarter, healed, DEFAULT_HEAL)


def test_stadium_of_tessellated_ends_heals_smooth() -> None:
    """Half circles of 1° chords between straight sides split in three: two arcs tangent to two lines."""
    h, r = 0.02, 0.008
    right = _arc_points((h, 0.0), r, -math.pi / 2, math.pi / 2, 180)
    left = _arc_points((-h, 0.0), r, math.pi / 2, 3 * math.pi / 2, 180)
    right[0], right[-1], left[0], left[-1] = (h, -r), (h, r), (-h, r), (-h, -r)
    top = np.column_stack([np.linspace(h, -h, 4), np.full(4, r)])
    bottom = np.column_stack([np.linspace(-h, h, 4), np.full(4, -r)])
    stadium = Path.from_segments(_polyline(right) + _polyline(top) + _polyline(left) + _polyline(bottom))
    healed, report = heal_path(stadium)
    assert sorted(type(s).__name__ for s in healed.segments) == ["Arc", "Arc", "Line", "Line"]
    assert (report.lines_merged, report.segments_out) == (366, 4)
    assert not healed.corners  # the arcs meet the sides tangentially
    assert healed.length == pytest.approx(2 * math.pi * r + 4 * h, rel=1e-12)
    _assert_within(stadium, healed, DEFAULT_HEAL)
    # the same with the path starting in the middle of an end: the run across joint 0 is not cut
    segs = stadium.segments
    turned = Path.from_segments(segs[90:] + segs[:90])
    healed, report = heal_path(turned)
    assert sorted(type(s).__name__ for s in healed.segments) == ["Arc", "Arc", "Line", "Line"]
    assert not healed.corners and report.segments_out == 4


# ===================================================================== other formats
def test_svg_polyline_circle_heals() -> None:
    pts = _arc_points((30.0, 40.0), 10.0, 0.0, 2 * math.pi, 240)[:-1]  # mm, user units
    d = "M " + " L ".join(f"{x:.9f} {y:.9f}" for x, y in pts) + " Z"
    svg = f'<svg xmlns="http://www.w3.org/2000/svg"><path d="{d}"/></svg>'.encode()
    c, report = parse_contour_report(svg)
    assert report is not None and (report.lines_merged, report.arcs_made) == (240, 2)
    arcs = path_of(c).segments
    assert all(isinstance(a, Arc) for a in arcs)
    assert arcs[0].radius == pytest.approx(R, rel=1e-9)  # type: ignore[union-attr]
    np.testing.assert_allclose(arcs[0].center, (0.03, -0.04), atol=1e-12)  # type: ignore[union-attr]
    assert c.perimeter == pytest.approx(2 * math.pi * R, rel=1e-9)
    assert parse_contour(svg, heal=0).n_pieces == 240


def test_polygon_json_rectangle_with_collinear_midpoints_heals_to_four_lines() -> None:
    verts = [[0, 0], [10, 0], [20, 0], [20, 5], [20, 10], [10, 10], [0, 10], [0, 5]]
    data = json.dumps({"kind": "polygon", "vertices": verts, "units": "mm"}).encode()
    c, report = parse_contour_report(data)
    assert report is not None and (report.lines_merged, report.lines_made, report.max_deviation) == (8, 4, 0.0)
    segs = path_of(c).segments
    assert all(isinstance(s, Line) for s in segs) and len(segs) == 4
    ends = sorted((round(s.p0[0], 15), round(s.p0[1], 15)) for s in segs)  # type: ignore[union-attr]
    assert ends == [(0.0, 0.0), (0.0, 0.01), (0.02, 0.0), (0.02, 0.01)]
    assert c.perimeter == pytest.approx(0.06, rel=1e-15)
    assert parse_contour(data, heal=0).n_pieces == 8


def test_path_json_heals_lines_among_arcs() -> None:
    """A JSON path: a drawn half circle and the other half as 180 lines: both halves one circle
    (as 60 lines of 3° their sagitta, 3.4 µm, is beyond the default 1 µm: they stay)."""
    pts = _arc_points((0.0, 0.0), R, math.pi, 2 * math.pi, 60)
    pts[0], pts[-1] = (-R, 0.0), (R, 0.0)
    segs = [{"arc": {"center": [0, 0], "radius": R, "start_deg": 0, "end_deg": 180}}]
    segs += [{"line": [list(map(float, a)), list(map(float, b))]} for a, b in itertools.pairwise(pts)]
    data = json.dumps({"kind": "path", "segments": segs}).encode()
    assert not parse_contour_report(data)[1].changed  # type: ignore[union-attr]
    assert parse_contour_report(data, heal=4e-6)[1].segments_out == 2  # type: ignore[union-attr]
    pts = _arc_points((0.0, 0.0), R, math.pi, 2 * math.pi, 180)
    pts[0], pts[-1] = (-R, 0.0), (R, 0.0)
    segs = [{"arc": {"center": [0, 0], "radius": R, "start_deg": 0, "end_deg": 180}}]
    segs += [{"line": [list(map(float, a)), list(map(float, b))]} for a, b in itertools.pairwise(pts)]
    c, report = parse_contour_report(json.dumps({"kind": "path", "segments": segs}).encode())
    assert report is not None and report.lines_merged == 180 and report.segments_out == 2
    assert c.perimeter == pytest.approx(2 * math.pi * R, rel=1e-12)


def test_sampled_outlines_are_fitted_not_healed() -> None:
    c, report = load_contour_report(CAD / "noisy_rect.csv")
    assert report is None and c.n_pieces > 0


# ===================================================================== never beyond tol
@pytest.mark.parametrize("noise", [0.3e-6, 0.9e-6, 3e-6, 30e-6])
def test_a_noisy_polyline_is_never_merged_beyond_tol(noise: float) -> None:
    rng = np.random.default_rng(7)
    k = 400
    t = np.arange(k) * 2 * math.pi / k
    rr = R + rng.uniform(-noise, noise, k)
    noisy = Path.polygon(np.column_stack([rr * np.cos(t), rr * np.sin(t)]))
    healed, report = heal_path(noisy)
    _assert_within(noisy, healed, DEFAULT_HEAL)
    assert report.max_deviation <= DEFAULT_HEAL
    if noise < DEFAULT_HEAL:  # the circle is there within tol: a few arcs (short runs fit other circles)
        assert report.changed and len(healed.segments) <= k // 8
    else:  # only the runs that happen to fit within tol are merged
        assert len(healed.segments) >= k // 3


def test_a_tessellated_ellipse_heals_within_tol() -> None:
    t = np.arange(720) * 2 * math.pi / 720
    ellipse = Path.polygon(np.column_stack([0.02 * np.cos(t), 0.01 * np.sin(t)]))
    for tol in (1e-6, 1e-5):
        healed, report = heal_path(ellipse, tol)
        assert report.changed and all(isinstance(s, (Arc, Line)) for s in healed.segments)
        _assert_within(ellipse, healed, tol)


@pytest.mark.parametrize("bad", [-1e-6, math.nan, math.inf, 2.0, "1e-6", True])
def test_bad_tolerance_is_one_clear_error(bad: object) -> None:
    with pytest.raises(ContourError, match="healing tolerance"):
        parse_contour((CAD / "circle.dxf").read_bytes(), heal=bad)  # type: ignore[arg-type]


# ===================================================================== command line
def test_cli_prints_the_merge_report(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["analyze", str(CAD / "circle_360_lines.dxf"), "--grid", "32"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("healed: 360 lines -> 2 arcs (max deviation 0.38 µm")
    assert out[1].startswith("contour: 2 pieces, perimeter 0.0628319 m")


def test_cli_heal_tolerance(tmp_path: FsPath, capsys: pytest.CaptureFixture[str]) -> None:
    """A 12-gon of r = 10 mm (sagitta 0.34 mm): as drawn by default and with 0, two arcs with 1 mm."""
    f = tmp_path / "dodecagon.json"
    ring = _arc_points((0.0, 0.0), 10.0, 0.0, 2 * math.pi, 12)[:-1]
    f.write_text(json.dumps({"kind": "polygon", "vertices": ring.tolist(), "units": "mm"}))
    for extra in ([], ["--heal", "0"]):
        assert main(["analyze", str(f), "--grid", "32", *extra]) == 0
        assert capsys.readouterr().out.splitlines()[0].startswith("contour: 12 pieces")
    assert main(["analyze", str(f), "--grid", "32", "--heal", "1e-3"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("healed: 12 lines -> 2 arcs (max deviation 3.4e+02 µm")
    assert out[1].startswith("contour: 2 pieces")
    assert main(["analyze", str(f), "--heal", "-1"]) == 2
    assert "healing tolerance" in capsys.readouterr().err


def test_batch_settings_carry_the_tolerance() -> None:
    """The batch's settings key names the tolerance, the default included: rows stored before
    healing existed (or at another tolerance) are redone, since healing changes the part."""
    import hashlib

    from graspcore.batch.run import SCHEMA_VERSION, Settings

    before = {"grid": 256, "simulate": False, "schema": SCHEMA_VERSION}
    assert Settings().sha256 != hashlib.sha256(json.dumps(before, sort_keys=True).encode()).hexdigest()[:16]
    assert len({Settings().sha256, Settings(heal=0.0).sha256, Settings(heal=1e-5).sha256}) == 3


def test_a_concave_tessellated_notch_heals_to_a_concave_arc() -> None:
    """A 20 mm square with a quarter-circle notch (r = 8 mm) at one corner drawn as 90 chords:
    one clockwise (concave) arc between the two straight edges, its corners kept."""
    s, r = 0.02, 0.008
    notch = _arc_points((s, s), r, -math.pi / 2, -math.pi, 90)  # clockwise round (s, s)
    notch[0], notch[-1] = (s, s - r), (s - r, s)
    pts = np.vstack([[[0.0, 0.0], [s, 0.0]], notch, [[0.0, s]]])
    plate = Path.polygon(pts)
    healed, report = heal_path(plate)
    arcs = [a for a in healed.segments if isinstance(a, Arc)]
    assert len(healed.segments) == 5 and len(arcs) == 1 and report.lines_merged == 90
    assert arcs[0].dtheta == pytest.approx(-math.pi / 2, rel=1e-12) and arcs[0].radius == pytest.approx(r, rel=1e-12)
    turns = sorted(round(c.turn / (math.pi / 2), 9) for c in healed.corners)
    assert turns == [1.0, 1.0, 1.0, 1.0, 1.0]  # the notch's ends meet the edges at convex right angles
    _assert_within(plate, healed, DEFAULT_HEAL)


@pytest.mark.parametrize("fraction", [0.999, 0.9999])
def test_short_lines_between_drawn_arcs_merge_into_arcs_that_close(fraction: float) -> None:
    """A square whose fillets almost meet (radius 0.999 of the half-side: 47 µm lines between
    quarter arcs) once read as "internal: ... the path is not closed": a merged arc took its
    drawn arcs' own sweeps, not the angles they subtend about the merged centre."""
    h = 0.0236913
    square = Path.rounded_polygon(np.array([[-h, -h], [h, -h], [h, h], [-h, h]]), fraction * h)
    healed, report = heal_path(square)
    assert report.segments_out < report.segments_in
    length = [sum(s.length for s in p.segments) for p in (healed, square)]
    assert length[0] == pytest.approx(length[1], abs=4 * DEFAULT_HEAL)
    # each path within the tolerance of the other (exact distances to the paths' pieces)
    for a, b in ((healed, square), (square, healed)):
        assert float(np.max(_distances_to_path(a.polyline(per_turn=20_000), b))) <= DEFAULT_HEAL
