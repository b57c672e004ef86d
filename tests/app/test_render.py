"""Heat-map colours, orientation, region shading, legend, dashes and the paper-style PNG."""

from __future__ import annotations

import cv2
import numpy as np

from app import render
from app.samples import builtin_ellipse
from graspcore.cspace import friction_map


def test_orientation_row_is_s2_column_is_s1() -> None:
    s = np.full((8, 8), 5.0)
    s[2, 6] = 0.0  # s1 index 2, s2 index 6
    rgb = render.heat_rgb(s, mu=None, iso=False)
    assert rgb.shape == (8, 8, 3) and rgb.dtype == np.uint8
    low = render.colormap_lut()[0]
    assert np.array_equal(rgb[6, 2], low)  # row j = s2_j, column i = s1_i
    assert not np.array_equal(rgb[2, 6], low)


def test_infeasible_and_region() -> None:
    s = np.array([[0.1, np.inf], [0.5, 1.0]])
    plain = render.heat_rgb(s, mu=None, iso=False)
    shaded = render.heat_rgb(s, mu=0.3, iso=False)
    assert tuple(plain[1, 0]) == render.INFEASIBLE_RGB  # s[0, 1] is infeasible
    assert not np.array_equal(plain[0, 0], shaded[0, 0])  # S = 0.1 < μ is shaded
    assert np.array_equal(plain[1, 1], shaded[1, 1])  # S = 1.0 is not


def test_display_scale_is_monotone() -> None:
    v = render.s_to_unit(np.array([0.0, 0.1, 0.6, 3.0, np.inf]))
    assert v[0] == 0 and abs(v[2] - 0.5) < 1e-12 and np.all(np.diff(v[:4]) > 0) and np.isnan(v[4])
    ticks = render.legend_positions()
    assert [t for t, _ in ticks] == list(render.LEGEND_TICKS)
    assert np.all(np.diff([f for _, f in ticks]) > 0)
    assert render.legend_rgb(64, 4).shape == (64, 4, 3)


def test_jpeg_round_trip() -> None:
    m = friction_map(builtin_ellipse(), 64)
    rgb = render.heat_rgb(m.friction, 0.3)
    img = cv2.imdecode(np.frombuffer(render.encode_jpeg(rgb), np.uint8), cv2.IMREAD_COLOR)
    assert img is not None
    assert img.shape == (64, 64, 3)
    assert np.abs(img[:, :, ::-1].astype(int) - rgb).mean() < 12


def test_dashes() -> None:
    line = np.array([[0.0, 0.0], [1.0, 0.0]])
    solid = render.dashed_segments(line, 0.1, 0.0)
    dashed = render.dashed_segments(line, 0.1, 0.1, step=0.01)
    length = lambda segs: float(np.hypot(*(segs[:, 1] - segs[:, 0]).T).sum())  # noqa: E731
    assert abs(length(solid) - 1.0) < 1e-9
    assert abs(length(dashed) - 0.5) < 0.03
    assert render.dashed_segments(line[:1], 0.1, 0.1).shape == (0, 2, 2)


def test_paper_png() -> None:
    m = friction_map(builtin_ellipse(), 64)
    L = m.perimeter
    curves = {"anti_symmetry": [np.array([[0.0, L / 2], [L / 2, L]])], "symmetry": [], "critical": []}
    seeds = [render.PaperSeed((0.0, L / 2), "1", "min"), render.PaperSeed((L / 8, 5 * L / 8), "2a", "saddle")]
    png = render.paper_png(m.friction, L, curves, seeds, mu=0.3, size=300)
    img = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)
    assert img is not None
    assert img.shape[0] > 300 and img.shape[1] > 300
    assert (img < 30).all(axis=2).sum() > 500  # black lines, blobs and labels were drawn


def test_mu_text_shows_the_digits_a_tour_chose() -> None:
    from app.render import mu_text

    got = [mu_text(x) for x in (0.6, 0.523, 0.05, 0.0, 1.5, 0.5218)]
    assert got == ["0.60", "0.523", "0.05", "0.00", "1.50", "0.5218"]


def test_the_wedges_same_side_blocks_are_solid() -> None:
    """Two fingers on one straight side: the chord is the tangent, S is +inf or 1e14 by round-off;
    the block is drawn as one solid infeasible square, not a lattice with yellow holes."""
    from pathlib import Path

    from scipy import ndimage

    from app.render import INFEASIBLE_RGB, heat_rgb
    from graspcore.cspace import friction_map
    from graspcore.figures import S_DEGENERATE
    from graspcore.formats import load_contour

    wedge = load_contour(Path(__file__).resolve().parents[2] / "samples" / "wedge.json")
    s = friction_map(wedge, 256).friction
    assert np.sum(np.isfinite(s) & (s >= S_DEGENERATE)) > 1000  # the round-off cells are there
    dark = np.all(heat_rgb(s, 0.6) == np.array(INFEASIBLE_RGB, np.uint8), axis=2)
    labels, n = ndimage.label(dark)
    sizes = ndimage.sum(dark, labels, range(1, n + 1))
    for k in np.argsort(sizes)[-2:] + 1:  # the two blocks (one per side, mirrored)
        rows, cols = np.nonzero(labels == k)
        inner = dark[rows.min() + 2 : rows.max() - 1, cols.min() + 2 : cols.max() - 1]
        assert inner.size > 1000 and inner.all()
