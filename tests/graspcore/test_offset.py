"""The disc-finger offset: the outer boundary of part ⊕ disc (graspcore.path.dilate,
graspcore.families.disc_offset), exact perimeters and areas of the CAD catalogue's plates,
shapely's buffer as an independent reference, and the contact map back onto the part."""

from __future__ import annotations

import json
import math
from pathlib import Path as FsPath

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from graspcore.cli import main
from graspcore.contour import Contour
from graspcore.errors import ContourError
from graspcore.families import disc_offset, finger_offset, offset_of, path_of
from graspcore.formats import load_contour
from graspcore.path import Arc, Bezier, Line, Path, dilate

CAD = FsPath(__file__).resolve().parents[2] / "samples" / "cad"
MM = 1e-3


def _part(name: str) -> Path:
    return path_of(load_contour(str(CAD / name)))


def _buffer(part: Path, rho: float) -> shapely.Polygon:
    """shapely's dilation of the part's polygon, its holes filled (the outer boundary).

    Arcs at 1024 chords per turn and quarter circles of 64 chords: the polygonisations are
    within 1e-5 of the size (GEOS 3.14 mis-buffers the keyhole at 4096 chords per turn)."""
    ring = np.vstack(
        [s.point(np.arange(512) / 512) if isinstance(s, Bezier) else s.sample(1024) for s in part.segments]
    )  # Béziers at 512 chords (Path.polyline draws 32)
    return shapely.Polygon(shapely.Polygon(ring).buffer(rho, quad_segs=64).exterior)


def _matches_buffer(part: Path, off: Path, rho: float, rel: float = 2e-5) -> None:
    ref = _buffer(part, rho)
    assert off.area == pytest.approx(ref.area, rel=rel)
    assert off.length == pytest.approx(ref.length, rel=rel)
    # the same region, not just the same numbers: the symmetric difference is a sliver
    mine = shapely.Polygon(off.polyline(1024))
    assert mine.symmetric_difference(ref).area < rel * ref.area


def _plate(width: float, rho: float) -> tuple[float, float]:
    """Perimeter and area of the 60 x 40 mm plate ⊕ disc whose top gap of ``width`` < 2ρ is
    bridged: the rectangle's offset, the gap's straight edge replaced by two arcs of radius ρ
    about the mouth's corners that cross over the gap's middle at half-angle β = asin(w / 2ρ)."""
    h, beta = 0.5 * width, math.asin(0.5 * width / rho)
    length = 0.2 + 2 * math.pi * rho - width + 2 * rho * beta
    area = 0.06 * 0.04 + 0.2 * rho + math.pi * rho**2 - width * rho + h * math.sqrt(rho**2 - h**2) + rho**2 * beta
    return length, area


def test_slotted_plate_is_bridged_at_4mm() -> None:
    part = _part("slotted_plate.dxf")
    off = dilate(part, 4 * MM)
    length, area = _plate(3 * MM, 4 * MM)
    assert off.path.length == pytest.approx(length, rel=1e-13)
    assert off.path.area == pytest.approx(area, rel=1e-13)
    _matches_buffer(part, off.path, 4 * MM)
    # one wedged corner, over the slot's middle, the disc touching both mouth corners
    (k,) = np.flatnonzero(off.wedged)
    assert off.path.segments[k].start == pytest.approx([0.03, 0.04 + math.sqrt(16 - 1.5**2) * MM], abs=1e-15)
    assert all(isinstance(s, (Line, Arc)) for s in off.path.segments)


def test_notched_plate_disc_enters_at_2mm_and_bridges_at_4mm() -> None:
    part = _part("notched_plate.dxf")
    rho = 2 * MM
    off = dilate(part, rho)
    # the polygon offset: A + ρL + ρ²(Σ convex φ/2 − Σ concave tan(|φ|/2)), six convex right
    # angles (four outer, two at the mouth) and two concave ones at the notch's bottom
    turns = 6 * math.pi / 4 - 2 * math.tan(math.pi / 4)
    assert off.path.area == pytest.approx(0.06 * 0.04 - 0.006 * 0.01 + 0.22 * rho + rho**2 * turns, rel=1e-13)
    assert off.path.length == pytest.approx(0.22 + 2 * rho * turns, rel=1e-13)
    assert int(np.count_nonzero(off.wedged)) == 2  # the notch's two concave corners
    _matches_buffer(part, off.path, rho)
    off4 = dilate(part, 4 * MM)
    length, area = _plate(6 * MM, 4 * MM)
    assert off4.path.length == pytest.approx(length, rel=1e-13)
    assert off4.path.area == pytest.approx(area, rel=1e-13)
    _matches_buffer(part, off4.path, 4 * MM)


def test_c_shape_mouth_closed_at_4mm_the_inside_dropped() -> None:
    part = _part("c_shape.dxf")
    rho, h = 4 * MM, 2.5 * MM
    off = dilate(part, rho)
    beta = math.asin(h / rho)
    # the 40 x 40 square's offset with the 5 mm mouth bridged; nothing of the inside is left
    assert off.path.length == pytest.approx(0.16 + 2 * math.pi * rho - 2 * h + 2 * rho * beta, rel=1e-13)
    area = 0.04**2 + 0.16 * rho + math.pi * rho**2 - 2 * h * rho + h * math.sqrt(rho**2 - h**2) + rho**2 * beta
    assert off.path.area == pytest.approx(area, rel=1e-13)
    assert len(off.path) == 11 and int(np.count_nonzero(off.wedged)) == 1
    _matches_buffer(part, off.path, rho)
    # a 2 mm disc enters the mouth and runs around the inside: the polygon formula, with eight
    # convex and four concave right angles
    off2 = dilate(part, 2 * MM)
    assert off2.path.length == pytest.approx(0.25 + 4 * MM * (2 * math.pi - 4), rel=1e-13)
    _matches_buffer(part, off2.path, 2 * MM)


@pytest.mark.parametrize("name", ["rounded_triangle.dxf", "slot.dxf", "circle.dxf", "hex_nut.dxf"])
def test_convex_part_offset_is_perimeter_plus_two_pi_rho(name: str) -> None:
    part = _part(name)
    rho = 4 * MM
    off = part.offset(rho)
    assert off.length == pytest.approx(part.length + 2 * math.pi * rho, rel=1e-12)
    assert off.area == pytest.approx(part.area + part.length * rho + math.pi * rho**2, rel=1e-12)
    _matches_buffer(part, off, rho)


@pytest.mark.parametrize("name", ["gear20.dxf", "keyhole.dxf", "l_bracket.dxf"])
@pytest.mark.parametrize("rho", [2 * MM, 4 * MM])
def test_catalogue_parts_match_the_buffer(name: str, rho: float) -> None:
    part = _part(name)
    _matches_buffer(part, part.offset(rho), rho)


def test_gear_tooth_gaps_are_bridged_at_4mm() -> None:
    off = dilate(_part("gear20.dxf"), 4 * MM)
    # each tooth: its tip arc (r = 34 mm) and the arcs about its two tip corners; the arcs of
    # neighbouring teeth cross over every gap
    radii = sorted({round(s.radius, 12) for s in off.path.segments if isinstance(s, Arc)})
    assert radii == [0.004, 0.034] and len(off.path) == 60
    assert int(np.count_nonzero(off.wedged)) == 20 and int(np.count_nonzero(off.at_corner)) == 40


@pytest.mark.parametrize("name", ["gear20.dxf", "keyhole.dxf"])
def test_cli_analyses_with_a_4mm_disc(name: str, tmp_path: FsPath, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "a.json"
    assert main(["analyze", str(CAD / name), "--finger-radius", "0.004", "--grid", "64", "--json", str(out)]) == 0
    capsys.readouterr()
    data = json.loads(out.read_text())
    part = _part(name)
    assert data["perimeter"] == pytest.approx(part.offset(0.004).length, rel=1e-12)
    assert data["part_perimeter"] == pytest.approx(part.length, rel=1e-12)
    assert data["finger_radius"] == 0.004


def test_contact_points_lie_on_the_part_rho_from_the_centre() -> None:
    part_contour = load_contour(str(CAD / "slotted_plate.dxf"))
    rho = 4 * MM
    fo = disc_offset(part_contour, rho)
    assert offset_of(finger_offset(part_contour, rho)) is fo
    u = np.linspace(0.0, 1.0, 997, endpoint=False)
    centres = fo.contour.point(u)
    contacts = fo.contact_points(u)
    assert np.allclose(np.hypot(*(centres - contacts).T), rho, rtol=0, atol=1e-15)
    ring = shapely.LinearRing(part_contour.dense_points)
    assert max(ring.distance(shapely.Point(p)) for p in contacts) < 1e-15
    # the disc touches the part's piece it is said to touch
    k = np.minimum((u * fo.contour.n_pieces).astype(int), fo.contour.n_pieces - 1)
    part = path_of(part_contour)
    for i in np.unique(k)[:: max(1, np.unique(k).size // 10)]:
        seg = part.segments[int(fo.source_piece[i])]
        on = shapely.LineString(np.vstack([seg.sample(1024), seg.end[None, :]]))
        assert max(on.distance(shapely.Point(p)) for p in contacts[k == i]) < 1e-15
    # the wedge over the slot touches both mouth corners
    idx, pairs = fo.wedge_contacts()
    assert idx.size == 1
    assert pairs[0] == pytest.approx(np.array([[0.0315, 0.04], [0.0285, 0.04]]), abs=1e-15)


def test_bspline_with_a_tight_waist_offsets() -> None:
    # a peanut whose waist bends tighter than the disc (1 + ρκ < 0 there): the offset's
    # swallowtail is cut away
    t = np.linspace(0.0, 2 * math.pi, 24, endpoint=False)
    r = 0.02 * (1.0 - 0.7 * np.cos(2 * t) ** 2 * (np.abs(np.sin(t)) > 0.5))
    pts = np.column_stack([0.04 * np.cos(t), r * np.sin(t)])
    contour = Contour.from_control_points(pts)
    rho = 0.006
    off = finger_offset(contour, rho)
    ref = shapely.Polygon(contour.dense_points).buffer(rho, quad_segs=64)
    assert off.signed_area == pytest.approx(shapely.Polygon(ref.exterior).area, rel=1e-4)


def test_bad_radius_is_refused() -> None:
    part = Path.polygon([[0, 0], [0.01, 0], [0, 0.01]])
    for rho in (-1e-3, math.nan, math.inf):
        with pytest.raises(ContourError, match="finger radius"):
            part.offset(rho)
    with pytest.raises(ContourError, match="100 times"):
        part.offset(10.0)
    assert part.offset(0.0) is part


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(st.floats(0.2, 1.0), min_size=5, max_size=14),
    st.floats(0.01, 0.4),
    st.integers(0, 2**31 - 1),
)
def test_random_polygon_offset_never_refuses_and_matches_the_buffer(
    radii: list[float], rho_rel: float, seed: int
) -> None:
    # a polygon star-shaped about the origin (simple: every angular gap below π) with deep
    # notches where a radius is small
    rng = np.random.default_rng(seed)
    k = len(radii)
    ang = np.sort(rng.uniform(0.0, 2 * math.pi, k))
    gaps = np.diff(np.concatenate([ang, [ang[0] + 2 * math.pi]]))
    if np.min(gaps) < 0.05 or np.max(gaps) > math.pi - 0.1:
        ang = np.linspace(0.0, 2 * math.pi, k, endpoint=False)
    v = 0.05 * np.column_stack([np.array(radii) * np.cos(ang), np.array(radii) * np.sin(ang)])
    part = Path.polygon(v)
    rho = rho_rel * 0.05
    off = part.offset(rho)
    ref = _buffer(part, rho)
    assert off.area == pytest.approx(ref.area, rel=1e-4)
    assert off.length == pytest.approx(ref.length, rel=1e-4)


GLYPH_U = (
    '<svg xmlns="http://www.w3.org/2000/svg" width="10mm" height="30mm" viewBox="0 0 10 30">'
    '<path d="M 0 0 L 4 0 L 4 22 C 4 24.5 6 24.5 6 22 L 6 0 L 10 0 L 10 30 L 0 30 Z"/></svg>'
)


def test_glyph_with_a_cubic_channel_narrower_than_the_disc() -> None:
    # a "U" glyph of lines and a cubic: its 2 mm channel is bridged by a 4 mm disc (the cubic's
    # offset is dropped whole: the exact bridge formula holds), entered by a 0.8 mm one
    from graspcore.formats import parse_contour

    contour = parse_contour(GLYPH_U.encode(), "u.svg")
    rho, w = 4 * MM, 2 * MM
    off = disc_offset(contour, rho)
    beta = math.asin(w / (2 * rho))
    assert off.contour.perimeter == pytest.approx(0.08 + 2 * math.pi * rho - w + 2 * rho * beta, rel=1e-12)
    assert int(np.count_nonzero(off.wedged)) == 1
    part = path_of(contour)
    _matches_buffer(part, path_of(off.contour), rho)
    small = finger_offset(contour, 0.8 * MM)
    _matches_buffer(part, path_of(small), 0.8 * MM)


@pytest.mark.parametrize("scale", [1.0 - 1e-12, 1.0, 1.0 + 1e-12])
def test_gap_exactly_two_rho_wide_is_bridged(scale: float) -> None:
    # the 6 mm notch and ρ = 3 mm: the mouth's arcs touch (a cusp); the offset is that of a
    # disc 1e-9 larger, recorded in rho
    part = _part("notched_plate.dxf")
    off = dilate(part, 3 * MM * scale)
    assert 3 * MM < off.rho < 3 * MM * (1 + 2e-9)
    length, area = _plate(6 * MM, off.rho)
    assert off.path.length == pytest.approx(length, rel=1e-9)
    assert off.path.area == pytest.approx(area, rel=1e-9)


def _cold_caches(monkeypatch: pytest.MonkeyPatch) -> None:
    """Empty the Hermite nodes' cache and the interned Béziers (which keep their leaves per ρ,
    path._offset_beziers): the next offset is built from scratch."""
    from collections import OrderedDict

    from graspcore import families
    from graspcore import path as path_mod

    monkeypatch.setattr(path_mod, "_BEZIER_OFFSETS", OrderedDict())
    monkeypatch.setattr(families, "_BEZIERS", OrderedDict())


def test_a_drag_reuses_the_offsets_of_the_unmoved_spans_bit_for_bit(monkeypatch: pytest.MonkeyPatch) -> None:
    """Moving one control point of a B-spline changes four spans: the offset built with the other
    spans' cached Hermite pieces (graspcore.path._BEZIER_OFFSETS) is the one built from scratch,
    bit for bit."""
    part = load_contour(CAD.parent / "ellipse.json")
    cp = np.array(part.control_points)
    finger_offset(part, 0.004)  # fills the cache with the unmoved spans' offsets
    cp[5] += [2e-4, -1e-4]
    moved = Contour.from_control_points(cp, part.degree)
    warm = np.array(finger_offset(moved, 0.004).pieces)
    _cold_caches(monkeypatch)
    cold = np.array(finger_offset(Contour.from_control_points(cp, part.degree), 0.004).pieces)
    np.testing.assert_array_equal(warm, cold)


def test_a_drag_that_changes_the_size_rebuilds_only_the_moved_spans(monkeypatch: pytest.MonkeyPatch) -> None:
    """The subdivision nodes are cached without the size (only the accuracy test reads it): a
    drag outwards, which grows the bounding box, builds the nodes of the four moved spans only,
    and the offset is still the one built from scratch, bit for bit."""
    from graspcore import path as path_mod
    from graspcore.families import path_of

    _cold_caches(monkeypatch)
    part = load_contour(CAD.parent / "ellipse.json")
    finger_offset(part, 0.004)
    before = set(path_mod._BEZIER_OFFSETS)
    cp = np.array(part.control_points)
    cp[0] *= 1.05  # outwards: a larger bounding box
    moved = Contour.from_control_points(cp, part.degree)
    assert moved.size != part.size
    warm = np.array(finger_offset(moved, 0.004).pieces)
    added = {key[0] for key in path_mod._BEZIER_OFFSETS if key not in before}
    old = {seg.control for seg in path_of(part).segments}
    changed = {seg.control for seg in path_of(moved).segments} - old
    assert len(changed) == 4 and added == changed  # the nodes of the four moved spans only
    _cold_caches(monkeypatch)
    cold = np.array(finger_offset(Contour.from_control_points(cp, part.degree), 0.004).pieces)
    np.testing.assert_array_equal(warm, cold)


def test_a_recorded_drag_offsets_as_from_scratch(monkeypatch: pytest.MonkeyPatch) -> None:
    """Control point 0 of the ellipse on a circle (benchmarks.offset --drag): every shape's
    offset, built with the caches its predecessors left (the Hermite nodes, each span's leaves),
    is the one built from scratch: pieces bit for bit, the same perimeter."""
    part = load_contour(CAD.parent / "ellipse.json")
    base = np.array(part.control_points)
    step = float(np.median(np.hypot(*(np.roll(base, -1, axis=0) - base).T)))
    shapes = []
    for k in range(6):
        pts = base.copy()
        pts[0] = base[0] * 1.05 + step * np.array([np.cos(k / 3), np.sin(k / 3)])
        shapes.append(pts)
    warm = [disc_offset(Contour.from_control_points(p, part.degree), 0.004) for p in shapes]
    for pts, got in zip(shapes, warm, strict=True):
        _cold_caches(monkeypatch)
        cold = disc_offset(Contour.from_control_points(pts, part.degree), 0.004)
        np.testing.assert_array_equal(np.array(got.contour.pieces), np.array(cold.contour.pieces))
        assert path_of(got.contour).length == path_of(cold.contour).length


def test_a_spans_leaves_are_the_walks_at_every_size() -> None:
    """The leaves a Bézier keeps per ρ (path._offset_beziers) are reused only for the sizes
    they hold for: at sizes over five decades, in an order that moves the threshold out of the
    kept interval and back, the leaves of one object are those of a fresh copy."""
    from graspcore import path as path_mod

    seg = Bezier(((0.0, 0.0), (0.03, 0.05), (0.06, -0.04), (0.09, 0.01)))
    for size in (0.1, 0.3, 0.01, 1.0, 0.1, 3.0, 0.03, 0.1, 10.0, 0.1):
        got = path_mod._offset_beziers([seg], 0.004, size)[0]
        fresh = path_mod._offset_beziers([Bezier(seg.control)], 0.004, size)[0]
        assert [s.control for s in got] == [s.control for s in fresh]
    lo, hi, _ = seg.__dict__["_offset_leaves"][0.004]
    assert lo <= 1e-8 < hi
    for k in range(20):  # a radius slider's sweep: the latest eight radii are kept
        path_mod._offset_beziers([seg], 0.001 * (k + 1), 0.1)
    assert list(seg.__dict__["_offset_leaves"]) == [0.001 * (k + 1) for k in range(12, 20)]


def _random_segments(rng: np.random.Generator, n: int) -> list[Line | Arc | Bezier]:
    """Lines, arcs (either sense) and Béziers of degree 2 to 5 in the unit square, some of
    them sharing ends (the joins the crossing search must not report)."""
    out: list[Line | Arc | Bezier] = []
    for k in range(n):
        kind = k % 3
        if kind == 0:
            out.append(Line(tuple(rng.uniform(-1, 1, 2)), tuple(rng.uniform(-1, 1, 2))))  # type: ignore[arg-type]
        elif kind == 1:
            sweep = float(rng.uniform(0.2, 3.0)) * (1 if k % 2 else -1)
            out.append(
                Arc(tuple(rng.uniform(-0.5, 0.5, 2)), float(rng.uniform(0.2, 1.0)), float(rng.uniform(-3, 3)), sweep)
            )  # type: ignore[arg-type]
        else:
            pts = rng.uniform(-1, 1, (int(rng.integers(3, 7)), 2))
            if out:
                pts[0] = out[-1].end  # a shared end
            out.append(Bezier(tuple((float(x), float(y)) for x, y in pts)))
    return out


def test_compiled_crossings_and_distances_are_the_python_ones() -> None:
    """graspcore._offset_c against the Python and numpy code it replaced: the crossings of
    every pair with a polynomial piece are the same floats (path._curve_crossings), and the
    decisions 'nearer than the limit' those of path._distance_to, on random segments."""
    from graspcore import _offset_c
    from graspcore import path as path_mod

    rng = np.random.default_rng(7)
    segs = _random_segments(rng, 45)
    tab = path_mod._segment_table(segs)
    pairs = np.array(
        [
            (i, j)
            for i in range(len(segs))
            for j in range(i + 1, len(segs))
            if isinstance(segs[i], Bezier) or isinstance(segs[j], Bezier)
        ],
        dtype=np.intp,
    )
    k, ta, tb = _offset_c.curve_crossings(tab, pairs, 2.0)
    got = sorted(zip(k.tolist(), ta.tolist(), tb.tolist(), strict=True))
    want = sorted(
        (p, u, v)
        for p, (i, j) in enumerate(pairs.tolist())
        for u, v in path_mod._curve_crossings(segs[i], segs[j], 2.0)
    )
    assert len(want) > 100 and got == want
    # distances: a closed path of lines, arcs and Béziers, points near and far
    part = Path.from_segments(
        [
            Line((0.0, 0.0), (1.0, 0.0)),
            Arc((1.0, 0.5), 0.5, -math.pi / 2, math.pi),
            Bezier(((1.0, 1.0), (0.7, 1.6), (0.3, 0.4), (0.0, 1.0))),
            Line((0.0, 1.0), (0.0, 0.0)),
        ]
    )
    q = rng.uniform(-0.5, 2.0, (4000, 2))
    dist = path_mod._distance_to(part, q)
    for limit in (np.full(q.shape[0], 0.1), rng.uniform(0.0, 0.6, q.shape[0])):
        near = path_mod._nearer_than(part, q, limit, part.size)
        np.testing.assert_array_equal(near, dist < limit)
        assert 0.1 < near.mean() < 0.9


def test_primed_bezier_properties_are_the_lazy_ones() -> None:
    """path._prime_beziers fills the properties from_segments reads, a degree at a time, with
    the floats the properties compute one piece at a time (a degenerate end handle left to
    the tangent's fallback)."""
    import copy

    from graspcore import path as path_mod

    rng = np.random.default_rng(3)
    beziers = [
        Bezier(tuple((float(x), float(y)) for x, y in rng.normal(size=(int(q), 2)) * 10 ** rng.uniform(-3, 1)))
        for q in rng.integers(2, 7, 400)
    ]
    beziers.append(Bezier(((0.0, 0.0), (0.0, 0.0), (1.0, 1.0), (2.0, 0.0))))
    lazy = [copy.deepcopy(b) for b in beziers]
    path_mod._prime_beziers(beziers)
    assert "_end_tangents" not in beziers[-1].__dict__
    for primed, ref in zip(beziers, lazy, strict=True):
        for name in ("power", "_dpower", "length", "_end_tangents", "_area_term"):
            np.testing.assert_array_equal(np.asarray(getattr(primed, name)), np.asarray(getattr(ref, name)))


def test_box_sweep_finds_the_pairs_of_the_full_table() -> None:
    """_offset_c.overlapping_pairs (the crossing search's sweep) against the n² comparisons."""
    from graspcore import _offset_c

    rng = np.random.default_rng(5)
    lo = rng.uniform(0, 1, (300, 2))
    hi = lo + rng.uniform(0, 0.1, (300, 2))
    hi[::7] = lo[::7]  # points: boxes of no extent
    overlap = np.all(lo[:, None, :] <= hi[None, :, :], axis=2) & np.all(lo[None, :, :] <= hi[:, None, :], axis=2)
    want = np.column_stack(np.nonzero(np.triu(overlap, 1)))
    got = _offset_c.overlapping_pairs(lo, hi)
    assert want.shape[0] > 300
    np.testing.assert_array_equal(got, want)


def test_the_offset_loops_path_is_the_validated_one() -> None:
    """dilate builds its outline with Path._from_offset, which checks only what the loop
    search cannot guarantee: the same segments as Path.from_segments; a gap or a cusp is refused."""
    ellipse = path_of(load_contour(CAD.parent / "ellipse.json"))
    for part, rho in ((_part("notched_plate.dxf"), 4 * MM), (_part("keyhole.dxf"), 2 * MM), (ellipse, 4 * MM)):
        segs = list(dilate(part, rho).path.segments)
        assert Path._from_offset(segs, 1e-7).segments == Path.from_segments(segs, join_tol=1e-7).segments
    with pytest.raises(ContourError, match="not closed"):
        Path._from_offset([Line((0, 0), (1, 0)), Line((1, 0), (0, 1)), Line((0, 1), (0, 0.1))], 1e-7)
    with pytest.raises(ContourError, match="cusp"):
        Path._from_offset([Line((0, 0), (1, 0)), Line((1, 0), (0, 0))], 1e-7)


def test_tables_built_a_kind_at_a_time_are_the_per_segment_ones() -> None:
    """The segment table, boxes, midpoints, piece rows and polyline of mixed segments, a kind
    (and a degree) at a time: the per-segment values bit for bit."""
    from graspcore import path as path_mod

    segs = _random_segments(np.random.default_rng(3), 60)
    table = path_mod._segment_table(segs)
    for k, s in enumerate(segs):
        if isinstance(s, Bezier):
            q = s.power.shape[0]
            assert table[k, 0] == 2.0 and table[k, 1] == q
            np.testing.assert_array_equal(table[k, 2 : 2 + q], s.power[:, 0])
            np.testing.assert_array_equal(table[k, 8 : 8 + q], s.power[:, 1])
    np.testing.assert_array_equal(path_mod._boxes(segs, table), np.array([path_mod._bbox(s) for s in segs]))
    np.testing.assert_array_equal(path_mod._midpoints(segs), np.vstack([s.point(0.5) for s in segs]))
    np.testing.assert_array_equal(Path(segments=tuple(segs)).pieces(), np.vstack([s.piece() for s in segs]))
    np.testing.assert_array_equal(Path(segments=tuple(segs)).polyline(), np.vstack([s.sample(256) for s in segs]))
    corners = Path(segments=tuple(segs)).corners  # the tangents' turns, arrays at once
    for c in corners:
        t_in, t_out = path_mod._end_tangent(segs[c.index - 1], 1.0), path_mod._end_tangent(segs[c.index], 0.0)
        turn = math.atan2(t_in[0] * t_out[1] - t_in[1] * t_out[0], t_in[0] * t_out[0] + t_in[1] * t_out[1])
        assert c.turn == turn
        np.testing.assert_array_equal(c.normal_in, path_mod._normal(t_in))
        np.testing.assert_array_equal(c.normal_out, path_mod._normal(t_out))
    assert len(corners) == 60  # random segments meet at corners only


def test_compiled_hermite_offsets_are_the_numpy_ones() -> None:
    """graspcore._offset_c.hermite_frames/hermite_pieces (path._hermite_arrays) against the
    array passes they replaced: control points, power bases and errors bit for bit, on random
    nodes of polynomials of degree 1 to 5."""
    from graspcore import path as path_mod

    rng = np.random.default_rng(5)
    for deg in range(1, 6):
        for _ in range(4):
            k = int(rng.integers(1, 30))
            power = rng.normal(size=(k, deg + 1, 2)) * rng.uniform(0.01, 1.0)
            t0 = rng.uniform(0.0, 0.9, k)
            t1 = t0 + rng.uniform(1e-4, 0.1, k)
            rho = float(rng.uniform(1e-3, 0.1))
            got = path_mod._hermite_arrays(power, t0, t1, rho)
            want = path_mod._hermite_arrays_numpy(power, t0, t1, rho)
            for a, b in zip(got, want, strict=True):
                np.testing.assert_array_equal(a, b)


def test_a_kept_closed_piece_is_reused_only_for_the_same_end() -> None:
    """path._close_gaps keeps a Bézier's copy ending on its successor's start; it is reused for
    the same end, bit for bit (a zero of the other sign is another end), and rebuilt otherwise."""
    from graspcore import path as path_mod

    a = Bezier(((1.0, 0.0), (1.0, 0.5), (0.5, 1.0), (1e-17, 1.0)))
    b = Bezier(((0.0, 1.0), (0.0, 0.0), (1.0, 0.0)))
    first = path_mod._close_gaps([a, b])[0]
    assert path_mod._close_gaps([a, b])[0] is first and first.control[-1] == (0.0, 1.0)
    other = path_mod._close_gaps([a, Bezier(((-0.0, 1.0), (0.0, 0.0), (1.0, 0.0)))])[0]
    assert other is not first and math.copysign(1.0, other.control[-1][0]) == -1.0


def _dragged(name: str, step: float) -> Contour:
    """``samples/<name>.json`` with control point 0 moved as benchmarks/latency.py's drag moves
    it: on a circle of one control-polygon edge about a point 5 % out from the centroid, at
    angle 2π step/40."""
    part = load_contour(CAD.parent / f"{name}.json")
    base = np.array(part.control_points)
    centre = base.mean(axis=0)
    radius = float(np.median(np.hypot(*(np.roll(base, -1, axis=0) - base).T)))
    ang = 2 * np.pi * step / 40.0
    pts = base.copy()
    pts[0] = base[0] + (base[0] - centre) * 0.05 + radius * np.array([np.cos(ang), np.sin(ang)])
    return Contour.from_control_points(pts, part.degree)


@pytest.mark.parametrize(("name", "step"), [("ellipse", 11.74), ("ellipse", 4.1), ("kidney", 33.3)])
def test_a_swallowtail_shallower_than_the_hermite_tolerance_is_trimmed(name: str, step: float) -> None:
    """Issue #22: the ellipse dragged to step 11.74 bends at the moved control point with
    κ = -253 /m against 1/ρ = 250 /m at ρ = 4 mm; the offset's swallowtail there is ~2e-8 of the
    size deep, inside the Hermite pieces' 3e-7 test, and was left in (the offset crossed itself).
    At step 4.1 κ dips below -1/ρ inside one span: the swallowtail is a loop of one Hermite cubic,
    which the crossing search (of distinct pieces) did not see. The kidney at step 33.3 has both,
    and the loop's piece between the two crossings dangles (the loop search must close the
    chain that began on it where it comes back). Now: simple, every sampled point
    at ρ from the part to the Hermite tolerance (1e-7 of the size), and the area of shapely's
    buffer."""
    from graspcore.path import _distance_to

    contour = _dragged(name, step)
    part = path_of(contour)
    rho = 0.004
    assert shapely.is_simple(shapely.LinearRing(np.asarray(contour.dense_points)))  # a valid part
    off = dilate(part, rho)
    assert off.rho == rho
    assert shapely.is_simple(shapely.LinearRing(off.path.polyline()))
    pts = np.vstack([s.point(np.linspace(0.0, 1.0, 65)) for s in off.path.segments])
    dist = _distance_to(part, pts)
    assert np.max(np.abs(dist - rho)) <= 1e-7 * part.size
    assert off.path.area == pytest.approx(_buffer(part, rho).area, rel=1e-6)
    # the analysis' contour of it (which refused it: "contour crosses itself near (0.0641, 0.00192)")
    assert disc_offset(contour, rho).contour.n_pieces == len(off.path.segments)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ellipse", "kidney", "star"])
def test_the_latency_drag_shapes_offset_at_every_radius(name: str) -> None:
    """Every fourth of the benchmark's 40 drag shapes of a sample at ρ = 1, 2, 4, 6 mm (all 40
    took ~55 s; the shapes that were refused are tested above): none refused, and each offset's
    area is shapely's buffer's."""
    for step in range(0, 40, 4):
        contour = _dragged(name, step)
        part = path_of(contour)
        for rho in (1 * MM, 2 * MM, 4 * MM, 6 * MM):
            disc_offset(contour, rho)  # not refused: its contour is simple
            area = dilate(part, rho).path.area
            assert area == pytest.approx(_buffer(part, rho).area, rel=1e-6), (step, rho)


def test_a_hermite_cubics_own_loop_is_found() -> None:
    """path._self_crossings: the loop b(s) = b(t) of a looped cubic, none for an S-curve."""
    from graspcore.path import _Candidate, _self_crossings

    looped = Bezier(((0.0, 0.0), (2.0, 1.0), (-1.0, 1.0), (1.0, 0.0)))
    s_curve = Bezier(((0.0, 0.0), (1.0, 1.0), (2.0, -1.0), (3.0, 0.0)))
    got = _self_crossings([_Candidate(s_curve, 0, False, True), _Candidate(looped, 1, False, True)])
    assert len(got) == 1 and got[0][0] == 1
    _, s, t = got[0]
    assert 0.0 < s < t < 1.0
    a, b = looped.point(np.array([s, t]))
    assert math.hypot(*(a - b)) <= 1e-14
    assert _self_crossings([_Candidate(looped, 1, False, False)]) == []  # exact candidates: none
