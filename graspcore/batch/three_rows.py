"""Catalogue rows of a thumb-and-pair design (``"finger": "thumb_pair"``; :mod:`graspcore.three`).

The columns are the two-finger ones, read for three fingers: ``n_type1`` counts the μ* = 0
families (frictionless equilibrium), ``n_type2_min`` the minima with μ* > 0, ``best_S`` and
``min_mu_to_hold`` the least μ* of the seeds, ``fc_fraction`` the share of grid cells with
μ* < μ. The reach of a thumb and pair is not modelled yet: the reachable columns stay empty and
``best_reachable_reason`` says so. With ``simulate`` (``batch --simulate``) the best seed the
thumb and pair's thin fingers can sit on (least μ*, then the largest equilibrium share) is
squeezed and lifted in MuJoCo (:mod:`graspcore.physics.three`) at the design's μ and force:
``sim_held``. A trial that cannot be simulated raises, for the row's error column.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from graspcore.batch.spec import DesignSpec
from graspcore.contour import Contour
from graspcore.three import ThreeSeed, three_map, three_seeds

NOT_CHECKED = "thumb and pair: reach and simulation not modelled"
NOT_REACHED = "thumb and pair: reach not modelled"


def thumb_pair_row(
    row: dict[str, Any], contour: Contour, spec: DesignSpec, grid: int, simulate: bool = False
) -> dict[str, Any]:
    """Fill ``row`` with the thumb-and-pair figures of ``contour`` for ``spec`` (its spacing);
    ``simulate``: also the MuJoCo trial of its best seed the fingers fit (``sim_held``)."""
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
    if simulate:
        row.update(_simulated(contour, spec, seeds))
    return row


def _simulated(contour: Contour, spec: DesignSpec, seeds: list[ThreeSeed]) -> dict[str, Any]:
    """``sim_held`` and ``best_reachable_reason`` of the MuJoCo trial of the best seed the
    fingers fit (physics imported here: MuJoCo only with ``--simulate``)."""
    from graspcore.physics.three import build_three_model, fit_problem, run_three_trial, three_grasp

    assert spec.spacing is not None
    ranked = sorted((sd for sd in seeds if np.isfinite(sd.mu_star)), key=lambda sd: (sd.mu_star, -sd.margin))
    tm = build_three_model(contour, spec.gripper)
    for sd in ranked:
        g = three_grasp(contour, sd.s[0], sd.s[1], spec.spacing)
        if fit_problem(contour, g, tm.gripper) is None:
            r = run_three_trial(tm, g, spec.mu, spec.force)
            s = f"s1 = {sd.s[0]:.4g} m, s2 = {sd.s[1]:.4g} m, mu* = {sd.mu_star:.3g}"
            return {"sim_held": r.held, "best_reachable_reason": f"{NOT_REACHED}; simulated the best seed ({s})"}
    return {"sim_held": None, "best_reachable_reason": f"{NOT_REACHED}; the fingers fit on no seed to simulate"}
