"""Capture in the browser: a photo upload becomes the contour, drawn on the picture; the snake
runs from clicks on the table and freezes; a video upload is tracked and scrubbed."""

from __future__ import annotations

import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from tests.e2e.conftest import Tab
from tests.graspcore.capture_helpers import renderer

pytestmark = pytest.mark.browser


def _upload(tab: Tab, handle: object, path: Path) -> None:
    tab.page.locator(f"[id='file_upload_{handle._impl.uuid}']").set_input_files(str(path))  # type: ignore[attr-defined]


def _wait_status(tab: Tab, text: str, timeout: float = 30.0) -> None:
    """Wait until the Capture folder's status line (server side; the folder may be closed) says ``text``."""
    deadline = time.monotonic() + timeout
    while text not in tab.app.capture.panel.status.content:
        assert time.monotonic() < deadline, f"status is {tab.app.capture.panel.status.content!r}"
        tab.page.wait_for_timeout(100)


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
    tab.page.get_by_text("Capture", exact=True).first.click()  # open the folder
    # 1. a photo: traced at once, shown under the contour
    _upload(tab, cap.panel.upload_image, photo)
    _wait_status(tab, "Traced (Otsu threshold)")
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
    assert np.allclose(shift, expected, atol=3e-3)  # the default scale is 1 mm per pixel
