"""The scene on the arm's table in a real browser: a neighbour added from the samples is drawn
with its gizmo, a neighbour at a finger's way down marks the selected seed in the seed table and
frees it 40 mm away, and "Plan pick and place" plays the motion and says how the carry went."""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import pytest

from app.arm.planner import ObjectPose, object_origin
from app.server import App
from app.views.scene_view import neighbour, scene_pose
from graspcore.formats import parse_contour
from graspcore.grasp import evaluate_grasp
from graspcore.gripper import placement
from tests.e2e.conftest import open_tab

pytestmark = pytest.mark.browser

SQUARE = b'{"kind": "polygon", "vertices": [[-0.006, -0.006], [0.006, -0.006], [0.006, 0.006], [-0.006, 0.006]]}'


def _nodes(page: Any) -> list[str]:
    return page.evaluate("() => Object.keys(window.__viserSceneTree.getState())")


def test_scene_neighbours_block_seeds_and_the_pick_and_place_plays(browser: Any, server: App) -> None:
    tab = open_tab(browser, server, 90.0, nodes=("/cspace/heat", "/arm/object/body"))
    page, capp = tab.page, tab.app
    arm, sv = capp.arm, capp.arm.scene_view
    page.set_viewport_size({"width": 640, "height": 420})  # software WebGL: keep the browser's share small
    page.get_by_text("Scene on the arm's table").click()
    tab.click_button(sv.add_button)
    page.wait_for_function("() => '/arm/scene/n1/body' in window.__viserSceneTree.getState()", timeout=10000)
    assert "/arm/scene/h1" in _nodes(page) and len(sv.neighbours) == 1
    sv.remove(0)

    # a 12 mm square post on the selected seed's finger 2, then 40 mm further out along the jaw
    snap = capp.session.snapshot()
    g = evaluate_grasp(snap.contour, *snap.selection.u)
    pl = placement(snap.contour, g, arm.gripper)
    e = pl.axis / np.linalg.norm(pl.axis)
    pose = arm.pose
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    turn = np.array([[c, -s], [s, c]])
    at = turn @ (np.asarray(pl.finger_centres[1]) - object_origin(snap.contour)) + [pose.x, pose.y]
    out = turn @ e
    post = parse_contour(SQUARE, "post.json")
    sv.add(neighbour(post, "post", (float(at[0] + 0.012 * out[0]), float(at[1] + 0.012 * out[1])), height=0.05))
    tab.wait_text("finger 2 would hit the post")
    away = at + 0.052 * out
    sv.move(0, scene_pose(ObjectPose(float(away[0]), float(away[1]), 0.0), object_origin(post)))
    page.wait_for_function("() => !document.body.innerText.includes('would hit the post')", timeout=15000)

    # plan and play the pick and place to a free spot
    tab.click_button(sv.plan_button)
    tab.wait_text("Planned:", timeout=30.0)
    assert sv.outcome is not None and sv.outcome.plan is not None
    tab.wait_text("the carry kept the grasp" if sv.outcome.plan.held else "the carry slipped")
    deadline = time.monotonic() + 15  # the motion plays to its end, then Replay is enabled
    while sv.replay.disabled and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not sv.replay.disabled and not sv.playing
    page.close()
