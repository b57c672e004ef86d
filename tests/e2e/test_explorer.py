"""The explorer in a real headless Chromium: render, drag, μ, seed click, upload, two tabs."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from app.controller import CUSTOM_SAMPLE
from app.tours import TOURS
from app.views.cspace_view import seed_marker_points
from tests.e2e.conftest import Tab, canvas_png, choose

pytestmark = pytest.mark.browser


def heat_image(tab: Tab) -> np.ndarray:
    return np.array(tab.app.cspace.diff._keys["heat"])


def test_page_connects_and_renders(shared_tab: Tab) -> None:
    tab = shared_tab
    names = tab.page.evaluate("() => Object.keys(window.__viserSceneTree.getState())")
    for node in ("/table", "/contour/curve", "/contour/handles", "/cspace/heat", "/cspace/curves/anti_symmetry"):
        assert node in names
    img = canvas_png(tab)
    assert img.std() > 20
    assert len(np.unique(img.reshape(-1, 3) // 8, axis=0)) > 100  # a heat map, not a blank page
    assert tab.app.result is not None and tab.app.result.seeds
    assert "distinct force-closure region" in tab.page.content()


def test_mu_slider_reshades_without_recomputing(shared_tab: Tab) -> None:
    tab = shared_tab
    res = tab.app.result
    before = heat_image(tab)
    tab.fill_slider(tab.app.panel.mu, 0.8)
    tab.idle()
    assert tab.app.session.mu == pytest.approx(0.8)
    assert not np.array_equal(heat_image(tab), before)
    assert tab.app.result is res  # no recomputation of S
    tab.wait_text("μ = 0.80")


def test_clicking_a_seed_fills_the_readout(shared_tab: Tab) -> None:
    tab = shared_tab
    res = tab.app.result
    assert res is not None
    top = next(sd for sd in res.seeds if sd.rank == 0)
    marks = seed_marker_points([top], res.contour.perimeter)
    x, y = tab.project([*marks[0][1], 0.01])
    tab.page.mouse.click(x, y)
    tab.idle()
    sel = tab.app.session.selection
    assert sel is not None and sel.source == "seed" and sel.seed_rank == 0
    tab.wait_text("Seed #1", "safe range, μ=0.05")
    names = tab.page.evaluate("() => Object.keys(window.__viserSceneTree.getState())")
    assert "/grasp/sel/rect1" in names and "/grasp/sel/cones" in names


def test_clicking_a_seed_row_selects_it(shared_tab: Tab) -> None:
    tab = shared_tab
    row = tab.app.panel.seed_rows[1]
    tab.click_button(row)
    tab.idle()
    sel = tab.app.session.selection
    assert sel is not None and sel.seed_rank is not None
    tab.wait_text(f"Seed #{sel.seed_rank + 1}")


def test_clicking_the_heat_map_selects_a_grasp(shared_tab: Tab) -> None:
    tab = shared_tab
    from app.views.layout import s_to_cspace

    L = tab.app.session.contour.perimeter
    res = tab.app.result
    assert res is not None
    marks = np.array([m[1] for m in seed_marker_points(res.seeds, L)])
    candidates = [(f1 * L, f2 * L) for f1 in np.linspace(0.05, 0.95, 10) for f2 in np.linspace(0.05, 0.95, 10)]
    target = max(candidates, key=lambda s: float(np.min(np.hypot(*(marks - s_to_cspace(np.array([s]), L)).T))))
    q = s_to_cspace(np.array([target]), L)[0]
    x, y = tab.project([*q, 0.0])
    tab.page.mouse.click(x, y)
    tab.idle()
    sel = tab.app.session.selection
    assert sel is not None and sel.source == "cspace"
    s = tab.app.session.contour.s_of_u(np.array(sel.u))
    assert abs(s[0] - target[0]) < 0.02 * L and abs(s[1] - target[1]) < 0.02 * L
    tab.wait_text("Selected grasp")


def _upload(tab: Tab, path: Path) -> None:
    tab.page.locator(f"[id='file_upload_{tab.app.panel.upload._impl.uuid}']").set_input_files(str(path))


def test_bad_file_keeps_the_contour_and_notifies(shared_tab: Tab, tmp_path: Path) -> None:
    tab = shared_tab
    before = tab.app.session.contour
    f = tmp_path / "broken.json"
    f.write_text('{"kind": "bspline", "control_points": [[0, 0], [1')
    _upload(tab, f)
    tab.page.locator(".mantine-Notification-root").filter(has_text="Could not import").first.wait_for(timeout=10000)
    tab.idle()
    assert tab.app.session.contour is before
    assert "broken.json" in tab.notifications()


def test_drag_control_point_changes_heat_map(shared_tab: Tab) -> None:
    tab = shared_tab
    tab.close_toasts()  # a toast over the canvas would take the pointer
    snap = tab.app.session.snapshot()
    before = heat_image(tab)
    p_world = snap.frame.to_world(snap.handles[:1])[0]
    centre = snap.frame.to_world(np.asarray(snap.contour.dense_points).mean(axis=0)[None])[0]
    out = (p_world - centre) / np.linalg.norm(p_world - centre)
    x0, y0 = tab.project([*p_world, 0.02])
    x1, y1 = tab.project([*(p_world + 0.12 * out), 0.02])
    page = tab.page
    page.mouse.move(x0, y0)
    page.mouse.down()
    page.mouse.move(x1, y1, steps=6)
    page.wait_for_timeout(300)
    page.mouse.up()
    tab.idle()
    after = tab.app.session.snapshot()
    assert not np.allclose(after.contour.control_points[0], snap.contour.control_points[0])
    moved = after.frame.to_world(after.contour.control_points[:1])[0]
    assert np.linalg.norm(moved - (p_world + 0.12 * out)) < 0.03  # the point followed the pointer
    assert not np.array_equal(heat_image(tab), before)
    assert tab.app.result is not None and tab.app.result.contour is after.contour  # curves/seeds match the shape
    assert tab.app.session.can_undo


def test_upload_replaces_the_contour(shared_tab: Tab, tmp_path: Path) -> None:
    tab = shared_tab
    a = np.linspace(0, 2 * np.pi, 9, endpoint=False)[:-1]
    pts = np.c_[0.05 * np.cos(a) + 0.01 * np.cos(3 * a), 0.03 * np.sin(a)]
    f = tmp_path / "bean.json"
    f.write_text(json.dumps({"kind": "bspline", "degree": 3, "control_points": pts.tolist()}))
    _upload(tab, f)
    for _ in range(50):
        if tab.app.session.name == "bean.json":
            break
        tab.page.wait_for_timeout(100)
    tab.idle()
    snap = tab.app.session.snapshot()
    assert snap.name == "bean.json" and snap.contour.n_control == 8
    assert tab.app.result is not None and tab.app.result.contour is snap.contour
    tab.wait_text("bean.json: 8 control points")  # the status line names the import, not the old sample
    box = tab.page.locator(f"[id='{tab.app.panel.sample._impl.uuid}']")
    assert tab.app.panel.sample.value == CUSTOM_SAMPLE and box.input_value() == CUSTOM_SAMPLE


def test_two_tabs_do_not_interfere(tab_pair: tuple[Tab, Tab]) -> None:
    a, b = tab_pair
    heat_b = heat_image(b)
    contour_b = b.app.session.contour
    a.fill_slider(a.app.panel.mu, 1.2)
    a.idle()
    b.idle()
    assert a.app.session.mu == pytest.approx(1.2)
    assert b.app.session.mu == pytest.approx(0.3)
    assert np.array_equal(heat_image(b), heat_b)
    assert b.app.session.contour is contour_b
    b.wait_text("μ = 0.30")
    a.wait_text("μ = 1.20")


def test_presenter_mode(tab_pair: tuple[Tab, Tab], server: Any) -> None:
    a, b = tab_pair
    for t in (a, b):
        t.page.get_by_text("Presenter", exact=True).click()  # open the folder
    box = a.page.locator(f"[id='{a.app.panel.present._impl.uuid}']")
    box.click()  # without the presenter key: refused, the box unticks itself
    a.wait_text("Presenter key needed")
    assert server.presenter is None and not a.app.panel.present.value
    a.app.panel.presenter_key.value = server.presenter_key  # what the teacher types from the console
    a.page.wait_for_timeout(300)
    box.check()
    _wait(a, lambda: server.presenter is a.app)
    b.page.locator(f"[id='{b.app.panel.follow._impl.uuid}']").check()
    _wait(b, lambda: server.is_follower(b.app))
    a.fill_slider(a.app.panel.mu, 0.9)
    _wait(b, lambda: b.app.session.mu == pytest.approx(0.9))
    b.idle()
    b.wait_text("μ = 0.90", "following the presenter", "Following the presenter")
    assert b.app.session.contour is a.app.session.contour
    # read-only: the follower's μ slider is disabled; viser leaves the number box beside it enabled,
    # and what is typed there is put back at once
    _wait(b, lambda: _slider_disabled(b, b.app.panel.mu))
    box = b.page.locator(f"[id='{b.app.panel.mu._impl.uuid}']").locator("xpath=..").locator("input").last
    assert box.evaluate("(e) => getComputedStyle(e).pointerEvents") == "none"  # no click reaches it
    b.fill_slider(b.app.panel.mu, 1.3)
    b.page.wait_for_timeout(600)
    assert b.app.session.mu == pytest.approx(0.9) and b.app.panel.mu.value == pytest.approx(0.9)
    # the presenter plays "Grasp selected" in its browser: the follower's 3D view plays the same
    # clip (the presenter's plan and MuJoCo lift) and shows its outcome
    arm_a, arm_b = a.app.arm, b.app.arm
    _wait(a, lambda: a.app.session.selection is not None and b.app.session.selection == a.app.session.selection)
    arm_a.player.speed = 3.0  # a shorter clip: software WebGL draws slowly while it plays
    a.click_button(arm_a.grasp_button)
    _wait(a, lambda: arm_a.plan is not None and arm_a.plan.trajectory is not None and arm_a.player.playing, 20000)
    plan = arm_a.plan
    _wait(b, lambda: arm_b.plan is plan, 20000)
    _wait(a, lambda: not arm_a.player.playing and arm_a.player.t == plan.duration, 30000)
    lift = arm_a.physics.lift
    assert lift is not None and lift.plan is plan and arm_b.physics.lift is lift
    end = np.array(arm_a.object_node.position)
    _wait(b, lambda: np.allclose(_node_position(b, "/arm/object"), end, atol=1e-5), 20000)
    _wait(a, lambda: np.allclose(_node_position(a, "/arm/object"), end, atol=1e-5), 20000)
    if lift.trial.outcome == "held":
        assert end[2] > 0.01  # lifted in both browsers
    b.wait_text("MuJoCo", "(done")
    assert arm_b.readout.content == arm_a.readout.content
    assert b.page.locator(f"[id='{arm_b.grasp_button._impl.uuid}']").is_disabled()  # the follower plans nothing
    # exports stay live for the follower: they export the mirrored view
    b.page.get_by_text("Export", exact=True).click()  # open the folder
    export = b.page.locator(f"[id='{b.app.panel.export_json._impl.uuid}']")
    assert export.is_enabled()
    export.click()
    b.wait_text("to your browser's downloads")
    assert b.app.session.contour is a.app.session.contour
    # the presenter opens a tour, steps on and toggles a view option, all in its browser
    t = a.app.teaching
    tour = next(x for x in TOURS if x.title == "C-space regions (fig. 6)")
    choose(a, t.tour_choice, tour.title)
    a.wait_text("step 1 of")
    _wait(a, lambda: t.wait_idle(1) and a.app.session.tour == (tour.title, 0), 30000)
    a.click_button(t.tour_next)
    a.wait_text(f"step 2 of {len(tour.steps)}", tour.steps[1].title)
    _wait(a, lambda: t.wait_idle(1) and a.app.session.tour == (tour.title, 1), 30000)
    a.idle()
    for u in (a, b):
        u.page.get_by_text("Views", exact=True).first.click()  # open the folder
    hull = a.app.panel.show_hull
    was = bool(hull.value)
    a.page.locator(f"[id='{hull._impl.uuid}']").click()
    _wait(a, lambda: a.app.session.options.hull is (not was))
    a.idle()
    b.idle()
    b.wait_text(f"step 2 of {len(tour.steps)}", tour.steps[1].title, tour.steps[1].text.split(".")[0][:40])
    b_hull = b.page.locator(f"[id='{b.app.panel.show_hull._impl.uuid}']")
    _wait(b, lambda: b_hull.is_checked() is (not was))  # the follower shows the presenter's toggle
    assert b_hull.is_disabled() and b.app.session.options == a.app.session.options
    assert b.page.locator(f"[id='{b.app.teaching.tour_next._impl.uuid}']").is_disabled()
    # the presenter's camera moves: the follower's browser shows the same view
    a.app.set_camera("3d")
    _wait(b, lambda: np.allclose(_camera(b), _camera(a), atol=1e-3) and _camera(a)[2] < 2.0, 20000)
    # Leave: the controls come back and the follower goes its own way
    b.click_button(b.app.follow_lock.leave)
    _wait(b, lambda: not server.is_follower(b.app))
    _wait(b, lambda: not _slider_disabled(b, b.app.panel.mu))
    assert not b.app.panel.follow.value
    left_at = b.app.session.mu  # the tour step's μ, mirrored
    a.fill_slider(a.app.panel.mu, 0.5 if left_at != 0.5 else 0.6)
    _wait(a, lambda: a.app.session.mu != left_at)
    a.idle()
    assert b.app.session.mu == left_at  # no longer following


def _node_position(tab: Tab, name: str) -> np.ndarray:
    """A scene node's position in the browser (NaNs if it has none yet)."""
    js = "(n) => { const p = window.__viserMutable.nodePoseData[n]; return p ? [...p.position] : null; }"
    p = tab.page.evaluate(js, name)
    return np.array(p if p is not None else [np.nan] * 3, dtype=float)


def _camera(tab: Tab) -> np.ndarray:
    """The browser's three.js camera position."""
    return np.array(
        tab.page.evaluate("() => { const p = window.__viserMutable.camera.position; return [p.x, p.y, p.z]; }")
    )


def _slider_disabled(tab: Tab, handle: Any) -> bool:
    return bool(
        tab.page.evaluate(
            "(u) => { const e = document.getElementById(u); const t = e && e.querySelector('[role=slider]');"
            " return !!t && t.getAttribute('aria-disabled') === 'true'; }",
            handle._impl.uuid,
        )
    )


def _wait(tab: Tab, cond: Any, timeout_ms: int = 10000) -> None:
    for _ in range(timeout_ms // 100):
        if cond():
            return
        tab.page.wait_for_timeout(100)
    raise AssertionError("condition not met in time")
