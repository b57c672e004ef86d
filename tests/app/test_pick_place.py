"""Pick, carry and place around other objects: a wall the carry goes around, jerk-limited
timing, a blocked grasp, and the command line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, Polygon

from app.arm.pick_place import PickPlacePlan, PlanningError, plan_pick_place
from app.arm.pick_place_cli import main
from app.arm.timing import LIMITS
from graspcore.grasp import grasp_at_s
from graspcore.gripper import thin
from graspcore.scene import Scene, parse_scene

W, H = 0.04, 0.03
WALL_HEIGHT = 0.15  # above the 60 mm lift: the carry must go around it
PLACE = (0.55, 0.2, 0.0)


def box(w: float, h: float) -> dict[str, object]:
    return {"kind": "polygon", "vertices": [[-w / 2, -h / 2], [w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2]]}


def wall_scene() -> dict[str, object]:
    """The part in front of a wall of three tall blocks (x 0.45 .. 0.65 at y = 0); the place behind it."""
    objs = [{"contour": box(W, H), "pose": [0.55, -0.2, 0.0], "height": 0.02, "name": "part"}]
    for k, x in enumerate((0.4833, 0.55, 0.6167)):
        objs.append({"contour": box(0.0667, 0.02), "pose": [x, 0.0, 0.0], "height": WALL_HEIGHT, "name": f"block {k}"})
    return {"objects": objs}


@pytest.fixture(scope="module")
def planned() -> tuple[Scene, PickPlacePlan, dict]:
    scene = parse_scene(wall_scene())
    g = grasp_at_s(scene.objects[0].contour, W / 2, W + H + W / 2)
    plan = plan_pick_place(scene, 0, g, PLACE, thin(0.004), mu=0.3)
    return scene, plan, plan.to_json(rate=120.0)


def test_the_carry_goes_around_the_wall_with_clearance_everywhere(planned: tuple[Scene, PickPlacePlan, dict]) -> None:
    scene, plan, js = planned
    assert js["held"] and min(js["clearance"]) >= 0.0
    # an independent check of every sample against the footprints, from the JSON alone
    walls = [o.footprint() for o in scene.objects[1:]]
    outline = np.asarray(scene.objects[0].contour.dense_points)
    crossed_at: list[float] = []
    prev_y = None
    for pose, tips in zip(js["object_pose"], js["fingertips"], strict=True):
        x, y, z, qw, _, _, qz = pose
        th = 2.0 * np.arctan2(qz, qw)
        c, s = np.cos(th), np.sin(th)
        body = Polygon(outline @ np.array([[c, s], [-s, c]]) + [x, y])
        if z < WALL_HEIGHT:
            assert all(shapely.intersection(body, w).area < 1e-12 for w in walls)
        for tip in tips:
            if tip[2] - 0.005 < WALL_HEIGHT:
                assert all(not w.contains(Point(tip[0], tip[1])) for w in walls)
        if prev_y is not None and (prev_y < 0) != (y < 0):
            crossed_at.append(x)
        prev_y = y
    # it crossed the wall's line beside the wall, not through it
    assert crossed_at and all(abs(x - 0.55) > 0.1 + W / 2 for x in crossed_at)
    assert js["object_pose"][-1][:3] == pytest.approx([PLACE[0], PLACE[1], 0.0], abs=1e-9)
    carry = [p for p in js["phases"] if p["name"] == "carry"]
    assert len(carry) == 1 and plan.path.phases()[5][0] == "carry"
    assert sum(1 for s in plan.path.segments if s.name == "carry") >= 2  # planned, not straight


def test_the_timing_is_jerk_limited_and_rests_between_segments(planned: tuple[Scene, PickPlacePlan, dict]) -> None:
    _, plan, _ = planned
    t = np.linspace(0.0, plan.path.duration, 4001)
    _, vel, acc = plan.path.at(t)
    assert np.all(np.abs(vel) <= LIMITS[:, 0] * (1 + 1e-6))
    assert np.all(np.abs(acc) <= LIMITS[:, 1] * (1 + 1e-6))
    ends = np.array([s.t1 for s in plan.path.segments])
    _, v_end, _ = plan.path.at(ends)
    assert np.abs(v_end).max() < 1e-9
    assert plan.path.duration == pytest.approx(plan.path.segments[-1].t1)


def test_a_grasp_blocked_by_a_neighbour_is_refused_with_the_reason() -> None:
    data = wall_scene()
    objs = data["objects"]
    assert isinstance(objs, list)
    objs.append({"contour": box(0.06, 0.02), "pose": [0.55, -0.2 + H / 2 + 0.012, 0.0], "height": 0.05, "name": "mug"})
    scene = parse_scene(data)
    g = grasp_at_s(scene.objects[0].contour, W / 2, W + H + W / 2)
    with pytest.raises(PlanningError, match="finger 2 would hit the mug on its way down"):
        plan_pick_place(scene, 0, g, PLACE, thin(0.004))
    with pytest.raises(PlanningError, match="the place pose overlaps the block 1"):
        plan_pick_place(parse_scene(wall_scene()), 0, g, (0.55, 0.0, 0.0), thin(0.004))


def test_the_command_line_writes_the_plan_or_says_why_not(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps(wall_scene()))
    out = tmp_path / "plan.json"
    base = [str(scene), "--object", "1", "--grasp", str(W / 2), str(W + H + W / 2), "--json", str(out)]
    assert main([*base, "--place", "0.55", "0.2", "0", "--rate", "30"]) == 0
    js = json.loads(out.read_text())
    n = len(js["t"])
    assert {"t", "joints", "fingertips", "object_pose", "clearance", "held"} <= set(js)
    assert len(js["object_pose"]) == len(js["clearance"]) == n and len(js["joints"]["shoulder"]) == n
    assert main([*base, "--place", "0.55", "0.0", "0"]) == 1
    assert "overlaps the block 1" in capsys.readouterr().err
    assert main([*base, "--place", "0.55", "0.2", "0", "--object", "9"]) == 2
    assert "--object must be between 1 and 4" in capsys.readouterr().err
    scene.write_text("{")
    assert main([*base, "--place", "0.55", "0.2", "0"]) == 2
    assert "not valid JSON" in capsys.readouterr().err


def test_a_fast_carry_slips_a_grasp_near_its_friction_limit_and_a_slow_one_keeps_it() -> None:
    """MuJoCo carries the box along the planned path: S = 0.29 at μ = 0.3 (the fingers 8.7 mm
    off the centre line) holds at the default speed and slips at 8×; a centred grasp (S = 0)
    holds at 8× too."""
    scene = parse_scene(wall_scene())
    contour = scene.objects[0].contour
    off = 0.0087
    near = grasp_at_s(contour, W / 2 - off / 2, W + H + W / 2 - off / 2)
    assert near.friction == pytest.approx(0.29, abs=1e-9)
    slow = plan_pick_place(scene, 0, near, PLACE, thin(0.004), mu=0.3, speed=1.0)
    fast = plan_pick_place(scene, 0, near, PLACE, thin(0.004), mu=0.3, speed=8.0)
    assert slow.simulation is not None and fast.simulation is not None
    assert slow.held and slow.simulation.outcome == "held" and max(slow.simulation.slip) < 0.2e-3
    assert not fast.held and fast.simulation.outcome == "slipped" and max(fast.simulation.slip) > 0.5e-3
    js = fast.to_json(rate=30.0)
    assert js["held"] is False and js["simulation"]["outcome"] == "slipped"
    # the slipped object is drawn where MuJoCo left it, not at the place pose
    end = np.array(js["object_pose"][-1][:2])
    assert float(np.hypot(*(end - PLACE[:2]))) > 1e-4
    centred = grasp_at_s(contour, W / 2, W + H + W / 2)
    assert plan_pick_place(scene, 0, centred, PLACE, thin(0.004), mu=0.3, speed=8.0).held
