"""graspcore.stability on the ellipse's type 1 seeds (docs/MATH.md, "Stability" and "Ellipse")."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.cspace import grid_fields
from graspcore.seeds import find_seeds
from graspcore.stability import (
    dynamic_class,
    linear_safe_range,
    region_area,
    safe_interval,
    spring_hessian,
    stability_scores,
)
from tests.conftest import ELLIPSE_A, ELLIPSE_B

A, B = ELLIPSE_A, ELLIPSE_B
_SAMPLES_DIR = Path(__file__).resolve().parents[2] / "samples"
_CAD = _SAMPLES_DIR / "cad"


@pytest.fixture(scope="module")
def axes(ellipse: Contour) -> dict[str, tuple[float, float]]:
    """u of the minor-axis (chord 2b) and major-axis (chord 2a) type 1 seeds."""
    seeds = [sd for sd in find_seeds(grid_fields(ellipse, 64)) if sd.type == "1"]
    by_length = sorted(seeds, key=lambda sd: sd.grasp.length)
    return {"minor": tuple(by_length[0].grasp.u), "major": tuple(by_length[-1].grasp.u)}  # type: ignore[dict-item]


def test_dynamic_class_of_the_two_axes(ellipse: Contour, axes: dict[str, tuple[float, float]]) -> None:
    assert dynamic_class(spring_hessian(ellipse, *axes["minor"])) == "conditional"
    assert dynamic_class(spring_hessian(ellipse, *axes["major"])) == "unstable"
    assert dynamic_class(np.diag([1.0, 2.0])) == "stable"
    assert dynamic_class(np.diag([-1.0, 2.0])) == "conditional"
    assert dynamic_class(np.diag([-1.0, -2.0])) == "unstable"


def test_linear_range_and_area_of_the_analytic_jacobian() -> None:
    # minor axis: chord l = 2b, equal curvature κ = b / a² at both ends
    chord, k = 2 * B, B / A**2
    jac = np.array([[1 / chord - k, 1 / chord], [-1 / chord, k - 1 / chord]])
    np.testing.assert_allclose(linear_safe_range(jac, 0.05), [0.05 * chord, 0.05 * chord], rtol=1e-15)
    det = float(np.linalg.det(jac))
    assert region_area(det, 0.05) == pytest.approx(4 * 0.05**2 / abs(det), rel=1e-15)
    assert region_area(0.0, 0.05) == np.inf


def test_exact_safe_interval_tends_to_the_linear_one(ellipse: Contour, axes: dict[str, tuple[float, float]]) -> None:
    mu = 0.002
    iv = safe_interval(ellipse, *axes["minor"], mu)
    assert iv.shape == (2, 2) and np.all(iv[:, 0] < 0) and np.all(iv[:, 1] > 0)
    np.testing.assert_allclose(-iv[:, 0], iv[:, 1], rtol=1e-6)  # the ellipse is symmetric about its axes
    np.testing.assert_allclose(iv[:, 1], mu * 2 * B, rtol=0.02)  # μ / max|J_i| = μ l, first order


def test_no_interval_where_the_grasp_needs_more_friction(ellipse: Contour) -> None:
    iv = safe_interval(ellipse, 0.02, 0.55, 0.05)  # S ≈ 0.38 (tours, fig. 5)
    assert np.all(np.isnan(iv))
    scores = stability_scores(np.stack([iv, np.array([[-1.0, 2.0], [-3.0, 0.5]])]))
    np.testing.assert_array_equal(scores, [0.0, 0.5])


# ------------------------------------------------- safe intervals across piece joints and corners
_SAMPLES = 20_000  # per finger and side, over half the outline


def _gear_480(lam: float = 0.5) -> tuple[Contour, FloatArray]:
    """samples/cad/gear20.dxf with every arc replaced by 12 chords (a tessellated CAD gear), and
    the u (n, 2) there of the exact gear's families' chords at fraction ``lam`` of their extent
    (the flanks are kept as they are: the contacts are projected onto the same lines)."""
    from graspcore.dxf import parse_dxf_path
    from graspcore.families import exact_type1
    from graspcore.path import Arc, Line, Path

    exact = parse_dxf_path((_CAD / "gear20.dxf").read_text())
    segs: list = []
    for sg in exact.segments:
        if isinstance(sg, Arc):
            pts = sg.point(np.linspace(0.0, 1.0, 13))
            segs += [Line(tuple(pts[i]), tuple(pts[i + 1])) for i in range(12)]
        else:
            segs.append(sg)
    contour = Path.from_segments(segs).to_contour()
    families, _ = exact_type1(Path.from_segments(exact.segments))
    tab = contour.pieces
    m = contour.n_pieces
    a0, a1 = tab[:, [1, 7]], tab[:, [2, 8]]  # line rows: x(t) = a0 + a1 t
    us = []
    for f in families:
        pts = (1 - lam) * f.point_ends[0] + lam * f.point_ends[1]
        row = []
        for p in pts:
            t = np.clip(np.einsum("ij,ij->i", p - a0, a1) / np.einsum("ij,ij->i", a1, a1), 0.0, 1.0)
            dist = np.hypot(*(a0 + a1 * t[:, None] - p).T)
            j = int(np.argmin(dist))
            row.append((j + t[j]) / m)
        us.append(row)
    return contour, np.array(us)


def _outline(name: str) -> Contour:
    from graspcore.formats import load_contour

    if name == "gear480":
        return _gear_480()[0]
    if name == "kidney":
        return load_contour(_SAMPLES_DIR / "kidney.json")
    return load_contour(_CAD / f"{name}.dxf")


def _dense_first_crossing(contour: Contour, s_start: float, sign: float, s_fixed: float, mu: float,
                          moving_first: bool, cone_corner: object | None = None) -> tuple[float, float]:  # fmt: skip
    """The sample step [d_(j-1), d_j] of the first S >= μ with one finger moved by d (sign)
    and the other fixed, S sampled at _SAMPLES offsets over half the outline; (L/2, L/2) if none.
    With ``cone_corner`` (a graspcore.path.Corner) the fixed finger's α is the angle to its cone."""
    from graspcore.grasp import fields_at

    total = contour.perimeter
    d = np.arange(1, _SAMPLES + 1) * (0.5 * total / _SAMPLES)
    u = contour.u_of_s(np.mod(s_start + sign * d, total))
    uf = np.full(d.size, float(contour.u_of_s(np.array([s_fixed]))[0]))
    if cone_corner is None:
        f = fields_at(contour, u, uf).friction if moving_first else fields_at(contour, uf, u).friction
    else:
        fr = contour.frame(u, with_s=False, with_dkappa=False)
        w = fr.r - np.asarray(cone_corner.point)  # type: ignore[attr-defined]
        ell = np.hypot(w[:, 0], w[:, 1])
        w /= np.where(ell > 0, ell, 1.0)[:, None]  # a finger on the other: infeasible below
        a_m = np.arccos(np.clip(np.einsum("ij,ij->i", fr.n, w), -1.0, 1.0))
        a_f = cone_corner.cone_angle(-w)  # type: ignore[attr-defined]
        a = np.maximum(a_m, a_f)
        f = np.where((a < np.pi / 2) & (ell > 0), np.tan(a), np.inf)
    bad = f >= mu
    if not bad.any():
        return 0.5 * total, 0.5 * total
    j = int(np.argmax(bad))
    return (d[j - 1] if j else 0.0), d[j]


def _assert_within_samples(got: float, lo: float, hi: float, total: float) -> None:
    assert lo - 1e-9 * total <= got <= hi + 1e-9 * total, (got, lo, hi)


@pytest.mark.parametrize("name", ["gear480", "notched_plate", "keyhole", "rounded_triangle", "kidney"])
def test_safe_interval_follows_the_outline_across_pieces(name: str) -> None:
    """The exact safe interval of every finger and side agrees with S sampled densely along the
    outline (20,000 samples per finger and side) to one sample step, on the type 1 grasps."""
    from graspcore.families import exact_type1, path_of
    from graspcore.stability import safe_intervals

    contour = _outline(name)
    mu = 0.05
    if name == "gear480":
        us = list(_gear_480()[1])
    elif contour.is_piecewise:
        families, points = exact_type1(path_of(contour))
        us = [f.u_rep for f in families] + [p.u for p in points if not any(p.at_corner)]
    else:
        us = [sd.grasp.u for sd in find_seeds(grid_fields(contour, 64)) if sd.type == "1"]
    u = np.mod(np.array(us[:10], dtype=np.float64), 1.0)
    assert len(u) >= 2
    iv = safe_intervals(contour, u[:, 0].copy(), u[:, 1].copy(), mu)
    total = contour.perimeter
    s = contour.s_of_u(u.ravel()).reshape(-1, 2)
    for g in range(len(u)):
        for k in range(2):
            for side, sign in enumerate((-1.0, 1.0)):
                lo, hi = _dense_first_crossing(contour, s[g, k], sign, s[g, 1 - k], mu, k == 0)
                _assert_within_samples(abs(float(iv[g, k, side])), lo, hi, total)


def test_safe_interval_of_the_tessellated_gear_stops_at_the_tooth_corner() -> None:
    """On the 480-chord gear, diameters through the middles of a tooth tip's 12 chords: a finger
    slides over the tip's chords (they turn by less than atan μ) and stops exactly at the tip's
    corner, unless the fixed finger's α reaches atan μ first. The former scan in u stepped over
    the flank's narrow window of S >= μ and reported 8.15 mm for chords 1 and 10."""
    from graspcore.stability import safe_intervals

    contour, _ = _gear_480()
    m = contour.n_pieces
    mid = contour.point((np.arange(m) + 0.5) / m)
    radius = np.hypot(mid[:, 0], mid[:, 1])
    assert np.flatnonzero(radius > radius.max() - 1e-9)[:12].tolist() == list(range(12))  # the first tip
    chord = float(np.hypot(*(contour.point(np.array([1 / m])) - contour.point(np.array([0.0])))[0]))
    u1 = (np.arange(12) + 0.5) / m
    u2 = u1 + 0.5  # the gear is symmetric under a half turn: the opposite chord's middle
    iv = safe_intervals(contour, u1, u2, 0.05)
    to_end = np.stack([-(np.arange(12) + 0.5) * chord, (11.5 - np.arange(12)) * chord], axis=1)
    # the fixed finger's limit: its chord turns by atan μ (the same for every grasp and side)
    limit = float(np.max(np.abs(iv[:, 0])))
    assert 2.9e-3 < limit < 3.0e-3
    expected = np.sign(to_end) * np.minimum(np.abs(to_end), limit)
    np.testing.assert_allclose(iv[:, 0], expected, rtol=0, atol=1e-9 * contour.size)
    # finger 2 sits on the half-turned copy of finger 1's chord: the same interval
    np.testing.assert_allclose(iv[:, 1], iv[:, 0], rtol=0, atol=1e-9 * contour.size)


@pytest.mark.parametrize("name", ["keyhole", "notched_plate", "hex_nut", "l_bracket"])
def test_corner_safe_interval_against_dense_sampling(name: str) -> None:
    """Grasps with a finger on a convex corner: the fixed corner finger's α is the angle to its
    normal cone; the marched offsets agree with dense samples to one step."""
    from graspcore.families import _corner_safe_intervals, exact_type1, path_of

    contour = _outline(name)
    path = path_of(contour)
    _, points = exact_type1(path)
    corner = [p for p in points if any(p.at_corner)][:6]
    if not corner:
        pytest.skip(f"{name}: no corner grasp")
    mu = 0.05
    iv = _corner_safe_intervals(contour, corner, mu)
    total = contour.perimeter
    m = contour.n_pieces
    cones = {c.index: c for c in path.corners}
    for g, p in enumerate(corner):
        s = contour.s_of_u(np.mod(p.u, 1.0))
        for k in range(2):
            fixed_corner = cones[round(p.u[1 - k] * m) % m] if p.at_corner[1 - k] else None
            for side, sign in enumerate((-1.0, 1.0)):
                if fixed_corner is None:
                    # a smooth fixed finger: S of the grasp as the kernel computes it
                    lo, hi = _dense_first_crossing(contour, s[k], sign, s[1 - k], mu, k == 0)
                else:
                    lo, hi = _dense_first_crossing(contour, s[k], sign, s[1 - k], mu, k == 0, fixed_corner)
                _assert_within_samples(abs(float(iv[g, k, side])), lo, hi, total)


@pytest.mark.parametrize("name", ["star", "kidney"])
def test_compiled_march_matches_the_numpy_rounds(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """On a B-spline (polynomial pieces only) the compiled march of graspcore/_stability_c.pyx
    returns the numpy rounds' offsets: 300 starts near the seeds, both directions, fixed fingers with
    and without a normal cone, three frictions. Equal to the Illinois tolerance (1e-14 of a
    piece): the numpy rounds stop refining when the whole batch has converged, the compiled
    march when its own bracket has."""
    from graspcore import stability
    from graspcore.formats import load_contour

    contour = load_contour(_SAMPLES_DIR / f"{name}.json")
    rng = np.random.default_rng(7)
    seeds = np.array([sd.grasp.u for sd in find_seeds(grid_fields(contour, 64))])
    pick = rng.integers(0, len(seeds), 300)
    u = np.mod(seeds[pick, 0] + 1e-3 * rng.standard_normal(300), 1.0)  # near the seeds: S < μ at the start
    sign = np.where(rng.random(300) < 0.5, -1.0, 1.0)
    other = contour.frame(seeds[pick, 1], with_s=False, with_dkappa=False)
    cone = np.where(rng.random(300) < 0.3, rng.random(300), 0.0)
    got = {}
    for compiled in (True, False):
        monkeypatch.setattr(stability, "_COMPILED_MARCH", compiled)
        got[compiled] = [
            stability.safe_offsets(contour, u, sign, other.r, other.n, mu, fixed_cone=cone) for mu in (0.3, 1.0, 3.0)
        ]
    for a, b in zip(got[True], got[False], strict=True):
        np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-13 * contour.perimeter)
        # marched crossings, not only the start or the cap
        assert np.any((a > 1e-6 * contour.perimeter) & (a < 0.5 * contour.perimeter))


@pytest.mark.parametrize("shape", ["star", "gear"])
def test_compiled_line_march_is_the_numpy_rounds(monkeypatch: pytest.MonkeyPatch, shape: str) -> None:
    """On a contour of lines only (a 240-sided star polygon, and a 240-edge gear whose
    polygonised tips and roots a march at small μ walks many chords of, most of them skipped
    as certainly safe) the compiled march (``_stability_c.march_lines``) returns the numpy
    rounds' offsets bit for bit: 400 starts (a quarter exactly at a vertex), both directions,
    fixed fingers with and without a normal cone, three frictions (and μ = 0.05 on the gear)."""
    from benchmarks.scaling import gear
    from graspcore import stability
    from graspcore.path import Path

    rng = np.random.default_rng(3)
    ang = np.linspace(0.0, 2 * np.pi, 240, endpoint=False)
    r = 1.0 + 0.1 * np.cos(3 * ang + 0.4) + 0.06 * np.cos(5 * ang + 1.1)
    contour = Path.polygon(0.025 * np.column_stack([r * np.cos(ang), r * np.sin(ang)])).to_contour()
    if shape == "gear":
        contour = gear(240)
    m = contour.n_pieces
    u = rng.random(400)
    u[:100] = rng.integers(0, m, 100) / m  # at a vertex: the backward march starts on the piece before
    sign = np.where(rng.random(400) < 0.5, -1.0, 1.0)
    other = contour.frame(rng.random(400), with_s=False, with_dkappa=False)
    cone = np.where(rng.random(400) < 0.3, rng.random(400), 0.0)
    got = {}
    for compiled in (True, False):
        monkeypatch.setattr(stability, "_COMPILED_MARCH", compiled)
        got[compiled] = [
            stability.safe_offsets(contour, u, sign, other.r, other.n, mu, fixed_cone=cone)
            for mu in ((0.05, 0.3, 1.0, 3.0) if shape == "gear" else (0.3, 1.0, 3.0))
        ]
    for a, b in zip(got[True], got[False], strict=True):
        np.testing.assert_array_equal(a, b)
        assert np.any((a > 1e-6 * contour.perimeter) & (a < 0.5 * contour.perimeter))


def test_one_grasp_safe_interval_is_kept_per_contour_and_mu() -> None:
    """A single grasp's safe interval asked again (a family's member, then its batch row) is
    the first call's floats, returned as a copy; another μ or another grasp is computed."""
    from graspcore import stability
    from graspcore.formats import load_contour

    contour = load_contour(_SAMPLES_DIR / "star.json")
    u = np.array([sd.grasp.u for sd in find_seeds(grid_fields(contour, 64))])[0]
    first = stability.safe_intervals(contour, u[:1].copy(), u[1:].copy(), 0.5)
    fresh = stability._safe_intervals(contour, u[:1].copy(), u[1:].copy(), 0.5, 1)
    np.testing.assert_array_equal(first, fresh)
    first[:] = 0.0  # the caller's copy: the kept value is not changed
    again = stability.safe_intervals(contour, u[:1].copy(), u[1:].copy(), 0.5)
    np.testing.assert_array_equal(again, fresh)
    other = stability.safe_intervals(contour, u[:1].copy(), u[1:].copy(), 1.0)
    np.testing.assert_array_equal(other, stability._safe_intervals(contour, u[:1].copy(), u[1:].copy(), 1.0, 1))
    assert not np.array_equal(other, fresh, equal_nan=True)
