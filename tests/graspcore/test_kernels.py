"""The compiled kernels agree with the numpy reference implementation in graspcore.grasp."""

from __future__ import annotations

import numpy as np
import pytest

from graspcore import _kernels
from graspcore.cspace import grid_fields
from graspcore.grasp import fields_at, pair_fields
from tests.conftest import star_contour

NAMES = ("friction", "symmetry", "anti_symmetry", "critical", "cos_b1", "sin_b1", "cos_b2", "sin_b2")


@pytest.mark.parametrize("seed", [0, 11])
def test_grid_kernel_matches_pair_fields(seed: int) -> None:
    c = star_contour(seed, amplitude=0.3)
    g = grid_fields(c, 96)
    idx = np.arange(96)
    ref = pair_fields(g.frame, g.frame, idx[:, None], idx[None, :])
    for name in NAMES:
        a, b = getattr(ref, name), getattr(g.pairs, name)
        assert np.array_equal(np.isfinite(a), np.isfinite(b)), name
        fin = np.isfinite(a)
        np.testing.assert_allclose(b[fin], a[fin], rtol=1e-12, atol=1e-12, err_msg=name)


def test_field_at_and_arc_length_match() -> None:
    c = star_contour(4)
    rng = np.random.default_rng(1)
    u1, u2 = rng.random(50), rng.random(50)
    pf = fields_at(c, u1, u2)
    ref = {0: pf.symmetry, 1: pf.anti_symmetry, 2: pf.critical, 3: pf.sin_b1, 4: pf.sin_b2}
    moving = np.ones(50, dtype=bool)
    f2 = c.frame(u2)
    fixed = np.stack([f2.r[:, 0], f2.r[:, 1], f2.t[:, 0], f2.t[:, 1], f2.kappa], axis=1)
    for fid, values in ref.items():
        # a degenerate bracket [u1, u1] returns its end: the field value at (u1, u2)
        _, res, feas = _kernels.refine_edges(
            c.kernel_coef, c.n_control, c.degree, fid, moving, fixed, u1, u1, values, values
        )
        np.testing.assert_allclose(res, np.abs(values), rtol=1e-12, atol=1e-14)
        assert np.array_equal(feas, pf.feasible)
    # compiled arc length against the adaptive table: s(1) = L, s(0) = 0, monotone
    s = c.s_of_u(np.linspace(0, 1, 201, endpoint=False))
    assert s[0] == 0 and np.all(np.diff(s) > 0)
    assert c.s_of_u(np.array([1.0 - 1e-15]))[0] == pytest.approx(c.perimeter, rel=1e-12)
