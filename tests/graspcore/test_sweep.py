"""The friction sweep (graspcore.sweep): regions are born at the S of the minima."""

from __future__ import annotations

import numpy as np
import pytest

from graspcore.analysis import Analysis, analyze
from graspcore.cspace import friction_map
from graspcore.sweep import birth_values, friction_sweep, seeded_region_count
from tests.graspcore.test_morph import load_sample

# samples/README.md: the type 2 minima of the two figures' shapes
TYPE2_MIN = {"fig6_blob": ("2a", 0.200025), "wedge_perturbed": ("2s", 0.521764)}
FINE = 512


@pytest.fixture(scope="module", params=sorted(TYPE2_MIN))
def shape(request: pytest.FixtureRequest) -> tuple[str, Analysis]:
    name = str(request.param)
    return name, analyze(load_sample(name), grid=256)


def test_birth_values_are_the_s_of_the_minima(shape: tuple[str, Analysis]) -> None:
    name, a = shape
    births, types = birth_values(a.seeds)
    n1 = sum(1 for sd in a.seeds if sd.type == "1")
    assert types.count("1") == n1 and np.all(births[:n1] == 0.0)
    type2 = [sd for sd in a.seeds if sd.type != "1" and sd.kind == "min"]
    np.testing.assert_array_equal(births[n1:], np.sort([sd.grasp.friction for sd in type2]))
    want_type, want_s = TYPE2_MIN[name]
    assert types[n1:] == (want_type,)
    assert births[n1] == pytest.approx(want_s, abs=2e-6)


def test_fine_grid_count_jumps_just_above_each_type2_minimum(shape: tuple[str, Analysis]) -> None:
    _, a = shape
    fine = friction_map(a.contour, FINE)
    sweep = friction_sweep(a.cspace, a.seeds, mu_max=1.0, steps=41)
    for s in sweep.type2_births():
        # the grid has no node in the new region below its birth; just above, it has
        assert fine.count_regions(s + 1e-3) > fine.count_regions(s - 1e-3)
        assert fine.count_regions(s - 1e-3) == fine.count_regions(s - 1e-2)  # no earlier jump nearby
        # counting regions that hold a minimum: exactly one more, exactly at S
        assert seeded_region_count(fine, a.seeds, s + 1e-9) == seeded_region_count(fine, a.seeds, s - 1e-9) + 1


def test_sweep_counts(shape: tuple[str, Analysis]) -> None:
    _, a = shape
    sw = friction_sweep(a.cspace, a.seeds, mu_max=1.5, steps=31)
    assert sw.mu[0] == 0.0 and sw.mu[-1] == pytest.approx(1.5)
    assert sw.counts[0] == 0 and sw.seeded[0] == 0  # nothing holds without friction
    n1 = sum(1 for t in sw.birth_types if t == "1")
    assert 1 <= sw.seeded[1] <= n1  # small μ: the type 1 regions (some merged)
    assert sw.seeded[-1] == 1  # large μ: everything joined
    assert sw.counts[-1] == 1
    assert np.all(np.diff(sw.saddles) >= 0)
    assert sw.born_below(0.0) == 0 and sw.born_below(2.0) == sw.births.size


def test_sweep_accepts_explicit_mu() -> None:
    a = analyze(load_sample("ellipse"), grid=128)
    sw = friction_sweep(a.cspace, a.seeds, mu=np.array([0.0, 0.05, 0.5]))
    assert sw.seeded.tolist() == [0, 2, 1]  # two type 1 seeds; joined past the 2a saddles at 0.417
    assert sw.type2_births().size == 0
