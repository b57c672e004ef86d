"""Grasp kernel: angles, Jacobian and spring Hessian against finite differences; symmetries."""

from __future__ import annotations

import numpy as np
import pytest

from graspcore.contour import Contour
from graspcore.grasp import evaluate_grasp, grasp_at_s
from graspcore.stability import spring_hessian
from tests.conftest import star_contour


def _alpha(c: Contour, s1: float, s2: float) -> np.ndarray:
    return grasp_at_s(c, s1, s2).alpha


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_jacobian_matches_finite_differences(seed: int) -> None:
    c = star_contour(seed)
    rng = np.random.default_rng(seed)
    L = c.perimeter
    h = 1e-6 * L
    for _ in range(6):
        s1, s2 = rng.uniform(0, L), rng.uniform(0, L)
        if min(abs(s1 - s2), L - abs(s1 - s2)) < 0.1 * L:
            continue
        g = grasp_at_s(c, s1, s2)
        fd = np.stack(
            [
                (_alpha(c, s1 + h, s2) - _alpha(c, s1 - h, s2)) / (2 * h),
                (_alpha(c, s1, s2 + h) - _alpha(c, s1, s2 - h)) / (2 * h),
            ],
            axis=1,
        )
        np.testing.assert_allclose(g.jacobian, fd, rtol=1e-5, atol=1e-5 * np.abs(fd).max())
        assert g.det_j == pytest.approx(np.linalg.det(g.jacobian), rel=1e-10, abs=1e-12)


def test_spring_hessian_matches_finite_differences() -> None:
    c = star_contour(4)
    L = c.perimeter
    s1, s2 = 0.1 * L, 0.55 * L
    h = 1e-4 * L

    def p(a: float, b: float) -> float:
        r = c.point(c.u_of_s(np.array([a, b])))
        return 0.5 * float(np.sum((r[1] - r[0]) ** 2))

    fd = np.array(
        [
            [(p(s1 + h, s2) - 2 * p(s1, s2) + p(s1 - h, s2)) / h**2, 0.0],
            [0.0, (p(s1, s2 + h) - 2 * p(s1, s2) + p(s1, s2 - h)) / h**2],
        ]
    )
    fd[0, 1] = fd[1, 0] = (p(s1 + h, s2 + h) - p(s1 + h, s2 - h) - p(s1 - h, s2 + h) + p(s1 - h, s2 - h)) / (4 * h * h)
    u = c.u_of_s(np.array([s1, s2]))
    np.testing.assert_allclose(spring_hessian(c, u[0], u[1]), fd, rtol=1e-5, atol=1e-7)


def test_finger_swap_symmetry() -> None:
    c = star_contour(7)
    g = evaluate_grasp(c, 0.1, 0.62)
    h = evaluate_grasp(c, 0.62, 0.1)
    assert g.friction == pytest.approx(h.friction, rel=1e-13)
    np.testing.assert_allclose(g.swapped().alpha, h.alpha, atol=1e-13)
    np.testing.assert_allclose(g.swapped().jacobian, h.jacobian, atol=1e-9)


def test_ellipse_axis_grasp_has_analytic_jacobian(ellipse: Contour) -> None:
    # MATH.md: J = [[1/l - κ, 1/l], [-1/l, κ - 1/l]] at a type 1 grasp with equal κ at both ends
    g = evaluate_grasp(ellipse, 0.25, 0.75)
    k, ell = g.kappa[0], g.length
    np.testing.assert_allclose(g.jacobian, [[1 / ell - k, 1 / ell], [-1 / ell, k - 1 / ell]], rtol=1e-9)
    assert g.friction == pytest.approx(0.0, abs=1e-12)
    assert g.feasible


def test_infeasible_grasp_has_infinite_friction(ellipse: Contour) -> None:
    # both fingers on the same side, chord almost tangent: finger 2 pushes outward
    g = evaluate_grasp(ellipse, 0.0, 0.3)
    assert np.isfinite(g.friction) == g.feasible


def test_result_objects_carry_every_field() -> None:
    """Grasps and seeds are built by ``frozen_instance`` (not the dataclass ``__init__``): each
    must hold exactly its class's fields, and stay frozen."""
    import dataclasses

    from graspcore.analysis import analyze
    from graspcore.grasp import Grasp
    from graspcore.seeds import Seed

    seeds = analyze(star_contour(5, amplitude=0.3), grid=128).seeds
    assert seeds
    for sd in seeds:
        for obj, cls in ((sd, Seed), (sd.grasp, Grasp)):
            assert type(obj) is cls
            assert set(vars(obj)) == {f.name for f in dataclasses.fields(cls)}
    with pytest.raises(dataclasses.FrozenInstanceError):
        seeds[0].grasp.length = 0.0  # type: ignore[misc]
    assert dataclasses.replace(seeds[0], rank=7).rank == 7
