"""graspcore.seeds: the seeds of the ellipse, exact and independent of the grid."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from graspcore import _seed_polish
from graspcore.analysis import analyze
from graspcore.contour import Contour
from graspcore.cspace import grid_fields
from graspcore.formats import load_contour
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


def test_seeds_at_branch_points_of_a_mirror_line_sit_on_their_roots() -> None:
    """On wedge_perturbed (exactly mirror-symmetric, line g1 + g2 = 62) three 2s seeds are
    branch points of the symmetric set, where J is singular: 2-D Newton stalled 1.9e-6 to
    6.9e-6 spans off the line; polished (Newton on the gradient of the symmetric field) they
    lie on it to rounding, and the system holds to 1e-13."""
    c = load_contour(Path(__file__).resolve().parents[2] / "samples" / "wedge_perturbed.json")
    seeds = analyze(c).seeds
    singular = [sd for sd in seeds if sd.type == "2s" and not sd.isolated]
    assert len(singular) == 3
    for sd in singular:
        g = np.asarray(sd.grasp.u) * 62
        assert abs(g[0] + g[1] - 62.0) < 1e-12
        assert sd.residual < 1e-13


def test_polish_moves_a_stalled_seed_onto_the_branch_point() -> None:
    """The screwdriver's former spurious 2s seed, 1.1e-4 spans off its mirror line g1 + g2 = 48
    next to the branch point (g1 = 22.997183398089, proven by the mirror lemma), polishes onto
    that point, where the symmetric field's gradient vanishes (so the seed merges with the
    branch point's own)."""
    c = load_contour(Path(__file__).resolve().parents[2] / "samples" / "screwdriver.json")
    got = _seed_polish.polish(c, "2s", 0.4791057209839566, 0.5208897460429988, 0)
    assert got is not None
    g = np.asarray(got) * 48
    assert g[0] == pytest.approx(22.997183398089, abs=1e-11) and abs(g[0] + g[1] - 48.0) < 1e-12
    _, jac = _seed_polish.system_and_jacobian(c, "2s", *got)
    assert np.max(np.abs(jac[0])) < 1e-12 * np.max(np.abs(jac[1]))  # the symmetric field's gradient vanishes
