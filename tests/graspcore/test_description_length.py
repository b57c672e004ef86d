"""Choosing an outline by description length: pieces and residual together."""

from __future__ import annotations

import math

import numpy as np
import pytest

from graspcore.contour import fit_points
from graspcore.errors import ContourError
from graspcore.formats import parse_contour
from graspcore.outline_fit import description_length, fit_outline, path_parameters, spline_parameters
from graspcore.path import Path


def _csv(pts: np.ndarray) -> bytes:
    return "\n".join(f"{x:.9g},{y:.9g}" for x, y in pts).encode()


def test_the_formula() -> None:
    # k log m + m log(rms²), the rms floored
    assert description_length(100, 0.5, 10, 0.01) == pytest.approx(10 * math.log(100) + 100 * math.log(0.25))
    assert description_length(100, 1e-9, 10, 0.01) == description_length(100, 0.01, 10, 0.01)
    with pytest.raises(ContourError):
        description_length(100, 0.5, 10, 0.0)


def test_parameters_per_piece() -> None:
    box = Path.polygon([[0, 0], [0.06, 0], [0.06, 0.04], [0, 0.04]])
    assert path_parameters(box) == 8  # four corners
    rounded = Path.rounded_polygon([[0, 0], [0.06, 0], [0.06, 0.04], [0, 0.04]], 0.005)
    assert path_parameters(rounded) == 4 * 2 + 4 * 3  # four lines, four arcs
    assert spline_parameters(40) == 80


def _rectangle(m: int, sigma: float, rng: np.random.Generator) -> np.ndarray:
    t = np.arange(m) / m * 0.2
    x = np.interp(t, [0, 0.06, 0.1, 0.16, 0.2], [0, 0.06, 0.06, 0, 0])
    y = np.interp(t, [0, 0.06, 0.1, 0.16, 0.2], [0, 0, 0.04, 0.04, 0])
    return np.c_[x, y] + rng.normal(0, sigma, (m, 2))


def test_a_noisy_rectangle_is_four_lines() -> None:
    c = parse_contour(_csv(_rectangle(800, 2e-5, np.random.default_rng(0))), "rect.csv")
    assert c.is_piecewise and c.n_pieces <= 8


def test_a_noisy_ellipse_is_one_b_spline() -> None:
    t = np.linspace(0, 2 * np.pi, 600, endpoint=False)
    pts = np.c_[0.05 * np.cos(t), 0.03 * np.sin(t)] + np.random.default_rng(1).normal(0, 2e-5, (600, 2))
    c = parse_contour(_csv(pts), "ellipse.csv")
    assert not c.is_piecewise and c.n_control <= 64


def test_a_wavy_outline_takes_the_shorter_description() -> None:
    """A wavy closed curve with noise: the path needs 31 Béziers (186 parameters, 0.6 σ
    short of the tolerance), the B-spline follows the samples closer; the B-spline's
    description is the shorter and is taken."""
    t = np.linspace(0, 2 * np.pi, 900, endpoint=False)
    r = 0.05 * (1 + 0.15 * np.cos(5 * t))
    pts = np.c_[r * np.cos(t), r * np.sin(t)] + np.random.default_rng(2).normal(0, 1e-5, (900, 2))
    path = fit_outline(pts)
    smooth = fit_points(pts)
    floor = 1e-7 * float(np.hypot(*np.ptp(pts, axis=0)))
    dl_path = description_length(900, path.rms, path_parameters(path.path), floor)
    dl_spline = description_length(900, smooth.rms, spline_parameters(smooth.contour.n_control), floor)
    assert dl_spline < dl_path
    c = parse_contour(_csv(pts), "wave.csv")
    assert not c.is_piecewise and c.n_control == smooth.contour.n_control
