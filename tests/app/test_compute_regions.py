"""The panel's region count (app.compute.region_count): exact, from the merge tree, never blocking."""

from __future__ import annotations

import pytest

from app import compute
from app.samples import load_samples


def test_region_count_is_none_until_the_tree_is_built_then_exact(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(compute, "USE_PROCESS", False)  # analyse in this process
    contour = load_samples()["fig6_blob"].contour
    assert compute.region_count(contour, 0.1) is None  # the fast lane never computes it
    res = compute.full(contour, 64)
    tree = compute.merge_tree(res)
    assert tree is not None
    # fig6_blob: four type 1 regions; pairs join at 0.108; the 2a seed's region lives in (0.200, 0.212)
    assert [compute.region_count(contour, mu) for mu in (0.1, 0.15, 0.205, 0.3)] == [4, 2, 3, 2]
    # the tree does not depend on the grid: another grid's result reuses it
    assert compute.merge_tree(compute.full(contour, 128)) is tree
