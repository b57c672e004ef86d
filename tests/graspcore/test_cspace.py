"""graspcore.cspace: the S grid over the torus and its regions."""

from __future__ import annotations

import numpy as np
import pytest

from graspcore.contour import Contour
from graspcore.cspace import friction_map
from graspcore.grasp import fields_at
from tests.conftest import ELLIPSE_A, ELLIPSE_B


@pytest.fixture(scope="module")
def cmap(ellipse: Contour):
    return friction_map(ellipse, 64)


def test_grid_nodes_and_values_match_pointwise_evaluation(ellipse: Contour, cmap) -> None:
    n = cmap.n
    assert cmap.friction.shape == (n, n) and cmap.s.shape == (n,)
    np.testing.assert_allclose(cmap.s, np.arange(n) * ellipse.perimeter / n, rtol=0, atol=1e-15)
    i, j = np.array([3, 10, 40, 63]), np.array([30, 50, 7, 20])
    pf = fields_at(ellipse, cmap.u[i], cmap.u[j])
    np.testing.assert_allclose(cmap.friction[i, j], pf.friction, rtol=1e-12)


def test_finger_swap_leaves_s_unchanged(cmap) -> None:
    np.testing.assert_array_equal(cmap.friction, cmap.friction.T)
    assert np.all(cmap.friction[np.isfinite(cmap.friction)] >= 0)


def test_regions_of_the_ellipse(ellipse: Contour, cmap) -> None:
    assert cmap.count_regions(0.05) == 2  # one around each type 1 seed (with its mirror image)
    assert cmap.count_regions(0.0) == 0
    top = (ELLIPSE_A**2 - ELLIPSE_B**2) / (2 * ELLIPSE_A * ELLIPSE_B)
    assert cmap.count_regions(0.05) == friction_map(ellipse, 96).count_regions(0.05)  # not the grid's
    assert top > 0.4
