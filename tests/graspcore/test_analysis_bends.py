"""Tight bends: analysed on a seed grid refined where the tangent turns fast, not refused."""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from graspcore.analysis import SEED_GRID_MAX, analyze, max_curvature, seed_fields, seed_grid_size, seed_nodes
from graspcore.contour import Contour
from graspcore.cspace import GridFields, grid_fields_at
from graspcore.formats import load_contour
from graspcore.jaws import jaw_profile
from graspcore.seeds import find_seeds_with_notes

ROOT = Path(__file__).resolve().parents[2]
KIDNEY = np.array(json.loads((ROOT / "samples" / "kidney.json").read_text())["control_points"])
# 40 perturbations of the kidney (5 of its 40 control points moved by up to 6 mm per
# coordinate, seed 6); these 5 bend tighter than the 1024 grid resolves and were refused
# (the "random 6 mm perturbations of the kidney sample")
REFUSED_BEFORE = (0, 7, 9, 27, 30)


@cache
def _perturbed() -> dict[int, Contour]:
    rng = np.random.default_rng(6)
    out = {}
    for i in range(40):
        q = KIDNEY.copy()
        j = rng.choice(len(KIDNEY), 5, replace=False)
        q[j] += rng.uniform(-6e-3, 6e-3, (5, 2))
        out[i] = Contour.from_control_points(q)
    return out


def _signature(fields: GridFields) -> list[tuple[str, str, float, float]]:
    c = fields.contour
    seeds, _ = find_seeds_with_notes(fields, hull_starts=jaw_profile(c, 180).type1_starts())
    return sorted((sd.type, sd.kind, round(float(sd.grasp.u[0]), 7), round(float(sd.grasp.u[1]), 7)) for sd in seeds)


def _reference(c: Contour) -> GridFields:
    """A denser search: the nodes of the 512 grid with every cell halved (about 2 100 nodes)."""
    u = seed_nodes(c, 512)
    mid = 0.5 * (u + np.append(u[1:], 1.0 + u[0]))
    return grid_fields_at(c, c.frame(np.sort(np.mod(np.concatenate([u, mid]), 1.0))))


def test_exactly_these_five_bend_too_tightly_for_the_uniform_grid() -> None:
    tight = [i for i, c in _perturbed().items() if 0.8 * c.perimeter * max_curvature(c) > SEED_GRID_MAX]
    assert tuple(tight) == REFUSED_BEFORE


@pytest.mark.timeout(120)
@pytest.mark.parametrize("index", REFUSED_BEFORE)
def test_a_tight_bend_is_analysed_with_the_seeds_of_a_denser_search(index: int) -> None:
    c = _perturbed()[index]
    an = analyze(c)
    ref = _signature(_reference(c))
    got = sorted((sd.type, sd.kind, round(float(sd.grasp.u[0]), 7), round(float(sd.grasp.u[1]), 7)) for sd in an.seeds)
    assert got == ref and len(ref) >= 100
    assert any(sd.type == "1" and sd.on_hull for sd in an.seeds)


@pytest.mark.timeout(120)
@pytest.mark.parametrize("index", REFUSED_BEFORE)
def test_the_seeds_do_not_depend_on_the_grid(index: int) -> None:
    """Bases 256 and 512 (each refined at the bend) find the dense search's seeds. Case 7 has
    a 2s minimum (u2 5e-5 before the knot 35/40) and a 2a regular point (u1 2e-5 after the
    knot 4/40) where the critical field's slope jumps a hundredfold across the knot: the
    starts of the cells the knot crosses lay on the wrong side until each got a twin across
    the knot (:func:`graspcore.seeds._knot_side_starts`)."""
    c = _perturbed()[index]
    ref = _signature(_reference(c))
    assert _signature(seed_fields(c, 256)) == ref
    assert _signature(seed_fields(c, 512)) == ref


@pytest.mark.parametrize("index", REFUSED_BEFORE)
def test_no_cell_turns_more_than_the_uniform_grid_allows(index: int) -> None:
    c = _perturbed()[index]
    u = seed_nodes(c, 256)
    assert u.size > 256 and np.all(np.diff(u) > 0)
    ends = np.append(u, 1.0 + u[0])
    # 4 000 samples per cell, the bend's own cells included
    t = np.linspace(0.0, 1.0, 4001)
    uu = (ends[:-1, None] + t[None, :] * np.diff(ends)[:, None]).ravel()
    fr = c.frame(np.mod(uu, 1.0), with_s=False, with_dkappa=False)
    tx, ty = fr.t[:, 0].reshape(u.size, -1), fr.t[:, 1].reshape(u.size, -1)
    cross = tx[:, :-1] * ty[:, 1:] - ty[:, :-1] * tx[:, 1:]
    step = np.abs(np.arctan2(cross, tx[:, :-1] * tx[:, 1:] + ty[:, :-1] * ty[:, 1:]))
    assert float(np.max(step.sum(axis=1))) <= 1.25 * (1 + 1e-3)
    # and the cell lengths never exceed the uniform L / 256
    s = c.s_of_u(u)
    assert float(np.max(np.diff(np.append(s, c.perimeter)))) <= c.perimeter / 256 * (1 + 1e-9)


@pytest.mark.parametrize(
    "name", ["ellipse", "fig6_blob", "kidney", "plug", "screwdriver", "star", "wedge", "wedge_perturbed"]
)
def test_samples_keep_their_uniform_seed_grid(name: str) -> None:
    c = load_contour(ROOT / "samples" / f"{name}.json")
    n = seed_grid_size(c)
    u = seed_nodes(c)
    np.testing.assert_array_equal(u, c.u_of_s(np.arange(n) * (c.perimeter / n)))


def test_perturbation_7_keeps_its_knot_side_roots_at_every_base() -> None:
    """The two roots next to knots, by value: found at bases 256, 512 and 1024 alike."""
    c = _perturbed()[7]
    for base in (256, 512, 1024):
        sig = _signature(seed_fields(c, base))
        assert ("2s", "min", 0.6222248, 0.8749502) in sig
        assert ("2a", "regular", 0.1000221, 0.4912565) in sig
        assert len(sig) == 102
