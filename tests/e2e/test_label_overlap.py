"""Every guided tour, step by step, in a real headless Chromium, and no two texts drawn on the
canvas overlap: the scene labels, the finger and seam labels, the offline readout and caption, at
1024x700 and 1400x900, at the start, in every tour step (the 3D step included) and in the offline
pages' tour steps.

One browser, one tab for the live app and one for an offline recording's scene, served live by
its studio while the tours are recorded into it. At the first size each tour is chosen in the
panel and walked with its Next button, and each step is checked against what it promises (its
sample, μ, selection, views, gripper and scene nodes); at the second size the steps are opened from
the server side, so no clicks wait on the panel. The boxes are those of tests/e2e/test_layout.py
(the client's own label layout at the projected anchor, with the browser's camera); only labels on
the canvas count (a zoomed step leaves most of them out of view).
"""

from __future__ import annotations

from typing import Any

import pytest

from app.export_static.explorer import Analyses
from app.export_static.studio import Studio
from app.lessons import Context, record_tour
from app.samples import load_samples
from app.tours import TOURS, Tour, expected_nodes
from tests.e2e.conftest import Tab, choose, open_tab
from tests.e2e.test_layout import _BOXES_JS, _overlap

pytestmark = [pytest.mark.browser, pytest.mark.timeout(900)]  # a software-rendered page is slow under load

SIZES = ((1024, 700), (1400, 900))
# the offline pages share the live views' layout; these tours add what only they draw at each kind
# of step: a grasp at s = 0 (fig. 5), a zoomed step (fig. 9), a 3D step (fig. 7), the safe marks
OFFLINE_TOURS = [t for t in TOURS if t.key in ("force_closure", "type2", "friction_function", "stability")]


def _on_canvas(got: dict[str, Any]) -> dict[str, Any]:
    c = got["canvas"]
    out = {}
    for name, v in got["labels"].items():
        b = v["box"]
        if v["text"].strip() and b[2] > c[0] and b[0] < c[2] and b[3] > c[1] and b[1] < c[3]:
            out[name] = v
    return out


def _clashes(page: Any, where: str, seen: list[int] | None = None) -> list[tuple[str, str, str]]:
    labels = _on_canvas(page.evaluate(_BOXES_JS))
    if seen is not None:
        seen.append(len(labels))
    names = sorted(labels)
    return [
        (where, labels[a]["text"], labels[b]["text"])
        for i, a in enumerate(names)
        for b in names[i + 1 :]
        if _overlap(labels[a]["box"], labels[b]["box"])
    ]


_CAMERA_JS = "() => { const c = window.__viserMutable.camera; return [c.position.x, c.position.y, c.position.z]; }"


def _camera_still(page: Any, tries: int = 40) -> None:
    """Wait until the browser's camera has stopped moving (the client eases to a new pose)."""
    last = None
    for _ in range(tries):
        now = [round(v, 5) for v in page.evaluate(_CAMERA_JS)]
        if now == last:
            return
        last = now
        page.wait_for_timeout(150)
    raise AssertionError("the camera did not come to rest")


def _settle(tab: Tab) -> None:
    assert tab.app.teaching.wait_idle(60), "the teaching lane did not settle"
    tab.idle(60)
    assert tab.app.teaching.wait_idle(60)
    _camera_still(tab.page)


def _check_step(tab: Tab, tour: Tour, i: int) -> None:
    """The session and the browser's scene show what step ``i`` of ``tour`` promises."""
    step = tour.steps[i]
    snap = tab.app.session.snapshot()
    where = f"{tour.title}, step {i + 1}"
    if step.sample is not None:
        assert snap.name == step.sample, where
    if step.mu is not None:
        assert snap.mu == pytest.approx(step.mu, abs=1e-3), where
    assert (snap.selection is not None) == (step.pick is not None), where
    for key, on in step.view_state().items():
        assert getattr(snap.options, key) == on, (where, key)
    assert snap.gripper == step.gripper, where
    names = set(tab.page.evaluate("() => Object.keys(window.__viserSceneTree.getState())"))
    missing = [n for n in expected_nodes(step) if n not in names]
    assert not missing, (where, missing)


def test_every_tour_runs_and_no_label_overlaps_another_in_the_app_and_offline(browser: Any, server: Any) -> None:
    found: list[tuple[str, str, str]] = []
    offline_seen: list[int] = []
    tab = open_tab(browser, server, size=SIZES[0], nodes=("/cspace/heat", "/labels/cspace_title"))
    try:
        t = tab.app.teaching
        for w, h in SIZES:
            tab.page.set_viewport_size({"width": w, "height": h})
            tab.page.wait_for_timeout(800)
            tab.app.set_camera("top")  # fitted to the resized canvas
            tab.idle()
            _camera_still(tab.page)
            found += _clashes(tab.page, f"{w}x{h} start")
            clicked = (w, h) == SIZES[0]  # the panel's own controls walk the tours at the first size
            for tour in TOURS:
                for k, step in enumerate(tour.steps):
                    if (w, h) != SIZES[0] and k > 0 and step.camera != "3d":
                        continue  # scene-sized labels scale with the view: the larger window repeats
                        # the smaller's layout, so there it sees each tour's first step and the 3D step
                    if not clicked:
                        t.go_to(tour.title, k)
                    else:
                        if k == 0:
                            choose(tab, t.tour_choice, tour.title)
                        else:
                            tab.click_button(t.tour_next)
                        tab.wait_text(f"step {k + 1} of {len(tour.steps)}", step.title)
                    _settle(tab)
                    if clicked:
                        _check_step(tab, tour, k)
                    n: list[int] = []
                    found += _clashes(tab.page, f"{w}x{h} {tour.key} {k + 1} ({step.camera})", n)
                    if step.zoom is None and step.camera != "3d":
                        assert n[0] >= 30, (tour.key, k, n)  # the whole view's labels were all found
                if clicked:
                    assert t.tour_next.disabled  # the last step
            if clicked:
                tab.click_button(t.tour_back)
                last = TOURS[-1]
                tab.wait_text(f"step {len(last.steps) - 1} of {len(last.steps)}", last.steps[-2].title)
                assert "Something went wrong" not in tab.notifications()
        t._open_tour(None, 0)
    finally:
        tab.page.close()
    # the offline pages: each tour recorded into a studio whose server this tab watches
    samples = load_samples()
    analyses = Analyses(128)
    with Studio() as studio:
        page = browser.new_page()
        try:
            page.set_viewport_size({"width": SIZES[0][0], "height": SIZES[0][1]})
            page.goto(f"http://127.0.0.1:{studio.server.get_port()}")
            ctx = Context(studio, analyses, samples, 128)
            for tour in OFFLINE_TOURS:

                def look(i: int, tour: Any = tour) -> None:
                    page.wait_for_function(
                        "() => window.__viserMutable && window.__viserMutable.camera !== undefined", timeout=30_000
                    )
                    page.wait_for_timeout(300)
                    _camera_still(page)
                    found.extend(_clashes(page, f"offline {tour.key} {i + 1}", offline_seen))

                record_tour(ctx, tour, on_step=look)
        finally:
            page.close()
    assert len(offline_seen) == sum(len(t.steps) for t in OFFLINE_TOURS) and max(offline_seen) >= 30, offline_seen
    assert not found, found
