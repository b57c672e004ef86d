"""Shared fixtures: analytic shapes as fitted splines."""

from __future__ import annotations

import faulthandler

import numpy as np
import pytest

from graspcore.contour import Contour, fit_points

ELLIPSE_A = 0.06
ELLIPSE_B = 0.04


def ellipse_contour(a: float = ELLIPSE_A, b: float = ELLIPSE_B, n_control: int = 128) -> Contour:
    """A uniform-B-spline ellipse x = a cos t, y = b sin t, symmetric about both axes."""
    t = np.linspace(0.0, 2.0 * np.pi, 4000, endpoint=False)
    return fit_points(np.c_[a * np.cos(t), b * np.sin(t)], n_control=n_control).contour


def star_contour(seed: int, n: int = 14, amplitude: float = 0.2) -> Contour:
    """A random smooth star-shaped contour (radii with low-frequency noise)."""
    rng = np.random.default_rng(seed)
    ang = 2 * np.pi * np.arange(n) / n
    radius = 0.05 * (1 + amplitude * sum(rng.normal() * np.cos(k * ang + rng.uniform(0, 6)) / k for k in (2, 3, 4)))
    return Contour.from_control_points(np.c_[radius * np.cos(ang), radius * np.sin(ang)])


@pytest.fixture(scope="session")
def ellipse() -> Contour:
    return ellipse_contour()


def pytest_unconfigure(config: pytest.Config) -> None:
    """Nothing may keep the interpreter from exiting once the run is over: a CI run once sat
    90 minutes after every test had passed (a thread of concurrent.futures blocked in recv).
    Past 120 s, every thread's stack is printed and the run exits with status 1."""
    faulthandler.dump_traceback_later(120, exit=True)
