"""Capture: outlines from synthetic photographs with known ground truth, sub-pixel accuracy,
conventions, failures and the ``graspcore capture`` command."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

from graspcore import capture as cp
from graspcore.cli import main
from graspcore.errors import ContourError
from tests.graspcore.capture_helpers import renderer

MEAN_PX = 0.5  # the targets on the synthetic images
MIN_IOU = 0.98


def png_bytes(image: np.ndarray) -> bytes:
    ok, buf = cv2.imencode(".png", cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    assert ok
    return buf.tobytes()


def outline_error(c: cp.Capture, truth: np.ndarray) -> cp.OutlineError:
    est = cp.plane_to_image(cp.dense_outline(c.contour_px), c.shape[0])
    return cp.compare_outlines(est, truth)


@pytest.fixture(scope="module")
def scenes() -> dict[str, Any]:
    return renderer().render_images()


@pytest.fixture(scope="module")
def photo() -> dict[str, Any]:
    return renderer().render_photo()


@pytest.mark.parametrize("name", ["plug_wood", "screwdriver_fabric", "plug_paper", "screwdriver_wood"])
def test_synthetic_images_meet_the_accuracy_targets(scenes: dict[str, Any], name: str) -> None:
    sc = scenes[name]
    c = cp.capture(sc.image, scale=1.0)
    err = outline_error(c, sc.truth)
    assert err.mean <= MEAN_PX and err.iou >= MIN_IOU, err
    # in practice much better: the figures in the report
    assert err.mean < 0.25 and err.iou > 0.995, err
    assert c.support > 0.95 and c.rms_px < 0.6


@pytest.mark.parametrize("method", ["adaptive", "edges", "grabcut"])
def test_other_segmentations_trace_the_plug(scenes: dict[str, Any], method: cp.Method) -> None:
    sc = scenes["plug_wood"]
    err = outline_error(cp.capture(sc.image, method=method, scale=1.0), sc.truth)
    assert err.mean <= MEAN_PX and err.iou >= MIN_IOU, err


def test_photo_of_two_objects_on_paper(photo: dict[str, Any]) -> None:
    """The largest object is taken by default; a box around the other one selects it."""
    image = photo["plug"].image
    c = cp.capture(image, scale=1.0)
    errs = {k: outline_error(c, v.truth) for k, v in photo.items()}
    best = max(errs.values(), key=lambda e: e.iou)
    assert best.mean <= MEAN_PX and best.iou >= MIN_IOU, errs
    # a GrabCut box around the plug
    truth = photo["plug"].truth
    lo, hi = truth.min(axis=0) - 25, truth.max(axis=0) + 25
    boxed = cp.capture(image, method="grabcut", box=(*lo, *hi), scale=1.0)
    err = outline_error(boxed, truth)
    assert err.mean <= MEAN_PX and err.iou >= MIN_IOU, err


def test_subpixel_accuracy_on_a_clean_disc() -> None:
    mcs = renderer()
    t = np.linspace(0, 2 * np.pi, 2000, endpoint=False)
    truth = np.c_[160.37 + 52.6 * np.cos(t), 119.81 + 52.6 * np.sin(t)]
    cov = mcs.coverage([truth], (240, 320))
    img = (200 - 150 * cov).astype(np.float64)
    img = cv2.GaussianBlur(img, (0, 0), 0.8)
    c = cp.capture(np.repeat(img[..., None], 3, axis=2), scale=1.0)
    err = outline_error(c, truth)
    assert err.mean < 0.06 and err.iou > 0.998, err
    assert c.n_control <= 16  # a circle needs few control points


def test_control_points_scale_and_orientation(scenes: dict[str, Any]) -> None:
    sc = scenes["screwdriver_fabric"]
    c = cp.capture(sc.image, n_control=20, scale=2e-4)
    assert c.n_control == 20 and c.contour.n_control == 20
    # metres = pixels x scale; y up: the contour's top is the outline's smallest row
    pts = c.contour.dense_points
    h = sc.image.shape[0]
    assert pts[:, 1].max() == pytest.approx((h - 0.5 - sc.truth[:, 1].min()) * 2e-4, abs=2e-4)
    assert pts[:, 0].min() == pytest.approx((sc.truth[:, 0].min() + 0.5) * 2e-4, abs=2e-4)
    assert c.contour.signed_area > 0
    q = cp.plane_to_image(cp.image_to_plane(sc.truth, h, 3e-3), h, 3e-3)
    assert np.allclose(q, sc.truth)


def test_scale_from_a_known_length() -> None:
    assert cp.scale_from_length((10, 10), (13, 14), 0.05) == pytest.approx(0.01)
    with pytest.raises(ContourError, match="positive"):
        cp.scale_from_length((0, 0), (10, 0), -1.0)
    with pytest.raises(ContourError, match="half a pixel"):
        cp.scale_from_length((0, 0), (0.1, 0), 1.0)


def test_failures_are_one_clear_sentence() -> None:
    flat = np.full((120, 160, 3), 128, np.uint8)
    with pytest.raises(ContourError, match="no object found"):
        cp.capture(flat)
    noisy = np.random.default_rng(0).integers(100, 110, (120, 160, 3)).astype(np.uint8)
    with pytest.raises(ContourError, match="no object"):
        cp.capture(noisy)
    edge = np.full((120, 160, 3), 200, np.uint8)
    cv2.circle(edge, (10, 60), 40, (30, 30, 30), -1)
    with pytest.raises(ContourError, match="touches the image border"):
        cp.capture(edge)
    with pytest.raises(ContourError, match="too small"):
        cp.capture(np.zeros((8, 8, 3), np.uint8))
    with pytest.raises(ContourError, match="unknown segmentation"):
        cp.capture(edge, method="magic")  # type: ignore[arg-type]
    with pytest.raises(ContourError, match="scale"):
        cp.capture(edge, scale=0.0)
    for exc in (ContourError,):
        assert issubclass(exc, ValueError)


def test_decoding_is_checked_by_content(scenes: dict[str, Any]) -> None:
    img = scenes["plug_wood"].image
    data = png_bytes(img)
    assert cp.sniff_media(data) == "png"
    assert np.array_equal(cp.decode_image(data), img)
    ok, jpg = cv2.imencode(".jpg", img)
    assert ok and cp.sniff_media(jpg.tobytes()) == "jpeg"
    assert cp.decode_image(jpg.tobytes()).shape == img.shape
    with pytest.raises(ContourError, match="not a PNG or JPEG"):
        cp.decode_image(b'{"kind": "bspline"}')
    with pytest.raises(ContourError, match="corrupt"):
        cp.decode_image(data[:200])
    with pytest.raises(ContourError, match="too large"):
        cp.decode_image(b"\x89PNG\r\n\x1a\n" + bytes(cp.MAX_IMAGE_BYTES))
    # a header claiming a huge picture is refused before decoding
    huge = bytearray(data[:33])
    huge[16:24] = (100000).to_bytes(4, "big") + (100000).to_bytes(4, "big")
    with pytest.raises(ContourError, match="too large"):
        cp.decode_image(bytes(huge))


def _jpeg_with_size(img: np.ndarray, w: int, h: int) -> bytes:
    """A JPEG of ``img`` whose frame header (SOF0) claims ``w`` x ``h`` pixels."""
    ok, buf = cv2.imencode(".jpg", img)
    assert ok
    data = bytearray(buf.tobytes())
    i = data.index(b"\xff\xc0")
    assert cp._image_size_from_header(bytes(data), "jpeg") == (img.shape[1], img.shape[0])
    data[i + 5 : i + 9] = h.to_bytes(2, "big") + w.to_bytes(2, "big")
    return bytes(data)


def test_huge_images_are_refused_before_decoding(scenes: dict[str, Any], monkeypatch: pytest.MonkeyPatch) -> None:
    img = scenes["plug_wood"].image
    calls: list[int] = []
    real_imdecode = cv2.imdecode

    def imdecode(buf: Any, flags: int) -> Any:
        calls.append(len(buf))
        return real_imdecode(buf, flags)

    monkeypatch.setattr(cv2, "imdecode", imdecode)
    # the sizes in the PNG IHDR and in the JPEG SOF are read first: a lie is refused undecoded
    png = bytearray(png_bytes(img))
    png[16:24] = (60_000).to_bytes(4, "big") + (60_000).to_bytes(4, "big")
    with pytest.raises(ContourError, match=r"too large \(60000 x 60000 pixels; the limit is 40 megapixels\)"):
        cp.decode_image(bytes(png))
    with pytest.raises(ContourError, match=r"too large \(65000 x 1000 pixels"):
        cp.decode_image(_jpeg_with_size(img, 65_000, 1_000))
    # no size before the first scan (the frame header turned into a comment): refused undecoded
    ok, jpg = cv2.imencode(".jpg", img)
    assert ok
    no_sof = jpg.tobytes().replace(b"\xff\xc0", b"\xff\xfe", 1)
    assert cp._image_size_from_header(no_sof, "jpeg") is None
    with pytest.raises(ContourError, match="corrupt or truncated"):
        cp.decode_image(no_sof)
    assert calls == []
    # within the limit: decoded, and the decoded picture is checked again
    assert cp.decode_image(jpg.tobytes()).shape == img.shape
    assert len(calls) == 1
    h, w = img.shape[:2]
    monkeypatch.setattr(cp, "_image_size_from_header", lambda data, kind: (16, 16))  # a header that lies
    monkeypatch.setattr(cp, "MAX_IMAGE_PIXELS", h * w - 1)
    monkeypatch.setattr(cv2, "cvtColor", lambda *a: pytest.fail("converted a picture over the limit"))
    with pytest.raises(ContourError, match=rf"too large \({w} x {h} pixels"):
        cp.decode_image(jpg.tobytes())
    assert len(calls) == 2


def test_cli_capture(scenes: dict[str, Any], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    src = tmp_path / "plug.png"
    src.write_bytes(png_bytes(scenes["plug_wood"].image))
    out = tmp_path / "plug.json"
    assert main(["capture", str(src), "--scale", "0.0002", "--control-points", "32", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["kind"] == "bspline" and doc["degree"] == 3 and len(doc["control_points"]) == 32
    assert "32 control points" in capsys.readouterr().out
    # the file is a contour the rest of graspcore reads
    from graspcore.formats import load_contour

    c = load_contour(out)
    length_px = float(np.sum(np.hypot(*np.diff(np.vstack([scenes["plug_wood"].truth] * 2), axis=0).T))) / 2
    assert c.perimeter == pytest.approx(length_px * 2e-4, rel=0.01)
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not an image at all")
    assert main(["capture", str(bad), "--json", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["graspcore: not a PNG or JPEG image"]
    assert main(["capture", str(src), "--scale", "-1", "--json", str(out)]) == 2
    assert main(["capture", str(tmp_path / "missing.png"), "--json", str(out)]) == 2


def test_contour_from_image_with_defaults(scenes: dict[str, Any]) -> None:
    c = cp.contour_from_image(scenes["plug_wood"].image)
    assert c.n_control >= 8 and c.signed_area > 0


# --------------------------------------------------------------------------- scale markers and several objects
@pytest.fixture(scope="module")
def marked() -> dict[str, Any]:
    mcs = renderer()
    return {name: mcs.render_marked(name) for name in mcs.marked_specs()}


@pytest.mark.parametrize("name", ["plug_marker", "two_objects", "box"])
def test_the_marker_gives_the_scale_and_lengths_to_one_percent(marked: dict[str, Any], name: str) -> None:
    """A 40 mm ArUco marker beside objects of known size: the measured scale, and every
    captured outline's length, agree with the truth to 1 %."""
    sc = marked[name]
    s = cp.marker_scale(sc.image)
    assert s is not None and s.source == "marker" and s.marker_id == 0
    assert s.m_per_px == pytest.approx(sc.extra["m_per_px"], rel=0.01)
    assert s.describe() == f"ArUco marker 40 mm: {s.m_per_px * 1e3:.4g} mm/px"
    (mk,) = cp.find_markers(sc.image)
    assert np.abs(mk.corners - sc.extra["marker_corners"]).max() < 0.5  # sub-pixel corners
    objects = cp.find_objects(sc.image)
    assert len(objects) == len(sc.extra["truths"])  # the marker and its card are never candidates
    for k, truth in enumerate(sc.extra["truths"]):
        # the candidate whose box holds the truth's centre
        cx, cy = truth.mean(axis=0)
        (obj,) = [o for o in objects if o.contains(cx, cy)]
        c = cp.capture(sc.image, scale=s.m_per_px, number=obj.number)
        assert c.number == obj.number and len(c.markers) == 1
        assert c.contour.perimeter == pytest.approx(sc.extra["perimeters_m"][k], rel=0.01)
        assert outline_error(c, truth).iou >= MIN_IOU


def test_several_objects_are_listed_not_picked(marked: dict[str, Any]) -> None:
    image = marked["two_objects"].image
    with pytest.raises(cp.SeveralObjectsError, match=r"^2 objects found: choose one \(1: \d+ px, ") as info:
        cp.capture(image, scale=1e-3)
    objs = info.value.objects
    assert [o.number for o in objs] == [1, 2] and objs[0].area_px >= objs[1].area_px
    assert objs == cp.find_objects(image)
    a = cp.capture(image, scale=1e-3, number=1)
    b = cp.capture(image, scale=1e-3, number=2)
    assert np.count_nonzero(a.mask & b.mask) == 0
    x0, y0, x1, y1 = objs[1].bbox
    ys, xs = np.nonzero(b.mask)
    assert (xs.min(), ys.min(), xs.max(), ys.max()) == (x0, y0, x1, y1)
    with pytest.raises(ContourError, match="there is no object 3: the picture shows 2"):
        cp.capture(image, scale=1e-3, number=3)
    assert "cm²" in objs[0].describe(5e-4)


def test_a_picture_without_a_marker_has_no_marker_scale(scenes: dict[str, Any]) -> None:
    assert cp.marker_scale(scenes["plug_wood"].image) is None
    assert cp.entered_scale(2e-4).describe() == "entered by you: 0.2 mm/px"
    with pytest.raises(ContourError, match="unknown ArUco dictionary"):
        cp.find_markers(scenes["plug_wood"].image, "DICT_9X9")
    with pytest.raises(ContourError, match="marker side"):
        cp.marker_scale(scenes["plug_wood"].image, side=0.0)


def test_the_cli_measures_or_asks_for_the_scale(
    marked: dict[str, Any], scenes: dict[str, Any], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out.json"
    plain = tmp_path / "plain.png"
    plain.write_bytes(png_bytes(scenes["plug_wood"].image))
    # no marker and no --scale: refused, never a silent default
    assert main(["capture", str(plain), "--json", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no ArUco marker (DICT_4X4_50) found" in err[0] and "--scale" in err[0]
    assert not out.exists()
    # the marker measures it; the JSON and the output say so
    src = tmp_path / "plug_marker.png"
    src.write_bytes(png_bytes(marked["plug_marker"].image))
    assert main(["capture", str(src), "--json", str(out)]) == 0
    line = capsys.readouterr().out
    doc = json.loads(out.read_text())
    scale = doc["source"]["scale"]
    assert scale["source"] == "marker" and scale["marker_side_m"] == 0.04 and scale["dictionary"] == "DICT_4X4_50"
    assert scale["text"].startswith("ArUco marker 40 mm: 0.40") and scale["text"] in line
    assert doc["source"]["scale_m_per_px"] == pytest.approx(4e-4, rel=0.01)
    # a stated side of 80 mm doubles every length
    assert main(["capture", str(src), "--marker-mm", "80", "--json", str(out)]) == 0
    assert "ArUco marker 80 mm" in capsys.readouterr().out
    assert json.loads(out.read_text())["source"]["scale"]["m_per_px"] == pytest.approx(8e-4, rel=0.01)
    # an entered scale wins and is named as such
    assert main(["capture", str(src), "--scale", "0.0005", "--json", str(out)]) == 0
    assert "scale entered by you: 0.5 mm/px" in capsys.readouterr().out
    assert json.loads(out.read_text())["source"]["scale"]["source"] == "entered"


def test_the_cli_lists_several_objects(
    marked: dict[str, Any], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out.json"
    src = tmp_path / "two.png"
    src.write_bytes(png_bytes(marked["two_objects"].image))
    assert main(["capture", str(src), "--json", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0] == "graspcore: 2 objects in the picture: choose one with --object K"
    assert [e.split(":")[0].strip() for e in err[1:]] == ["1", "2"] and all("cm²" in e for e in err[1:])
    assert not out.exists()
    assert main(["capture", str(src), "--object", "2", "--json", str(out)]) == 0
    assert "object 2 of 2" in capsys.readouterr().out
    doc = json.loads(out.read_text())
    assert doc["source"]["object"] == 2 and len(doc["source"]["objects"]) == 2
    assert main(["capture", str(src), "--object", "5", "--json", str(out)]) == 2
    assert "there is no object 5" in capsys.readouterr().err


def test_parser_constants_match_the_library() -> None:
    """capture_cli writes these out so that building the parser does not import OpenCV."""
    import argparse

    from graspcore import capture_cli

    parser = argparse.ArgumentParser()
    capture_cli.add_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["capture", "x.png", "--json", "o.json"])
    assert args.marker_mm * 1e-3 == cp.DEFAULT_MARKER_SIDE and args.marker_dict == cp.DEFAULT_MARKER_DICT
    assert args.scale is None and args.method == cp.METHODS[0]
    action = {a.dest: a for a in parser._subparsers._group_actions[0].choices["capture"]._actions}  # type: ignore[union-attr]
    assert tuple(action["method"].choices) == cp.METHODS
    assert tuple(action["marker_dict"].choices) == cp.MARKER_DICTIONARIES


def test_the_shipped_capture_samples(tmp_path: Path) -> None:
    """samples/capture/ holds the marked pictures as make_capture_samples renders them."""
    mcs = renderer()
    shipped = mcs.SAMPLES / "capture"
    # horse.png is not rendered: it is scikit-image's horse silhouette (the staircase test)
    rendered = sorted(p.name for p in shipped.glob("*.png") if p.name != HORSE.name)
    assert rendered == sorted(f"{n}.png" for n in mcs.marked_specs())
    for name in mcs.marked_specs():
        image = cp.decode_image((shipped / f"{name}.png").read_bytes())
        # the same picture (a tolerance for other OpenCV builds' rounding)
        diff = np.abs(image.astype(int) - mcs.render_marked(name).image.astype(int))
        assert diff.max() <= 3 and diff.mean() < 0.05, name
        assert (shipped / f"{name}.png").stat().st_size < 400_000


def test_batch_reads_a_photo_at_its_marker_scale(
    marked: dict[str, Any], scenes: dict[str, Any], tmp_path: Path
) -> None:
    """graspcore batch lists photos as parts: at their marker's scale, never at a default."""
    from graspcore.batch.rows import read_part

    src = tmp_path / "plug_marker.png"
    src.write_bytes(png_bytes(marked["plug_marker"].image))
    contour, _ = read_part(str(src))
    assert contour.perimeter == pytest.approx(marked["plug_marker"].extra["perimeters_m"][0], rel=0.01)
    plain = tmp_path / "plain.png"
    plain.write_bytes(png_bytes(scenes["plug_wood"].image))
    with pytest.raises(ContourError, match=r"plain\.png: no 40 mm ArUco marker"):
        read_part(str(plain))


def test_the_snake_starts_on_the_chosen_object_never_the_marker(marked: dict[str, Any]) -> None:
    from graspcore.tracking import Snake

    image = marked["two_objects"].image
    with pytest.raises(cp.SeveralObjectsError):
        Snake.from_outline(image)
    objs = cp.find_objects(image)
    for obj in objs:
        snake = Snake.from_outline(image, number=obj.number)
        pts = snake.q  # control points: their mean lies inside the outline's box
        cx, cy = pts.mean(axis=0)
        assert obj.contains(cx, cy)
    # one object beside a marker: the snake goes round the object, not the marker's card
    sc = marked["plug_marker"]
    snake = Snake.from_outline(sc.image)
    assert np.linalg.norm(snake.q.mean(axis=0) - sc.truth.mean(axis=0)) < 15


def test_a_photographed_box_becomes_lines_and_smooth_parts_stay_b_splines(marked: dict[str, Any]) -> None:
    """The box's outline is four exact lines (sides 60 and 38 mm to 1 %, opposite sides
    parallel), while the plug and the screwdriver, which no lines and arcs fit as well as the
    B-spline does, keep their B-splines."""
    from graspcore.path import Line

    sc = marked["box"]
    s = cp.marker_scale(sc.image)
    assert s is not None
    fit = cp.capture(sc.image, scale=s.m_per_px).lines_and_arcs()
    assert fit is not None and fit.counts == {"line": 4, "arc": 0, "bezier": 0}
    segs = fit.path.segments
    assert all(isinstance(g, Line) for g in segs)
    d = np.array([np.subtract(g.p1, g.p0) for g in segs if isinstance(g, Line)])
    lengths = np.sort(np.hypot(d[:, 0], d[:, 1]))
    assert lengths == pytest.approx([0.038, 0.038, 0.060, 0.060], rel=0.01)
    for a, b in ((d[0], d[2]), (d[1], d[3])):  # opposite sides: antiparallel within 0.5°
        cos = float(a @ b) / float(np.hypot(*a) * np.hypot(*b))
        assert cos < np.cos(np.radians(179.5))
    for name in ("plug_marker", "two_objects"):
        scm = marked[name]
        sm = cp.marker_scale(scm.image)
        assert sm is not None
        for number in range(1, len(scm.extra["truths"]) + 1):
            assert cp.capture(scm.image, scale=sm.m_per_px, number=number).lines_and_arcs() is None, (name, number)


def test_the_cli_writes_a_box_as_a_path_with_two_edge_pair_families(
    marked: dict[str, Any], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    src, out = tmp_path / "box.png", tmp_path / "box.json"
    src.write_bytes(png_bytes(marked["box"].image))
    assert main(["capture", str(src), "--json", str(out)]) == 0
    assert "captured 4 lines, fit rms" in capsys.readouterr().out
    doc = json.loads(out.read_text())
    assert doc["kind"] == "path" and [next(iter(g)) for g in doc["segments"]] == ["line"] * 4
    assert doc["source"]["max_error_px"] < 1.0
    assert main(["analyze", str(out), "--json", str(tmp_path / "a.json")]) == 0
    capsys.readouterr()
    seeds = json.loads((tmp_path / "a.json").read_text())["seeds"]
    families = [sd for sd in seeds if sd.get("kind") == "family"]
    assert len(families) == 2 and all(sd["type"] == "1" for sd in families)
    # --outline bspline keeps the B-spline
    assert main(["capture", str(src), "--outline", "bspline", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["kind"] == "bspline"


HORSE = Path(__file__).resolve().parents[2] / "samples" / "capture" / "horse.png"


@pytest.fixture(scope="module")
def horse() -> cp.Capture:
    return cp.capture(cv2.imread(str(HORSE)), scale=2e-4)


def test_the_pixelated_horse_is_a_b_spline_not_a_staircase(horse: cp.Capture) -> None:
    """The scikit-image horse (a hard-edged 400 × 328 px silhouette): its lines-and-arcs fit is
    the polygon of the refined points (1 258 lines and 20 arcs, 0.02 px), which the residual
    alone took; by description length the 128-control-point B-spline (0.45 px) wins, by ~5 000
    nats: 128 pieces, not 1 278."""
    fit = horse.outline_fit()
    assert sum(fit.counts.values()) > 1000 and fit.rms < 0.05 * horse.scale  # the staircase
    scores = horse.outline_scores()
    assert scores["bspline"] < scores["path"] - 3000
    assert horse.lines_and_arcs() is None
    assert horse.contour.n_pieces <= 200 and horse.rms_px < 0.6


@pytest.mark.timeout(120)
def test_the_captured_horse_is_analysed_with_at_most_1000_seeds(horse: cp.Capture) -> None:
    """Its B-spline bends tighter than the uniform 1024 grid resolves (it was refused); the
    refined seed grid analyses it, and a finer base finds the same seeds."""
    from graspcore.analysis import analyze, max_curvature, seed_fields
    from graspcore.jaws import jaw_profile
    from graspcore.seeds import find_seeds_with_notes

    c = horse.contour
    assert 0.8 * c.perimeter * max_curvature(c) > 1024
    an = analyze(c)
    assert 100 <= len(an.seeds) <= 1000
    assert any(sd.type == "1" and sd.on_hull for sd in an.seeds)
    key = [(sd.type, sd.kind, round(float(sd.grasp.u[0]), 6), round(float(sd.grasp.u[1]), 6)) for sd in an.seeds]
    other, _ = find_seeds_with_notes(seed_fields(c, 512), hull_starts=jaw_profile(c, 180).type1_starts())
    key512 = [(sd.type, sd.kind, round(float(sd.grasp.u[0]), 6), round(float(sd.grasp.u[1]), 6)) for sd in other]
    assert sorted(key) == sorted(key512)
