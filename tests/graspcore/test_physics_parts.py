"""Physics on every kind of part: exact mass properties of lines, arcs and B-splines, and trials
on the CAD catalogue (samples/cad)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import shapely

from graspcore.contour import Contour
from graspcore.errors import ContourError
from graspcore.formats import load_contour
from graspcore.physics import contour_moments, polygon_moments
from graspcore.physics.mass import AreaMoments, pieces_moments
from graspcore.pieces import arc_piece, line_piece

pytest.importorskip("mujoco")
CAD = "samples/cad"


def _dense_moments(c: Contour, n: int = 400_000) -> AreaMoments:
    """Shapely's polygon of a very dense sampling (area, centroid) and the polygon forms."""
    return polygon_moments(c.point(np.arange(n) / n))


def _assert_close(m: AreaMoments, ref: AreaMoments, size: float, rtol: float) -> None:
    """Each moment within ``rtol`` of its natural scale (A, A·size, A·size²)."""
    assert m.area == pytest.approx(ref.area, rel=rtol)
    np.testing.assert_allclose(m.first, ref.first, rtol=0, atol=rtol * ref.area * size)
    np.testing.assert_allclose(m.second, ref.second, rtol=0, atol=rtol * ref.area * size * size)


def test_hex_nut_area_is_the_hexagon_across_flats() -> None:
    c = load_contour(f"{CAD}/hex_nut.dxf")  # the bore is a hole the reader ignores
    m = contour_moments(c)
    flats = 0.019
    assert m.area == pytest.approx(math.sqrt(3) / 2 * flats**2, rel=1e-13)
    # a regular hexagon: polar moment 5√3/144 · (2a)⁴ ... with a the side, a = flats/√3
    a = flats / math.sqrt(3)
    cx, cy = m.centroid
    central = m.second[:2] - m.area * np.array([cx * cx, cy * cy])
    assert central.sum() == pytest.approx(5 * math.sqrt(3) / 8 * a**4, rel=1e-12)
    assert central[0] == pytest.approx(central[1], rel=1e-12)  # isotropic
    poly = shapely.Polygon(c.point(np.arange(6) / 6))
    np.testing.assert_allclose(m.centroid, [poly.centroid.x, poly.centroid.y], atol=1e-15)


def test_circle_and_slot_in_closed_form() -> None:
    r, length = 0.008, 0.04
    # the slot (stadium): π r² + 2 r L, centred
    slot = load_contour(f"{CAD}/slot.dxf")
    m = contour_moments(slot)
    assert m.area == pytest.approx(math.pi * r * r + 2 * r * length, rel=1e-13)
    circle = load_contour(f"{CAD}/circle.dxf")
    mc = contour_moments(circle)
    assert mc.area == pytest.approx(math.pi * 0.01**2, rel=1e-13)
    cx, cy = mc.centroid
    # ∫x² dA about the centre of a disc: π r⁴ / 4
    assert mc.second[0] - mc.area * cx * cx == pytest.approx(math.pi * 0.01**4 / 4, rel=1e-12)
    assert mc.second[2] - mc.area * cx * cy == pytest.approx(0.0, abs=1e-13 * 0.01**4)


def test_an_off_centre_quarter_disc_in_closed_form() -> None:
    """A quarter disc of radius R at (x0, y0): two lines and one arc of 90°."""
    rad, x0, y0 = 0.02, 0.013, -0.007
    tab = np.array(
        [
            line_piece((x0, y0), (x0 + rad, y0)),
            arc_piece((x0, y0), rad, 0.0, math.pi / 2),
            line_piece((x0, y0 + rad), (x0, y0)),
        ]
    )
    m = pieces_moments(Contour.from_pieces(tab).pieces)
    area = math.pi * rad * rad / 4
    xbar = 4 * rad / (3 * math.pi)
    assert m.area == pytest.approx(area, rel=1e-14)
    np.testing.assert_allclose(m.centroid, [x0 + xbar, y0 + xbar], rtol=1e-13)
    # about the corner: ∫x² dA = ∫y² dA = π R⁴ / 16, ∫xy dA = R⁴ / 8; then shift to the origin
    ixx = math.pi * rad**4 / 16 + 2 * x0 * xbar * area + x0 * x0 * area
    iyy = math.pi * rad**4 / 16 + 2 * y0 * xbar * area + y0 * y0 * area
    ixy = rad**4 / 8 + (x0 * xbar + y0 * xbar) * area + x0 * y0 * area
    np.testing.assert_allclose(m.second, [ixx, iyy, ixy], rtol=1e-12)


@pytest.mark.parametrize("name", ["l_bracket.dxf", "gear20.dxf", "keyhole.dxf", "rounded_rect.svg", "noisy_rect.csv"])
def test_parts_against_a_dense_polygon(name: str) -> None:
    c = load_contour(f"{CAD}/{name}")
    m = contour_moments(c)
    ref = _dense_moments(c)
    _assert_close(m, ref, c.size, 1e-6)
    poly = shapely.Polygon(c.point(np.arange(100_000) / 100_000))
    assert m.area == pytest.approx(poly.area, rel=1e-6)
    np.testing.assert_allclose(m.centroid, [poly.centroid.x, poly.centroid.y], atol=1e-6 * c.size)


def _old_bspline_moments(c: Contour) -> AreaMoments:
    """The former B-spline path: 16-point Gauss–Legendre per control-point segment."""
    n = c.n_control
    x, w = np.polynomial.legendre.leggauss(16)
    t, w = 0.5 * (x + 1.0), 0.5 * w
    u = (np.arange(n)[:, None] + t[None, :]).ravel() / n
    r, r1 = c.derivatives(u, order=1)
    ww = np.tile(w, n) / n
    x, y = r[:, 0], r[:, 1]
    dx, dy = r1[:, 0] * ww, r1[:, 1] * ww
    return AreaMoments(
        area=0.5 * float(np.sum(x * dy - y * dx)),
        first=np.array([0.5 * np.sum(x * x * dy), -0.5 * np.sum(y * y * dx)]),
        second=np.array([np.sum(x**3 * dy) / 3.0, -np.sum(y**3 * dx) / 3.0, 0.5 * np.sum(x * x * y * dy)]),
    )


@pytest.mark.parametrize("name", ["star.json", "kidney.json", "ellipse.json"])
def test_bsplines_unchanged(name: str) -> None:
    c = load_contour(f"samples/{name}")
    _assert_close(contour_moments(c), _old_bspline_moments(c), c.size, 1e-13)


def test_degree_seven_bspline_against_dense_polygon() -> None:
    t = np.arange(24) * 2 * np.pi / 24
    c = Contour.from_control_points(np.c_[0.03 * np.cos(t), 0.02 * np.sin(t) + 0.004 * np.cos(3 * t)], degree=7)
    _assert_close(contour_moments(c), _dense_moments(c), c.size, 1e-9)
    _assert_close(contour_moments(c), _old_bspline_moments(c), c.size, 1e-13)


def test_a_clockwise_table_is_refused() -> None:
    tab = np.array([line_piece((0, 0), (0, 1)), line_piece((0, 1), (1, 0)), line_piece((1, 0), (0, 0))])
    with pytest.raises(ContourError, match="positive area"):
        pieces_moments(tab)


# ---------------------------------------------------------------------- decomposition and trials
@pytest.mark.parametrize(
    "name", ["hex_nut.dxf", "gear20.dxf", "l_bracket.dxf", "keyhole.dxf", "notched_plate.dxf", "circle.dxf"]
)
def test_lines_and_arcs_decompose_into_convex_pieces_with_every_corner(name: str) -> None:
    from graspcore.physics import decompose
    from graspcore.physics.decompose import DEFAULT_TOL

    c = load_contour(f"{CAD}/{name}")
    d = decompose(c)
    polys = [shapely.Polygon(p) for p in d.piece_points()]
    outline = shapely.Polygon(d.vertices)
    assert outline.is_valid
    for p in polys:
        assert p.area > 0 and p.area == pytest.approx(p.convex_hull.area, rel=1e-12)
    assert sum(p.area for p in polys) == pytest.approx(outline.area, rel=1e-12)
    assert shapely.union_all(polys).symmetric_difference(outline).area <= 1e-12 * outline.area
    # every corner of the part is a polyline vertex (a chord across it would cut it off)
    if len(c.corners):
        gap = np.hypot(*(c.corners.point[:, None, :] - d.vertices[None, :, :]).transpose(2, 0, 1)).min(axis=1)
        assert gap.max() <= 1e-12 * c.size
    # and the polyline stays within its tolerance of the curve (a dense sampling of it)
    dense = shapely.LinearRing(c.point(np.arange(200_000) / 200_000))
    assert shapely.hausdorff_distance(dense, outline.exterior) <= 1.05 * DEFAULT_TOL


def test_convex_parts_are_one_piece_and_non_convex_ones_few() -> None:
    from graspcore.physics import decompose

    count = {n: len(decompose(load_contour(f"{CAD}/{n}")).pieces) for n in ("hex_nut.dxf", "notched_plate.dxf")}
    assert count["hex_nut.dxf"] == 1
    assert 3 <= count["notched_plate.dxf"] <= 4  # a U: three convex pieces at best


def _hex_face_centres() -> tuple[float, float]:
    c = load_contour(f"{CAD}/hex_nut.dxf")
    side = c.perimeter / 6
    return 0.5 * side, 3.5 * side  # opposite faces' midpoints


def test_cli_simulate_holds_the_hex_nut_across_its_flats(tmp_path: Path) -> None:
    from graspcore.cli import main

    s1, s2 = _hex_face_centres()
    out = tmp_path / "hex.json"
    assert main(["simulate", f"{CAD}/hex_nut.dxf", "--grasp", str(s1), str(s2), "--mu", "0.3", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["held"] is True and doc["outcome"] == "held" and doc["S"] == pytest.approx(0.0, abs=1e-9)
    # ρ h A: 1000 kg/m³ × 20 mm × (√3/2) 19² mm²
    assert doc["mass_kg"] == pytest.approx(1000 * 0.02 * math.sqrt(3) / 2 * 0.019**2, rel=1e-12)
    assert doc["rise_mm"] > 45.0 and max(doc["slip_mm"]) < 0.5


def test_gear_tip_to_tip_holds_and_an_s_far_above_mu_does_not() -> None:
    from graspcore.grasp import evaluate_grasp
    from graspcore.gripper import GripperModel
    from graspcore.physics import build_model, run_trial

    c = load_contour(f"{CAD}/gear20.dxf")
    tab = c.pieces
    m = c.n_pieces
    tips = np.flatnonzero((tab[:, 0] == 1) & np.isclose(tab[:, 3], 0.030))
    mid = tab[tips, 4] + 0.5 * tab[tips, 5]
    a = int(tips[0])
    b = int(tips[np.argmin(np.abs(np.angle(np.exp(1j * (mid - mid[0] - np.pi)))))])
    g = evaluate_grasp(c, (a + 0.5) / m, (b + 0.5) / m)
    assert g.friction == pytest.approx(0.0, abs=1e-9)
    gm = build_model(c, GripperModel(finger="thin", radius=0.002))
    assert gm.mass.mass == pytest.approx(1000 * 0.02 * contour_moments(c).area, rel=1e-12)
    assert run_trial(gm, g, 0.3).held
    # a grasp on the flanks, far off antipodal: S well above μ = 0.1 slips or drops
    g2 = evaluate_grasp(c, (a + 1.5) / m, (b + 0.5) / m)
    assert g2.friction > 0.3
    assert not run_trial(gm, g2, 0.1).held


def test_a_diverged_simulation_raises_instead_of_dropping(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from graspcore.grasp import evaluate_grasp
    from graspcore.physics import SimulationError, build_model, run_trial

    c = load_contour(f"{CAD}/hex_nut.dxf")
    gm = build_model(c)
    monkeypatch.chdir(tmp_path)  # MuJoCo writes its warnings to MUJOCO_LOG.TXT in the cwd
    with pytest.raises(SimulationError, match="diverged"):
        run_trial(gm, evaluate_grasp(c, 1 / 12, 7 / 12), 0.3, force=1e30)


def test_a_failed_simulation_fills_the_rows_error_not_sim_held() -> None:
    from graspcore.batch.rows import part_rows
    from graspcore.batch.spec import load_spec
    from graspcore.physics import SimulationError

    def broken(*_: object) -> bool:
        raise SimulationError("the simulation diverged (NaN, infinite or huge values in QACC)")

    d = (load_spec("samples/grippers/thin_4mm.json"),)
    (row,) = part_rows("ellipse", "samples/ellipse.json", d, "s", 128, simulate=broken)
    assert row["sim_held"] is None
    assert row["error"] == "simulation failed: the simulation diverged (NaN, infinite or huge values in QACC)"
    assert row["n_reachable"] >= 1  # the analysis itself stands


def test_a_design_that_reaches_nothing_simulates_nothing() -> None:
    """No reachable seed: nothing is simulated, so sim_held is empty (not False) and the reason
    says what the design lacks."""
    from dataclasses import replace

    from graspcore.batch.rows import part_rows
    from graspcore.batch.spec import load_spec

    calls: list[object] = []

    def simulate(*args: object) -> bool:
        calls.append(args)
        return True

    spec = load_spec("samples/grippers/thin_4mm.json")
    # opens 5 mm, closing 2 mm per finger: the ellipse needs more
    narrow = replace(spec, gripper=replace(spec.gripper, max_opening=0.005, stroke=0.002))
    (row,) = part_rows("ellipse", "samples/ellipse.json", (narrow,), "s", 128, simulate=simulate)
    assert row["n_reachable"] == 0 and row["best_reachable_reason"]
    assert row["sim_held"] is None and not calls
