"""graspcore.curves: the three curve sets of the ellipse (docs/MATH.md, "Ellipse")."""

from __future__ import annotations

import numpy as np

from graspcore.contour import Contour
from graspcore.cspace import grid_fields
from graspcore.curves import curve_sets, zero_set_residual


def test_the_anti_symmetry_set_is_the_chords_through_the_centre(ellipse: Contour) -> None:
    cs = curve_sets(grid_fields(ellipse, 64))
    L = ellipse.perimeter
    pts = np.concatenate(cs.anti_symmetry)
    assert pts.shape[0] > 50
    gap = np.remainder(pts[:, 1] - pts[:, 0], L)
    np.testing.assert_allclose(gap, L / 2, rtol=0, atol=1e-9 * L)
    centre = ellipse.point(ellipse.u_of_s(pts.ravel())).reshape(-1, 2, 2).mean(axis=1)
    np.testing.assert_allclose(centre, 0.0, atol=1e-9)


def test_every_set_lies_on_its_exact_zero_set(ellipse: Contour) -> None:
    cs = curve_sets(grid_fields(ellipse, 64))
    L = ellipse.perimeter
    for name in ("symmetry", "anti_symmetry", "critical"):
        pieces = cs.by_name(name)
        assert pieces, name
        pts = np.concatenate(pieces)
        assert np.all((pts >= 0) & (pts <= L))
        assert float(zero_set_residual(ellipse, name, pts).max()) < 1e-9, name
    assert cs.max_residual < 1e-9


def test_the_sets_do_not_depend_on_the_grid(ellipse: Contour) -> None:
    counts = {
        n: tuple(len(curve_sets(grid_fields(ellipse, n)).by_name(k)) for k in ("symmetry", "anti_symmetry"))
        for n in (48, 96)
    }
    assert counts[48] == counts[96]
