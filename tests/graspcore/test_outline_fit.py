"""Sampled outlines fitted with lines, arcs and Béziers (corner and straight-run detection)."""

from __future__ import annotations

import itertools
import math
import pathlib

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


CHAMFERED = [
    [0.004, 0.0], [0.076, 0.0], [0.08, 0.004], [0.08, 0.036], [0.076, 0.04], [0.004, 0.04], [0.0, 0.036], [0.0, 0.004]
]  # fmt: skip


def _noisy(path: Path, spacing: float, sigma: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    pl = path.polyline(4096)
    closed = np.vstack([pl, pl[:1]])
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(closed, axis=0).T))])
    n = round(cum[-1] / spacing)
    s = (np.arange(n) + rng.uniform()) * (cum[-1] / n)
    pts = np.column_stack([np.interp(s, cum, closed[:, 0]), np.interp(s, cum, closed[:, 1])])
    return pts + rng.normal(0.0, sigma, pts.shape)


def _direction_deg(seg: object) -> float:
    d = np.asarray(seg.end) - np.asarray(seg.start)  # type: ignore[attr-defined]
    return math.degrees(math.atan2(d[1], d[0]))


@pytest.mark.parametrize("seed", range(4))
def test_noisy_chamfered_rectangle_keeps_its_faces_parallel(seed: int) -> None:
    """80 × 40 with 4 mm 45° chamfers, sampled every 0.5 mm with σ = 0.05 mm of noise. The
    noise (not the 2e-3-of-the-size cap, 0.18 mm = 3.6 σ) sets the tolerance; a chamfer's end
    that the noise splits over two simplified vertices is one corner; the long faces and the
    short ones share one least-squares frame. So: 8 lines, opposite faces parallel (and the
    sides perpendicular) to round-off, and the exact analysis has its 2 edge-pair families."""
    from graspcore.analysis import analyze
    from graspcore.families import FamilySeed
    from graspcore.path import Line

    pts = _noisy(Path.polygon(CHAMFERED), 0.5e-3, 0.05e-3, seed)
    fit = fit_outline(pts)
    assert fit.counts == {"line": 8, "arc": 0, "bezier": 0}
    assert 4 * 0.05e-3 < fit.tol < 7 * 0.05e-3
    assert fit.rms < 1.2 * 0.05e-3 * math.sqrt(2) and fit.max_error <= fit.tol
    segs = fit.path.segments
    assert all(isinstance(sg, Line) for sg in segs)
    faces = sorted(segs, key=lambda sg: -sg.length)[:4]
    bottom_top = sorted(faces[:2], key=lambda sg: float(np.asarray(sg.start)[1]))
    assert all(abs(sg.length - want) < 1e-3 for sg, want in zip(faces, (0.072, 0.072, 0.032, 0.032), strict=True))
    ang = [_direction_deg(sg) for sg in faces]
    assert abs(math.remainder(ang[0] - ang[1], 180.0)) < 1e-9  # within 0.2° asked; exact here
    assert abs(math.remainder(ang[2] - ang[3], 180.0)) < 1e-9
    assert abs(abs(math.remainder(ang[0] - ang[2], 180.0)) - 90.0) < 1e-9
    assert abs(math.remainder(ang[0], 180.0)) < 0.2  # and the frame is the part's, to the noise
    gap = float(np.asarray(bottom_top[1].start)[1] - np.asarray(bottom_top[0].start)[1])
    assert gap == pytest.approx(0.04, abs=1e-4)
    an = analyze(fit.path.to_contour())
    assert sum(isinstance(sd, FamilySeed) for sd in an.seeds) == 2
    assert len(an.seeds) <= 6


def test_noisy_chamfered_rectangle_through_the_cli(tmp_path: pathlib.Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``graspcore analyze`` on the CSV of those samples lists the 2 edge-pair families."""
    from graspcore.cli import main
    from graspcore.formats import points_to_csv

    src = tmp_path / "chamfered.csv"
    src.write_text(points_to_csv(_noisy(Path.polygon(CHAMFERED), 0.5e-3, 0.05e-3, 11)))
    assert main(["analyze", str(src)]) == 0
    out = capsys.readouterr().out
    assert out.count(" family ") == 2


# the benchmark's slots (realparts slot#2, #14, #30): length, radius, samples
_SLOTS = [(0.03025, 0.0372, 1985), (0.0455, 0.00963, 1104), (0.2055, 0.0365, 1327)]


@pytest.mark.parametrize(("shape", "noisy"), [(0, False), (0, True), (1, True), (2, True)])
def test_a_sampled_slot_is_two_lines_and_two_arcs(shape: int, noisy: bool) -> None:
    """A slot sampled (with σ = 1e-4 of its size, as a scanner: realparts' noise) reads as its
    2 lines and 2 tangent arcs, refined jointly: residual at the noise (the pieces fitted one by
    one with pinned ends gave 1.7 σ), radius and side lengths within a fraction of σ of the
    truth; and the description length then takes the path, not a 64-96-point B-spline."""
    from graspcore.formats import parse_contour, points_to_csv
    from graspcore.path import Arc, Line

    length, radius, n = _SLOTS[shape]
    truth = Path.slot(length, radius, center=(0.1, -0.2), angle=0.7 + shape)
    sigma = 1e-4 * truth.size if noisy else 0.0
    pts = _samples(truth, n) + np.random.default_rng(shape).normal(0.0, sigma, (n, 2))
    fit = fit_outline(pts)
    assert fit.counts == {"line": 2, "arc": 2, "bezier": 0}
    arcs = [s for s in fit.path.segments if isinstance(s, Arc)]
    lines = [s for s in fit.path.segments if isinstance(s, Line)]
    assert len(fit.path.corners) == 0  # tangent joins
    exact = 1e-6 * truth.size  # the samples are on a 4096-point polyline of the slot
    assert all(abs(a.radius - radius) < 0.5 * sigma + exact for a in arcs)
    assert all(abs(s.length - length) < 1.0 * sigma + exact for s in lines)
    assert all(abs(abs(a.dtheta) - math.pi) < 1e-9 for a in arcs)
    if noisy:
        assert 0.9 * sigma < fit.rms < 1.1 * sigma
        contour = parse_contour(points_to_csv(pts).encode(), "slot.csv")
        assert contour.is_piecewise and contour.n_pieces == 4


@pytest.mark.parametrize("seed", range(2))
def test_a_noisy_box_stays_four_lines(seed: int) -> None:
    """The joint refinement keeps a box's 4 corners (and its sides perpendicular)."""
    from graspcore.formats import parse_contour, points_to_csv

    box = Path.polygon(RECT).transformed(rotation=0.3 + seed, translation=(0.02, 0.01))
    sigma = 1e-4 * box.size
    pts = _samples(box, 900) + np.random.default_rng(seed).normal(0.0, sigma, (900, 2))
    fit = fit_outline(pts)
    assert fit.counts == {"line": 4, "arc": 0, "bezier": 0}
    assert fit.rms < 1.1 * sigma
    ang = [_direction_deg(s) for s in fit.path.segments]
    assert all(abs(abs(math.remainder(a - b, 180.0)) - 90.0) < 1e-9 for a, b in itertools.pairwise(ang))
    assert parse_contour(points_to_csv(pts).encode(), "box.csv").n_pieces == 4
