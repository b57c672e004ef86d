"""The C-space shaded by grasp quality: ε (L1) per grid node, exact, and its colours."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from app import compute, render
from app.controller import ClientApp
from graspcore.contour import Contour
from graspcore.cspace import CSpaceMap
from graspcore.quality import epsilon, torque_scale
from tests.conftest import ellipse_contour

MU = 0.3
Mapped = tuple[Contour, CSpaceMap]


@pytest.fixture(scope="module")
def ellipse_map() -> Mapped:
    c = ellipse_contour(n_control=32)
    return c, compute.heat(c, 32)


def test_each_node_has_the_epsilon_of_its_grasp_and_none_outside_force_closure(ellipse_map: Mapped) -> None:
    c, cmap = ellipse_map
    eps = compute.epsilon_map(c, c, 0.0, cmap, MU)
    assert eps.shape == (32, 32) and np.allclose(eps, eps.T)
    closed = np.isfinite(cmap.friction) & (cmap.friction < MU)
    np.fill_diagonal(closed, False)
    assert np.all(eps[~closed] == 0.0) and np.all(eps[closed] > 0.0)
    fr = c.frame(cmap.u)
    ts = torque_scale(c)
    for i, j in [(0, 16), (3, 19), (5, 20), (8, 24)]:  # opposite sides of the ellipse
        want, _ = epsilon(fr.r[[i, j]], -fr.n[[i, j]], MU, ts.centroid, ts.rho)
        assert eps[i, j] == pytest.approx(want, rel=1e-9, abs=1e-15)
    assert eps[0, 16] == pytest.approx(eps.max())  # the major axis's ends: the best grasp here


def test_the_map_is_drawn_with_no_force_closure_in_the_infeasible_colour(ellipse_map: Mapped) -> None:
    c, cmap = ellipse_map
    eps = compute.epsilon_map(c, c, 0.0, cmap, MU)
    rgb = render.epsilon_rgb(eps)
    assert rgb.shape == (32, 32, 3) and rgb.dtype == np.uint8
    assert np.all(rgb[eps.T == 0] == render.INFEASIBLE_RGB)
    best = np.unravel_index(np.argmax(eps), eps.shape)
    assert tuple(rgb[best[1], best[0]]) == tuple(render.colormap_lut()[0])  # the top ε: the low-S colour
    # the controller's cache: one map per (map, μ, finger radius, contour)
    snap = SimpleNamespace(mu=MU, finger_radius=0.0, contour=c)
    host = SimpleNamespace(_eps_cache=None, _torque_cache=None)
    host._part_torque = lambda part: ClientApp._part_torque(host, part)  # type: ignore[arg-type]
    first = ClientApp._epsilon_rgb(host, snap, c, cmap)  # type: ignore[arg-type]
    assert np.array_equal(first, rgb) and ClientApp._epsilon_rgb(host, snap, c, cmap) is first  # type: ignore[arg-type]
