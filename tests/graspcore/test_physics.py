"""Physics check (graspcore.physics): mass properties, decomposition, model reuse, trial outcomes."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from scipy.optimize import brentq

from graspcore.contour import Contour
from graspcore.formats import load_contour
from graspcore.grasp import Grasp, evaluate_grasp
from graspcore.gripper import GripperModel, plates
from graspcore.physics import (
    GraspModel,
    PhysicsParams,
    build_model,
    contour_moments,
    decompose,
    least_holding_force,
    mass_properties,
    outline_polyline,
    polygon_moments,
    run_trial,
)
from graspcore.physics.mass import slab_mass_properties
from graspcore.physics.trial import TrialPlan

pytest.importorskip("mujoco")
SAMPLES = "samples"


@pytest.fixture(scope="module")
def ellipse() -> Contour:
    return load_contour(f"{SAMPLES}/ellipse.json")


@pytest.fixture(scope="module")
def kidney() -> Contour:
    return load_contour(f"{SAMPLES}/kidney.json")


@pytest.fixture(scope="module")
def model(ellipse: Contour) -> GraspModel:
    return build_model(ellipse)


def _u_support(c: Contour, e: tuple[float, float]) -> float:
    _, u = c.support(np.array([e], dtype=np.float64))
    return float(u[0])


@pytest.fixture(scope="module")
def minor_axis(ellipse: Contour) -> Grasp:
    """The ellipse's minor-axis grasp (type 1, S = 0)."""
    return evaluate_grasp(ellipse, _u_support(ellipse, (0.0, 1.0)), _u_support(ellipse, (0.0, -1.0)))


@pytest.fixture(scope="module")
def half_grasp(ellipse: Contour) -> Grasp:
    """Finger 1 at the top of the ellipse, finger 2 moved round from the bottom until S = 0.5."""
    u1, u0 = _u_support(ellipse, (0.0, 1.0)), _u_support(ellipse, (0.0, -1.0))
    d = float(brentq(lambda x: evaluate_grasp(ellipse, u1, u0 + x).friction - 0.5, 0.0, 0.2, xtol=1e-14))  # type: ignore[arg-type]
    g = evaluate_grasp(ellipse, u1, u0 + d)
    assert g.friction == pytest.approx(0.5, abs=1e-9)
    return g


# ---------------------------------------------------------------------- mass properties
def test_rectangle_moments_are_exact() -> None:
    a, b, x0, y0 = 0.03, 0.02, 0.01, -0.005
    rect = np.array([[x0, y0], [x0 + a, y0], [x0 + a, y0 + b], [x0, y0 + b]])
    m = polygon_moments(rect)
    assert m.area == pytest.approx(a * b, rel=1e-14)
    np.testing.assert_allclose(m.centroid, [x0 + a / 2, y0 + b / 2], rtol=1e-13)
    ix = b * ((x0 + a) ** 3 - x0**3) / 3
    iy = a * ((y0 + b) ** 3 - y0**3) / 3
    ixy = ((x0 + a) ** 2 - x0**2) * ((y0 + b) ** 2 - y0**2) / 4
    np.testing.assert_allclose(m.second, [ix, iy, ixy], rtol=1e-12)
    h, rho = 0.02, 800.0
    mp = slab_mass_properties(m, h, rho)
    mass = rho * a * b * h
    assert mp.mass == pytest.approx(mass, rel=1e-13)
    # a box about its centre: m (b² + h²) / 12 etc.
    np.testing.assert_allclose(
        np.diag(mp.inertia), [mass * (b * b + h * h) / 12, mass * (a * a + h * h) / 12, mass * (a * a + b * b) / 12],
        rtol=1e-10,
    )  # fmt: skip
    assert abs(mp.inertia[0, 1]) < 1e-12 * mp.inertia[0, 0]


@pytest.mark.parametrize("n", [4096, 16384])
def test_ellipse_polygon_converges_to_the_analytic_moments(n: int) -> None:
    a, b = 0.05, 0.02
    t = 2 * np.pi * np.arange(n) / n
    m = polygon_moments(np.c_[a * np.cos(t), b * np.sin(t)])
    # the inscribed polygon's error is O(1/n²): 2π²/(3 n²) relative for the area
    tol = 4 * (2 * np.pi) ** 2 / n**2
    assert m.area == pytest.approx(np.pi * a * b, rel=tol)
    np.testing.assert_allclose(m.second[:2], [np.pi * a**3 * b / 4, np.pi * a * b**3 / 4], rtol=2 * tol)
    assert abs(m.second[2]) < 1e-15 and np.all(np.abs(m.first) < 1e-15)


def test_spline_moments_are_the_limit_of_fine_polygons(ellipse: Contour, kidney: Contour) -> None:
    for c in (ellipse, kidney):
        exact = contour_moments(c)
        assert exact.area == pytest.approx(c.signed_area, rel=1e-13)
        u = np.arange(200_000) / 200_000
        fine = polygon_moments(c.point(u))
        scale = c.size
        assert exact.area == pytest.approx(fine.area, rel=1e-8)
        np.testing.assert_allclose(exact.first, fine.first, atol=1e-8 * scale**3)
        np.testing.assert_allclose(exact.second, fine.second, atol=1e-8 * scale**4)


def test_mass_properties_move_with_the_contour(kidney: Contour) -> None:
    mp = mass_properties(kidney, 0.02, 1000.0)
    moved = mass_properties(kidney.transformed(rotation=0.0, translation=(0.3, -0.2)), 0.02, 1000.0)
    assert moved.mass == pytest.approx(mp.mass, rel=1e-12)
    np.testing.assert_allclose(moved.com - mp.com, [0.3, -0.2, 0.0], atol=1e-12)
    np.testing.assert_allclose(moved.inertia, mp.inertia, atol=1e-9 * mp.inertia[2, 2])
    turned = mass_properties(kidney.transformed(rotation=0.7), 0.02, 1000.0)
    r = np.array([[math.cos(0.7), -math.sin(0.7), 0], [math.sin(0.7), math.cos(0.7), 0], [0, 0, 1]])
    np.testing.assert_allclose(turned.inertia, r @ mp.inertia @ r.T, atol=1e-9 * mp.inertia[2, 2])


# ---------------------------------------------------------------------- decomposition
def _convex_ccw(p: np.ndarray) -> bool:
    a, b, c = p, np.roll(p, -1, axis=0), np.roll(p, -2, axis=0)
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - b[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - b[:, 0])
    return bool(np.all(cross >= -1e-12 * np.ptp(p) ** 2))


@pytest.mark.parametrize("name", ["kidney", "star", "plug", "ellipse"])
def test_pieces_are_convex_and_tile_the_outline(name: str) -> None:
    c = load_contour(f"{SAMPLES}/{name}.json")
    dec = decompose(c)
    outline = shapely.Polygon(dec.vertices)
    pieces = [shapely.Polygon(p) for p in dec.piece_points()]
    assert all(_convex_ccw(p) for p in dec.piece_points())
    total = sum(p.area for p in pieces)
    assert total == pytest.approx(outline.area, rel=1e-12)
    # no overlaps (the areas add up) and no holes (the union is the outline)
    assert shapely.union_all(pieces).symmetric_difference(outline).area < 1e-9 * outline.area
    hull = dec.vertices[list(dec.hull)]
    assert shapely.Polygon(hull).area == pytest.approx(outline.convex_hull.area, rel=1e-12)
    if name == "ellipse":
        assert len(dec.pieces) == 1
    else:
        assert 5 <= len(dec.pieces) <= 60


def test_kidney_pieces_count_tens(kidney: Contour) -> None:
    assert 8 <= len(decompose(kidney).pieces) <= 40


def test_polyline_stays_within_its_tolerance(kidney: Contour) -> None:
    tol = 2e-5
    poly = outline_polyline(kidney, tol)
    ring = shapely.LinearRing(poly)
    dense = kidney.point(np.arange(20_000) / 20_000)
    dist = shapely.distance(ring, shapely.points(dense))
    assert float(np.max(dist)) <= 1.1 * tol
    assert poly.shape[0] < 400


# ---------------------------------------------------------------------- model and trials
def test_model_has_the_exact_mass_and_the_object_starts_in_the_contour_frame(model: GraspModel) -> None:
    m = model.model
    b = model.body_object
    assert m.body_mass[b] == pytest.approx(model.mass.mass, rel=1e-9)
    np.testing.assert_allclose(m.body_ipos[b], model.mass.com, atol=1e-12)
    assert model.mass.mass == pytest.approx(1000.0 * 0.02 * model.contour.signed_area, rel=1e-12)
    for f in model.body_fingers:
        assert m.body_mass[f] == pytest.approx(0.03)


def test_s0_grasp_holds_at_mu_03(model: GraspModel, minor_axis: Grasp) -> None:
    assert minor_axis.friction < 1e-9
    r = run_trial(model, minor_axis, 0.3)
    assert r.outcome == "held" and r.predicted_hold
    assert r.rise >= 0.9 * 0.05 and math.degrees(r.rotation) < 1.0
    assert np.all(r.slip < 0.1e-3)
    assert r.penetration < 0.3e-3
    np.testing.assert_allclose(r.pose[0], [0, 0, 0, 1, 0, 0, 0], atol=1e-12)
    assert r.t[-1] == pytest.approx(TrialPlan().duration)


def test_s05_grasp_slips_at_mu_02_and_holds_at_mu_08(model: GraspModel, half_grasp: Grasp) -> None:
    low = run_trial(model, half_grasp, 0.2)
    assert not low.held and not low.predicted_hold
    assert low.outcome in ("slipped", "dropped")
    assert float(np.max(low.slip)) > 0.5e-3 or math.degrees(low.rotation) > 5.0
    high = run_trial(model, half_grasp, 0.8)
    assert high.held and high.predicted_hold
    assert np.all(high.slip < 0.5e-3)


def test_reusing_the_model_equals_rebuilding(ellipse: Contour, model: GraspModel, half_grasp: Grasp) -> None:
    u = [(0.02, 0.55), (0.1, 0.62), (0.3, 0.79)]
    grasps = [evaluate_grasp(ellipse, a, b) for a, b in u] + [half_grasp]
    mus = [0.3, 0.5, 0.8, 0.2]
    for g, mu in zip(grasps, mus, strict=True):
        reused = run_trial(model, g, mu)
        fresh = GraspModel(ellipse, xml=model.placed_xml(g, mu))
        rebuilt = run_trial(fresh, g, mu)
        assert reused.outcome == rebuilt.outcome
        np.testing.assert_allclose(reused.pose[-1], rebuilt.pose[-1], atol=1e-9)


def test_plates_hold_the_minor_axis(ellipse: Contour, minor_axis: Grasp) -> None:
    gm = build_model(ellipse, plates(width=0.03))
    r = run_trial(gm, minor_axis, 0.3)
    assert r.held


def test_least_holding_force_matches_the_weight(model: GraspModel, minor_axis: Grasp) -> None:
    mu = 0.3
    plan = TrialPlan()
    f = least_holding_force(model, minor_axis, mu, rel_tol=0.1)
    # lifting needs 2 μ F > m (g + a), a the lift's peak acceleration (minimum jerk: 5.77 h / T²)
    need = model.mass.mass * (9.81 + 5.7735 * plan.lift / plan.lift_time**2) / (2 * mu)
    assert need <= f <= 1.6 * need


def test_least_force_needs_far_more_for_an_s05_grasp(model: GraspModel, minor_axis: Grasp, half_grasp: Grasp) -> None:
    # at μ = 0.8 the minor axis needs only m (g + a) / 2μ ≈ 1.1 N; the S = 0.5 grasp's chord passes
    # 18 mm from the centre of mass and its contacts spend most of their friction in the plane
    easy = least_holding_force(model, minor_axis, 0.8, rel_tol=0.05)
    hard = least_holding_force(model, half_grasp, 0.8, rel_tol=0.05)
    need = model.mass.mass * (9.81 + 5.7735 * 0.05 / 0.16) / (2 * 0.8)
    assert need <= easy <= 1.6 * need
    assert hard > 3.0 * easy
    assert run_trial(model, half_grasp, 0.8, hard).held and not run_trial(model, half_grasp, 0.8, 0.9 * hard).held


def test_least_force_grows_with_the_mass(ellipse: Contour, model: GraspModel, minor_axis: Grasp) -> None:
    heavy = build_model(ellipse, params=PhysicsParams(density=2000.0))
    assert heavy.mass.mass == pytest.approx(2 * model.mass.mass, rel=1e-12)
    light_f = least_holding_force(model, minor_axis, 0.3, rel_tol=0.05)
    heavy_f = least_holding_force(heavy, minor_axis, 0.3, rel_tol=0.05)
    assert 1.6 < heavy_f / light_f < 2.5


def test_a_strong_shake_drops_what_the_lift_held(model: GraspModel, minor_axis: Grasp) -> None:
    # ±10 mm at 5 Hz accelerates at A (2πf)² = 9.9 m/s²: 4 N lifts the 151 g minor axis at μ = 0.3
    # (it needs 2.9 N) but not through the shake (it needs m (g + 9.9) / 2μ = 5.0 N)
    plan = TrialPlan().with_shake(0.01, 5.0, 1.0)
    assert plan.peak_acceleration == pytest.approx(0.01 * (10 * math.pi) ** 2)
    r = run_trial(model, minor_axis, 0.3, 4.0, plan)
    assert r.lift_outcome == "held" and r.outcome == "dropped"
    assert r.t[-1] == pytest.approx(TrialPlan().duration + 1.0 + 0.2)
    gentle = run_trial(model, minor_axis, 0.3, 10.0, TrialPlan().with_shake())
    assert gentle.lift_outcome == "held" and gentle.held
    assert run_trial(model, minor_axis, 0.3).lift_outcome is None
    with pytest.raises(ValueError, match="shake_frequency"):
        TrialPlan().with_shake(0.01, 0.0)


def test_the_weights_moment_swings_an_offset_chord_unless_the_squeeze_is_firm() -> None:
    from graspcore.analysis import analyze
    from graspcore.physics import load_limits

    wedge = load_contour(f"{SAMPLES}/wedge.json")
    gm = build_model(wedge)
    # the wedge's S = 0 seed whose chord passes 28 mm from the centre of mass
    g = max((sd.grasp for sd in analyze(wedge).seeds if sd.grasp.friction < 1e-9),
            key=lambda g: load_limits(gm, g, 10.0).offset)  # fmt: skip
    weak, firm = load_limits(gm, g, 10.0), load_limits(gm, g, 40.0)
    assert weak.offset == pytest.approx(0.0278, abs=5e-4)
    # m (g + a) δ against 2 (μ h/4) F √(1 − (μ_lift/μ)²): 31.7 mN m against 19.7 at 10 N, 79.9 at 40 N
    assert weak.moment > weak.torsion_capacity(0.2) and firm.moment < firm.torsion_capacity(0.2)
    assert not weak.predicts_hold(g, 0.2) and firm.predicts_hold(g, 0.2)
    r = run_trial(gm, g, 0.2, 10.0)
    assert r.predicted_hold and not r.held and math.degrees(r.rotation) > 5.0  # it turns about the chord
    assert run_trial(gm, g, 0.2, 40.0).held


def test_bad_inputs_raise_one_clear_error(model: GraspModel, minor_axis: Grasp) -> None:
    with pytest.raises(ValueError, match="friction"):
        run_trial(model, minor_axis, -0.1)
    with pytest.raises(ValueError, match="friction"):
        run_trial(model, minor_axis, math.nan)
    with pytest.raises(ValueError, match="squeeze force"):
        run_trial(model, minor_axis, 0.3, force=0.0)
    with pytest.raises(ValueError, match="thickness"):
        PhysicsParams(thickness=-1.0)
    with pytest.raises(ValueError, match="density"):
        PhysicsParams(density=math.inf)
    # the model is still usable after refused input
    assert run_trial(model, minor_axis, 0.3).held


def test_gripper_radius_sets_the_finger_size(ellipse: Contour) -> None:
    gm = build_model(ellipse, GripperModel(radius=0.006))
    assert gm.model.geom_size[gm.geom_fingers[0], 0] == pytest.approx(0.006)


def test_polyline_facets_turn_by_at_most_two_degrees_on_convex_arcs() -> None:
    star = load_contour(f"{SAMPLES}/star.json")  # tips of 1.6 mm radius
    poly = outline_polyline(star)
    e = np.roll(poly, -1, axis=0) - poly
    f = np.roll(e, -1, axis=0)
    turn = np.arctan2(e[:, 0] * f[:, 1] - e[:, 1] * f[:, 0], np.einsum("ij,ij->i", e, f))
    # a facet's normal is the contact normal a finger feels: on convex arcs it stays within ~1° of the curve's
    assert float(np.max(turn)) < math.radians(2.2)
    coarse = outline_polyline(star, turn=math.radians(20.0))  # the sagitta alone: far fewer points
    assert coarse.shape[0] < 0.6 * poly.shape[0]


def test_the_soft_contact_has_the_line_contacts_torsional_friction(ellipse: Contour, minor_axis: Grasp) -> None:
    gm = build_model(ellipse)
    gm.set_grasp(minor_axis, 0.4)
    m = gm.model
    for i in range(2):
        (pad,) = gm.geom_contacts[i]
        # uniform pressure on a line of contact over the 20 mm height resists a spin up to μ F h/4
        np.testing.assert_allclose(m.geom_friction[pad], [0.4, 0.4 * 0.02 / 4, 0.0])
        assert m.geom_condim[pad] == 4 and m.geom_pos[pad][2] == 0.0  # at mid-height
        assert m.geom_contype[gm.geom_fingers[i]] == 0  # the full finger only shows
    mesh = build_model(ellipse, params=PhysicsParams(finger_contact="mesh"))
    mesh.set_grasp(minor_axis, 0.4)
    assert mesh.model.geom_friction[mesh.geom_contacts[0][0], 1] == pytest.approx(0.001)
    with pytest.raises(ValueError, match="finger_contact"):
        PhysicsParams(finger_contact="glue")


def test_ear_clipping_fallback_gives_convex_pieces(kidney: Contour) -> None:
    from graspcore.physics.decompose import ear_clip, merge_convex

    verts = outline_polyline(kidney, 1e-4)
    pieces = merge_convex(verts, ear_clip(verts))
    assert all(_convex_ccw(verts[list(p)]) for p in pieces)
    assert sum(polygon_moments(verts[list(p)]).area for p in pieces) == pytest.approx(
        polygon_moments(verts).area, rel=1e-12
    )


def test_explain_names_the_weight_when_the_squeeze_is_too_weak(model: GraspModel, minor_axis: Grasp) -> None:
    from graspcore.physics import explain, load_limits

    lim = load_limits(model, minor_axis, 1.0)
    # 151 g lifted by two contacts at 1 N each: μ must exceed m (g + a) / 2F ≈ 0.88
    assert lim.mu_to_lift == pytest.approx(model.mass.mass * (9.81 + 5.7735 * 0.05 / 0.16) / 2.0, rel=1e-3)
    assert lim.offset < 1e-9 and lim.concave == (False, False)
    r = run_trial(model, minor_axis, 0.3, force=1.0)
    assert r.predicted_hold and not r.held
    text = explain(minor_axis, r, lim)
    assert "differ" in text and "too weak for the weight" in text
    assert not lim.predicts_hold(minor_axis, 0.3)
    ok = run_trial(model, minor_axis, 0.3)
    assert "agree" in explain(minor_axis, ok, load_limits(model, minor_axis, 10.0))


def test_the_carry_joints_change_nothing_until_the_hand_moves(
    ellipse: Contour, model: GraspModel, half_grasp: Grasp
) -> None:
    carrier = build_model(ellipse, carry=True)
    assert run_trial(carrier, half_grasp, 0.2).outcome == run_trial(model, half_grasp, 0.2).outcome
    a, b = run_trial(model, half_grasp, 0.8), run_trial(carrier, half_grasp, 0.8)
    assert a.outcome == b.outcome == "held"
    assert b.slip == pytest.approx(a.slip, abs=2e-5) and b.rise == pytest.approx(a.rise, abs=1e-5)
    with pytest.raises(ValueError, match="carry joints"):
        run_trial(model, half_grasp, 0.8, carry=np.zeros((10, 3)))
    # a carry that turns the hand by 90° about its centre turns the object with it: held
    dt = float(carrier.model.opt.timestep)
    tau = np.arange(1, round(1.0 / dt) + 1) * dt
    s = tau**3 * (10 - 15 * tau + 6 * tau * tau)
    r = run_trial(carrier, half_grasp, 0.8, carry=np.column_stack([0.1 * s, 0.05 * s, 0.5 * math.pi * s]))
    assert r.held and math.degrees(r.rotation) < 1.0 and np.all(r.slip < 0.5e-3)
    yaw = 2.0 * math.atan2(r.pose[-1, 6], r.pose[-1, 3])
    assert yaw == pytest.approx(0.5 * math.pi, abs=math.radians(1.0))
