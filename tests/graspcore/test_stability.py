"""graspcore.stability on the ellipse's type 1 seeds (docs/MATH.md, "Stability" and "Ellipse")."""

from __future__ import annotations

import numpy as np
import pytest

from graspcore.contour import Contour
from graspcore.cspace import grid_fields
from graspcore.seeds import find_seeds
from graspcore.stability import (
    dynamic_class,
    linear_safe_range,
    region_area,
    safe_interval,
    spring_hessian,
    stability_scores,
)
from tests.conftest import ELLIPSE_A, ELLIPSE_B

A, B = ELLIPSE_A, ELLIPSE_B


@pytest.fixture(scope="module")
def axes(ellipse: Contour) -> dict[str, tuple[float, float]]:
    """u of the minor-axis (chord 2b) and major-axis (chord 2a) type 1 seeds."""
    seeds = [sd for sd in find_seeds(grid_fields(ellipse, 64)) if sd.type == "1"]
    by_length = sorted(seeds, key=lambda sd: sd.grasp.length)
    return {"minor": tuple(by_length[0].grasp.u), "major": tuple(by_length[-1].grasp.u)}  # type: ignore[dict-item]


def test_dynamic_class_of_the_two_axes(ellipse: Contour, axes: dict[str, tuple[float, float]]) -> None:
    assert dynamic_class(spring_hessian(ellipse, *axes["minor"])) == "conditional"
    assert dynamic_class(spring_hessian(ellipse, *axes["major"])) == "unstable"
    assert dynamic_class(np.diag([1.0, 2.0])) == "stable"
    assert dynamic_class(np.diag([-1.0, 2.0])) == "conditional"
    assert dynamic_class(np.diag([-1.0, -2.0])) == "unstable"


def test_linear_range_and_area_of_the_analytic_jacobian() -> None:
    # minor axis: chord l = 2b, equal curvature κ = b / a² at both ends
    chord, k = 2 * B, B / A**2
    jac = np.array([[1 / chord - k, 1 / chord], [-1 / chord, k - 1 / chord]])
    np.testing.assert_allclose(linear_safe_range(jac, 0.05), [0.05 * chord, 0.05 * chord], rtol=1e-15)
    det = float(np.linalg.det(jac))
    assert region_area(det, 0.05) == pytest.approx(4 * 0.05**2 / abs(det), rel=1e-15)
    assert region_area(0.0, 0.05) == np.inf


def test_exact_safe_interval_tends_to_the_linear_one(ellipse: Contour, axes: dict[str, tuple[float, float]]) -> None:
    mu = 0.002
    iv = safe_interval(ellipse, *axes["minor"], mu)
    assert iv.shape == (2, 2) and np.all(iv[:, 0] < 0) and np.all(iv[:, 1] > 0)
    np.testing.assert_allclose(-iv[:, 0], iv[:, 1], rtol=1e-6)  # the ellipse is symmetric about its axes
    np.testing.assert_allclose(iv[:, 1], mu * 2 * B, rtol=0.02)  # μ / max|J_i| = μ l, first order


def test_no_interval_where_the_grasp_needs_more_friction(ellipse: Contour) -> None:
    iv = safe_interval(ellipse, 0.02, 0.55, 0.05)  # S ≈ 0.38 (tours, fig. 5)
    assert np.all(np.isnan(iv))
    scores = stability_scores(np.stack([iv, np.array([[-1.0, 2.0], [-3.0, 0.5]])]))
    np.testing.assert_array_equal(scores, [0.0, 0.5])
