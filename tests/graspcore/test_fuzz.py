"""Fuzzing the library: any polygon is analysed correctly or refused with a ContourError."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from graspcore.analysis import analyze
from graspcore.contour import Contour, fit_points
from graspcore.errors import ContourError

FUZZ = settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _check_analysis(points: np.ndarray) -> None:
    try:
        c = Contour.from_control_points(points)
    except ContourError as exc:
        assert str(exc)
        return
    try:
        an = analyze(c, grid=32)
    except ContourError as exc:  # e.g. bends too sharp for the analysis: refused with a reason
        assert "bends too sharply" in str(exc)
        return
    # the library's own guarantees on whatever it accepted
    assert c.signed_area > 0 and np.isfinite(c.perimeter)
    type1 = [sd for sd in an.seeds if sd.type == "1"]
    assert type1, "every smooth contour has a type 1 seed"
    assert any(sd.on_hull for sd in type1), "one type 1 seed lies on the convex hull"
    for sd in an.seeds:
        assert sd.residual < 1e-10
        assert sd.grasp.feasible
        assert np.all(np.isfinite(sd.grasp.points))


@FUZZ
@given(arrays(np.float64, st.tuples(st.integers(4, 40), st.just(2)), elements=st.floats(-1, 1)))
def test_random_polygons(points: np.ndarray) -> None:
    _check_analysis(points)


@st.composite
def adversarial(draw: st.DrawFn) -> np.ndarray:
    n = draw(st.sampled_from([4, 5, 8, 17, 64, 400]))
    kind = draw(st.sampled_from(["collinear", "coincident", "spike", "near_cross", "scale", "wobble"]))
    t = 2 * np.pi * np.arange(n) / n
    base = np.c_[np.cos(t), np.sin(t)] * 0.05
    if kind == "collinear":
        base[:, 1] = 0.0
        base[: n // 2, 1] = draw(st.sampled_from([0.0, 1e-12, 1e-6]))
    elif kind == "coincident":
        i = draw(st.integers(0, n - 1))
        base[(i + 1) % n] = base[i] + draw(st.sampled_from([0.0, 1e-15, 1e-9]))
    elif kind == "spike":
        i = draw(st.integers(0, n - 1))
        base[i] *= draw(st.sampled_from([3.0, 30.0, 1e3]))
    elif kind == "near_cross":
        base[: n // 2, 0] *= -draw(st.sampled_from([0.5, 0.99, 1.0, 1.01]))
    elif kind == "scale":
        base *= draw(st.sampled_from([1e-10, 1e-7, 1e-3, 1e3, 1e7, 1e10]))
    else:
        base *= 1 + draw(st.floats(0, 0.5)) * np.cos(draw(st.integers(2, 12)) * t)[:, None]
    return base


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(adversarial())
def test_adversarial_polygons(points: np.ndarray) -> None:
    _check_analysis(points)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf, 1e308, 10**400])
def test_non_finite_and_huge_values_are_refused(bad: float) -> None:
    pts = [[0, 0], [1, 0], [1, 1], [0, bad]]
    with pytest.raises(ContourError):
        Contour.from_control_points(pts)
    with pytest.raises(ContourError):
        fit_points(pts * 3)


def test_four_and_four_hundred_control_points() -> None:
    for n in (4, 400):
        t = 2 * np.pi * np.arange(n) / n
        c = Contour.from_control_points(np.c_[0.05 * np.cos(t), 0.03 * np.sin(t)])
        an = analyze(c, grid=64)
        assert len([sd for sd in an.seeds if sd.type == "1"]) == 2
