"""Designs that carry a scene: the spec's keys, its hash, and the rows' reach in clutter."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from graspcore.batch.rows import part_rows
from graspcore.batch.spec import SpecError, load_spec, spec_from_dict

W, H = 0.04, 0.03  # the part: a 40 x 30 mm box centred on its origin
# an opening that spans the 30 mm side only (30 + 2 x 4 mm fingers + clearance), so the one
# seed the design reaches is the grasp across the top and bottom faces
NARROW = {"finger": "thin", "radius": 0.004, "mu": 0.3, "max_opening": 0.045, "stroke": 0.02}


def box(w: float, h: float) -> dict[str, Any]:
    return {"kind": "polygon", "vertices": [[-w / 2, -h / 2], [w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2]]}


PART = json.dumps(box(W, H)).encode()


def mug(gap: float) -> dict[str, Any]:
    """A 60 x 20 mm mug, 50 mm tall, ``gap`` beyond the top face of the part standing at (0.55, 0)."""
    return {"contour": box(0.06, 0.02), "pose": [0.55, H / 2 + gap + 0.01, 0.0], "height": 0.05, "name": "mug"}


def design(gap: float, **kw: Any) -> Any:
    doc = {**NARROW, "scene": {"objects": [mug(gap)]}, "pose": [0.55, 0.0, 0.0], "height": 0.02, **kw}
    return spec_from_dict("narrow", doc)


def row(spec: Any) -> dict[str, Any]:
    return part_rows("box.json", "box.json", (spec,), "settings", 64, data=PART)[0]


def test_a_neighbour_2mm_from_the_face_blocks_the_grasp_and_40mm_away_frees_it() -> None:
    alone = row(spec_from_dict("narrow", NARROW))
    assert alone["error"] is None and alone["n_reachable"] == 1
    assert alone["n_blocked"] is None and alone["best_reachable_blocked_by"] is None
    # the one reachable seed: across the 30 mm side, finger 2 on the top face
    assert sorted([alone["best_reachable_y1"], alone["best_reachable_y2"]]) == pytest.approx([-H / 2, H / 2])

    blocked = row(design(0.002))
    assert blocked["error"] is None and blocked["n_reachable"] == 0 and blocked["n_blocked"] == 1
    assert blocked["best_reachable_blocked_by"] == "finger 2 would hit the mug on its way down"
    assert blocked["best_reachable_reason"] == (
        "the scene blocks the one seed grasp the design reaches (the best: finger 2 would hit the mug on its way down)"
    )
    assert blocked["best_reachable_S"] is None

    free = row(design(0.040))
    assert free["n_reachable"] == 1 and free["n_blocked"] == 0 and free["best_reachable_blocked_by"] is None
    for k in ("best_reachable_S", "best_reachable_x1", "best_reachable_y1", "best_reachable_x2", "best_reachable_y2"):
        assert free[k] == alone[k]


def test_the_part_may_replace_a_scene_object(tmp_path: Path) -> None:
    # a scene file with a placeholder where the part goes (object 1) and the mug 2 mm away
    (tmp_path / "placeholder.json").write_text(json.dumps(box(0.01, 0.01)))
    scene = {"objects": [{"contour": "placeholder.json", "pose": [0.55, 0.0, 0.0], "height": 0.02}, mug(0.002)]}
    (tmp_path / "tray.json").write_text(json.dumps(scene))
    (tmp_path / "narrow_tray.json").write_text(json.dumps({**NARROW, "scene": "tray.json", "object": 1}))
    spec = load_spec(tmp_path / "narrow_tray.json")  # the scene is read from the spec's folder
    assert spec.replaces == 0 and spec.scene is not None and len(spec.scene) == 2
    r = row(spec)
    assert r["n_reachable"] == 0 and r["best_reachable_blocked_by"] == "finger 2 would hit the mug on its way down"
    # the same part at the same place as a design that places it there: the same figures (the
    # design's name and hash differ: its scene holds the placeholder)
    placed = row(design(0.002))
    skip = ("analysis_ms", "design", "design_sha256")
    assert {k: r[k] for k in r if k not in skip} == {k: placed[k] for k in placed if k not in skip}


def test_the_scene_is_hashed_with_the_design_and_round_trips() -> None:
    near, far = design(0.002), design(0.040)
    assert near.sha256 != far.sha256 != spec_from_dict("narrow", NARROW).sha256
    # a spec without a scene keeps the hash it had before scenes existed
    assert "scene" not in spec_from_dict("narrow", NARROW).to_dict()
    again = spec_from_dict("narrow", json.loads(json.dumps(near.to_dict())))
    assert again.sha256 == near.sha256 and again.pose == (0.55, 0.0, 0.0) and again.height == 0.02


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        ({"pose": [0, 0, 0], "height": 0.02}, "give the 'scene' too"),
        ({"scene": {"objects": [mug(0.002)]}}, "needs either 'pose'"),
        ({"scene": {"objects": [mug(0.002)]}, "pose": [0, 0, 0]}, "needs its 'height'"),
        ({"scene": {"objects": [mug(0.002)]}, "object": 2}, "1 to 1, got 2"),
        ({"scene": {"objects": [mug(0.002)]}, "pose": [0, 0], "height": 0.02}, "'pose' must be [x, y, deg]"),
        ({"scene": {"objects": []}, "object": 1}, "the scene has no objects"),
        ({"scene": "missing.json", "object": 1}, "cannot read the scene 'missing.json'"),
    ],
)
def test_bad_scene_keys_give_one_line(extra: dict[str, Any], needle: str) -> None:
    with pytest.raises(SpecError) as info:
        spec_from_dict("d", {**NARROW, **extra}, where="d.json")
    assert needle in str(info.value) and "\n" not in str(info.value)
