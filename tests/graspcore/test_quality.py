"""Grasp quality (graspcore.quality): ε against closed forms and scipy's hull, ρ exactly."""

from __future__ import annotations

import json
import pathlib
import tempfile

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from graspcore.analysis import analyze
from graspcore.errors import ContourError
from graspcore.path import Path
from graspcore.quality import edge_wrenches, epsilon, friction_at_s, icr_halfwidth, p_hold, p_hold_many, torque_scale
from tests.conftest import ellipse_contour, star_contour

A, B = 0.03, 0.01  # rectangle half-width and half-height (m)


def _opposed_closed_form(mu: float, k: float) -> tuple[float, float]:
    """ε of two opposed contacts at (∓a, 0) with inward normals ±x, k = a μ / ρ (MATH.md)."""
    return 1.0 / np.sqrt(1 + mu**-2 + k**-2), 2.0 / np.sqrt(4 + mu**-2 + k**-2)


@pytest.mark.parametrize("mu", [0.1, 0.5, 1.0])
def test_rectangle_opposed_contacts_closed_form(mu: float) -> None:
    rect = Path.polygon([[-A, -B], [A, -B], [A, B], [-A, B]]).to_contour()
    ts = torque_scale(rect)
    assert ts.rho == pytest.approx(np.hypot(A, B), rel=1e-14)
    assert np.allclose(ts.centroid, 0.0, atol=1e-15)
    got = epsilon([[-A, 0.0], [A, 0.0]], [[1.0, 0.0], [-1.0, 0.0]], mu, ts.centroid, ts.rho)
    assert got == pytest.approx(_opposed_closed_form(mu, A * mu / ts.rho), rel=1e-12)


def test_disc_antipodal_closed_form() -> None:
    r, mu = 0.02, 0.3
    disc = Path.circle(r, (0.01, -0.005)).to_contour()
    ts = torque_scale(disc)
    assert ts.rho == pytest.approx(r, rel=1e-13)
    c = ts.centroid
    ang = 0.7  # any antipodal pair: k = R μ / ρ = μ
    d = np.array([np.cos(ang), np.sin(ang)])
    got = epsilon([c - r * d, c + r * d], [d, -d], mu, c, ts.rho)
    assert got == pytest.approx(_opposed_closed_form(mu, mu), rel=1e-12)


def test_outside_force_closure_is_zero() -> None:
    # the chord makes 20° with both normals: force closure iff μ > tan 20°
    t = np.radians(20.0)
    n1, n2 = np.array([np.cos(t), np.sin(t)]), np.array([-np.cos(t), np.sin(t)])
    p = np.array([[-A, 0.0], [A, 0.0]])
    assert epsilon(p, [n1, n2], 0.9 * np.tan(t), (0, 0), 0.03) == (0.0, 0.0)
    e1, ei = epsilon(p, [n1, n2], 1.1 * np.tan(t), (0, 0), 0.03)
    assert 0 < e1 < ei


def _reference(points: np.ndarray) -> float:
    """scipy's Qhull: the least distance from the origin to a facet, 0 if outside."""
    eq = ConvexHull(points).equations  # a·x + b ≤ 0 inside, |a| = 1
    return max(0.0, float(np.min(-eq[:, 3])))


@pytest.mark.parametrize("n", [2, 3])
def test_epsilon_against_qhull_on_random_grasps(n: int) -> None:
    rng = np.random.default_rng(26 + n)
    star = star_contour(5)
    ts = torque_scale(star)
    u = np.linspace(0, 1, 400, endpoint=False)
    pts, nrm = star.point(u), -star.frame(u).n  # inward
    hits = 0
    for _ in range(60):
        idx = rng.choice(u.size, n, replace=False)
        mu = float(rng.uniform(0.05, 1.0))
        e1, ei = epsilon(pts[idx], nrm[idx], mu, ts.centroid, ts.rho)
        w = edge_wrenches(pts[idx], nrm[idx], mu, ts.centroid, ts.rho)
        tri = np.concatenate([np.zeros((n, 1, 3)), w], axis=1)
        sums = tri[0]
        for i in range(1, n):
            sums = (sums[:, None] + tri[i][None]).reshape(-1, 3)
        assert e1 == pytest.approx(_reference(w.reshape(-1, 3)), abs=1e-12)
        assert ei == pytest.approx(_reference(sums), abs=1e-12)
        hits += e1 > 0
    assert hits >= 10  # the comparison covers force-closure grasps, not only zeros


@pytest.mark.parametrize("which", ["ellipse", "star", "rounded"])
def test_torque_scale_against_dense_sampling(which: str) -> None:
    shapes = {
        "ellipse": lambda: ellipse_contour(n_control=32),
        "star": lambda: star_contour(3),
        "rounded": lambda: Path.rounded_polygon([[-A, -B], [A, -B], [A, B], [-A, B]], 0.005).to_contour(),
    }
    c = shapes[which]()
    ts = torque_scale(c)
    p = c.point(np.linspace(0, 1, 100001))
    dense = float(np.max(np.hypot(*(p - ts.centroid).T)))
    assert dense <= ts.rho * (1 + 1e-12)
    assert ts.rho - dense < 1e-8 * ts.rho  # samples 1e-5 apart miss a smooth maximum by O(1e-10)
    assert np.hypot(*(ts.farthest - ts.centroid)) == pytest.approx(ts.rho, rel=1e-14)


def test_bad_input_is_refused() -> None:
    with pytest.raises(ContourError, match="unit"):
        epsilon([[0, 0], [1, 0]], [[2, 0], [-1, 0]], 0.5, (0, 0), 1.0)
    with pytest.raises(ContourError, match="rho"):
        epsilon([[0, 0], [1, 0]], [[1, 0], [-1, 0]], 0.5, (0, 0), 0.0)
    with pytest.raises(ContourError, match="friction"):
        epsilon([[0, 0], [1, 0]], [[1, 0], [-1, 0]], -1.0, (0, 0), 1.0)


W = 2 * A  # the rectangle's width: fingers on its short sides, the chord W long


def _rect_and_seed() -> tuple[object, np.ndarray]:
    rect = Path.polygon([[-A, -B], [A, -B], [A, B], [-A, B]]).to_contour()
    # perimeter 0.16: the right side's middle at s = 0.07, the left side's at 0.15
    return rect, np.array([2 * A + B, 4 * A + 3 * B])


def test_rectangle_icr_closed_form() -> None:
    # fingers moved by δ1 (up the right side) and δ2 (down the left): tan α = |δ1 + δ2| / W on
    # both, so the square is inside {S < μ} iff 2h / W < μ: h = μ W / 2 (while h < B)
    rect, s = _rect_and_seed()
    for mu in (0.1, 0.25):
        assert icr_halfwidth(rect, s, mu) == pytest.approx(mu * W / 2, abs=2e-10)  # bisection to 1e-9 P
    off = s + np.array([0.0, 0.004])  # S = 0.004 / W = 0.067 there
    assert icr_halfwidth(rect, off, 0.05) == 0.0
    assert icr_halfwidth(rect, off, 0.1) == pytest.approx((0.1 * W - 0.004) / 2, abs=2e-10)


def test_rectangle_p_hold_closed_form() -> None:
    # σ_μ = 0: holds iff |δ1 + δ2| < μ W with δ1 + δ2 ~ N(0, 2σ²): p = erf(μ W / (2σ))
    from scipy.special import erf

    rect, s = _rect_and_seed()
    mu, sig = 0.02, 0.001
    assert p_hold(rect, s, mu, sig, 0.0) == pytest.approx(float(erf(mu * W / (2 * sig))), abs=2e-5)


@pytest.mark.parametrize(("which", "sigma_s", "sigma_mu"), [("ellipse", 0.002, 0.02), ("rect", 0.004, 0.01)])
def test_p_hold_against_monte_carlo(which: str, sigma_s: float, sigma_mu: float) -> None:
    mu = 0.1
    if which == "ellipse":
        c = ellipse_contour(n_control=32)
        s = analyze(c, grid=64, mu_static=mu).minima()[0].grasp.s
    else:  # near the corners: a finger crosses one in ~1 of 6 samples
        c, s = _rect_and_seed()
        s = s + np.array([0.006, 0.0])
    got = p_hold(c, s, mu, sigma_s, sigma_mu)
    rng = np.random.default_rng(7)
    n = 100_000
    d = rng.normal(0.0, sigma_s, (n, 2))
    held = friction_at_s(c, s[0] + d[:, 0], s[1] + d[:, 1]) < rng.normal(mu, sigma_mu, n)
    mc = float(np.mean(held))
    assert abs(got - mc) < 4 * np.sqrt(mc * (1 - mc) / n)
    assert 0.05 < got < 0.999  # a case where the noise matters


@pytest.mark.parametrize(("sigma_s", "sigma_mu", "atol"), [(0.002, 0.02, 1e-7), (0.003, 0.0, 1e-5), (0.0, 0.2, 1e-7)])
def test_p_hold_many_is_p_hold_of_each(sigma_s: float, sigma_mu: float, atol: float) -> None:
    # each grasp refines its own cells (to different depths): the batch gives each grasp's
    # value bit for bit
    c = star_contour(3)
    a = analyze(c, grid=64, mu_static=0.2)
    s = np.array([sd.grasp.s for sd in a.seeds[:4]])
    assert len(s) >= 3
    many = p_hold_many(c, s, 0.2, sigma_s, sigma_mu, atol=atol)
    each = [p_hold(c, si, 0.2, sigma_s, sigma_mu, atol=atol) for si in s]
    assert many.tolist() == each and len(set(each)) > 1
    assert p_hold_many(c, np.zeros((0, 2)), 0.2, sigma_s, sigma_mu).shape == (0,)


def test_robustness_refuses_bad_sigmas() -> None:
    rect, s = _rect_and_seed()
    with pytest.raises(ContourError, match="sigma_s"):
        p_hold(rect, s, 0.1, -0.001, 0.0)
    # an error far beyond the perimeter (0.16 m): the fingers land anywhere, uniformly
    wide = p_hold(rect, s, 0.1, 1.0, 0.0)
    assert 0 < wide < 0.5
    with pytest.raises(ContourError, match="sigma_mu"):
        p_hold(rect, s, 0.1, 0.001, -1.0)


def test_cli_defaults_are_the_library_defaults() -> None:
    from graspcore import cli, quality

    assert (cli.SIGMA_S, cli.SIGMA_MU) == (quality.SIGMA_S, quality.SIGMA_MU)


def test_analyze_json_and_table_carry_the_quality(tmp_path: pathlib.Path, capsys: pytest.CaptureFixture[str]) -> None:
    from graspcore.cli import main
    from graspcore.formats import contour_to_json

    src, out = tmp_path / "e.json", tmp_path / "out.json"
    src.write_text(contour_to_json(ellipse_contour(n_control=32)))
    argv = ["analyze", str(src), "--grid", "64", "--mu", "0.1", "--sigma-s", "0.002", "--json", str(out)]
    assert main(argv) == 0
    table = capsys.readouterr().out
    assert "eps L1" in table and "p_hold" in table and "sigma_s = 0.002 m" in table
    data = json.loads(out.read_text())
    assert data["quality"]["sigma_s"] == 0.002 and data["quality"]["sigma_mu"] == 0.01
    assert data["quality"]["torque_scale"] == pytest.approx(0.06, rel=1e-4)  # the major semi-axis (a fit)
    for sd in data["seeds"]:
        closure = sd["S"] < 0.1
        assert (sd["epsilon_l1"] > 0) == closure and (sd["icr_halfwidth"] > 0) == closure
        assert 0 <= sd["epsilon_l1"] <= sd["epsilon_linf"]
        assert 0 <= sd["p_hold"] <= 1 and sd["torque_scale"] == data["quality"]["torque_scale"]
        n = np.asarray(sd["normals"])
        assert np.allclose(np.hypot(n[:, 0], n[:, 1]), 1.0)
    # the minor-axis pair (contacts (0, ∓b), normals ±y): the closed form with a = b, ρ = a_major
    top, rho = data["seeds"][0], data["quality"]["torque_scale"]
    half = 0.5 * top["chord"]
    assert top["epsilon_l1"] == pytest.approx(_opposed_closed_form(0.1, half * 0.1 / rho)[0], rel=1e-6)


def _disc_design(**extra: float) -> object:
    from graspcore.batch.spec import spec_from_dict

    doc = {"finger": "thin", "radius": 0.004, "max_opening": 0.045, "stroke": 0.02, "clearance": 0.01, "mu": 1.0}
    return spec_from_dict("d", doc | extra)


def test_reachable_fc_fraction_of_a_disc_by_hand() -> None:
    # disc r, thin fingers ρ at angular separation Δφ, ψ = |π − Δφ| uniform on [0, π):
    # force closure iff ψ < 2 atan μ (|tan α| = tan(ψ/2)); the jaw width 2(r+ρ)cos(ψ/2) − 2ρ
    # plus the clearance fits the opening iff cos(ψ/2) ≤ q = (W − c + 2ρ)/(2(r+ρ)), i.e.
    # ψ ≥ 2 acos q. Reachable share: (2 atan μ − 2 acos q)/π = 0.2068 of the torus (of 0.5)
    from graspcore.analysis import analyze_fingers
    from graspcore.batch.rows import fc_fraction, fc_fraction_reachable

    r = 0.02
    spec = _disc_design()
    g = spec.gripper
    q = (g.max_opening - g.clearance + 2 * g.radius) / (2 * (r + g.radius))
    want = (2 * np.arctan(spec.mu) - 2 * np.arccos(q)) / np.pi
    a = analyze_fingers(Path.circle(r).to_contour(), g.radius, grid=128, mu_static=spec.mu)
    # the cell rule's error: a quarter sub-cell along each of the four boundary lines
    tol = 4 * 128 / (2 * 4 * 128**2)
    assert fc_fraction(a.contour, a.cspace, spec.mu, a.seeds) == pytest.approx(0.5, abs=tol)
    assert fc_fraction_reachable(a, g, spec.mu) == pytest.approx(want, abs=tol)


def test_design_sigmas_and_rows() -> None:
    from graspcore.batch.rows import COLUMN_NAMES, part_rows
    from graspcore.formats import contour_to_json

    # opening 60 mm: the antipodal grasps (jaw width 40 mm + 10 mm clearance) are reachable
    wide = {"max_opening": 0.06, "mu": 0.1}
    plain, noisy = _disc_design(**wide), _disc_design(**wide, sigma_s=0.002, sigma_mu=0.05)
    assert (plain.sigma_s, plain.sigma_mu) == (1e-3, 0.01)
    assert _disc_design(**wide, sigma_s=1e-3, sigma_mu=0.01).sha256 == plain.sha256  # defaults spelt out
    assert noisy.sha256 != plain.sha256
    from graspcore.batch.spec import SpecError

    with pytest.raises(SpecError, match="sigma"):
        _disc_design(sigma_s=-1.0)
    with tempfile.TemporaryDirectory() as tmp:
        path = pathlib.Path(tmp) / "disc.json"
        path.write_text(contour_to_json(Path.circle(0.02).to_contour()))
        rows = part_rows("disc", str(path), (plain, noisy), "s", 64)
    for row in rows:
        assert set(row) == set(COLUMN_NAMES) and row["error"] is None
        # antipodal on a disc (k = μ): the closed form, whichever antipodal pair is best
        assert row["best_reachable_epsilon_l1"] == pytest.approx(_opposed_closed_form(0.1, 0.1)[0], rel=1e-6)
        assert row["max_reachable_epsilon_l1"] >= row["best_reachable_epsilon_l1"]
        assert row["torque_scale"] == pytest.approx(0.02, rel=1e-12)
        assert row["best_reachable_icr_halfwidth"] > 0
    assert rows[1]["sigma_s"] == 0.002 and rows[1]["best_reachable_p_hold"] < rows[0]["best_reachable_p_hold"]


def test_paired_comparison_of_designs() -> None:
    from graspcore.batch.report import _verdict, paired

    a = {"p1": (0.10, 0.90), "p2": (0.20, 0.50), "p3": (0.0, 0.0), "only_a": (1.0, 1.0)}
    b = {"p1": (0.15, 0.80), "p2": (0.20, 0.70), "p3": (0.05, 0.10)}
    c = paired(a, b)
    assert c["n"] == 3  # the parts both designs analysed
    assert (c["eps_wins"], c["eps_losses"], c["eps_median"]) == (2, 0, pytest.approx(0.05))
    assert (c["p_hold_wins"], c["p_hold_losses"], c["p_hold_median"]) == (2, 1, pytest.approx(0.1))
    row = {"error": None, "n_reachable": 1, "min_mu_to_hold": 7e-17, "mu": 0.3, "best_reachable_safe_range": 1e-3}
    assert _verdict(row) == "holds at μ, safe ±1.00 mm"  # nothing simulated: no "held"
    assert _verdict(row | {"sim_held": False}).endswith("simulated: dropped")


def test_vectorised_epsilon_of_pairs_matches_the_exact_one() -> None:
    from graspcore.quality import epsilon_l1_pairs

    rng = np.random.default_rng(9)
    star = star_contour(2)
    ts = torque_scale(star)
    u = rng.uniform(0, 1, (300, 2))
    p, nrm = star.point(u.ravel()).reshape(-1, 2, 2), -star.frame(u.ravel()).n.reshape(-1, 2, 2)
    got = epsilon_l1_pairs(p, nrm, 0.6, ts.centroid, ts.rho)
    want = np.array([epsilon(p[i], nrm[i], 0.6, ts.centroid, ts.rho)[0] for i in range(len(u))])
    assert np.count_nonzero(want) > 20
    assert np.allclose(got, want, rtol=1e-10, atol=1e-13)


@pytest.mark.parametrize("radius", [0.0, 0.002])
def test_compiled_friction_is_friction_at_s_bit_for_bit(radius: float) -> None:
    """p_hold's and the ICR's compiled S (frames once per placement) against friction_at_s:
    the same doubles, +inf where infeasible, on arcs, lines and a disc-finger contact radius."""
    from graspcore import _quality_c
    from graspcore.quality import _friction_outer

    c = Path.rounded_polygon([[0, 0], [0.04, 0], [0.04, 0.02], [0, 0.03]], [0.004, 0.0, 0.006, 0.002]).to_contour()
    c = c.with_contact_radius(radius)
    rng = np.random.default_rng(3)
    L = c.perimeter
    s1, s2 = rng.uniform(-L, 2 * L, (5, 7)), rng.uniform(0, L, (5, 4))
    want = friction_at_s(c, s1[:, :, None], s2[:, None, :])
    got = _friction_outer(c, s1, s2)
    assert np.isinf(want).any() and np.isfinite(want).any()
    assert np.array_equal(got, want)
    a, b = s1.ravel()[:20], s2.ravel()
    pairs = _quality_c.friction_pairs(c.pieces, c.u_of_s(a), c.u_of_s(b))
    assert np.array_equal(pairs, friction_at_s(c, a, b))


@pytest.mark.parametrize("shape", ["star", "gear", "gear_offset"])
def test_compiled_golden_rounds_are_the_numpy_rounds(monkeypatch: pytest.MonkeyPatch, shape: str) -> None:
    """The ICR square's golden-section rounds compiled (``_quality_c.golden_side_max``) give the
    numpy rounds' (``quality._golden_side_max``) maxima and half-widths bit for bit: a spline,
    a gear of lines and arcs, and its 2 mm disc offset, every seed and squares of three sizes."""
    from graspcore import quality
    from graspcore.families import finger_offset
    from graspcore.formats import load_contour

    samples = pathlib.Path(__file__).resolve().parents[2] / "samples"
    contour = star_contour(3) if shape == "star" else load_contour(samples / "cad" / "gear20.dxf")
    if shape == "gear_offset":
        contour = finger_offset(contour, 0.002)
    a = analyze(contour, grid=128, mu_static=0.5)
    got: dict[bool, list[float]] = {}
    for compiled in (True, False):
        monkeypatch.setattr(quality, "_COMPILED_GOLDEN", compiled)
        got[compiled] = []
        for sd in a.seeds[:6]:
            s = np.asarray(sd.grasp.s, dtype=np.float64)
            got[compiled].append(icr_halfwidth(contour, s, 0.5))
            got[compiled] += [quality._square_max(contour, s, f * contour.perimeter) for f in (1e-3, 1e-2, 0.1)]
    assert got[True] == got[False]
    assert any(0 < h < 0.25 * contour.perimeter for h in got[True][::4])  # real half-widths among them


def test_u_of_s_of_distinct_values_is_u_of_s() -> None:
    """p_hold's nodes repeat (a tensor grid of cells): solving each distinct arc length once
    gives contour.u_of_s's parameters bit for bit, in the nodes' shape and order."""
    from graspcore.quality import _u_of_s_distinct

    c = star_contour(3)
    rng = np.random.default_rng(2)
    s = rng.choice(rng.uniform(-c.perimeter, 2 * c.perimeter, 40), size=(25, 6))  # many repeats
    s[0, 0], s[0, 1] = 0.0, -0.0
    got = _u_of_s_distinct(c, s)
    np.testing.assert_array_equal(got, c.u_of_s(s.ravel()))
    assert got.shape == (150,)
