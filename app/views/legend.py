"""The legend of the C-space marks: a swatch and a name for every line style, marker and tint.

The colour bar explains the colours of S; this legend names everything else drawn over the
heat map (the curve sets by dash pattern, the seed markers by shape, the force-closure tint, the
gripper's and the arm's hatches, infeasible grey, the unresolved diagonal band). The scene
shows it below the table and the C-space square (one small image and one label per entry); the panel repeats
it as text, and the exported figures carry the same names (``ENTRIES``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import viser
from numpy.typing import NDArray

from app import render
from app.views import _nodes as nd
from app.views.layout import (
    CONTENT_BOX,
    CSPACE_ORIGIN,
    FONT_AXIS,
    FONT_LEGEND,
    FONT_TICK,
    LABEL_BOX,
    TABLE_CENTRE,
    TABLE_SIZE,
    TICK_GAP,
    Z_HEAT,
)
from app.views.reach_view import ALPHA_SOLID, ALPHA_STRIPE, ARM_RGB, HATCH_RGB

ImageU8 = NDArray[np.uint8]

# swatch size in pixels and in world units; rows of the legend below the table and the square,
# across the whole content width (the longest text, ~19 em, fits a column at FONT_LEGEND)
_W, _H = 60, 28
SWATCH_W = 0.075
SWATCH_H = SWATCH_W * _H / _W
COLUMNS = 3
LEFT = CONTENT_BOX[0][0] + 0.04  # a margin: the view's edge is not exactly the box's
COLUMN_W = (CONTENT_BOX[1][0] - LEFT) / COLUMNS
ROW_STEP = 0.062
FONT = FONT_LEGEND
# world y of the first row's centre: below the table and below the s1 axis label (whose box
# ends LABEL_BOX font heights under the tick labels)
_AXIS_BOTTOM = float(CSPACE_ORIGIN[1]) - TICK_GAP - LABEL_BOX * FONT_TICK - 0.005 - LABEL_BOX * FONT_AXIS
TOP = min(_AXIS_BOTTOM, float(TABLE_CENTRE[1] - TABLE_SIZE / 2)) - 0.012 - SWATCH_H / 2


def _background() -> ImageU8:
    """A mid-range heat-map colour, so white and dark marks both show."""
    img = np.empty((_H, _W, 3), dtype=np.uint8)
    img[:] = render.colormap_lut()[150]
    return img


def _line(
    dash: float, gap: float, rgb: tuple[int, int, int], thick: int = 3, background: Callable[[], ImageU8] | None = None
) -> ImageU8:
    """A swatch of a line, dashed ``dash`` on / ``gap`` off (pixels), on the heat-map colour or
    on ``background()``."""
    img = (background or _background)()
    x = np.arange(_W)
    on = np.ones(_W, dtype=bool) if gap <= 0 else (x % (dash + gap)) < dash
    y0 = _H // 2 - thick // 2
    img[y0 : y0 + thick, on] = rgb
    return img


def _marker(shape: str, rgb: tuple[int, int, int], radius: float) -> ImageU8:
    img = _background()
    yy, xx = np.mgrid[0:_H, 0:_W]
    cx, cy = _W / 2 - 0.5, _H / 2 - 0.5
    d = np.abs(xx - cx) + np.abs(yy - cy) if shape == "diamond" else np.hypot(xx - cx, yy - cy)
    img[d <= radius * 1.3] = 0  # the black rim of the scene's markers
    img[d <= radius] = nd.mesh_shown_rgb(nd.mesh_input_rgb(rgb))  # as the lit marker shows it
    return img


def _tint() -> ImageU8:
    img = _background().astype(np.float64)
    a = render.REGION_ALPHA
    img = img * (1 - a) + render.REGION_TINT * a
    out = img.astype(np.uint8)
    out[0, :] = out[-1, :] = 255
    out[:, 0] = out[:, -1] = 255
    return out


def _hatch(rgb: tuple[int, int, int]) -> ImageU8:
    img = _background().astype(np.float64)
    yy, xx = np.mgrid[0:_H, 0:_W]
    stripe = ((xx + yy) % 8) < 3
    alpha = np.where(stripe, ALPHA_STRIPE, ALPHA_SOLID)[..., None] / 255.0
    return (img * (1 - alpha) + np.array(rgb) * alpha).astype(np.uint8)


def _solid(rgb: tuple[int, int, int]) -> ImageU8:
    img = np.empty((_H, _W, 3), dtype=np.uint8)
    img[:] = rgb
    return img


def _band() -> ImageU8:
    """The diagonal band: the critical set is not drawn there (see docs/MATH.md)."""
    img = _background()
    yy, xx = np.mgrid[0:_H, 0:_W]
    d = np.abs((xx - _W / 2) * 0.45 - (yy - _H / 2))
    img[d < 6] = (img[d < 6] * 0.55 + 255 * 0.45).astype(np.uint8)
    img[np.abs(d) < 1] = 255
    return img


# (key, text, swatch); the text is what the page and the exported figures call each mark
ENTRIES: tuple[tuple[str, str, Callable[[], ImageU8]], ...] = (
    ("symmetry", "symmetry set (short dashes)", lambda: _line(6, 6, nd.SYMMETRY_RGB)),
    ("anti_symmetry", "anti-symmetry set (long dashes)", lambda: _line(18, 7, nd.ANTI_SYMMETRY_RGB)),
    ("critical", "critical set (solid)", lambda: _line(1, 0, nd.CRITICAL_RGB)),
    ("type1", "type 1 seed (S = 0)", lambda: _marker("disc", nd.SEED_RGB["1"], 9)),
    ("type2_min", "type 2 minimum (2s pink, 2a orange)", lambda: _marker("disc", nd.SEED_RGB["2s"], 6)),
    ("saddle", "type 2 saddle (diamond)", lambda: _marker("diamond", nd.SEED_RGB["2a"], 8)),
    ("regular", "type 2 regular: no extremum", lambda: _marker("disc", (170, 170, 170), 4)),
    ("region", "force closure at μ (white tint)", _tint),
    ("infeasible", "infeasible: a finger would pull", lambda: _solid(render.INFEASIBLE_RGB)),
    ("gripper", "gripper cannot reach (dark hatch)", lambda: _hatch(HATCH_RGB)),
    ("arm", "arm cannot reach (purple)", lambda: _hatch(ARM_RGB)),
    ("band", "diagonal band: critical set unresolved", _band),
)


def _on_table() -> ImageU8:
    img = np.empty((_H, _W, 3), dtype=np.uint8)
    img[:] = nd.TABLE_RGB
    return img


def _table_line(rgb: tuple[int, int, int], dash: int, gap: int, thick: int = 2) -> ImageU8:
    return _line(dash, gap, rgb, thick, _on_table)


def _part() -> ImageU8:
    img = _table_line(nd.CONTOUR_RGB, 1, 0, 3)
    img[_H // 2 - 6 : _H // 2 - 2, 6:20] = nd.SEAM_RGB  # the s = 0 arrow
    return img


def _fingers() -> ImageU8:
    img = _on_table()
    yy, xx = np.mgrid[0:_H, 0:_W]
    for cx, rgb in ((_W * 0.3, nd.FINGER_RGB[0]), (_W * 0.7, nd.FINGER_RGB[1])):
        img[np.hypot(xx - cx, yy - _H / 2) <= 7] = nd.mesh_shown_rgb(rgb)  # lit spheres, as shown
    img[_H // 2, int(_W * 0.3) : int(_W * 0.7)] = nd.CHORD_RGB
    return img


def _cones() -> ImageU8:
    img = _on_table().astype(np.float64)
    yy, xx = np.mgrid[0:_H, 0:_W]
    for x0, rgb in ((2, nd.CONE_OK_RGB), (_W // 2 + 2, nd.CONE_BAD_RGB)):
        dx = xx - x0
        inside = (dx >= 0) & (dx < _W // 2 - 4) & (np.abs(yy - _H / 2) <= 0.45 * dx)
        img[inside] = img[inside] * 0.75 + np.array(rgb) * 0.25
        edge = (dx >= 0) & (dx < _W // 2 - 4) & (np.abs(np.abs(yy - _H / 2) - 0.45 * dx) < 0.8)
        img[edge] = rgb
    return img.astype(np.uint8)


def _safe() -> ImageU8:
    img = _on_table()
    img[_H // 2 - 3 : _H // 2 + 3, 4 : _W // 2 - 4] = nd.FINGER_RGB[0]
    x0, x1, y0, y1 = _W // 2 + 6, _W - 6, 4, _H - 5
    dark = render.colormap_lut()[150]
    img[y0:y1, x0:x1] = dark  # the box is drawn on the heat map
    img[[y0, y1 - 1], x0:x1] = (255, 255, 0)
    img[y0:y1, [x0, x1 - 1]] = (255, 255, 0)
    return img


# The table's marks (the selected grasp on the object), in the same rows after the C-space's.
TABLE_ENTRIES: tuple[tuple[str, str, Callable[[], ImageU8]], ...] = (
    ("part", "the part (red arrow: s = 0)", _part),
    ("fingers", "fingers 1 (red) and 2 (blue), chord", _fingers),
    ("cones", "friction cones: green hold, orange not", _cones),
    ("osculating", "osculating circles (purple dashes)", lambda: _table_line(nd.OSC_RGB, 6, 5)),
    ("hull", "convex hull (blue dashes)", lambda: _table_line(nd.HULL_RGB, 10, 6)),
    ("safe", "safe ranges: rectangles, yellow box", _safe),
)
ALL_ENTRIES = ENTRIES + TABLE_ENTRIES


def table_entry_texts() -> list[str]:
    """The table legend's entries in order."""
    return [text for _, text, _ in TABLE_ENTRIES]


def entry_texts() -> list[str]:
    """The legend's entries in order (for the panel, the figures and the tests)."""
    return [text for _, text, _ in ENTRIES]


def legend_markdown() -> str:
    """The legend as panel text, with the seed kinds explained."""
    lines = ["**Legend of the C-space**"]
    lines += [f"- {text}" for text in entry_texts()]
    lines.append("- red square edges: torus seams (s = 0 ≡ L); red cross: the selected grasp")
    # not in the scene's legend rows (full); drawn only after Seeds → Certify
    lines.append("- cyan outlined boxes: unknown boxes of the certificate (Seeds → Certify seed list)")
    lines.append("\n**Legend of the table**")
    lines += [f"- {text}" for text in table_entry_texts()]
    return "\n".join(lines)


SEED_KINDS_NOTE = (
    "_Types: **1** both fingers on inward normals (S = 0); **2s** symmetry ∩ critical set (mirror pair); "
    "**2a** anti-symmetry ∩ critical set (parallel tangents). Kinds: **min** a seed, a region is born at its S; "
    "**saddle** two regions join at its S; **regular** a crossing where S has no extremum (S rises straight "
    "across the ridge), so nothing is born or joined there._"
)


def add_marks_legend(scene: viser.SceneApi) -> None:
    """Swatches and names below the table and the C-space square (static nodes)."""
    for k, (key, text, swatch) in enumerate(ALL_ENTRIES):
        row, col = divmod(k, COLUMNS)
        cx = LEFT + col * COLUMN_W + SWATCH_W / 2
        cy = TOP - row * ROW_STEP
        scene.add_image(
            f"/cspace/marks_legend/{key}",
            swatch(),
            SWATCH_W,
            SWATCH_H,
            format="png",
            position=(cx, cy, Z_HEAT),
            cast_shadow=False,
            receive_shadow=False,
        )
        scene.add_label(
            f"/labels/marks_legend_{key}",
            text,
            position=(cx + SWATCH_W / 2 + 0.012, cy, 0.0),
            anchor="center-left",
            font_size_mode="scene",
            font_scene_height=FONT,
        )


def legend_bottom() -> float:
    """World y just below the last legend row (for the camera's content box)."""
    rows = -(-len(ALL_ENTRIES) // COLUMNS)
    return TOP - (rows - 1) * ROW_STEP - SWATCH_H
