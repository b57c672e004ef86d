"""The friction sweep: how the force-closure regions {S < μ} appear and merge as μ grows.

A region of {S < μ} is born where μ passes a local minimum of S: at μ = 0 for the type 1
seeds (S = 0) and at μ = S for each type 2 minimum. Those birth values are exact (they are
the refined seeds' S); :func:`friction_sweep` puts them beside the region count of the grid.

The exact count comes from the merge tree (:mod:`graspcore.regions`): regions are born at the
minima's S and join at the saddles' S, both exact, so the count is a step function of μ whose
steps sit at those values and it is the same at every grid; :func:`friction_sweep` samples it
(``regions``) and :meth:`FrictionSweep.steps` gives its exact steps.

The grid count (:meth:`graspcore.cspace.CSpaceMap.count_regions`) is the literal number of
connected components of the sampled set. Right above a type 2 minimum's S the new region is
a thin lens around the ridge (S is V-shaped across it), thinner than a grid cell along most of
its length, so the grid sees it as several fragments, or none: the grid count jumps just
above S, but by a grid-dependent amount. The *seeded* count counts regions that hold a seed
grasp: each minimum with S < μ is a region, and two minima are one region where the grid
joins them (a region too thin to hold a grid node still counts, as its minimum exists).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from graspcore._types import FloatArray
from graspcore.cspace import CSpaceMap, mirror_roots
from graspcore.regions import MergeTree
from graspcore.seeds import Seed

IntArray = NDArray[np.int64]


@dataclass(frozen=True, eq=False)
class FrictionSweep:
    """Region counts against μ and the exact birth values.

    Attributes
    ----------
    mu : (m,) sampled friction coefficients (increasing).
    counts : (m,) grid count of distinct regions (mirror images across s1 = s2 counted once).
    seeded : (m,) regions holding a seed grasp (see the module docstring).
    births : (k,) μ at which each region is born, sorted: 0 for each type 1 seed, S for each
        type 2 minimum.
    birth_types : (k,) seed type of each birth ("1", "2s", "2a").
    saddles : S of the type 2 saddles (where regions may merge), sorted.
    regions : (m,) exact number of distinct regions (from the merge tree; ``seeded`` if no tree
        was given).
    merges : S of the saddles where two regions join (exact), sorted; empty without a tree.
    """

    mu: FloatArray
    counts: IntArray
    seeded: IntArray
    births: FloatArray
    birth_types: tuple[str, ...]
    saddles: FloatArray
    regions: IntArray
    merges: FloatArray
    tree: MergeTree | None = None

    def steps(self, mu_max: float | None = None) -> tuple[FloatArray, IntArray]:
        """The exact count as a step function: (μ of each step, count just above it), starting
        at (0, 0); from the merge tree (the sampled ``regions`` without one)."""
        top = float(self.mu[-1]) if mu_max is None else float(mu_max)
        if self.tree is None:
            return self.mu.copy(), self.regions.copy()
        xs, ys = [0.0], [0]
        for s, _, n in self.tree.events(top):
            if xs[-1] == s:
                ys[-1] = n
            else:
                xs.append(s)
                ys.append(n)
        return np.array(xs), np.array(ys, dtype=np.int64)

    def type2_births(self) -> FloatArray:
        """Birth values of the type 2 minima (μ > 0)."""
        return np.array([b for b, t in zip(self.births, self.birth_types, strict=True) if t != "1"])

    def born_below(self, mu: float) -> int:
        """Number of minima whose region exists at μ (births strictly below μ)."""
        return int(np.sum(self.births < mu))


def birth_values(seeds: Sequence[Seed]) -> tuple[FloatArray, tuple[str, ...]]:
    """Exact μ of each region's birth: 0 for type 1 seeds, S for type 2 minima (sorted)."""
    pairs = sorted((0.0 if sd.type == "1" else float(sd.grasp.friction), sd.type) for sd in seeds if sd.kind == "min")
    return np.array([p[0] for p in pairs], dtype=np.float64), tuple(p[1] for p in pairs)


def _grasp_roots(labels: NDArray[np.int32], k: int) -> NDArray[np.intp]:
    """Per label (0..k) the representative label of its grasp region (a region and its mirror
    image across s1 = s2 are the same grasps)."""
    return mirror_roots(labels, k)


def _node_of(cmap: CSpaceMap, s: ArrayLike) -> tuple[int, int]:
    n = cmap.n
    i, j = (np.rint(np.asarray(s) / cmap.perimeter * n).astype(np.intp) % n).tolist()
    return int(i), int(j)


def _seed_label(cmap: CSpaceMap, labels: NDArray[np.int32], seed: Seed, mu: float) -> int:
    """Grid label of the region around a seed at μ: the node nearest the seed, else the
    lowest-S node of its 3 x 3 neighbourhood inside the region; 0 if none."""
    i, j = _node_of(cmap, seed.grasp.s)
    n = cmap.n
    if labels[i, j] > 0:
        return int(labels[i, j])
    best, best_s = 0, np.inf
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            a, b = (i + di) % n, (j + dj) % n
            s = float(cmap.friction[a, b])
            if labels[a, b] > 0 and s < mu and s < best_s:
                best, best_s = int(labels[a, b]), s
    return best


def seeded_region_count(cmap: CSpaceMap, seeds: Sequence[Seed], mu: float) -> int:
    """Regions of {S < μ} holding a seed grasp (a minimum with S < μ), as distinct grasps."""
    labels, k = cmap.region_labels(mu)
    return _seeded(cmap, seeds, mu, labels, _grasp_roots(labels, k))


def _seeded(
    cmap: CSpaceMap, seeds: Sequence[Seed], mu: float, labels: NDArray[np.int32], roots: NDArray[np.intp]
) -> int:
    regions: set[int] = set()
    alone = 0
    for sd in seeds:
        if sd.kind != "min" or not sd.grasp.friction < mu:
            continue
        lab = _seed_label(cmap, labels, sd, mu)
        if lab == 0:
            alone += 1  # the region exists but holds no grid node yet
        else:
            regions.add(int(roots[lab]))
    return len(regions) + alone


def friction_sweep(
    cmap: CSpaceMap,
    seeds: Sequence[Seed],
    mu_max: float = 1.5,
    steps: int = 151,
    mu: FloatArray | None = None,
    tree: MergeTree | None = None,
) -> FrictionSweep:
    """Region counts of {S < μ} for μ from 0 to ``mu_max`` and the exact birth values.

    Parameters
    ----------
    cmap : the S grid.
    seeds : the analysis' seeds (minima give the births, type 2 saddles the merge levels).
    mu_max, steps : the sampled μ (``linspace(0, mu_max, steps)``) unless ``mu`` is given.
    mu : explicit increasing μ values.
    tree : the analysis' merge tree (``Analysis.merge_tree``), for the exact count.
    """
    mus = np.linspace(0.0, float(mu_max), int(steps)) if mu is None else np.asarray(mu, dtype=np.float64)
    counts = np.zeros(mus.size, dtype=np.int64)
    seeded = np.zeros(mus.size, dtype=np.int64)
    for idx, m in enumerate(mus):
        labels, k = cmap.region_labels(float(m))
        roots = _grasp_roots(labels, k)
        counts[idx] = len(set(roots[1:].tolist())) if k else 0
        seeded[idx] = _seeded(cmap, seeds, float(m), labels, roots)
    births, types = birth_values(seeds)
    saddles = np.sort(np.array([float(sd.grasp.friction) for sd in seeds if sd.type != "1" and sd.kind == "saddle"]))
    regions = tree.counts(mus).astype(np.int64) if tree is not None else seeded.copy()
    merges = tree.merges.copy() if tree is not None else np.zeros(0)
    return FrictionSweep(
        mu=mus,
        counts=counts,
        seeded=seeded,
        births=births,
        birth_types=types,
        saddles=saddles,
        regions=regions,
        merges=merges,
        tree=tree,
    )
