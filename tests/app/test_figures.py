"""Plots and publication figures (app.figures): sizes, contents, contour levels."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from app import figures, render
from app.samples import load_samples
from graspcore.analysis import Analysis, analyze
from graspcore.contour import Contour, fit_points
from graspcore.grasp import grasp_at_s
from graspcore.morph import trace_morph
from graspcore.stability import safe_interval
from graspcore.sweep import friction_sweep

SAMPLES = load_samples()


@pytest.fixture(scope="module")
def blob() -> Analysis:
    return analyze(SAMPLES["fig6_blob"].contour, grid=128)


def decode(png: bytes) -> np.ndarray:
    img = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)
    assert img is not None
    return img[:, :, ::-1]


def has_colour(img: np.ndarray, rgb: tuple[int, int, int], tol: int = 30) -> bool:
    return bool(np.any(np.all(np.abs(img.astype(int) - np.array(rgb)) < tol, axis=2)))


def test_bifurcation_diagram() -> None:
    t = np.linspace(0, 2 * np.pi, 1000, endpoint=False)
    a = fit_points(np.c_[0.06 * np.cos(t), 0.04 * np.sin(t)], n_control=24).contour
    p = np.asarray(a.control_points)
    ang = np.arctan2(p[:, 1], p[:, 0])
    b = Contour.from_control_points(p * (1 + 0.12 * np.cos(3 * ang + 0.7))[:, None])
    res = trace_morph(a, b, samples=5)
    img = figures.bifurcation_rgb(res, lam=0.4, width=320, height=220, scale=2)
    assert img.shape == (440, 640, 3) and img.dtype == np.uint8
    assert has_colour(img, figures.TYPE_RGB["2a"]) and has_colour(img, figures.MARKER_RGB)
    assert np.mean(img.min(axis=2) > 245) > 0.6  # white paper
    other = figures.bifurcation_rgb(res, lam=0.6, width=320, height=220, scale=2)
    assert not np.array_equal(img, other)  # the λ marker moved


def test_sweep_plot(blob: Analysis) -> None:
    sw = friction_sweep(blob.cspace, blob.seeds, mu_max=1.0, steps=41)
    img = figures.sweep_rgb(sw, mu=0.3, width=300, height=200, scale=1.5)
    assert img.shape == (300, 450, 3)
    assert has_colour(img, figures.TYPE_RGB["2a"])  # the type 2a birth at S = 0.2
    assert has_colour(img, figures.MARKER_RGB)


def test_contour_lines_follow_the_levels(blob: Analysis) -> None:
    c = blob.contour
    lines = figures.s_contour_lines(blob.cspace.friction, c.perimeter, (0.1, 0.3))
    for level, pieces in lines.items():
        assert pieces
        pts = np.concatenate(pieces)
        assert pts.min() >= 0 and pts.max() <= c.perimeter * (1 + 1e-12)
        sample = pts[:: max(1, len(pts) // 40)]
        exact = np.array([grasp_at_s(c, float(s1), float(s2)).friction for s1, s2 in sample])
        # marching squares on a 128 grid: the exact S at the vertices is close to the level
        assert np.median(np.abs(exact - level)) < 0.02 * (1 + level)


def test_cspace_figures_are_black_on_white_at_twice_the_size(blob: Analysis) -> None:
    c = blob.contour
    png = figures.cspace_figure_png(blob.cspace.friction, c.perimeter, size=300, scale=2)
    img = decode(png)
    assert img.shape[1] == 2 * (300 + 70 + 20) and img.shape[0] == 2 * (300 + 40 + 56)
    grey = img.max(axis=2) - img.min(axis=2)
    assert grey.max() < 8  # no colour at all
    assert np.mean(img.min(axis=2) < 60) > 0.01 and np.mean(img.min(axis=2) > 240) > 0.5
    curves = {k: list(getattr(blob.curves, k)) for k in ("symmetry", "anti_symmetry", "critical")}
    seeds = [render.PaperSeed((float(sd.grasp.s[0]), float(sd.grasp.s[1])), sd.type, sd.kind) for sd in blob.seeds]
    fig11 = decode(figures.cspace_figure_png(blob.cspace.friction, c.perimeter, curves=curves, seeds=seeds, size=300))
    assert fig11.shape == img.shape and not np.array_equal(fig11, img)


def test_grasp_figure(blob: Analysis) -> None:
    c = blob.contour
    sd = blob.seeds[0]
    iv = safe_interval(c, float(sd.grasp.u[0]), float(sd.grasp.u[1]), 0.05)
    img = decode(figures.grasp_figure_png(c, sd.grasp, 0.3, blob.seeds, iv, size=300, scale=2))
    assert img.shape == (2 * (300 + 60), 2 * (300 + 32), 3)
    assert has_colour(img, (220, 50, 50)) and has_colour(img, (40, 90, 220))  # the two fingers
    assert has_colour(img, (30, 140, 60))  # friction cones of a grasp that holds
    plain = decode(figures.grasp_figure_png(c, None, 0.3, (), None, size=300, scale=1))
    assert plain.shape == (360, 332, 3)
