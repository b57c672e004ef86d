"""The compiled fields of graspcore.certify.balls (MATH.md, "Certified seeds", "Speed"): the
straight-line functions give the very balls of the duals they were recorded from, and the
solver's compiled fields hold the float fields of graspcore.certify.systems."""

from __future__ import annotations

from pathlib import Path

import pytest
from flint import arb

from graspcore.certify.balls import SplineBalls, compile_fields, dual_jets
from graspcore.certify.systems import angles, critical, system
from graspcore.formats import load_contour

SAMPLES = Path(__file__).resolve().parents[2] / "samples"


def _same(x: arb, y: arb) -> bool:
    """The same ball, bit for bit (midpoint and radius)."""
    return bool(x.mid() == y.mid()) and bool(x.rad() == y.rad())


def _fields(j1: list, j2: list) -> tuple:
    x1, y1, x2, y2 = angles(j1, j2)
    return x1, y1, x2, y2, x1 * y2 + y1 * x2, critical(j1, j2), *system("1", j1, j2)


@pytest.mark.parametrize(
    ("p0", "p1", "q0", "q1"),
    [(3.1, 3.3, 40.2, 40.45), (0.9, 1.4, 7.75, 8.25), (12.5, 12.5, 50.125, 50.125)],  # across knots; a point
)
def test_compiled_duals_are_the_duals(p0: float, p1: float, q0: float, q1: float) -> None:
    balls = SplineBalls(load_contour(SAMPLES / "star.json").control_points.tolist(), 3)
    j1, j2 = balls.jets(p0, p1, 3), balls.jets(q0, q1, 3)
    want = _fields(dual_jets(j1, True), dual_jets(j2, False))
    got = compile_fields(_fields, True)(j1, j2)
    assert len(got) == len(want) == 8
    for d, (v, a, b) in zip(want, got, strict=True):
        assert _same(d.v, v) and _same(d.da(), a) and _same(d.db(), b)
    # a quantity of finger 1 alone (its speed squared) has the ball 0 as its partial in q
    v, a, b = compile_fields(lambda u, _w: (u[1][0] * u[1][0] + u[1][1] * u[1][1],), True)(j1, j2)[0]
    assert a.overlaps(2 * (j1[1][0] * j1[2][0] + j1[1][1] * j1[2][1]))  # both hold (|r'|²)' over the box
    assert _same(v, j1[1][0] * j1[1][0] + j1[1][1] * j1[1][1])
    assert b == 0 and b.rad() == 0
    plain = compile_fields(_fields, False)(j1, j2)
    for d, v in zip(_fields(j1, j2), plain, strict=True):
        assert _same(d, v)


def test_compiled_fields_hold_the_float_fields() -> None:
    """At a point, the compiled 2s fields enclose the float evaluation of the same formulas."""
    balls = SplineBalls(load_contour(SAMPLES / "ellipse.json").control_points.tolist(), 3)
    f = compile_fields(_fields, False)
    for p, q in [(1.25, 20.5), (5.0, 37.75), (60.5, 31.25)]:
        j1, j2 = balls.jets(p, p, 3), balls.jets(q, q, 3)
        mids = [[(float(v[0].mid()), float(v[1].mid())) for v in j] for j in (j1, j2)]
        want = _fields(*mids)
        got = f(j1, j2)
        for w, g in zip(want, got, strict=True):
            assert abs(w) > 1e-15  # no field vanishes at these points: a relative comparison
            assert abs(w - float(g.mid())) <= 1e-14 * abs(w)  # the floats round a few times
            assert float(g.rad()) <= 1e-13 * abs(w)  # the balls are tight
