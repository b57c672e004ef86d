"""Colour words in the app's texts name the colours drawn (as shown on screen, for lit meshes)."""

from __future__ import annotations

import colorsys

import pytest

from app.tours import TOURS
from app.views import _nodes as nd
from app.views.legend import entry_texts
from app.views.reach_view import ARM_RGB

# hue ranges in degrees (a colour word names a hue band; grey words name low saturation)
HUES = {"orange": (18.0, 42.0), "pink": (290.0, 335.0), "purple": (265.0, 300.0), "blue": (195.0, 240.0),
        "green": (90.0, 160.0), "red": (-15.0, 12.0), "yellow": (50.0, 66.0)}  # fmt: skip


def _hue_sat(rgb: tuple[int, int, int]) -> tuple[float, float]:
    h, _, s = colorsys.rgb_to_hls(*(c / 255 for c in rgb))
    deg = h * 360.0
    return (deg - 360.0 if deg > 345.0 else deg), s


# (colour word, what the text calls it, the colour as shown)
NAMED = [
    ("orange", "control points (title, panel, notifications)", nd.mesh_shown_rgb(nd.mesh_input_rgb(nd.HANDLE_RGB))),
    ("orange", "type 2a seed markers", nd.mesh_shown_rgb(nd.mesh_input_rgb(nd.SEED_RGB["2a"]))),
    ("pink", "type 2s seed markers", nd.mesh_shown_rgb(nd.mesh_input_rgb(nd.SEED_RGB["2s"]))),
    ("orange", "anti-symmetry dashes (lines show their colour exactly)", nd.ANTI_SYMMETRY_RGB),
    ("orange", "friction cones that fail", nd.CONE_BAD_RGB),
    ("green", "friction cones that hold", nd.CONE_OK_RGB),
    ("purple", "osculating circles", nd.OSC_RGB),
    ("blue", "convex hull", nd.HULL_RGB),
    ("red", "seams and the selection cross", nd.SEAM_RGB),
    ("red", "finger 1", nd.FINGER_RGB[0]),
    ("blue", "finger 2", nd.FINGER_RGB[1]),
    ("purple", "arm cannot reach", ARM_RGB),
    ("yellow", "the safe box in C-space", (255, 255, 0)),
]


@pytest.mark.parametrize(("word", "what", "rgb"), NAMED, ids=[w for _, w, _ in NAMED])
def test_colour_word_names_the_hue_drawn(word: str, what: str, rgb: tuple[int, int, int]) -> None:
    hue, sat = _hue_sat(rgb)
    lo, hi = HUES[word]
    assert lo <= hue <= hi and sat > 0.35, (what, rgb, round(hue), round(sat, 2))


def test_the_handles_are_not_drawn_mustard() -> None:
    # the old input (255, 140, 0) was shown as (203, 165, 26), hue 48°: the compensation's point
    assert _hue_sat(nd.mesh_shown_rgb((255, 140, 0)))[0] > 42.0
    shown = nd.mesh_shown_rgb(nd.mesh_input_rgb(nd.HANDLE_RGB))
    assert max(abs(a - b) for a, b in zip(shown, nd.HANDLE_RGB, strict=True)) <= 2


def test_mesh_colour_round_trip_and_white_is_pale_grey() -> None:
    for rgb in [(10, 100, 200), (180, 30, 60), (150, 150, 150)]:
        back = nd.mesh_shown_rgb(nd.mesh_input_rgb(rgb))
        assert max(abs(a - b) for a, b in zip(back, rgb, strict=True)) <= 2
    white = nd.mesh_shown_rgb(nd.mesh_input_rgb(nd.SEED_RGB["1"]))
    assert white[0] == white[1] == white[2] and 190 <= white[0] < 255
    texts = " ".join(s.text for t in TOURS for s in t.steps)
    assert "white discs" not in texts and "pale grey discs" in texts
    assert "orange" in " ".join(entry_texts())
