"""Exports, samples and the view transforms."""

from __future__ import annotations

import csv
import io
import json

import cv2
import numpy as np
import pytest

from app.exports import EXPORTS, export_file, safe_stem, seeds_csv
from app.samples import DEFAULT_SAMPLE, builtin_ellipse, default_name, load_samples
from app.views import layout
from graspcore.formats import parse_contour


@pytest.fixture(scope="module")
def ellipse():
    return builtin_ellipse()


def test_every_export(ellipse) -> None:
    files = {what: export_file(what, ellipse, "ellipse", 64, 0.3) for what in EXPORTS}
    name, data = files["json"]
    assert name == "ellipse.json" and json.loads(data)["kind"] == "bspline"
    back = parse_contour(data, name)
    assert np.allclose(back.control_points, ellipse.control_points)
    svg = parse_contour(files["svg"][1], "ellipse.svg")
    assert abs(svg.perimeter - ellipse.perimeter) < 1e-3 * ellipse.perimeter
    analysis = json.loads(files["analysis"][1])
    assert analysis["seeds"] and analysis["name"] == "ellipse"
    rows = list(csv.DictReader(io.StringIO(files["seeds"][1].decode())))
    assert len(rows) == len(analysis["seeds"]) and rows[0]["rank"] == "1"
    assert {r["type"] for r in rows} >= {"1", "2a"}
    img = cv2.imdecode(np.frombuffer(files["png"][1], np.uint8), cv2.IMREAD_COLOR)
    assert img is not None and img.shape[0] > 500
    with pytest.raises(ValueError, match="unknown export"):
        export_file("gif", ellipse, "x", 64, 0.3)


def test_seeds_csv_empty_and_stem() -> None:
    assert seeds_csv([]).strip().startswith("rank,type,kind,S")
    assert safe_stem("my shape.v2.json") == "my_shape_v2"
    assert safe_stem("???") == "contour"


def test_samples() -> None:
    samples = load_samples()
    assert DEFAULT_SAMPLE in samples or any(n.lower().startswith("ellipse") for n in samples)
    assert default_name(samples).lower().startswith("ellipse")
    with pytest.raises(KeyError):
        default_name(samples, "no-such-shape")


def test_samples_fallback(tmp_path) -> None:
    (tmp_path / "bad.json").write_text("{not json")
    samples = load_samples(tmp_path)
    assert list(samples) == [DEFAULT_SAMPLE]


def test_table_frame_round_trip(ellipse) -> None:
    f = layout.TableFrame.fit(ellipse)
    p = np.asarray(ellipse.dense_points)
    w = f.to_world(p)
    assert np.allclose(f.from_world(w), p)
    assert all(layout.on_table(q) for q in w)
    ext = w.max(axis=0) - w.min(axis=0)
    assert ext.max() <= layout.OBJECT_FILL * layout.TABLE_SIZE + 1e-9


def test_cspace_mapping() -> None:
    L = 0.5
    s = np.array([[0.1, 0.4]])
    w = layout.s_to_cspace(s, L)
    back = layout.cspace_to_s(w[0], L)
    assert back is not None and np.allclose(back, s[0])
    assert layout.cspace_to_s(layout.CSPACE_ORIGIN - 0.01, L) is None
    hit = layout.ray_to_plane((0.0, 0.0, 2.0), (0.1, 0.2, -1.0))
    assert hit is not None and np.allclose(hit, [0.2, 0.4])
    assert layout.ray_to_plane((0.0, 0.0, 2.0), (0.0, 0.0, 1.0)) is None


def test_analysis_json_records_mu_regions_and_the_gripper(ellipse) -> None:
    from graspcore.gripper import GripperModel

    g = GripperModel(max_opening=0.04, stroke=0.019)
    settings = {"gripper": "fingers", "gripper_model": {k: getattr(g, k) for k in g.__dataclass_fields__}}
    _, data = export_file("analysis", ellipse, "ellipse", 64, 0.5, settings)
    doc = json.loads(data)
    tree = doc["merge_tree"]
    exact = sum(b < 0.5 for b in tree["births"]) - sum(s < 0.5 for s in tree["merges"])
    assert doc["mu"] == 0.5 and doc["regions"] == exact >= 1
    assert json.loads(export_file("analysis", ellipse, "ellipse", 64, 0.01)[1])["regions"] == 2  # the two axes
    assert doc["settings"]["gripper"] == "fingers"
    assert (
        doc["settings"]["gripper_model"]["max_opening"] == 0.04 and doc["settings"]["gripper_model"]["stroke"] == 0.019
    )
