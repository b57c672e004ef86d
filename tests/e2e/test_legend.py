"""The legend of the C-space marks, found on the page (scene labels and the panel's text)."""

from __future__ import annotations

import pytest

from app.views.legend import ALL_ENTRIES, entry_texts, table_entry_texts
from tests.e2e.conftest import Tab

pytestmark = pytest.mark.browser

NAMES = (
    "symmetry set",
    "anti-symmetry set",
    "critical set",
    "force closure at μ",
    "gripper cannot reach",
    "infeasible",
)


def test_legend_entries_are_on_the_page(shared_tab: Tab) -> None:
    tab = shared_tab
    state = tab.page.evaluate(
        "() => { const s = window.__viserSceneTree.getState(); const out = {};"
        " for (const k of Object.keys(s)) { if (k.startsWith('/labels/marks_legend_') ||"
        " k.startsWith('/cspace/marks_legend/')) out[k] = JSON.stringify(s[k].message || s[k]); } return out; }"
    )
    for key, text, _ in ALL_ENTRIES:
        assert f"/cspace/marks_legend/{key}" in state  # the swatch
        label = state[f"/labels/marks_legend_{key}"]
        assert text in label  # the label's text, as the browser holds it
    for name in NAMES:
        assert any(t.startswith(name) for t in entry_texts()), name
    # the panel's copy of the legend and the seed kinds (folder text is in the document)
    html = tab.page.content()
    for name in (*NAMES, *table_entry_texts()):
        assert name in html
    assert "regular" in html and "no extremum" in html


def test_legend_sits_below_the_cspace_square_on_screen(shared_tab: Tab) -> None:
    from app.views.layout import CSPACE_ORIGIN
    from app.views.legend import legend_bottom

    tab = shared_tab
    x0, y0 = (float(v) for v in CSPACE_ORIGIN)
    _, y_square = tab.project((x0, y0, 0.0))
    _, y_last = tab.project((x0, legend_bottom(), 0.0))
    h = tab.page.viewport_size["height"]
    assert y_square < y_last <= h  # below the square and still inside the view
