"""The static export (app.export_static, app.lessons): the files, their sizes, the index, the
recordings' contents and pace, and the command line."""

from __future__ import annotations

import re
import sys
import tomllib
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import msgspec
import numpy as np
import pytest
import zstandard

from app.export_static import cli
from app.export_static.arm import kinematic_motion
from app.export_static.explorer import Analyses
from app.export_static.site import MAX_LESSON_BYTES, Entry, export_static, static_dir, viewer_build
from app.export_static.studio import (
    BAND,
    FPS,
    MIN_READ_SECONDS,
    READ_SECONDS_PER_WORD,
    Camera,
    plain_text,
    reading_time,
    wrap,
)
from app.lessons import ARM_MU, ARM_SAMPLE, MORPH_FRAMES, MORPH_PAIR, default_lessons
from app.samples import load_samples
from app.tours import TOURS
from graspcore.analysis import analyze
from graspcore.errors import ContourError
from graspcore.morph import make_blend

ROOT = Path(__file__).resolve().parents[2]


def read_recording(path: Path) -> dict[str, Any]:
    """Decode a ``.viser`` file: [inner size][zstd([msgpack length][msgpack][buffers])]."""
    data = path.read_bytes()
    inner = int.from_bytes(data[:8], "little")
    raw = zstandard.ZstdDecompressor().decompress(data[8:], max_output_size=inner)
    assert len(raw) == inner
    n = int.from_bytes(raw[:8], "little")
    obj = msgspec.msgpack.decode(raw[8 : 8 + n])
    assert isinstance(obj, dict)
    return obj


def updates(rec: dict[str, Any], name: str, key: str) -> list[tuple[float, Any]]:
    """(time, value) of every update of a node's prop ``key`` (creation included)."""
    out = []
    for t, m in rec["messages"]:
        if m.get("name") != name:
            continue
        if m["type"] == "SceneNodeUpdateMessage" and key in m["updates"]:
            out.append((float(t), m["updates"][key]))
        elif "props" in m and key in m["props"]:
            out.append((float(t), m["props"][key]))
    return out


class _Links(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.links: list[str] = []
        self.images: list[str] = []
        self.styles: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        if tag == "a" and a.get("href"):
            self.links.append(str(a["href"]))
        if tag == "img" and a.get("src"):
            self.images.append(str(a["src"]))
        if tag == "link" and a.get("href"):
            self.styles.append(str(a["href"]))


@pytest.fixture(scope="module")
def export(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Entry]]:
    """The full default export, once for the module."""
    out = tmp_path_factory.mktemp("static-export")
    entries = export_static(out, default_lessons())
    return out, entries


# ---------------------------------------------------------------------- the full default export
def test_every_file_is_written(export: tuple[Path, list[Entry]]) -> None:
    out, entries = export
    keys = [les.key for les in default_lessons()]
    assert [e.key for e in entries] == keys
    assert {t.key for t in TOURS} | {"morph", "sweep", "arm"} == set(keys)
    assert (out / "index.html").is_file() and (out / "style.css").is_file()
    viewer = out / "viewer" / "index.html"
    assert viewer.read_bytes() == (viewer_build() / "index.html").read_bytes()
    for key in keys:
        assert (out / "lessons" / f"{key}.viser").stat().st_size > 1000
        assert (out / "thumbs" / f"{key}.jpg").read_bytes()[:2] == b"\xff\xd8"
    assert sorted(p.name for p in (out / "lessons").iterdir()) == sorted(f"{k}.viser" for k in keys)


def test_recordings_are_small_and_parse(export: tuple[Path, list[Entry]]) -> None:
    out, entries = export
    for e in entries:
        path = out / e.recording
        assert path.stat().st_size == e.size <= MAX_LESSON_BYTES, e.key
        rec = read_recording(path)
        assert rec["viserVersion"] and rec["messages"]
        assert rec["durationSeconds"] == pytest.approx(e.duration)
        assert e.duration > 20.0
        times = [float(t) for t, _ in rec["messages"]]
        assert times == sorted(times) and times[-1] <= rec["durationSeconds"] + 1e-9
        kinds = {m["type"] for _, m in rec["messages"]}
        assert "LabelMessage" in kinds and "SetCameraPositionMessage" in kinds
        # the GUI panel is not recorded: the text is in the scene
        assert not any(k.startswith("Gui") for k in kinds)


_READOUT = re.compile(r"μ = ([0-9.]+):\s+(\d+) force-closure region")


def test_offline_readouts_count_regions_exactly(export: tuple[Path, list[Entry]]) -> None:
    """Every region count a lesson prints is the merge tree's (the live panel's), not a count of
    grid components: the morph's readouts are among the exact counts of its blend's steps."""
    out, entries = export
    counts: dict[str, set[int]] = {}
    for e in entries:
        texts = [v for _, v in updates(read_recording(out / e.recording), "/labels/readout", "text")]
        counts[e.key] = {int(m.group(2)) for t in texts if (m := _READOUT.search(str(t)))}
    assert counts["morph"], "the morph lesson shows its readout"
    samples = load_samples()
    blend = make_blend(samples[MORPH_PAIR[0]].contour, samples[MORPH_PAIR[1]].contour)
    exact = set()
    for lam in np.linspace(0.0, 1.0, MORPH_FRAMES):
        try:
            exact.add(analyze(blend.contour(float(lam)), grid=128).regions(0.6))
        except ContourError:
            continue
    assert counts["morph"] <= exact
    assert max(max(c) for c in counts.values() if c) <= 4  # grid components gave 46 and 13


def test_region_count_of_a_frame_is_the_merge_trees() -> None:
    wedge = load_samples()["wedge_perturbed"].contour
    full = analyze(wedge, grid=256)
    counts = Analyses(grid=256)
    for mu in (0.5, 0.523, 0.53, 0.6):
        assert counts.region_count(wedge, mu) == full.regions(mu)
    assert counts.region_count(wedge, 0.523) == 3  # the fig. 9 birth: 3 regions for 0.5218 <= mu < 0.525


def test_the_index_lists_every_lesson(export: tuple[Path, list[Entry]]) -> None:
    out, _ = export
    text = (out / "index.html").read_text(encoding="utf-8")
    parser = _Links()
    parser.feed(text)
    assert parser.styles == ["style.css"]
    for les in default_lessons():
        href = f"viewer/index.html?playbackPath=../lessons/{les.key}.viser"
        assert href in parser.links, les.key
        assert f"thumbs/{les.key}.jpg" in parser.images
        assert les.title.replace("'", "&#x27;") in text and les.description.replace("'", "&#x27;") in text
    for link in parser.links + parser.images + parser.styles:  # every link stays in the folder
        assert "://" not in link and not link.startswith(("/", "..")), link
        assert (out / link.split("?")[0]).is_file()
    assert not re.search(r"https?://", (out / "style.css").read_text(encoding="utf-8"))


def test_tour_steps_play_in_order_and_stay_long_enough_to_read(export: tuple[Path, list[Entry]]) -> None:
    out, _ = export
    for tour in TOURS:
        rec = read_recording(out / "lessons" / f"{tour.key}.viser")
        heads = [(t, v) for t, v in updates(rec, "/caption/header", "text") if v.strip()]
        # one heading per step, in order, with the step's title
        assert len(heads) == len(tour.steps), tour.key
        for i, (_, v) in enumerate(heads):
            assert f"step {i + 1} of {len(tour.steps)}" in v.replace("\n", " ")
        ends = [t for t, _ in heads[1:]] + [rec["durationSeconds"]]
        for (t, _), end, step in zip(heads, ends, tour.steps, strict=True):
            need = reading_time(step.title, step.shown_text(live=False))
            assert end - t >= need - 1e-6 and end - t >= MIN_READ_SECONDS, (tour.key, step.title)
        # the step's text is in the scene (wrapped), word for word
        bodies = [v for _, v in updates(rec, "/caption/body", "text") if v.strip()]
        for step in tour.steps:
            want = " ".join(plain_text(step.shown_text(live=False)).split())
            assert any(" ".join(b.split()) == want for b in bodies), step.title
        # each step's camera: the 3D steps look from below the square, the others from above
        ups = [m["position"] for _, m in rec["messages"] if m["type"] == "SetCameraUpDirectionMessage"]
        wanted = [(0.0, 0.0, 1.0) if st.camera == "3d" else (0.0, 1.0, 0.0) for st in tour.steps]
        got = [tuple(u) for u in ups[1:]]  # the first is the initial camera (for "reset view")
        assert [tuple(float(x) for x in u) for u in got] == wanted
        # a zoomed step looks down from close by (its window), the others from the whole view's height
        pos = [m["position"] for _, m in rec["messages"] if m["type"] == "SetCameraPositionMessage"][1:]
        for p, st in zip(pos, tour.steps, strict=True):
            if st.camera != "3d":
                assert (p[2] < 0.5) == (st.zoom is not None), (tour.key, st.title, p)


def test_every_text_stays_long_enough_to_read(export: tuple[Path, list[Entry]]) -> None:
    out, entries = export
    for e in entries:
        rec = read_recording(out / e.recording)
        events = sorted(
            [(t, 0, v) for t, v in updates(rec, "/caption/header", "text")]
            + [(t, 1, v) for t, v in updates(rec, "/caption/body", "text")],
            key=lambda x: x[0],
        )
        # the caption's states (heading, text) and when each began, replaying the updates in order
        states: list[tuple[float, str, str]] = []
        head = body = ""
        for t, which, v in events:
            head, body = (v, body) if which == 0 else (head, v)
            if states and states[-1][1:] == (head, body):
                continue  # set again to the same text: not a change
            if states and states[-1][0] == t:
                states.pop()  # heading and text set at one instant: one change
            states.append((t, head, body))
        ends = [t for t, _, _ in states[1:]] + [rec["durationSeconds"]]
        texts = [(t, end, h, b) for (t, h, b), end in zip(states, ends, strict=True) if b.strip()]
        assert len(texts) >= 2, e.key
        for t, end, h, b in texts:
            assert end - t >= reading_time(h, b) - 1e-6, (e.key, h)


def test_tour_scenes_show_the_step(export: tuple[Path, list[Entry]]) -> None:
    out, _ = export
    rec = read_recording(out / "lessons" / "type2.viser")
    names = {m.get("name") for _, m in rec["messages"]}
    for node in ("/cspace/heat", "/contour/curve", "/cspace/curves/symmetry", "/cspace/sel/cross", "/grasp/sel/chord"):
        assert node in names
    heat = [
        m
        for _, m in rec["messages"]
        if m.get("name") == "/cspace/heat" and "_data" in m.get("props", m.get("updates", {}))
    ]
    assert heat[0]["type"] == "ImageMessage" and heat[0]["props"]["_format"] == "jpeg"
    # re-send only what changed: the heat map once per distinct (shape, μ), not once per frame
    steps = TOURS[[t.key for t in TOURS].index("type2")].steps
    distinct = len({(st.sample, st.mu) for st in steps})
    assert len(heat) <= distinct


def test_the_arm_moves_in_real_time(export: tuple[Path, list[Entry]]) -> None:
    out, _ = export
    rec = read_recording(out / "lessons" / "arm.viser")
    # the quill's frame moves once per animation frame: 1/FPS s apart while playing
    joints = [
        float(t)
        for t, m in rec["messages"]
        if m["type"] == "SetPositionMessage" and str(m.get("name", "")).startswith("/arm/robot/")
    ]
    gaps = np.diff(np.unique(np.round(joints, 9)))
    assert gaps.size > 100
    assert np.median(gaps) == pytest.approx(1.0 / FPS, rel=0.05)
    # the object is lifted (its frame rises) and, for the slipping grasp, falls back
    z = [float(m["position"][2]) for _, m in rec["messages"] if m.get("name") == "/arm/object" and "position" in m]
    assert max(z) > 0.04 and z[-1] < 0.01


def test_thumbnails_show_the_lesson(export: tuple[Path, list[Entry]]) -> None:
    import cv2

    out, _ = export
    thumbs = []
    for p in sorted((out / "thumbs").iterdir()):
        img = cv2.imdecode(np.frombuffer(p.read_bytes(), np.uint8), cv2.IMREAD_COLOR)
        assert img is not None and img.shape[:2] == (240, 480), p.name
        thumbs.append(img)
    # not blank, and not all the same picture
    assert all(float(t.std()) > 20 for t in thumbs)
    assert len({t.tobytes() for t in thumbs}) == len(thumbs)


# ---------------------------------------------------------------------- the pieces
def test_reading_time() -> None:
    assert reading_time("one two") == MIN_READ_SECONDS
    text = " ".join(["word"] * 80)
    assert reading_time(text) == pytest.approx(80 * READ_SECONDS_PER_WORD)
    assert reading_time("**bold** *it*", "x") == MIN_READ_SECONDS
    assert plain_text("Two **fingers** at *s₁*.\n\nNext") == "Two fingers at s₁.\nNext"


def test_wrap_keeps_every_word_within_the_width() -> None:
    text = TOURS[0].steps[0].text
    lines = wrap(text, 40)
    assert all(len(line) <= 40 for line in lines)
    assert " ".join(" ".join(lines).split()) == " ".join(plain_text(text).split())


def test_top_camera_frames_the_box_above_the_caption_band() -> None:
    lo, hi = (-1.0, -0.5), (1.0, 0.5)
    cam = Camera.top(lo, hi, margin=0.0)
    _, right, up, half_h = cam.basis()
    assert np.allclose(right, [1, 0, 0]) and np.allclose(up, [0, 1, 0])
    cy = cam.look_at[1]
    assert cy + half_h == pytest.approx(hi[1])  # the box hugs the top
    assert cy - half_h + 2 * half_h * BAND <= lo[1] + 1e-12  # the band is below the box


def test_kinematic_motion_is_the_planners() -> None:
    from app.arm.planner import plan_reach
    from graspcore.gripper import GripperModel

    contour = load_samples()[ARM_SAMPLE].contour
    from graspcore.analysis import analyze

    seed = next(sd for sd in analyze(contour, grid=128).seeds if sd.kind == "min")
    plan = plan_reach(contour, seed.grasp, GripperModel(), mu=ARM_MU)
    t = np.linspace(0.0, plan.duration, 7)
    f = kinematic_motion(plan, t)
    assert np.array_equal(f.joints, plan.joints_at(t)) and np.array_equal(f.object, plan.object_at(t))


def test_static_sources_are_found_and_packaged() -> None:
    src = static_dir()
    assert src == ROOT / "static"
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    data = cfg["tool"]["setuptools"]["data-files"]["share/grasp-explorer/static"]
    for name in ("index.html", "card.html", "style.css", "thumbnails.py"):
        assert f"static/{name}" in data and (src / name).is_file()


# ---------------------------------------------------------------------- the command line
def run_cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    try:
        rc = cli.main(list(argv))
    except SystemExit as exc:
        rc = int(exc.code or 0)
    got = capsys.readouterr()
    return rc, got.out, got.err


@pytest.mark.parametrize(
    "argv",
    [
        (),
        ("OUT", "--lesson", "nope"),
        ("OUT", "--bogus"),
        ("OUT", "--grid", "8"),
        ("OUT", "--sample", "ellipse"),
        ("OUT", "--grasp", "0.01", "0.1"),
        ("OUT", "--sample", "no-such-shape", "--grasp", "0.01", "0.1"),
        ("OUT", "--sample", "ellipse", "--grasp", "0.01", "0.01"),
        ("OUT", "--sample", "ellipse", "--grasp", "0.01", "9"),
        ("OUT", "--sample", "ellipse", "--grasp", "0.01", "nan"),
        ("OUT", "--sample", "ellipse", "--grasp", "0.01", "0.1", "--mu", "-1"),
        ("OUT", "--sample", "ellipse", "--grasp", "0.01"),
    ],
)
def test_bad_input_is_one_line_and_status_2(
    argv: tuple[str, ...], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = [str(tmp_path / "out") if a == "OUT" else a for a in argv]
    rc, out, err = run_cli(capsys, *args)
    assert rc == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and err.startswith("grasp-explorer export-static: "), err
    assert not (tmp_path / "out").exists()  # nothing written


def test_a_lesson_whose_sample_is_missing_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import app.samples

    only_ellipse = {k: v for k, v in load_samples().items() if k == "ellipse"}
    monkeypatch.setattr(app.samples, "load_samples", lambda *a: only_ellipse)  # as in a wheel: no samples/
    rc, _, err = run_cli(capsys, str(tmp_path / "out"), "--lesson", "type1")
    assert rc == 2 and "needs the sample 'kidney'" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "out").exists()
    assert all(set(les.needs) <= set(load_samples()) for les in default_lessons())


def test_an_existing_file_is_not_a_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "file"
    f.write_text("x")
    rc, _, err = run_cli(capsys, str(f))
    assert rc == 2 and "not a folder" in err and f.read_text() == "x"


def test_list_and_help_name_every_lesson(capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = run_cli(capsys, "--list")
    assert rc == 0
    rc_help, help_text, _ = run_cli(capsys, "--help")
    assert rc_help == 0
    for les in default_lessons():
        assert les.key in out and les.key in help_text


def test_one_chosen_analysis_and_its_arm(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    contour = load_samples()["ellipse"].contour
    s1, s2 = (float(v) for v in contour.s_of_u(np.array([0.125, 0.7083])))  # reachable, S = 0.527
    out = tmp_path / "one"
    rc, text, err = run_cli(capsys, str(out), "--sample", "ellipse", "--grasp", f"{s1}", f"{s2}", "--mu", "0.45")
    assert rc == 0, err
    lessons = list((out / "lessons").iterdir())
    assert len(lessons) == 1 and "wrote" in text
    rec = read_recording(lessons[0])
    heads = " | ".join(v for _, v in updates(rec, "/caption/header", "text"))
    assert "ellipse at μ = 0.45" in heads and "real time" in heads  # the analysis, then the arm
    bodies = " ".join(v for _, v in updates(rec, "/caption/body", "text"))
    assert f"s₁ = {s1 * 1e3:.1f} mm" in " ".join(bodies.split())
    page = (out / "index.html").read_text(encoding="utf-8")
    assert page.count('class="lesson"') == 1 and lessons[0].name in page


def test_the_subcommand_is_dispatched_by_the_main_cli(capsys: pytest.CaptureFixture[str]) -> None:
    from app.main import main

    assert main(["export-static", "--list"]) == 0
    assert "morph" in capsys.readouterr().out
    assert sys.modules["app.export_static.cli"] is cli
