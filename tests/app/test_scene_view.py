"""The arm's table as a scene (issue 29, app side): the scene file round trip, a neighbour that
blocks seeds in the seed table and on the C-space hatch (and frees them 40 mm away), and the
pick-and-place plan of the "Plan pick and place" button."""

from __future__ import annotations

import json
import math
import re
import threading
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from app.arm.planner import ObjectPose, object_origin
from app.views.arm_view import ArmView
from app.views.scene_view import (
    PART_NAME,
    arm_scene,
    clutter_blocked,
    neighbour,
    object_pose,
    plan_in_scene,
    read_scene,
    scene_bytes,
    scene_pose,
    seed_clutter,
)
from graspcore.analysis import analyze
from graspcore.errors import ContourError
from graspcore.formats import parse_contour
from graspcore.grasp import grasp_at_s
from graspcore.gripper import plates, reach_mask, thin
from graspcore.scene import Scene

W, H = 0.04, 0.03  # the part: a 40 x 30 mm box
GRIPPER = thin(0.004)
PART_POSE = ObjectPose(0.55, -0.2, 0.0)


def box(w: float, h: float, x0: float = 0.0, y0: float = 0.0) -> Any:
    v = [[x0 - w / 2, y0 - h / 2], [x0 + w / 2, y0 - h / 2], [x0 + w / 2, y0 + h / 2], [x0 - w / 2, y0 + h / 2]]
    return parse_contour(json.dumps({"kind": "polygon", "vertices": v}).encode(), "box.json")


def mug_at(gap: float) -> Any:
    """A 60 x 20 mm, 50 mm tall 'mug' along the part's top face (+y), ``gap`` from it."""
    return neighbour(box(0.06, 0.02), "mug", (PART_POSE.x, PART_POSE.y + H / 2 + gap + 0.01), height=0.05)


def test_poses_and_the_scene_file_round_trip() -> None:
    # a part whose outline origin is off its bounding box: the two conventions differ
    part = box(W, H, 0.01, -0.02)
    p = ObjectPose(0.5, 0.1, math.radians(30.0))
    sp = scene_pose(p, object_origin(part))
    q = object_pose(sp, object_origin(part))
    assert (q.x, q.y, q.theta) == pytest.approx((p.x, p.y, p.theta), abs=1e-12)
    scene = arm_scene(part, p, (mug_at(0.02),))
    # the pose places the bounding-box centre at (x, y): the footprint is centred there
    c = scene.objects[0].footprint().envelope.centroid
    assert (c.x, c.y) == pytest.approx((p.x, p.y), abs=1e-9)

    back = read_scene(scene_bytes(scene))
    assert [o.name for o in back.objects] == [PART_NAME, "mug"]
    for a, b in zip(scene.objects, back.objects, strict=True):
        assert b.pose == pytest.approx(a.pose, abs=1e-12) and b.height == a.height
        np.testing.assert_allclose(b.outline(), a.outline(), atol=1e-12)
    assert scene_bytes(back) == scene_bytes(scene)
    # an uploaded scene reads no file of the server, only samples by their file name
    bad = {"objects": [{"contour": "/etc/hostname", "pose": [0, 0, 0], "height": 0.02}]}
    with pytest.raises(ContourError, match="inline or a sample's file name"):
        read_scene(json.dumps(bad).encode())
    with pytest.raises(ContourError, match="not valid JSON"):
        read_scene(b"{")


def _arm(part: Any, scene: Scene) -> Any:
    """What ArmView._seed_reach reads of itself, with the scene view's table."""
    snap = SimpleNamespace(contour=part)
    ctx = SimpleNamespace(session=SimpleNamespace(snapshot=lambda: snap), request_analysis=lambda: None)
    table = SimpleNamespace(neighbours=scene.objects[1:], version=id(scene), scene=lambda: scene)
    return SimpleNamespace(gripper=GRIPPER, pose=PART_POSE, _lock=threading.RLock(), _seed_key=None, _seed_cache={},
                           _judged=None, ctx=ctx, scene_view=table)  # fmt: skip


def test_a_neighbour_blocks_seeds_in_the_table_and_the_hatch_and_frees_them_40_mm_away() -> None:
    part = box(W, H)
    an = analyze(part, grid=64)
    res = SimpleNamespace(contour=part, seeds=an.seeds, analysis=an)
    near = arm_scene(part, PART_POSE, (mug_at(0.002),))
    far = arm_scene(part, PART_POSE, (mug_at(0.042),))

    # the seed table: the seeds across the top and bottom faces are blocked, with the reason
    got_near = ArmView._seed_reach(_arm(part, near), res)  # type: ignore[arg-type]
    got_far = ArmView._seed_reach(_arm(part, far), res)  # type: ignore[arg-type]
    across = [r for r, v in got_far.items() if v.grasp is not None and np.allclose(np.abs(v.grasp.points[:, 1]), H / 2)]
    assert across, "the box has a seed across its 30 mm faces"
    for rank in across:
        assert got_far[rank].reachable and got_far[rank].label == ""
        v = got_near[rank]
        assert not v.reachable and re.fullmatch(r"finger [12] would hit the mug", v.label)
        assert v.reason.startswith("Finger") and "mug on its way down" in v.reason
    # the seeds across the 40 mm faces stay free: the mug is beside neither of their fingers
    for rank, v in got_far.items():
        if rank not in across and v.reachable:
            assert got_near[rank].reachable

    # the same grasp, by hand: blocked 2 mm away, free 40 mm away
    g = grasp_at_s(part, W / 2, W + H + W / 2)
    blocked = seed_clutter(near, g, GRIPPER)
    assert blocked is not None and blocked.label == "finger 2 would hit the mug"
    assert seed_clutter(far, g, GRIPPER) is None

    # the C-space hatch: cell for cell what clutter_reach says, on the reachable cells (thin
    # fingers and plates, whose reachable cells are those of the parallel-jaw curve)
    s = np.arange(48) * (part.perimeter / 48)
    rng = np.random.default_rng(0)
    for gripper in (GRIPPER, plates(0.02)):
        m = reach_mask(part, gripper, 48)
        hatch_near = clutter_blocked(near, m, gripper, m.reachable)
        assert hatch_near.any() and not clutter_blocked(far, m, gripper, m.reachable).any()
        cells = np.argwhere(m.reachable)
        for i, j in cells[rng.choice(len(cells), size=min(120, len(cells)), replace=False)]:
            verdict = seed_clutter(near, grasp_at_s(part, s[i], s[j]), gripper)
            assert hatch_near[i, j] == (verdict is not None), (gripper.finger, i, j)


def test_plan_pick_and_place_on_a_small_scene_plays_or_says_why_not() -> None:
    part = box(W, H)
    wall = neighbour(box(0.2, 0.02), "wall", (0.55, 0.0), height=0.15)
    scene = arm_scene(part, PART_POSE, (wall,))
    g = grasp_at_s(part, W / 2, W + H + W / 2)
    place = scene_pose(ObjectPose(0.55, 0.2, 0.0), object_origin(part))
    out = plan_in_scene(scene, g, place, GRIPPER, mu=0.3, simulate=False)
    assert out.plan is not None and out.message.startswith("**Planned:**")
    assert "holds (S < μ; not simulated)" in out.message
    js = out.plan.to_json(rate=30.0)
    assert min(js["clearance"]) >= 0.0
    assert js["object_pose"][-1][:2] == pytest.approx(place[:2], abs=1e-9)
    # the frames the player shows: the arm view's object node takes the bounding-box centre
    from app.views.scene_view import _bbox_pose

    x, y, z, th = _bbox_pose(np.asarray(js["object_pose"][-1]), object_origin(part))
    assert (x, y, z, th) == pytest.approx((0.55, 0.2, 0.0, 0.0), abs=1e-9)

    blocked = arm_scene(part, PART_POSE, (wall, mug_at(0.002)))
    no = plan_in_scene(blocked, g, place, GRIPPER, mu=0.3, simulate=False)
    assert no.plan is None
    assert no.message == "**No plan:** the grasp is blocked: finger 2 would hit the mug on its way down."


def test_the_scene_view_loads_a_scene_file_saves_it_back_and_recomputes_on_a_move() -> None:
    """Upload a scene: object 1 becomes the session's part at its pose, the others neighbours;
    the download is the same scene; moving a neighbour bumps the version the arm view's seed
    notes and hatch are keyed on and kicks the arm view's worker."""
    from app.session import Session
    from app.views.scene_view import SceneView

    session = Session(box(0.05, 0.05), "square")
    kicks: list[int] = []
    state: dict[str, Any] = {"pose": ObjectPose()}
    ctx = SimpleNamespace(session=session, refresh=lambda: None, samples={})

    class Arm:  # what the scene view reads of the arm view
        client = SimpleNamespace(client_id=0)
        gripper = GRIPPER

        def __init__(self) -> None:
            self.ctx = ctx

        @property
        def pose(self) -> ObjectPose:
            return state["pose"]

        def set_pose(self, p: ObjectPose) -> None:
            state["pose"] = p

        def kick(self) -> None:
            kicks.append(1)

    arm = Arm()
    sv = SceneView(arm)  # type: ignore[arg-type]
    sv.kick = lambda: None  # type: ignore[method-assign]  # no worker thread here

    part = box(W, H, 0.01, 0.0)
    data = scene_bytes(arm_scene(part, ObjectPose(0.5, -0.1, math.radians(20.0)), (mug_at(0.02),)))
    sv.load(read_scene(data))
    assert session.contour.to_dict() == part.to_dict() and session.snapshot().name == PART_NAME
    p = state["pose"]
    assert (p.x, p.y, math.degrees(p.theta)) == pytest.approx((0.5, -0.1, 20.0), abs=1e-12)
    assert [o.name for o in sv.neighbours] == ["mug"]
    assert scene_bytes(sv.scene()) == data

    v0, k0 = sv.version, len(kicks)
    mug = sv.neighbours[0]
    sv.move(0, (mug.pose[0], mug.pose[1] + 0.04, mug.pose[2]))
    assert sv.version == v0 + 1 and len(kicks) == k0 + 1
    assert sv.scene().objects[1].pose[1] == pytest.approx(mug.pose[1] + 0.04)
    sv.move(0, sv.neighbours[0].pose)  # the browser's echo of the same pose: no recomputation
    assert sv.version == v0 + 1


def test_the_photos_other_objects_join_the_table_where_the_photo_shows_them() -> None:
    """'Add the photo's other objects': object 2 of a photo of two, in the part's frame, so the
    part's pose places it as the photo shows it beside the part (same offset, no overlap)."""
    from pathlib import Path

    import cv2

    from app.session import Session
    from app.views.scene_view import SceneView
    from graspcore.capture import DEFAULT_MARKER_DICT, capture, find_objects

    path = Path(__file__).resolve().parents[2] / "samples" / "capture" / "two_objects.png"
    image = cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2RGB)
    scale = 2e-4
    one = capture(image, scale=1.0, number=1).contour_px.transformed(scale=scale)
    session = Session(one, "two_objects.png · capture 1")
    cap = SimpleNamespace(image=image, doc_name=session.snapshot().name, doc_scale=scale, number=1,
                          objects=tuple(find_objects(image)), _method=lambda: "otsu",
                          panel=SimpleNamespace(marker_dict=SimpleNamespace(value=DEFAULT_MARKER_DICT)))  # fmt: skip
    notes: list[str] = []
    ctx = SimpleNamespace(session=session, capture=cap, notify=lambda *a, **k: notes.append(a[1]))
    pose = ObjectPose(0.5, 0.1, math.radians(35.0))
    arm = SimpleNamespace(ctx=ctx, client=SimpleNamespace(client_id=0), pose=pose, kick=lambda: None)
    sv = SceneView(arm)  # type: ignore[arg-type]
    sv.kick = lambda: None  # type: ignore[method-assign]
    sv.height = SimpleNamespace(value=30.0)  # type: ignore[assignment]
    sv.status = SimpleNamespace(content="")  # type: ignore[assignment]
    sv._do_photo()
    assert not notes and [o.name for o in sv.neighbours] == ["object 2"]
    two = sv.neighbours[0].contour  # object 2's outline in the photo's frame (metres)
    scene = sv.scene()
    part_fp, other_fp = scene.objects[0].footprint(), scene.objects[1].footprint()
    assert part_fp.intersection(other_fp).area == 0.0 and scene.objects[1].height == pytest.approx(0.03)
    # the offset between the two centroids, turned by the part's turn, is the photo's
    import shapely

    d_table = np.subtract(*(np.array(f.centroid.coords[0]) for f in (other_fp, part_fp)))
    d_photo = np.subtract(*(np.array(shapely.Polygon(c.dense_points).centroid.coords[0]) for c in (two, one)))
    np.testing.assert_allclose(d_table, pose.rotation() @ d_photo, atol=1e-9)


def test_the_arm_views_hatch_marks_what_a_neighbour_blocks() -> None:
    """ArmView._sync_mask: the C-space overlay hatches, in the arm's colour, the reachable pairs
    a neighbour blocks, and no more once the neighbour is 40 mm away."""
    from app.views.reach_view import ARM_RGB
    from graspcore.cspace import friction_map

    part = box(W, H)
    res = SimpleNamespace(contour=part, cspace=friction_map(part, 48))
    shown: list[Any] = []

    def arm_cells(scene: Scene) -> int:
        view = _arm(part, scene)
        view.shade = SimpleNamespace(value=True)
        view._mask_key, view._reach_mask, view._mask_fraction = None, None, None
        view.reach_overlay = SimpleNamespace(show=lambda rgba, visible: shown.append(rgba))
        ArmView._sync_mask(view, res, GRIPPER, PART_POSE)  # type: ignore[arg-type]
        rgba = shown[-1]
        return int(np.all(rgba[:, :, :3] == ARM_RGB, axis=2).sum())

    alone = arm_cells(arm_scene(part, PART_POSE, ()))
    near = arm_cells(arm_scene(part, PART_POSE, (mug_at(0.002),)))
    far = arm_cells(arm_scene(part, PART_POSE, (mug_at(0.042),)))
    m = reach_mask(part, GRIPPER, res.cspace)
    blocked = clutter_blocked(arm_scene(part, PART_POSE, (mug_at(0.002),)), m, GRIPPER, m.reachable)
    assert far == alone and near == alone + int(blocked.sum()) and blocked.sum() > 0
