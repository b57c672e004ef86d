"""The exact region count (graspcore.regions): a merge tree of the minima and saddles of S."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy import ndimage

from graspcore.analysis import Analysis, analyze
from graspcore.contour import Contour
from graspcore.cspace import friction_map, mirror_roots
from graspcore.regions import descend, merge_tree
from tests.graspcore.test_morph import load_sample

SAMPLES = sorted(p.stem for p in (Path(__file__).parents[2] / "samples").glob("*.json"))
GRIDS = (128, 256, 512, 1024)
MUS = np.round(np.arange(0.01, 1.5, 0.01), 2)


def random_contour(seed: int, n: int = 24, amp: float = 0.22) -> Contour:
    """A smooth random outline never used to tune anything: a radial curve with harmonics 2-5."""
    rng = np.random.default_rng(seed)
    th = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    r = np.ones(n)
    for k in range(2, 6):
        r += amp / k**0.5 * rng.uniform(-1.0, 1.0) * np.cos(k * th + rng.uniform(0.0, 2.0 * np.pi))
    pts = 0.04 * np.stack([r * np.cos(th) * rng.uniform(0.8, 1.2), r * np.sin(th)], axis=1)
    return Contour.from_control_points(pts)


def flood_fill_count(contour: Contour, mu: float, n: int, floor: float) -> int:
    """Independent reference: components of {S < μ} on an n × n grid, mirror images once.

    Right above a level where S along a V-shaped ridge is close to μ, the region is a lens thinner
    than a cell and the grid breaks it into specks; a speck holds no minimum, so components whose
    lowest node has S above ``floor`` (chosen with no minimum between it and μ) are not counted.
    """
    fm = friction_map(contour, n)
    labels, k = fm.region_labels(mu)
    roots = mirror_roots(labels, k)
    lowest = ndimage.minimum(fm.friction, labels, index=np.arange(1, k + 1))
    return len({int(roots[i]) for i in range(1, k + 1) if lowest[i - 1] < floor})


def test_ellipse_two_regions_below_the_saddles_one_above() -> None:
    a = analyze(load_sample("ellipse"), grid=128)
    mins = [sd for sd in a.seeds if sd.kind == "min"]
    saddles = [sd for sd in a.seeds if sd.kind == "saddle"]
    assert [sd.type for sd in mins] == ["1", "1"]
    assert len(saddles) == 2 and {sd.type for sd in saddles} == {"2a"}
    a_, b_ = 0.06, 0.04
    s_saddle = (a_**2 - b_**2) / (2 * a_ * b_)  # 0.416667, MATH.md
    tree = a.merge_tree
    np.testing.assert_array_equal(tree.births, [0.0, 0.0])
    assert tree.merges.size == 1 and tree.merges[0] == pytest.approx(s_saddle, abs=1e-5)
    assert tree.loops.size == 1 and tree.loops[0] == pytest.approx(s_saddle, abs=1e-5)  # the second chord
    assert a.regions(0.0) == 0
    assert a.regions(1e-6) == 2
    assert a.regions(s_saddle - 1e-4) == 2
    assert a.regions(s_saddle + 1e-4) == 1
    assert a.regions(1.5) == 1
    # the definition itself: a fine grid's components, mirror images once, away from the saddle
    assert flood_fill_count(a.contour, 0.2, 1024, 0.15) == 2
    assert flood_fill_count(a.contour, 0.7, 1024, 0.6) == 1


@pytest.fixture(scope="module")
def sample_counts() -> dict[str, dict[int, tuple[int, ...]]]:
    out: dict[str, dict[int, tuple[int, ...]]] = {}
    for name in SAMPLES:
        c = load_sample(name)
        out[name] = {g: tuple(int(x) for x in analyze(c, grid=g).merge_tree.counts(MUS)) for g in GRIDS}
    return out


@pytest.mark.parametrize("name", SAMPLES)
def test_count_is_the_same_at_every_grid(sample_counts: dict[str, dict[int, tuple[int, ...]]], name: str) -> None:
    by_grid = sample_counts[name]
    assert len(set(by_grid.values())) == 1, {g: by_grid[g][::10] for g in GRIDS}
    assert max(by_grid[128]) >= 1


@pytest.mark.parametrize("seed", [101, 202, 303])
def test_count_is_the_same_at_every_grid_on_unseen_contours(seed: int) -> None:
    c = random_contour(seed)
    counts = {g: tuple(analyze(c, grid=g).merge_tree.counts(MUS).tolist()) for g in GRIDS}
    assert len(set(counts.values())) == 1


def _never_more_than_minima(a: Analysis) -> None:
    births = np.array([0.0 if sd.type == "1" else sd.grasp.friction for sd in a.seeds if sd.kind == "min"])
    for mu in MUS:
        n = a.regions(float(mu))
        assert 1 <= n <= int(np.sum(births < mu)) or (n == 0 and not np.any(births < mu))


@pytest.mark.parametrize("name", SAMPLES)
def test_count_never_exceeds_the_minima_below_mu(name: str) -> None:
    _never_more_than_minima(analyze(load_sample(name), grid=128))


def test_count_never_exceeds_the_minima_below_mu_on_unseen_contours() -> None:
    for seed in (11, 12, 13):
        _never_more_than_minima(analyze(random_contour(seed), grid=128))


@pytest.mark.parametrize(
    ("shape", "mu", "floor", "want"),
    [
        ("kidney", 0.312, 0.25, 2),
        ("plug", 0.623, 0.6, 7),
        ("random:4", 0.355, 0.34, 4),
    ],
)
def test_count_agrees_with_a_fine_flood_fill(shape: str, mu: float, floor: float, want: int) -> None:
    c = random_contour(int(shape.split(":")[1])) if shape.startswith("random:") else load_sample(shape)
    a = analyze(c, grid=128)
    # μ and the floor lie between critical values of S (no birth or merge in [floor, μ])
    crit = np.array([sd.grasp.friction for sd in a.seeds if sd.kind != "regular"])
    assert not np.any((crit > floor - 0.005) & (crit < mu + 0.005))
    assert a.regions(mu) == want
    assert flood_fill_count(c, mu, 2048, floor) == want


def test_wedge_family_of_minima_joins_where_it_spills() -> None:
    """Mirror pairs on the straight sides of the wedge are a continuum of minima at S = tan 30°;
    it is one node, and its flat bottom spills into the type 1 regions at its own level."""
    a = analyze(load_sample("wedge"), grid=128)
    tree = a.merge_tree
    assert tree.births.size == 7  # six type 1 seeds and the one family
    assert tree.births[-1] == pytest.approx(np.tan(np.pi / 6), abs=1e-6)
    assert a.regions(0.6) == 1 and a.regions(1.2) == 1
    assert flood_fill_count(a.contour, 1.039, 1024, 0.95) == 1


def test_descend_ends_at_a_type1_seed() -> None:
    c = load_sample("ellipse")
    # a chord near the minor axis (u = 1/4 and 3/4 are its ends): S falls to 0 there
    ends, s, ok = descend(c, np.array([[0.26, 0.77]]))
    assert ok[0] and s[0] < 1e-9
    np.testing.assert_allclose(np.sort(ends[0]), [0.25, 0.75], atol=1e-6)


def test_json_and_cli_table_carry_mu_and_regions(tmp_path: Path) -> None:
    from graspcore.cli import main

    out = tmp_path / "a.json"
    assert (
        main(
            [
                "analyze",
                str(Path(__file__).parents[2] / "samples" / "ellipse.json"),
                "--mu",
                "0.5",
                "--grid",
                "64",
                "--json",
                str(out),
            ]
        )
        == 0
    )
    doc = json.loads(out.read_text())
    assert doc["mu"] == 0.5 and doc["regions"] == 1
    assert doc["merge_tree"]["births"] == [0.0, 0.0]
    assert doc["merge_tree"]["merges"][0] == pytest.approx(0.416667, abs=1e-5)


def test_merge_tree_without_saddles() -> None:
    a = analyze(load_sample("ellipse"), grid=64)
    tree = merge_tree(a.contour, [sd for sd in a.seeds if sd.kind == "min"])
    assert tree.count(0.5) == 2 and tree.merges.size == 0


def test_critical_set_is_left_out_of_the_diagonal_band() -> None:
    """Within two knot spans of the diagonal the critical set is not resolved: not reported."""
    from graspcore.curves import CRITICAL_BAND_SPANS

    for name in ("ellipse", "fig6_blob", "kidney"):
        a = analyze(load_sample(name), grid=128)
        L = a.contour.perimeter
        band = a.curves.diagonal_band
        assert band == pytest.approx(CRITICAL_BAND_SPANS * L / a.contour.n_control)
        pts = np.concatenate(a.curves.critical)
        d = np.abs(pts[:, 0] - pts[:, 1])
        assert np.min(np.minimum(d, L - d)) >= band
        assert all(p.shape[0] >= 2 for p in a.curves.critical)
