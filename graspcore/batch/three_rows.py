"""Catalogue rows of a thumb-and-pair design (``"finger": "thumb_pair"``; :mod:`graspcore.three`).

The columns are the two-finger ones, read for three fingers: ``n_type1`` counts the μ* = 0
families (frictionless equilibrium), ``n_type2_min`` the minima with μ* > 0, ``best_S`` and
``min_mu_to_hold`` the least μ* of the seeds, ``fc_fraction`` the share of grid cells with
μ* < μ. The reach of a thumb and pair is not modelled yet: the reachable columns stay empty and
``best_reachable_reason`` says so.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from graspcore.batch.spec import DesignSpec
from graspcore.contour import Contour
from graspcore.three import three_map, three_seeds

NOT_CHECKED = "thumb and pair: reach and simulation not modelled"


def thumb_pair_row(row: dict[str, Any], contour: Contour, spec: DesignSpec, grid: int) -> dict[str, Any]:
    """Fill ``row`` with the thumb-and-pair figures of ``contour`` for ``spec`` (its spacing)."""
    assert spec.spacing is not None
    tm = three_map(contour, spec.spacing, grid)
    seeds = three_seeds(contour, spec.spacing, grid, tm=tm)
    best = min((sd.mu_star for sd in seeds), default=None)
    row.update(
        analysed_on=f"part (thumb and pair, spacing {spec.spacing:g} m)",
        perimeter=contour.perimeter,
        n_control=contour.n_control,
        n_seeds=len(seeds),
        n_type1=sum(1 for sd in seeds if sd.mu_star == 0),
        n_type2_min=sum(1 for sd in seeds if sd.mu_star > 0),
        best_S=best if best is not None and np.isfinite(best) else None,
        min_mu_to_hold=best if best is not None and np.isfinite(best) else None,
        n_reachable=0,
        fc_fraction=float(np.mean(tm.mu_star < spec.mu)),
        best_reachable_reason=NOT_CHECKED,
        sim_held=None,
    )
    return row
