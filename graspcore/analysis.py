"""One call from a contour to everything the views draw: ``analyze(contour) -> Analysis``."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from graspcore.contour import Contour
from graspcore.cspace import CSpaceMap, grid_fields
from graspcore.curves import CurveSets, curve_sets
from graspcore.jaws import JawProfile, jaw_profile
from graspcore.seeds import Seed, find_seeds

DEFAULT_GRID = 256
# Seed candidates come from a grid at least this fine, whatever the display grid.
SEED_GRID_MIN = 128
MU_STATIC = 0.05


@dataclass(frozen=True, eq=False)
class Analysis:
    """Immutable result of :func:`analyze`.

    Attributes
    ----------
    contour : the analysed contour.
    grid : C-space grid size n.
    cspace : S, α and feasibility on the n × n grid.
    curves : symmetry, anti-symmetry and critical sets (exact points).
    seeds : type 1 seeds and type 2 points, most stable first.
    jaw : the parallel-jaw C-space.
    mu_static : μ of the static stability figures.
    timings : milliseconds per stage.
    """

    contour: Contour
    grid: int
    cspace: CSpaceMap
    curves: CurveSets
    seeds: tuple[Seed, ...]
    jaw: JawProfile
    mu_static: float
    timings: dict[str, float] = field(default_factory=dict)

    def minima(self) -> tuple[Seed, ...]:
        """The seed grasps proper: type 1 seeds and type 2 minima."""
        return tuple(sd for sd in self.seeds if sd.kind == "min")

    def to_dict(self) -> dict[str, object]:
        return {
            "perimeter": self.contour.perimeter,
            "size": self.contour.size,
            "grid": self.grid,
            "mu_static": self.mu_static,
            "contour": self.contour.to_dict(),
            "seeds": [sd.to_dict() for sd in self.seeds],
        }


def analyze(
    contour: Contour, grid: int = DEFAULT_GRID, mu_static: float = MU_STATIC, jaw_samples: int = 180
) -> Analysis:
    """Full analysis of a contour's grasp C-space.

    Parameters
    ----------
    contour : the object outline.
    grid : C-space grid nodes per side (display resolution; seeds are refined on the spline
        whatever the grid).
    mu_static : friction at which the static safe ranges are measured.
    jaw_samples : jaw angles sampled for the parallel-jaw profile.
    """
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    fields = grid_fields(contour, grid)
    cmap = fields.cspace
    t1 = time.perf_counter()
    curves = curve_sets(fields)
    t2 = time.perf_counter()
    seed_fields = fields if grid >= SEED_GRID_MIN else grid_fields(contour, SEED_GRID_MIN)
    seeds = find_seeds(seed_fields, mu_static=mu_static)
    t3 = time.perf_counter()
    jaw = jaw_profile(contour, jaw_samples)
    t4 = time.perf_counter()
    timings.update(
        grid=(t1 - t0) * 1e3, curves=(t2 - t1) * 1e3, seeds=(t3 - t2) * 1e3, jaw=(t4 - t3) * 1e3, total=(t4 - t0) * 1e3
    )
    return Analysis(
        contour=contour,
        grid=grid,
        cspace=cmap,
        curves=curves,
        seeds=seeds,
        jaw=jaw,
        mu_static=mu_static,
        timings=timings,
    )
