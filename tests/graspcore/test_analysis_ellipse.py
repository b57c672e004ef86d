"""The paper's fig. 11 ellipse: the analytic test case of MATH.md."""

from __future__ import annotations

import numpy as np
import pytest

from graspcore.analysis import analyze
from graspcore.contour import Contour
from graspcore.curves import zero_set_residual
from tests.conftest import ELLIPSE_A, ELLIPSE_B


@pytest.fixture(scope="module", params=[64, 256])
def result(request: pytest.FixtureRequest, ellipse: Contour):
    return analyze(ellipse, grid=request.param)


def test_two_type1_seeds_on_the_axes(result) -> None:
    type1 = [sd for sd in result.seeds if sd.type == "1"]
    assert len(type1) == 2
    by_class = {sd.stability: sd for sd in type1}
    minor, major = by_class["conditional"], by_class["unstable"]
    # on the circle u ∈ [0, 1): the fit's last bits decide whether the end of the major axis
    # reads 0 or 1 - 1e-16
    for sd, ends in ((minor, [0.25, 0.75]), (major, [0.0, 0.5])):
        u = sorted((np.asarray(sd.grasp.u) + 0.125) % 1.0 - 0.125)
        np.testing.assert_allclose(u, ends, atol=1e-9)
    assert minor.grasp.length == pytest.approx(2 * ELLIPSE_B, rel=1e-6)  # the fit is good to ~1e-7
    assert major.grasp.length == pytest.approx(2 * ELLIPSE_A, rel=1e-6)
    for sd in type1:
        assert sd.grasp.friction < 1e-12
        assert sd.residual < 1e-10
        assert sd.on_hull
        assert sd.kind == "min"


def test_two_type2a_saddles_at_the_analytic_friction(result) -> None:
    a, b = ELLIPSE_A, ELLIPSE_B
    type2a = [sd for sd in result.seeds if sd.type == "2a"]
    assert len(type2a) == 2
    for sd in type2a:
        assert sd.kind == "saddle"
        assert sd.grasp.friction == pytest.approx((a * a - b * b) / (2 * a * b), rel=1e-5)
        # the chord passes through the centre at parameter t = π/4 (mod π/2) of the ellipse
        p = sd.grasp.points
        np.testing.assert_allclose(p[0], -p[1], atol=1e-9)
        t = np.arctan2(p[0, 1] / b, p[0, 0] / a) % (np.pi / 2)
        assert t == pytest.approx(np.pi / 4, abs=1e-3)
    assert not [sd for sd in result.seeds if sd.type == "2s" and sd.kind != "regular"]


def test_anti_symmetry_profile_matches_analytic(ellipse: Contour) -> None:
    a, b = ELLIPSE_A, ELLIPSE_B
    res = analyze(ellipse, grid=64)
    jaw = res.jaw
    p = jaw.points[:, 0]
    t = np.arctan2(p[:, 1] / b, p[:, 0] / a)
    expected = (a * a - b * b) * np.abs(np.sin(t) * np.cos(t)) / (a * b)
    np.testing.assert_allclose(jaw.friction, expected, atol=2e-5)
    assert jaw.friction.max() == pytest.approx((a * a - b * b) / (2 * a * b), rel=1e-4)
    np.testing.assert_allclose(jaw.width.min(), 2 * b, rtol=1e-6)
    np.testing.assert_allclose(jaw.width.max(), 2 * a, rtol=1e-6)
    classes = dict(jaw.stability())
    assert sorted(classes.values()) == ["stable", "unstable"]


def test_curves_lie_on_the_exact_zero_sets(result) -> None:
    c = result.contour
    assert result.curves.max_residual < 1e-10
    for name in ("symmetry", "anti_symmetry", "critical"):
        pieces = result.curves.by_name(name)
        assert pieces, name
        pts = np.vstack(pieces)
        assert np.all((pts >= 0) & (pts <= c.perimeter + 1e-12))
        assert zero_set_residual(c, name, pts).max() < 1e-9
    # the anti-symmetry set of a centrally symmetric convex curve is s2 = s1 + L/2
    anti = np.vstack(result.curves.anti_symmetry)
    gap = np.mod(anti[:, 1] - anti[:, 0], c.perimeter)
    np.testing.assert_allclose(gap, c.perimeter / 2, atol=1e-9 * c.perimeter)


def test_static_stability_figures(result) -> None:
    for sd in (s for s in result.seeds if s.type == "1"):
        lo, hi = sd.safe_interval[:, 0], sd.safe_interval[:, 1]
        assert np.all(lo < 0) and np.all(hi > 0)
        # symmetric seed: both sides and both fingers alike
        np.testing.assert_allclose(-lo, hi, rtol=1e-6)
        np.testing.assert_allclose(hi[0], hi[1], rtol=1e-6)
        # exact range is close to the linearised one at small μ
        lin = 0.05 / np.max(np.abs(sd.grasp.jacobian), axis=0)
        np.testing.assert_allclose(hi, lin, rtol=0.1)
        assert sd.region_area == pytest.approx(4 * 0.05**2 / abs(sd.grasp.det_j))
    ranked = [sd for sd in result.seeds if sd.type == "1"]
    assert ranked[0].stability == "conditional"  # the minor-axis grasp is the more stable
