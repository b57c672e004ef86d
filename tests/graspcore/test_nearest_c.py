"""The compiled Newton step to the nearest point (``graspcore/_nearest_c.pyx``, behind
:func:`graspcore.contour.refine_nearest`) against the numpy loop it replaces
(:func:`graspcore._reference.refine_nearest`): the same floats, bit for bit, on splines (POLY
pieces of degree 3), lines, arcs and a disc offset, whole or in blocks that stop together."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from graspcore import _reference
from graspcore.contour import Contour, refine_nearest
from graspcore.families import finger_offset
from graspcore.formats import load_contour
from graspcore.path import Path as Outline

SAMPLES = Path(__file__).resolve().parents[2] / "samples"


def _contours() -> dict[str, Contour]:
    star = load_contour(SAMPLES / "star.json")  # cubic B-spline
    rounded = Outline.rounded_polygon(np.array([[0.0, 0.0], [0.05, 0.0], [0.05, 0.03], [0.0, 0.03]]), [0.005] * 4)
    plate = rounded.to_contour()  # lines and arcs
    gear = load_contour(SAMPLES / "cad" / "gear20.dxf")
    return {"star": star, "rounded": plate, "offset": finger_offset(plate, 0.004), "gear": gear}


@pytest.mark.parametrize("name", ["star", "rounded", "offset", "gear"])
@pytest.mark.parametrize(("group", "iterations"), [(0, 12), (0, 8), (3, 12), (1, 4)])
def test_compiled_refine_nearest_is_the_numpy_loop_bitwise(name: str, group: int, iterations: int) -> None:
    c = _contours()[name]
    rng = np.random.default_rng(7)
    du = np.asarray(c.dense_u)
    idx = rng.integers(0, du.size, 90)
    p = np.asarray(c.dense_points)[idx] + rng.normal(0.0, 0.01 * c.size, (90, 2))
    step = 1.0 / du.size
    got = refine_nearest(c, p, du[idx].copy(), step, iterations, group)
    want = _reference.refine_nearest(c.pieces, p, du[idx].copy(), step, iterations, group)
    np.testing.assert_array_equal(got, want)
    assert np.all(np.abs(got - du[idx]) <= 2 * step * (1 + 1e-9))  # kept within two steps of the start
    # and it converges: the points on the curve project to themselves
    on = c.point(np.mod(du[idx] + 0.3 * step, 1.0))
    back = refine_nearest(c, on, du[idx].copy(), step, 12)
    np.testing.assert_allclose(c.point(np.mod(back, 1.0)), on, atol=1e-12 * c.size)


def test_refine_nearest_of_no_points_and_bad_blocks() -> None:
    c = _contours()["rounded"]
    assert refine_nearest(c, np.zeros((0, 2)), np.zeros(0), 0.01, 12).shape == (0,)
    with pytest.raises(ValueError, match="multiple of group"):
        refine_nearest(c, np.zeros((3, 2)), np.zeros(3), 0.01, 12, group=2)
