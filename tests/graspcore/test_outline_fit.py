"""Sampled outlines fitted with lines, arcs and Béziers (corner and straight-run detection)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from graspcore.errors import ContourError
from graspcore.families import exact_type1
from graspcore.outline_fit import fit_outline
from graspcore.path import Path, elliptic_arc_beziers

RECT = [[0.0, 0.0], [0.08, 0.0], [0.08, 0.04], [0.0, 0.04]]


def _samples(path: Path, n: int) -> np.ndarray:
    pl = path.polyline(4096)
    closed = np.vstack([pl, pl[:1]])
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(closed, axis=0).T))])
    s = np.linspace(0.0, cum[-1], n, endpoint=False) + 0.37 * cum[-1] / n  # not on the corners
    return np.column_stack([np.interp(s, cum, closed[:, 0]), np.interp(s, cum, closed[:, 1])])


def test_vertices_are_the_polygon() -> None:
    fit = fit_outline(RECT)
    assert fit.counts == {"line": 4, "arc": 0, "bezier": 0}
    assert fit.max_error == 0.0


def test_dense_rectangle_gives_four_lines_and_exact_families() -> None:
    fit = fit_outline(_samples(Path.polygon(RECT), 800))
    assert fit.counts == {"line": 4, "arc": 0, "bezier": 0}
    assert fit.max_error < 1e-12
    assert fit.path.area == pytest.approx(0.0032, rel=1e-9)
    fams, pts = exact_type1(fit.path)
    assert len(fams) == 2 and len(pts) == 2


def test_rounded_rectangle_gives_tangent_fillets() -> None:
    fit = fit_outline(_samples(Path.rounded_polygon(RECT, 0.006), 800))
    assert fit.counts == {"line": 4, "arc": 4, "bezier": 0}
    assert len(fit.path.corners) == 0  # the fillets are tangent: no spurious corners
    assert fit.max_error <= fit.tol
    fams, _ = exact_type1(fit.path)
    assert len(fams) == 2


def test_circle_and_slot() -> None:
    circ = fit_outline(_samples(Path.circle(0.02), 500))
    assert circ.counts == {"line": 0, "arc": 2, "bezier": 0}
    slot = fit_outline(_samples(Path.slot(0.05, 0.01), 800))
    assert slot.counts == {"line": 2, "arc": 2, "bezier": 0}
    fams, pts = exact_type1(slot.path)
    assert len(fams) == 1 and len(pts) == 1


def test_free_form_becomes_beziers_within_tolerance() -> None:
    ellipse = Path.from_segments(elliptic_arc_beziers((0, 0), np.diag([0.04, 0.02]), 0.0, 2 * math.pi))
    fit = fit_outline(_samples(ellipse, 600))
    assert fit.counts["bezier"] > 0 and fit.counts["line"] == 0
    assert fit.max_error <= fit.tol


def test_orientation_and_residual_reported() -> None:
    fit = fit_outline(_samples(Path.polygon(RECT), 400)[::-1])
    assert fit.path.input_was_clockwise
    assert fit.rms <= fit.max_error


@pytest.mark.parametrize(
    ("pts", "message"),
    [
        ([[0, 0], [1, 1], [1, 0], [0, 1]], "crosses itself"),
        ([[0, 0], [1, 0], [2, 0]], "no area"),
        ([[0, 0], [1, 0]], "at least 3"),
    ],
)
def test_invalid_outlines_are_refused(pts: list, message: str) -> None:
    with pytest.raises(ContourError, match=message):
        fit_outline(pts)
