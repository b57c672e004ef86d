"""Editing in the browser: insert, delete, undo/redo, samples, invalid drags, presenter mode."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from tests.e2e.conftest import Tab, choose, open_tab

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def tab(browser: Any, server: Any) -> Iterator[Tab]:
    """One tab for the module: each test leaves it in the drag mode, on a valid contour."""
    t = open_tab(browser, server)
    yield t
    t.page.close()


def _click_world(tab: Tab, q: np.ndarray) -> None:
    x, y = tab.project([float(q[0]), float(q[1]), 0.0])
    tab.page.mouse.click(x, y)


def _wait(tab: Tab, cond: Any, timeout_ms: int = 10000) -> None:
    for _ in range(timeout_ms // 100):
        if cond():
            return
        tab.page.wait_for_timeout(100)
    raise AssertionError("condition not met in time")


def test_insert_delete_undo_redo(tab: Tab) -> None:
    s = tab.app.session
    n = s.contour.n_control
    snap = s.snapshot()
    pts = snap.frame.to_world(snap.contour.control_points)
    choose(tab, tab.app.panel.edit_mode, "Insert point")
    _wait(tab, lambda: s.edit_mode == "insert")
    _click_world(tab, 0.5 * (pts[0] + pts[1]))
    _wait(tab, lambda: s.contour.n_control == n + 1)
    tab.idle()
    tab.click_button(tab.app.panel.undo)
    _wait(tab, lambda: s.contour.n_control == n)
    tab.click_button(tab.app.panel.redo)
    _wait(tab, lambda: s.contour.n_control == n + 1)
    choose(tab, tab.app.panel.edit_mode, "Delete point")
    _wait(tab, lambda: s.edit_mode == "delete")
    tab.idle()
    snap = s.snapshot()
    _click_world(tab, snap.frame.to_world(snap.contour.control_points[3:4])[0])
    _wait(tab, lambda: s.contour.n_control == n)
    tab.idle()
    assert tab.app.result is not None and tab.app.result.contour is s.contour
    choose(tab, tab.app.panel.edit_mode, "Drag points")  # back to the default mode for the next test
    _wait(tab, lambda: s.edit_mode == "drag")


def test_dragging_into_self_intersection_keeps_last_good_contour(tab: Tab) -> None:
    s = tab.app.session
    snap = s.snapshot()
    pts = snap.frame.to_world(snap.contour.control_points)
    k = pts.shape[0] // 2
    target = pts[k] + 0.6 * (pts[k] - pts[0])  # far beyond the opposite side
    x0, y0 = tab.project([*pts[0], 0.02])
    x1, y1 = tab.project([*target, 0.02])
    tab.page.mouse.move(x0, y0)
    tab.page.mouse.down()
    tab.page.mouse.move(x1, y1, steps=8)
    tab.page.wait_for_timeout(300)
    tab.page.mouse.up()
    tab.page.locator(".mantine-Notification-root").filter(has_text="Invalid shape").first.wait_for(timeout=10000)
    tab.idle()
    after = s.snapshot()
    assert after.contour.n_control == snap.contour.n_control
    # the last good contour stays (somewhere along the way), and the handles match it again
    assert np.allclose(after.handles, after.contour.control_points)
    assert tab.app.result is not None and tab.app.result.contour is after.contour


def test_sample_dropdown(tab: Tab) -> None:
    names = [n for n in tab.app.app.samples if n != tab.app.session.name]
    if not names:
        pytest.skip("only one sample is installed")
    choose(tab, tab.app.panel.sample, names[0])
    _wait(tab, lambda: tab.app.session.name == names[0])
    tab.idle()
    assert tab.app.session.contour is tab.app.app.samples[names[0]].contour
    assert tab.app.result is not None and tab.app.result.contour is tab.app.session.contour
