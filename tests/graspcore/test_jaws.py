"""graspcore.jaws: the parallel-jaw profile of the ellipse against its support function."""

from __future__ import annotations

import numpy as np
import pytest

from graspcore.contour import Contour
from graspcore.jaws import jaw_profile
from tests.conftest import ELLIPSE_A, ELLIPSE_B

A, B = ELLIPSE_A, ELLIPSE_B


def test_opening_is_the_ellipse_width(ellipse: Contour) -> None:
    jaw = jaw_profile(ellipse, m=90)
    assert jaw.theta.shape == jaw.width.shape == jaw.friction.shape == (90,) and jaw.u.shape == (90, 2)
    width = 2 * np.sqrt((A * np.cos(jaw.theta)) ** 2 + (B * np.sin(jaw.theta)) ** 2)  # 2 h(e)
    np.testing.assert_allclose(jaw.width, width, rtol=1e-6)
    # each contact's outward normal is ±e
    chord = jaw.points[:, 0] - jaw.points[:, 1]
    e = np.c_[np.cos(jaw.theta), np.sin(jaw.theta)]
    assert np.all(np.einsum("ij,ij->i", chord, e) > 0)


def test_friction_along_the_jaw_angle(ellipse: Contour) -> None:
    jaw = jaw_profile(ellipse, m=180)
    assert jaw.friction[0] == pytest.approx(0.0, abs=1e-6) and jaw.friction[90] == pytest.approx(0.0, abs=1e-6)
    assert jaw.friction.max() == pytest.approx((A * A - B * B) / (2 * A * B), rel=1e-4)  # at 45°
    starts = jaw.type1_starts()
    assert starts.shape == (2, 2)


def test_squeeze_stability_at_the_extrema_of_the_opening(ellipse: Contour) -> None:
    jaw = jaw_profile(ellipse, m=180)
    marks = dict((round(float(np.degrees(t))), c) for t, c in jaw.stability())
    assert marks == {90: "stable", 0: "unstable"}  # closing on the minor axis is stable
