"""Invariances of the analysis: rigid motion, scale, point order, relabelling, grid size."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from graspcore.analysis import Analysis, analyze
from graspcore.contour import Contour, fit_points
from tests.conftest import star_contour

SETTINGS = settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _signature(an: Analysis, transform=lambda p: p) -> list[tuple[str, str, float, np.ndarray]]:
    """Seeds as (type, kind, S, sorted transformed finger points), sorted."""
    out = []
    for sd in an.seeds:
        pts = transform(sd.grasp.points)
        order = np.lexsort((pts[:, 1], pts[:, 0]))
        out.append((sd.type, sd.kind, sd.grasp.friction, pts[order]))
    return sorted(out, key=lambda x: (x[0], x[1], round(x[2], 6), tuple(np.round(x[3].ravel(), 6))))


def _assert_same(a: list, b: list, size: float) -> None:
    # compare on the minima and saddles; regular points near the grid's resolution limit may differ
    a = [x for x in a if x[1] != "regular"]
    b = [x for x in b if x[1] != "regular"]
    assert [(x[0], x[1]) for x in a] == [(x[0], x[1]) for x in b]
    for x, y in zip(a, b, strict=True):
        assert abs(x[2] - y[2]) <= 1e-7 * max(1.0, x[2])
        np.testing.assert_allclose(x[3], y[3], atol=1e-7 * size)


@SETTINGS
@given(
    seed=st.integers(0, 10_000),
    angle=st.floats(-np.pi, np.pi),
    shift=st.tuples(st.floats(-1, 1), st.floats(-1, 1)),
)
def test_rigid_motion(seed: int, angle: float, shift: tuple[float, float]) -> None:
    c = star_contour(seed)
    moved = c.transformed(rotation=angle, translation=shift)
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    a, b = analyze(c, grid=64), analyze(moved, grid=64)
    _assert_same(_signature(a, lambda p: p @ rot.T + np.asarray(shift)), _signature(b), c.size)


@SETTINGS
@given(seed=st.integers(0, 10_000), scale=st.floats(1e-3, 1e3))
def test_scaling(seed: int, scale: float) -> None:
    c = star_contour(seed)
    a, b = analyze(c, grid=64), analyze(c.transformed(scale=scale), grid=64)
    _assert_same(_signature(a, lambda p: p * scale), _signature(b), c.size * scale)


@SETTINGS
@given(seed=st.integers(0, 10_000), k=st.integers(1, 13))
def test_control_point_relabelling_and_reversal(seed: int, k: int) -> None:
    c = star_contour(seed)
    rolled = Contour.from_control_points(np.roll(c.control_points, k, axis=0))
    reversed_ = Contour.from_control_points(c.control_points[::-1])
    base = _signature(analyze(c, grid=64))
    _assert_same(base, _signature(analyze(rolled, grid=64)), c.size)
    _assert_same(base, _signature(analyze(reversed_, grid=64)), c.size)


def test_reversed_point_samples_give_the_same_seeds() -> None:
    t = np.linspace(0, 2 * np.pi, 1500, endpoint=False)
    r = 0.05 * (1 + 0.2 * np.cos(3 * t) + 0.05 * np.sin(2 * t))
    pts = np.c_[r * np.cos(t), r * np.sin(t)]
    a = fit_points(pts, n_control=48).contour
    b = fit_points(pts[::-1], n_control=48).contour
    assert b.input_was_clockwise
    # the two fits are different splines of one curve: seeds agree to the fit's accuracy
    sa, sb = _signature(analyze(a, grid=96)), _signature(analyze(b, grid=96))
    sa = [x for x in sa if x[1] == "min"]
    sb = [x for x in sb if x[1] == "min"]
    assert [(x[0]) for x in sa] == [(x[0]) for x in sb]
    for x, y in zip(sa, sb, strict=True):
        np.testing.assert_allclose(x[3], y[3], atol=1e-4 * a.size)


@settings(max_examples=6, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_seeds_do_not_depend_on_the_display_grid(seed: int) -> None:
    c = star_contour(seed, amplitude=0.3)
    coarse, fine = analyze(c, grid=64), analyze(c, grid=256)
    _assert_same(_signature(coarse), _signature(fine), c.size)


def test_every_convex_contour_has_two_type1_seeds_on_the_hull() -> None:
    for seed in range(5):
        c = star_contour(seed, amplitude=0.1)
        type1 = [sd for sd in analyze(c, grid=64).seeds if sd.type == "1"]
        assert len(type1) >= 2 and len(type1) % 2 == 0
        assert all(sd.on_hull for sd in type1)
