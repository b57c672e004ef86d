"""Capture in the browser: a photo upload becomes the contour, drawn on the picture; the snake
runs from clicks on the table and freezes; a video upload is tracked and scrubbed."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

from tests.e2e.conftest import Tab, open_tab
from tests.graspcore.capture_helpers import renderer

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def tab(browser: Any, server: Any) -> Iterator[Tab]:
    """One tab for the module: each test uploads its own picture (a tab costs Chromium 10-20 s of
    CPU to open)."""
    t = open_tab(browser, server)
    yield t
    t.page.close()


def _upload(tab: Tab, handle: object, path: Path) -> None:
    tab.page.locator(f"[id='file_upload_{handle._impl.uuid}']").set_input_files(str(path))  # type: ignore[attr-defined]


def _wait_status(tab: Tab, text: str, timeout: float = 30.0) -> None:
    """Wait until the Capture folder's status line (server side; the folder may be closed) says ``text``."""
    deadline = time.monotonic() + timeout
    while text not in tab.app.capture.panel.status.content:
        assert time.monotonic() < deadline, f"status is {tab.app.capture.panel.status.content!r}"
        tab.page.wait_for_timeout(100)


def _fill_number(tab: Tab, handle: object, value: float) -> None:
    box = tab.page.locator(f"[id='{handle._impl.uuid}']")  # type: ignore[attr-defined]
    box.fill(f"{value}")
    box.press("Enter")


def _open_folder(tab: Tab) -> None:
    """Open the Capture folder unless an earlier test of the module left it open."""
    if not tab.page.locator(f"[id='{tab.app.capture.panel.scale._impl.uuid}']").is_visible():
        tab.page.get_by_text("Capture", exact=True).first.click()


def _scene_has(tab: Tab, name: str) -> bool:
    return bool(tab.page.evaluate("(n) => window.__viserSceneTree.getState()[n] !== undefined", name))


def test_photo_snake_and_video(tab: Tab, tmp_path: Path) -> None:
    mcs = renderer()
    sc = mcs.render_image("plug_wood", (240, 320))
    photo = tmp_path / "plug.png"
    ok, buf = cv2.imencode(".png", cv2.cvtColor(sc.image, cv2.COLOR_RGB2BGR))
    assert ok
    photo.write_bytes(buf.tobytes())
    cap = tab.app.capture
    _open_folder(tab)
    # 1. a photo without a marker: traced at once, but nothing is analysed until the scale is entered
    before = tab.app.session.name
    _upload(tab, cap.panel.upload_image, photo)
    _wait_status(tab, "enter the scale")
    assert cap.wait_idle(30)
    tab.wait_text("Scale needed.")
    assert tab.app.session.name == before and cap.pending is not None
    _fill_number(tab, cap.panel.scale, 1.0)  # typed in the panel: 1 mm per pixel
    _wait_status(tab, "Loaded at entered by you: 1 mm/px")
    tab.wait_text("Scale: entered by you: 1 mm/px")
    assert cap.wait_idle(30)
    tab.idle()
    assert tab.app.session.name.startswith("plug.png")
    assert _scene_has(tab, "/capture/image")
    # 2. the snake from points clicked on the table, then frozen
    cap.set_mode("points")
    disp = cap._display(tab.app.session.snapshot())
    assert disp is not None
    truth = sc.truth
    c = truth.mean(axis=0)
    idx = np.linspace(0, len(truth), 10, endpoint=False).astype(int)
    clicks = truth[idx] + 6.0 * (truth[idx] - c) / np.linalg.norm(truth[idx] - c, axis=1)[:, None]
    for px in clicks:
        tab.app.handle_click(disp.to_world(px[None])[0])
    assert len(cap.clicks) == 10
    tab.click_button(cap.panel.start_snake)
    _wait_status(tab, "locked on")
    tab.click_button(cap.panel.freeze)
    _wait_status(tab, "Frozen")
    assert cap.wait_idle(30)
    tab.idle()
    assert "capture 2" in tab.app.session.name
    # 3. a video (a zip of frames): tracked, with a frame slider
    vid = mcs.render_video(24, (240, 320))
    clip = tmp_path / "clip.zip"
    clip.write_bytes(mcs.video_bytes(vid.frames, "zip"))
    _upload(tab, cap.panel.upload_video, clip)
    _wait_status(tab, "tracked frames 0–23", 60)
    assert cap.wait_idle(30)
    tab.idle()
    first = tab.app.session.contour
    tab.fill_slider(cap.panel.frame, 20)
    _wait_status(tab, "Frame 20: tracked")
    assert cap.wait_idle(30)
    tab.idle()
    moved = tab.app.session.contour
    assert moved is not first
    shift = np.asarray(moved.dense_points).mean(axis=0) - np.asarray(first.dense_points).mean(axis=0)
    expected = np.array([vid.poses[20].cx - vid.poses[0].cx, -(vid.poses[20].cy - vid.poses[0].cy)]) * 1e-3
    assert np.allclose(shift, expected, atol=3e-3)  # the scale entered above: 1 mm per pixel


def test_marker_scale_and_choosing_an_object(tab: Tab, tmp_path: Path) -> None:
    """The shipped two-object picture: the marker gives the scale, the two objects are listed,
    and the one chosen in the Object dropdown is captured at the marker's scale."""
    from graspcore.capture import find_objects, marker_scale
    from tests.e2e.conftest import choose

    path = Path(__file__).resolve().parents[2] / "samples" / "capture" / "two_objects.png"
    cap = tab.app.capture
    _open_folder(tab)
    _upload(tab, cap.panel.upload_image, path)
    _wait_status(tab, "2 objects in the picture")
    assert cap.wait_idle(30)
    tab.wait_text("Scale: ArUco marker 40 mm: 0.50")
    assert cap.panel.object.disabled is False
    image = cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2RGB)
    objs = find_objects(image)
    choose(tab, cap.panel.object, objs[1].describe())
    _wait_status(tab, "object 2 of 2")
    assert cap.wait_idle(30)
    tab.idle()
    scale = marker_scale(image)
    assert scale is not None and cap.doc_scale == scale.m_per_px
    assert tab.app.session.name.startswith("two_objects.png")
    # object 2 is the plug (samples/plug.json, 18.4 cm round)
    assert tab.app.session.contour.perimeter == pytest.approx(0.18437, rel=0.01)
    # the same picture again (a new file: the browser ignores a re-chosen one): this time
    # object 1 is chosen by a click on it on the table
    again = tmp_path / "again.png"
    again.write_bytes(path.read_bytes())
    _upload(tab, cap.panel.upload_image, again)
    _wait_status(tab, "2 objects in the picture")
    assert cap.wait_idle(30) and cap.mode == "object"
    disp = cap._display(tab.app.session.snapshot())
    assert disp is not None
    x0, y0, x1, y1 = objs[0].bbox
    tab.app.handle_click(disp.to_world(np.array([[(x0 + x1) / 2, (y0 + y1) / 2]]))[0])
    _wait_status(tab, "object 1 of 2")
    assert cap.wait_idle(30)
    tab.idle()
    assert tab.app.session.contour.perimeter == pytest.approx(0.22365, rel=0.01)  # the screwdriver


def test_a_photographed_box_becomes_an_editable_polygon(tab: Tab) -> None:
    """The shipped box picture is traced as four exact lines: the session holds an editable
    polygon of 4 vertices (60 x 38 mm) and the analysis reports the box's 2 type 1 families."""
    path = Path(__file__).resolve().parents[2] / "samples" / "capture" / "box.png"
    cap = tab.app.capture
    _open_folder(tab)
    _upload(tab, cap.panel.upload_image, path)
    _wait_status(tab, "4 lines, fit RMS")
    assert cap.wait_idle(30)
    tab.idle()
    snap = tab.app.session.snapshot()
    assert snap.contour.is_piecewise and snap.shape is not None and snap.shape.n_vertices == 4
    assert snap.contour.perimeter == pytest.approx(2 * (0.060 + 0.038), rel=0.01)
    tab.wait_text("type 1 family", timeout=30)
    assert sum("type 1 family" in b.label for b in tab.app.panel.seed_rows) == 2
