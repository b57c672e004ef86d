"""graspcore.seeds: the seeds of the ellipse, exact and independent of the grid."""

from __future__ import annotations

import pytest

from graspcore.contour import Contour
from graspcore.cspace import grid_fields
from graspcore.seeds import find_seeds
from tests.conftest import ELLIPSE_A, ELLIPSE_B

A, B = ELLIPSE_A, ELLIPSE_B


@pytest.mark.parametrize("n", [48, 64, 96])
def test_two_type1_and_two_type2a_saddles_at_every_grid(ellipse: Contour, n: int) -> None:
    seeds = find_seeds(grid_fields(ellipse, n))
    sig = sorted((sd.type, sd.kind) for sd in seeds)
    assert sig == [("1", "min"), ("1", "min"), ("2a", "saddle"), ("2a", "saddle")]
    t1 = sorted((sd for sd in seeds if sd.type == "1"), key=lambda sd: sd.grasp.length)
    assert t1[0].grasp.length == pytest.approx(2 * B, rel=1e-6) and t1[1].grasp.length == pytest.approx(2 * A, rel=1e-6)
    assert [sd.stability for sd in t1] == ["conditional", "unstable"]
    assert all(sd.grasp.friction == pytest.approx(0.0, abs=1e-9) for sd in t1)
    for sd in seeds:
        if sd.type == "2a":
            assert sd.grasp.friction == pytest.approx((A * A - B * B) / (2 * A * B), rel=1e-5)
            assert sd.residual < 1e-9


def test_ranked_most_stable_first_and_serialisable(ellipse: Contour) -> None:
    seeds = find_seeds(grid_fields(ellipse, 64))
    assert [sd.rank for sd in seeds] == list(range(len(seeds)))
    d = seeds[0].to_dict()
    assert d["type"] == "1" and d["rank"] == 0 and len(d["u"]) == 2 and d["S"] == pytest.approx(0.0, abs=1e-9)
