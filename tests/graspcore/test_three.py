"""Three fingers (graspcore.three): μ* against a linear program, the d → 0 limit against the
two-finger S, and the hand-worked rectangle and equilateral triangle of MATH.md."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import linprog

from graspcore import _three_c
from graspcore.cspace import friction_map
from graspcore.errors import ContourError
from graspcore.path import Path
from graspcore.three import mu_star, mu_star_at, three_map, thumb_pair_contacts
from tests.conftest import ellipse_contour

SQRT3 = math.sqrt(3.0)


def lp_closed(points: np.ndarray, tangents: np.ndarray, mu: float) -> bool:
    """Force closure by a linear program: the origin inside the hull of the six edge wrenches
    with a margin (max t: Σ λ_k w_k = 0, Σ λ_k = 1, λ_k ≥ t), independent of graspcore."""
    nu = np.c_[-tangents[:, 1], tangents[:, 0]]
    rows = []
    for sign in (1.0, -1.0):
        f = nu + sign * mu * tangents
        rows.append(np.c_[f, points[:, 0] * f[:, 1] - points[:, 1] * f[:, 0]])
    w = np.concatenate(rows) / np.sqrt(1.0 + mu * mu)
    m = w.shape[0]
    # variables λ_1..λ_m, t; minimise -t
    a_eq = np.zeros((4, m + 1))
    a_eq[:3, :m] = w.T
    a_eq[3, :m] = 1.0
    b_eq = np.array([0.0, 0.0, 0.0, 1.0])
    a_ub = np.c_[-np.eye(m), np.ones(m)]  # t - λ_k ≤ 0
    res = linprog(np.r_[np.zeros(m), -1.0], A_ub=a_ub, b_ub=np.zeros(m), A_eq=a_eq, b_eq=b_eq,
                  bounds=[(0, None)] * m + [(None, 1.0)], method="highs")  # fmt: skip
    return bool(res.status == 0 and -res.fun > 1e-10)


def lp_mu_star(points: np.ndarray, tangents: np.ndarray) -> float:
    """μ* by bisection on μ with the linear program (to 1e-9); +inf if μ = 1e4 does not close."""
    if not lp_closed(points, tangents, 1e4):
        return math.inf
    lo, hi = 0.0, 1e4
    while hi - lo > 1e-9 * max(1.0, hi):
        mid = 0.5 * (lo + hi) if hi < 2.0 else math.sqrt(max(lo, 1e-3) * hi)
        if lp_closed(points, tangents, mid):
            hi = mid
        else:
            lo = mid
    return hi


def test_mu_star_matches_a_linear_program_on_random_contacts() -> None:
    rng = np.random.default_rng(7)
    finite = infinite = 0
    cases = []
    for _ in range(10):
        ang = rng.uniform(0.0, 2.0 * np.pi, 3)
        cases.append((rng.uniform(-1.0, 1.0, (3, 2)), np.c_[np.cos(ang), np.sin(ang)]))
    # three contacts on one straight face: no friction closes them
    cases.append((np.array([[0.0, 0.0], [0.4, 0.0], [1.0, 0.0]]), np.array([[1.0, 0.0]] * 3)))
    for p, t in cases:
        ref = mu_star(p, t)
        compiled = float(_three_c.mu_triples(p[None].copy(), t[None].copy())[0])
        lp = lp_mu_star(p, t)
        assert math.isinf(lp) == math.isinf(ref) == math.isinf(compiled)
        if math.isinf(ref):
            infinite += 1
            continue
        finite += 1
        assert compiled == pytest.approx(ref, rel=1e-12, abs=1e-14)
        assert ref == pytest.approx(lp, rel=1e-7, abs=1e-8)
        # just above μ* the linear program closes it, just below it does not
        assert lp_closed(p, t, ref * (1 + 1e-6) + 1e-9)
        assert ref == 0 or not lp_closed(p, t, ref * (1 - 1e-6))
    assert finite >= 5 and infinite >= 1


def test_small_spacing_tends_to_the_two_finger_friction_cell_by_cell() -> None:
    c = ellipse_contour(n_control=32)
    n = 32
    s = friction_map(c, n).friction
    off = ~np.eye(n, dtype=bool)
    assert np.isfinite(s[off]).all()
    exact = three_map(c, 0.0, n).mu_star  # a pair of spacing 0 is one finger: μ* = S
    assert np.max(np.abs(exact[off] - s[off])) < 1e-12
    errs = []
    for d in (1e-7, 5e-8):
        mu = three_map(c, d * c.perimeter, n).mu_star
        err = np.abs(mu - s)[off]
        errs.append(err.max())
    assert errs[0] < 1e-4
    assert errs[1] == pytest.approx(errs[0] / 2, rel=0.05)  # first order in d


def _rectangle(w: float = 2.0, h: float = 1.0):
    return Path.polygon([[0, 0], [w, 0], [w, h], [0, h]]).to_contour()


def test_rectangle_band_and_closed_form() -> None:
    """Thumb at x = a on the bottom face, pair at x = b ± d/2 on the top: μ* = max(0, |a − b| − d/2)/H."""
    w, h, d = 2.0, 1.0, 0.3
    c = _rectangle(w, h)
    rng = np.random.default_rng(3)
    a = rng.uniform(0.05, 1.95, 200)
    b = rng.uniform(0.2, 1.8, 200)
    s1 = a  # the bottom face runs from (0, 0) to (2, 0): s = x
    s2 = w + h + (w - b)  # the top face runs from (2, 1) back to (0, 1)
    mu = mu_star_at(c, s1, s2, d)
    expect = np.maximum(0.0, np.abs(a - b) - d / 2) / h
    assert np.max(np.abs(mu - expect)) < 1e-12
    inside = np.abs(a - b) < d / 2
    assert inside.sum() > 5 and np.all(mu[inside] == 0.0)  # the band: frictionless equilibrium
    # three fingers on one face never close
    assert np.isinf(mu_star_at(c, [0.5], [1.0], 0.4)).all()


def test_equilateral_triangle_hand_values() -> None:
    c = Path.polygon([[0, 0], [1, 0], [0.5, SQRT3 / 2]]).to_contour()
    # thumb at the base's midpoint, pair centred on the apex: normal lines concurrent, μ* = 0
    for d in (0.1, 0.4, 1.0):
        assert mu_star_at(c, [0.5], [2.0], d)[0] == 0.0
    # thumb on the base at distance x from the vertex (1, 0), pair on the next side at y ± d/2:
    # forces need θ > 30° to span the plane, and suffice while the thumb's mirror point x lies
    # between the pair's fingers: μ* = tan 30° on |x − y| < d/2, more outside
    y, d = 0.5, 0.1
    x = np.array([0.46, 0.5, 0.54, 0.4, 0.6])
    mu = mu_star_at(c, 1.0 - x, 1.0 + y + 0 * x, d)
    assert np.max(np.abs(mu[:3] - 1 / SQRT3)) < 1e-12
    assert np.all(mu[3:] > 1 / SQRT3 + 0.05)


def test_bad_input_is_refused() -> None:
    c = _rectangle()
    with pytest.raises(ContourError):
        three_map(c, -0.1, 16)
    with pytest.raises(ContourError):
        three_map(c, c.perimeter, 16)
    with pytest.raises(ContourError):
        mu_star(np.zeros((3, 2)), np.zeros((3, 2)))


def test_rectangle_seeds_are_its_four_bands_at_their_centres() -> None:
    from graspcore.three import three_seeds

    c = _rectangle(0.06, 0.03)
    seeds = three_seeds(c, 0.01, 16)
    bands = [sd for sd in seeds if sd.kind == "band"]
    assert len(bands) == 4 and all(sd.mu_star == 0.0 for sd in bands)
    # the most stable point of a band: the thumb opposite the pair's centre, shares 1/2, 1/4, 1/4
    assert all(sd.margin == pytest.approx(0.25, abs=1e-9) for sd in bands)
    for sd in bands:
        assert mu_star_at(c, [sd.s[0]], [sd.s[1]], 0.01)[0] == 0.0
    assert all(sd.mu_star > 0 for sd in seeds if sd.kind not in ("band", "curve"))


def test_ellipse_curves_are_in_frictionless_equilibrium() -> None:
    from graspcore.three.seeds import concurrency, three_seeds

    c = ellipse_contour(n_control=32)
    d = 0.02
    curves = [sd for sd in three_seeds(c, d, 32) if sd.kind == "curve"]
    # the thumb facing the pair across each axis (both ways round): four curves, each most
    # stable where the thumb and the pair's centre are the axis' ends (by the mirror symmetry)
    assert len(curves) == 4
    ends = np.array([[0.0, 0.5], [0.5, 0.0], [0.25, 0.75], [0.75, 0.25]]) * c.perimeter
    for sd in curves:
        assert sd.mu_star == 0.0 and sd.margin > 0.25
        gap = np.abs((np.array(sd.s) - ends + c.perimeter / 2) % c.perimeter - c.perimeter / 2).max(axis=1)
        assert gap.min() < 1e-7 * c.perimeter
        assert abs(concurrency(c, np.array([sd.s[0]]), np.array([sd.s[1]]), d)[0]) < 1e-12


def test_cli_three(tmp_path) -> None:
    import json

    from graspcore.cli import main

    f = tmp_path / "rect.json"
    f.write_text(json.dumps({"kind": "polygon", "vertices": [[0, 0], [0.06, 0], [0.06, 0.03], [0, 0.03]]}))
    out = tmp_path / "g.json"
    assert (
        main(["three", str(f), "--spacing", "0.01", "--grasp", "0.02", "0.12", "--mu", "0.2", "--json", str(out)]) == 0
    )
    g = json.loads(out.read_text())
    # thumb at x = 0.02 below, pair centred at x = 0.03 above: |a - b| - d/2 = 0.005 over H = 0.03
    assert g["mu_star"] == pytest.approx(0.005 / 0.03, rel=1e-12)
    assert g["contacts"][0] == pytest.approx([0.02, 0.0]) and g["normals"][0] == pytest.approx([0.0, -1.0])
    assert g["closed"] is True and len(g["contacts"]) == len(g["normals"]) == 3
    assert main(["three", str(f), "--spacing", "0.01", "--grasp", "0.01", "0.02", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["mu_star"] is None  # all three on the bottom face
    assert main(["three", str(f), "--spacing", "0.01", "--grid", "16", "--json", str(out)]) == 0
    assert sum(s["kind"] == "band" for s in json.loads(out.read_text())["seeds"]) == 4
    assert main(["three", str(f), "--spacing", "-1"]) == 2
    assert main(["three", str(f), "--spacing", "0.01", "--mu", "nan"]) == 2


def test_trace_against_spacing_follows_the_axis_families() -> None:
    """The ellipse's two-finger type 1 seeds (the axes, both ways round) persist as μ* = 0
    curves as the pair opens; the pair's fingers share the load more evenly as d grows."""
    from graspcore.three import trace_spacing

    c = ellipse_contour(n_control=32)
    L = c.perimeter
    tr = trace_spacing(c, [0.0, 0.02 * L, 0.1 * L], 24)
    assert [len(step) for step in tr.seeds] == [4, 4, 4]
    assert {sd.kind for sd in tr.seeds[0]} == {"type1"}  # d = 0: the two-finger seeds, both ways round
    assert len(tr.branches) == 4 and all(len(br) == 3 for br in tr.branches)
    for br in tr.branches:
        zero, first, last = (tr.seeds[k][i] for k, i in br)
        assert zero.mu_star == first.mu_star == last.mu_star == 0.0
        assert first.margin == pytest.approx(0.25, abs=0.01) and last.margin > first.margin


def test_batch_thumb_pair_design(tmp_path) -> None:
    import json

    from graspcore.batch.rows import COLUMN_NAMES, part_rows
    from graspcore.batch.spec import SpecError, spec_from_dict

    spec = spec_from_dict("tp", {"finger": "thumb_pair", "spacing": 0.01, "mu": 0.3})
    assert spec.finger == "thumb_pair" and spec.to_dict()["spacing"] == 0.01
    other = spec_from_dict("tp", {"finger": "thumb_pair", "spacing": 0.02, "mu": 0.3})
    assert other.sha256 != spec.sha256
    for bad in ({"finger": "thumb_pair", "mu": 0.3}, {"finger": "thin", "spacing": 0.01, "mu": 0.3},
                {"finger": "thumb_pair", "spacing": -1, "mu": 0.3}):  # fmt: skip
        with pytest.raises(SpecError):
            spec_from_dict("x", bad)
    f = tmp_path / "rect.json"
    f.write_text(json.dumps({"kind": "polygon", "vertices": [[0, 0], [0.06, 0], [0.06, 0.03], [0, 0.03]]}))
    too_wide = spec_from_dict("wide", {"finger": "thumb_pair", "spacing": 0.5, "mu": 0.3})
    row, wide = part_rows("rect", str(f), (spec, too_wide), "s", 16)
    assert set(row) == set(COLUMN_NAMES) and row["error"] is None
    assert row["finger"] == "thumb_pair" and row["n_type1"] == 4 and row["best_S"] == 0.0
    assert 0 < row["fc_fraction"] < 1 and row["sim_held"] is None
    assert "spacing" in wide["error"]


def test_thumb_on_a_pair_finger_is_the_two_finger_grasp_of_the_pair() -> None:
    from graspcore.grasp import grasp_at_s

    c = ellipse_contour(n_control=32)
    L, d = c.perimeter, 0.1 * c.perimeter
    for s2 in (0.3 * L, 0.7 * L):
        mu = mu_star_at(c, [s2 - d / 2], [s2], d)[0]  # the thumb on finger A: a duplicated contact
        assert mu == pytest.approx(grasp_at_s(c, s2 - d / 2, s2 + d / 2).friction, rel=1e-12)


def test_one_grasp_mu_star_on_the_wrenches_antiparallel_at_its_bisection_point() -> None:
    """Regression: on an 80 × 40 mm rectangle the compiled one-grasp μ* (no row neighbour to
    guess from) bisected θ from [0, π/2], cut at θ = π/4 where the thumb's cone edge points
    along the 45° line to a pair finger (the two edge wrenches antiparallel, every determinant
    through both 0 to rounding), read "open" there and gave 1.0 for 0.75 on 3 of the 2304
    nodes of grid 48 at d = 10 mm. Their rows of grid 48, and random grasps, against the numpy
    reference; the three against the closed form max(0, |a − b| − d/2)/H."""
    c = _rectangle(0.08, 0.04)
    d, n, rows = 0.010, 48, [5, 11, 28]
    tm = three_map(c, d, n)
    s1, s2 = (x.ravel() for x in np.meshgrid(tm.s[rows], tm.s, indexing="ij"))
    rng = np.random.default_rng(11)
    s1 = np.r_[s1, rng.uniform(0.0, c.perimeter, 150)]
    s2 = np.r_[s2, rng.uniform(0.0, c.perimeter, 150)]
    one = mu_star_at(c, s1, s2, d)
    p, t = thumb_pair_contacts(c, s1, s2, d)
    ref = np.array([mu_star(p[k], t[k]) for k in range(s1.size)])
    grid = np.r_[tm.mu_star[rows].ravel(), one[len(rows) * n :]]
    for got in (one, grid):
        assert np.array_equal(np.isinf(got), np.isinf(ref)) and np.array_equal(got == 0, ref == 0)
        fin = np.isfinite(ref)
        assert np.max(np.abs(got[fin] - ref[fin]) / np.maximum(ref[fin], 1.0)) < 1e-12
    # the reported grasps: thumb at s = 25 mm (x = 25 mm), pair at s = 140 mm (x = 60 mm), and two
    # more with the same lever: μ* = (35 − 5) / 40 = 0.75
    cells = mu_star_at(c, [0.025, 0.055, 0.140], [0.140, 0.180, 0.025], d)
    assert cells == pytest.approx([0.75, 0.75, 0.75], rel=1e-14)


@pytest.mark.parametrize(("n", "d"), [(24, 0.02), (36, 0.01), (36, 0.03)])
def test_rectangle_seeds_no_crash_and_no_corner_curves(n: int, d: float) -> None:
    """Regression (80 × 40 mm rectangle): a grid sign change of F across a node on a vertex
    need not survive recomputing the edge's ends (brentq raised "f(a) and f(b) must have
    different signs" at grids 24, 36, …, 128); and μ* = 0 nodes with a finger at rest (the
    thumb in line with one pair finger round a corner, a band's edge) came out as "curve"
    families of share 0. MATH.md: the rectangle's μ* = 0 set is its four bands |a − b| < d/2
    (bottom/top and the two sides, either way round), each at its centre, shares 1/2, 1/4, 1/4."""
    from graspcore.three import three_seeds

    c = _rectangle(0.08, 0.04)
    seeds = three_seeds(c, d, n)
    zero = [sd for sd in seeds if sd.mu_star == 0]
    assert [sd.kind for sd in zero] == ["band"] * 4
    assert all(sd.margin == pytest.approx(0.25, abs=1e-9) for sd in zero)
    assert all(sd.mu_star > 0 for sd in seeds if sd.kind not in ("band", "curve"))
