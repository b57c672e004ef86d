"""The morph and sweep folders in a real headless Chromium (the tours, step by step, are walked
in tests/e2e/test_label_overlap.py)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import cv2
import numpy as np
import pytest

from tests.e2e.conftest import Tab, open_tab

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def tab(browser: Any, server: Any) -> Iterator[Tab]:
    """One tab for the module: the sweep runs on the start sample and stops its play, then the
    morph loads its own shape."""
    t = open_tab(browser, server)
    yield t
    t.page.close()


def settle(tab: Tab) -> None:
    assert tab.app.teaching.wait_idle(30), "the teaching lane did not settle"
    tab.idle()
    assert tab.app.teaching.wait_idle(30)


def _same_chart_in_browser(tab: Tab, plot: Any) -> None:
    """The browser's uPlot holds the chart the server sent: its series and their values."""
    assert plot.handle is not None and plot.chart is not None
    uuid = plot.handle._impl.uuid
    tab.page.wait_for_function(
        "(u) => { const r = window.__viserTestpoints && window.__viserTestpoints.uplots;"
        " return r && r[u] && r[u].chart.data && r[u].chart.data.length > 1; }",
        arg=uuid,
        timeout=15000,
    )
    got = tab.page.evaluate(
        "(u) => window.__viserTestpoints.uplots[u].chart.data"
        ".map((a) => Array.from(a, (v) => (Number.isFinite(v) ? v : null)))",
        uuid,
    )
    sent = [[float(v) if np.isfinite(v) else None for v in a] for a in plot.chart.data]
    assert len(got) == len(sent) == len(plot.chart.series)
    for a, b in zip(got, sent, strict=True):
        assert a == pytest.approx(b)


def _open(tab: Tab, folder: Any) -> None:
    tab.page.get_by_text(folder.label, exact=True).first.click()


def test_friction_sweep_plot_and_play(tab: Tab) -> None:
    t = tab.app.teaching
    _open(tab, t.sweep_folder)
    tab.click_button(t.sweep_plot)
    tab.wait_text("Regions are born at", timeout=30)
    settle(tab)
    assert t.sweep_result() is not None
    _same_chart_in_browser(tab, t.sweep_chart)
    mu_line = t.sweep_chart.chart.values("μ now")
    assert set(t.sweep_chart.chart.data[0][np.isfinite(mu_line)].tolist()) == {tab.app.session.mu}
    tab.click_button(t.sweep_play)
    tab.page.wait_for_timeout(1200)
    playing_mu = tab.app.session.snapshot().mu
    tab.click_button(t.sweep_play)  # stop
    settle(tab)
    assert 0.0 < playing_mu < 1.0
    assert not t._playing.is_set()


def test_morph_slider_moves_the_shape_and_the_diagram_is_drawn(tab: Tab) -> None:
    t = tab.app.teaching
    _open(tab, t.morph_folder)
    tab.fill_slider(t.morph_lam, 0.5)
    settle(tab)
    snap = tab.app.session.snapshot()
    assert snap.name == "wedge → wedge_perturbed"
    blend = t.blend()
    assert (snap.contour.control_points == blend.control_points(0.5)).all()
    tab.click_button(t.morph_compute)
    tab.wait_text("birth of a type 2s min", timeout=60)
    settle(tab)
    _same_chart_in_browser(tab, t.morph_plot)
    res = t.morph_result()
    assert res is not None and any(ev.type == "birth" and ev.seed_type == "2s" for ev in res.events)
    for what in ("contours", "curves", "grasp", "bifurcation", "sweep"):  # the Figures folder's files
        name, data = t.figure(what)
        img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
        assert name.endswith(".png") and img is not None and min(img.shape[:2]) > 400, what
