"""The legend of the table's marks: one swatch and name per mark, in its drawn colour."""

from __future__ import annotations

import numpy as np
import pytest

from app.views import _nodes as nd
from app.views.legend import ALL_ENTRIES, TABLE_ENTRIES, legend_markdown, table_entry_texts

COLOURS = {
    "part": [nd.CONTOUR_RGB, nd.SEAM_RGB],
    "fingers": [nd.mesh_shown_rgb(nd.FINGER_RGB[0]), nd.mesh_shown_rgb(nd.FINGER_RGB[1])],
    "cones": [nd.CONE_OK_RGB, nd.CONE_BAD_RGB],
    "osculating": [nd.OSC_RGB],
    "hull": [nd.HULL_RGB],
    "safe": [nd.FINGER_RGB[0], (255, 255, 0)],
}


@pytest.mark.parametrize(("key", "text", "swatch"), TABLE_ENTRIES, ids=[k for k, _, _ in TABLE_ENTRIES])
def test_table_swatch_shows_the_marks_colours(key: str, text: str, swatch: object) -> None:
    img = swatch()  # type: ignore[operator]
    assert img.dtype == np.uint8 and img.shape == (28, 60, 3)
    for rgb in COLOURS[key]:
        assert np.any(np.all(img == np.array(rgb, np.uint8), axis=2)), (key, rgb)


def test_table_legend_names_every_mark_and_is_in_the_panel_text() -> None:
    texts = table_entry_texts()
    for word in ("part", "fingers", "friction cones", "osculating circles", "convex hull", "safe ranges"):
        assert any(word in t for t in texts), word
    md = legend_markdown()
    assert "Legend of the table" in md and all(t in md for t in texts)
    assert len({k for k, _, _ in ALL_ENTRIES}) == len(ALL_ENTRIES)
    assert max(len(t) for _, t, _ in ALL_ENTRIES) <= 38  # fits a legend column (see legend.COLUMN_W)
