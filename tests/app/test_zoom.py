"""Tour steps about a seed zoom the C-space to it: the window, its exact S patch (the fig. 9 birth
shows), the marks kept at screen size, and the offline pages' camera."""

from __future__ import annotations

import numpy as np
import pytest

from app import compute, render
from app.lessons import zoom_camera
from app.samples import load_samples
from app.tours import FIG9_ZOOM, TOURS, selection_for
from app.views import layout
from app.views.cspace_view import SEED_RADIUS
from graspcore.grasp import evaluate_grasp

SAMPLES = load_samples()


def _fig9_birth() -> tuple[object, np.ndarray, float]:
    step = next(t for t in TOURS if t.key == "type2").steps[1]
    contour = SAMPLES["wedge_perturbed"].contour
    sel = selection_for(step.pick, compute.full(contour, 128).seeds)
    assert sel is not None and step.zoom == FIG9_ZOOM and step.mu is not None
    return contour, np.asarray(evaluate_grasp(contour, *sel.u).s, dtype=np.float64), float(step.mu)


def test_zoomed_steps_are_steps_about_a_selected_seed() -> None:
    zoomed = [(t.key, i) for t in TOURS for i, st in enumerate(t.steps) if st.zoom is not None]
    assert ("type2", 1) in zoomed and ("type2", 2) in zoomed and ("regions", 2) in zoomed
    for t in TOURS:
        for st in t.steps:
            if st.zoom is not None:
                assert st.pick is not None and st.pick.u is None and st.camera == "top"
                assert 0.0 < st.zoom < 0.5
                assert "zoomed" in st.shown_text() and "Top view" in st.shown_text()
                assert "Top view" not in st.shown_text(live=False)
            else:
                assert st.shown_text() == st.text


def test_the_patch_is_exact_and_shows_the_fig9_birth() -> None:
    contour, s, mu = _fig9_birth()
    L = contour.perimeter  # type: ignore[attr-defined]
    n = 64
    patch = compute.friction_patch(contour, s, FIG9_ZOOM * L, n)  # type: ignore[arg-type]
    assert patch.shape == (n, n)
    # nodes are pixel centres: the one at (i, j) is s + ((i + 0.5) / n * 2h - h, ...)
    i, j = 17, 40
    h = FIG9_ZOOM * L
    g = evaluate_grasp(contour, *contour.u_of_s(np.mod(s + (np.array([i, j]) + 0.5) / n * 2 * h - h, L)))  # type: ignore[attr-defined]
    assert patch[i, j] == pytest.approx(g.friction, rel=1e-12)
    # the newborn region at μ = 0.523: a visible blob in the window, around its centre, that the
    # whole view's grid of 128 cannot show as more than a pixel or two
    inside = patch < mu
    assert 20 <= inside.sum() <= n * n // 4  # a thin needle
    ii, jj = np.nonzero(inside)
    assert ii.max() - ii.min() >= 0.4 * n and jj.max() - jj.min() >= 0.4 * n  # across the view
    assert abs(ii.mean() - (n - 1) / 2) < 3 and abs(jj.mean() - (n - 1) / 2) < 3
    rgb = render.heat_rgb(patch, mu)
    assert rgb.shape == (n, n, 3)
    # the region is wider on screen than the seed marker drawn over it in the zoomed view
    half_world = FIG9_ZOOM * layout.CSPACE_SIZE
    radius = SEED_RADIUS["2s"] * 1.3 * layout.zoom_mark_scale(half_world)
    region_half = 0.5 * (ii.max() - ii.min() + 1) / n * 2 * half_world
    assert region_half > 2 * radius


def test_mark_scale_and_the_offline_zoom_camera() -> None:
    assert layout.zoom_mark_scale(10.0) == 1.0  # never larger than in the whole view
    whole = layout.CONTENT_BOX[1][1] - layout.CONTENT_BOX[0][1]
    assert layout.zoom_mark_scale(0.02) == pytest.approx(2 * 0.02 * layout.ZOOM_MARKS / whole)
    contour, s, _ = _fig9_birth()
    cam = zoom_camera(s, contour.perimeter, FIG9_ZOOM)  # type: ignore[attr-defined]
    centre, half = layout.zoom_window(s, contour.perimeter, FIG9_ZOOM)  # type: ignore[attr-defined]
    _, _, _, half_h = cam.basis()
    assert abs(cam.look_at[0] - centre[0]) < 1e-9 and half < half_h < 4 * half
