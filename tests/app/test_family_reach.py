"""The app judges a family as the batch does: over its extent, on the part at the contacts."""

from __future__ import annotations

import threading
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from app.arm.planner import ObjectPose
from app.views.arm_view import ArmView, judge_seeds, part_map
from graspcore.analysis import analyze
from graspcore.families import FamilySeed, finger_offset
from graspcore.formats import load_contour
from graspcore.gripper import reachability, thin

KEYHOLE = Path(__file__).resolve().parents[2] / "samples" / "cad" / "keyhole.dxf"
GRIPPER = thin(radius=0.002, max_opening=0.04, stroke=0.015)  # the 2 mm / 40 mm design


def _circle(seeds: tuple[Any, ...]) -> FamilySeed:
    return next(sd for sd in seeds if isinstance(sd, FamilySeed) and sd.family_kind == "arcs")


def _view(part: Any) -> Any:
    """What ArmView._seed_reach reads of itself and of the tab."""
    snap = SimpleNamespace(contour=part)
    ctx = SimpleNamespace(session=SimpleNamespace(snapshot=lambda: snap), request_analysis=lambda: None)
    return SimpleNamespace(
        gripper=GRIPPER,
        pose=ObjectPose(),
        _lock=threading.RLock(),
        _seed_key=None,
        _seed_cache={},
        _judged=None,
        ctx=ctx,
    )


@pytest.mark.parametrize("radius", [0.0, 0.002])
def test_the_keyhole_circle_family_is_reached_through_its_horizontal_diameter(radius: float) -> None:
    """With point fingers its representative (at the junction corner, where a 2 mm finger
    hits the stem) is not reachable; judged over the family, the seed table's verdict is
    reachable, through the horizontal diameter, contacts (±10 mm, 0) on the part. The same
    with disc fingers: the analysis of the 2 mm offset (centres on the 12 mm circle), judged
    on the part at the contacts."""
    part = load_contour(KEYHOLE)
    analysed = part if radius == 0 else finger_offset(part, radius)
    an = analyze(analysed, grid=128)
    circle = _circle(an.seeds)
    on_part = part_map(an, part, radius)
    assert (on_part is None) == (radius == 0)
    if radius == 0:  # the one point the app used to judge
        assert not reachability(part, circle.grasp, GRIPPER).reachable

    seeds = list(an.seeds)
    judged = judge_seeds(seeds, analysed, GRIPPER, None if radius == 0 else part, on_part)
    g, reach = judged[seeds.index(circle)]
    assert reach.reachable
    pts = g.points[np.argsort(g.points[:, 0])]
    np.testing.assert_allclose(pts, [[-0.01, 0.0], [0.01, 0.0]], atol=1e-9)

    # and the arm view's seed table says so (gripper and arm)
    res = SimpleNamespace(contour=analysed, seeds=an.seeds, analysis=an)
    got = ArmView._seed_reach(_view(part), res)  # type: ignore[arg-type]
    verdict = got[int(circle.rank)]
    assert verdict.reachable and verdict.label == ""
    np.testing.assert_allclose(verdict.grasp.points[np.argsort(verdict.grasp.points[:, 0])], pts, atol=1e-12)


def test_the_stem_family_stays_unreachable() -> None:
    """The stem's walls are 6 mm apart, under the smallest opening: no member, and the verdict
    keeps the representative's reason."""
    part = load_contour(KEYHOLE)
    an = analyze(part, grid=128)
    stem = next(sd for sd in an.seeds if isinstance(sd, FamilySeed) and sd.family_kind == "edges")
    seeds = list(an.seeds)
    g, reach = judge_seeds(seeds, part, GRIPPER)[seeds.index(stem)]
    assert not reach.reachable and g is stem.grasp
