"""The thumb-and-pair gripper in a real browser: picked in the Gripper dropdown, its spacing
slider moved, the C-space shows μ*, the seed table its families and the readout three contacts."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from app import three
from graspcore.three import three_map
from tests.e2e.conftest import Tab

pytestmark = [pytest.mark.browser, pytest.mark.timeout(900)]  # a software-rendered page is slow under load

_LABEL_JS = "(n) => { const s = window.__viserSceneTree.getState()[n]; return s ? s.message.props.text : null; }"


def _pick(tab: Tab, handle: Any, option: str, attempts: int = 4) -> None:
    """Pick a dropdown option. The gripper folder is far down the panel, and an ordinary
    pointer click there first waits for the scrolled panel to hold still over two animation
    frames, which can take minutes while the canvas renders in software on a loaded machine: so
    the list is opened by a forced click (no such wait; else by the keyboard) and the option
    picked by its own click event, as :func:`tests.e2e.conftest.choose` falls back to."""
    box = tab.page.locator(f"[id='{handle._impl.uuid}']")
    item = tab.page.get_by_role("option", name=option, exact=True)
    for k in range(attempts):
        try:
            if k % 2 == 0:
                box.click(force=True, timeout=30_000)
            else:
                box.focus(timeout=30_000)
                tab.page.keyboard.press("ArrowDown")
            item.wait_for(state="attached", timeout=20_000)
            item.dispatch_event("click", timeout=10_000)
            tab.page.wait_for_function(
                "([id, v]) => document.getElementById(id).value === v", arg=[handle._impl.uuid, option], timeout=20_000
            )
            return
        except Exception:
            if k == attempts - 1:
                raise
            tab.page.keyboard.press("Escape")


def test_thumb_and_pair_panel_shows_mu_star_its_families_and_three_contacts(tab: Tab) -> None:
    ca, p = tab.app, tab.app.panel
    assert not p.spacing.visible
    _pick(tab, p.gripper, "Thumb and pair")
    tab.page.wait_for_function(  # the spacing slider appears in the gripper folder
        "(id) => { const e = document.getElementById(id); return e && e.offsetParent !== null; }",
        arg=p.spacing._impl.uuid,
        timeout=30_000,
    )
    tab.fill_slider(p.spacing, 20)
    tab.idle(60.0)
    snap = ca.session.snapshot()
    assert snap.gripper == "thumb_pair" and snap.spacing == pytest.approx(0.02)
    # the heat map is the μ* map, and the browser's C-space labels say so
    want = three.mu_star_rgb(three_map(snap.contour, 0.02, ca.heat_grid).mu_star, snap.mu)
    assert np.array_equal(ca.cspace.diff._keys["heat"], want)
    tab.page.wait_for_function(
        "([n, t]) => { const s = window.__viserSceneTree.getState()[n]; return s && s.message.props.text === t; }",
        arg=["/labels/legend_title", "μ*"],
        timeout=15_000,
    )
    assert tab.page.evaluate(_LABEL_JS, "/labels/cspace_title") == three.TITLE
    # the seed table lists the μ* = 0 families (the ellipse: four curves), on the page too
    rows = [b.label for b in p.seed_rows]
    assert len(rows) == 4 and all(r.startswith(f"#{i + 1}  curve  μ*=0  share ") for i, r in enumerate(rows))
    tab.wait_text("curve", "μ*=0", rows[0].split("share ")[1], timeout=30.0)
    # a row picked in the browser: the readout gives μ* and the three contacts
    tab.page.locator(f"[id='{p.seed_rows[0]._impl.uuid}']").dispatch_event("click", timeout=30_000)
    tab.wait_text("Seed #1: curve", "μ* = 0", "thumb", "pair A", "pair B", "d = 20.0 mm", timeout=30.0)
    sel = ca.session.selection
    assert sel is not None and sel.source == "three" and sel.seed_rank == 0
    names = tab.page.evaluate("() => Object.keys(window.__viserSceneTree.getState())")
    assert {"/grasp/three/finger0", "/grasp/three/finger1", "/grasp/three/finger2", "/cspace/three/zero"} <= set(names)
