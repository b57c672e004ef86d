"""Scenes: reading and writing them, and reach in clutter (a neighbour beside the fingers)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from graspcore.errors import ContourError
from graspcore.grasp import grasp_at_s
from graspcore.gripper import plates, thin
from graspcore.scene import clutter_reach, load_scene, parse_scene, save_scene, scene_json

W, H = 0.04, 0.03  # the part: a 40 x 30 mm box centred on its origin


def box(w: float, h: float) -> dict[str, object]:
    return {"kind": "polygon", "vertices": [[-w / 2, -h / 2], [w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2]]}


def scene_with_neighbour(gap: float, height: float = 0.05) -> dict[str, object]:
    """The part at (0.55, 0), and a 60 x 20 mm neighbour ``gap`` beyond its top face (y = +15 mm)."""
    return {
        "objects": [
            {"contour": box(W, H), "pose": [0.55, 0.0, 0.0], "height": 0.02, "name": "part"},
            {"contour": box(0.06, 0.02), "pose": [0.55, H / 2 + gap + 0.01, 0.0], "height": height, "name": "mug"},
        ]
    }


def top_bottom_grasp(scene_data: dict[str, object]):  # finger 1 on the bottom face, finger 2 on the top
    scene = parse_scene(scene_data)
    return scene, grasp_at_s(scene.objects[0].contour, W / 2, W + H + W / 2)


def test_neighbour_2mm_from_the_face_blocks_the_finger_that_descends_there() -> None:
    scene, g = top_bottom_grasp(scene_with_neighbour(0.002))
    assert g.points[1][1] == pytest.approx(H / 2)  # finger 2 touches the top face
    r = clutter_reach(scene, 0, g, thin(0.004))
    assert r.blocked and r.finger == 2 and r.obstacle == 1 and r.phase == "approach"
    assert r.reason == "finger 2 would hit the mug on its way down"
    # the open finger's disc spans 5 .. 13 mm beyond the face and the mug starts at 2 mm: the
    # finger's axis comes down inside the mug
    assert r.clearance[1] == pytest.approx(-0.004, abs=1e-9)
    assert r.clearance[0] > 0.02


def test_the_same_grasp_is_free_when_the_neighbour_moves_40mm_away() -> None:
    scene, g = top_bottom_grasp(scene_with_neighbour(0.040))
    r = clutter_reach(scene, 0, g, thin(0.004))
    assert not r.blocked and r.reason == "" and r.finger == 0
    assert r.clearance[1] == pytest.approx(0.040 - 0.013, abs=1e-9)  # the open disc's far edge at 13 mm


def test_a_neighbour_lower_than_the_fingertips_is_passed_over() -> None:
    # the fingers touch at mid-height (10 mm) and reach 5 mm below: a 4 mm plate is no obstacle
    scene, g = top_bottom_grasp(scene_with_neighbour(0.002, height=0.004))
    assert not clutter_reach(scene, 0, g, thin(0.004)).blocked
    scene, g = top_bottom_grasp(scene_with_neighbour(0.002, height=0.0051))
    assert clutter_reach(scene, 0, g, thin(0.004)).blocked


def test_plates_are_blocked_by_the_closing_sweep_or_the_approach() -> None:
    scene, g = top_bottom_grasp(scene_with_neighbour(0.002))
    r = clutter_reach(scene, 0, g, plates(0.03, 0.006))
    assert r.blocked and r.finger == 2 and "mug" in r.reason
    scene, g = top_bottom_grasp(scene_with_neighbour(0.012))  # the open plate ends 5 + 6 = 11 mm out
    assert not clutter_reach(scene, 0, g, plates(0.03, 0.006)).blocked


def test_a_turned_scene_gives_the_same_verdict() -> None:
    data = scene_with_neighbour(0.002)
    objs = data["objects"]
    assert isinstance(objs, list)
    # turn the whole table by 90° about the origin: every pose turns with it
    for o in objs:
        x, y, deg = o["pose"]
        o["pose"] = [-y, x, deg + 90.0]
    scene, g = top_bottom_grasp(data)
    r = clutter_reach(scene, 0, g, thin(0.004))
    assert r.blocked and r.finger == 2 and r.clearance[1] == pytest.approx(-0.004, abs=1e-9)


def test_scene_files_round_trip(tmp_path: Path) -> None:
    part = tmp_path / "part.json"
    part.write_text(json.dumps(box(W, H)))
    (tmp_path / "scene.json").write_text(
        json.dumps({"objects": [{"contour": "part.json", "pose": [0.5, 0.1, 30], "height": 0.02}]})
    )
    scene = load_scene(tmp_path / "scene.json")
    assert scene.objects[0].name == "part" and scene.objects[0].pose == (0.5, 0.1, 30.0)
    save_scene(scene, tmp_path / "again.json")
    again = load_scene(tmp_path / "again.json")
    assert scene_json(again) == scene_json(scene)
    inline = parse_scene(scene_with_neighbour(0.01))
    assert parse_scene(scene_json(inline)).objects[1].name == "mug"


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ([], "a scene is a JSON object"),
        ({"objects": []}, "no objects"),
        ({"objects": [{"pose": [0, 0, 0], "height": 0.02}]}, 'scene object 1: needs a "contour"'),
        ({"objects": [{"contour": box(W, H), "pose": [0, 0], "height": 0.02}]}, "pose"),
        ({"objects": [{"contour": box(W, H), "pose": [0, 0, float("nan")], "height": 0.02}]}, "finite"),
        ({"objects": [{"contour": box(W, H), "pose": [0, 0, 0], "height": -1}]}, "height"),
        ({"objects": [{"contour": "missing.json", "pose": [0, 0, 0], "height": 0.02}]}, "scene object 1: cannot read"),
        ({"objects": [{"contour": {"kind": "polygon", "vertices": [[0, 0]]}, "pose": [0, 0, 0], "height": 0.02}]},
         "scene object 1:"),
    ],
)  # fmt: skip
def test_bad_scenes_get_one_clear_message(data: object, message: str, tmp_path: Path) -> None:
    with pytest.raises(ContourError, match=message.replace("(", r"\(").replace('"', '"')) as info:
        parse_scene(data, tmp_path)
    assert "\n" not in str(info.value)
