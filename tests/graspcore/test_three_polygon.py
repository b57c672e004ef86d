"""Exact minima of μ* > 0 on polygons (graspcore.three.polygon; MATH.md, "Minima on a polygon"):
no count, value or extent depends on the grid."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from graspcore.errors import ContourError
from graspcore.path import Path
from graspcore.three import mu_star_at, three_seeds, trace_spacing
from graspcore.three.polygon import polygon_curves, polygon_faces, polygon_minima
from graspcore.three.seeds import concurrency, equilibrium_margin

SQRT3 = math.sqrt(3.0)


def _rectangle(w: float = 0.08, h: float = 0.04):
    return Path.polygon([[0, 0], [w, 0], [w, h], [0, h]]).to_contour()


def _minima(seeds):
    return [(sd.kind, sd.s, sd.mu_star, sd.extent) for sd in seeds if sd.mu_star > 0]


@pytest.mark.parametrize(("d", "grids"), [(0.010, (16, 32, 64, 128)), (0.020, (16, 32, 64, 128))])
def test_rectangle_minima_do_not_depend_on_the_grid(d: float, grids: tuple[int, ...]) -> None:
    """80 × 40 mm: the grid search gave 5, 14 and 4 minima at grids 16, 32, 64 (d = 10 mm), the
    μ* = 1 plateaus cut at the vertices. Exactly: the long μ* = 1 plateaus are terraces
    (MATH.md); the minima are the four small span plateaus μ* = 1 with the thumb between the
    pair's fingers round a corner, each one seed with its corners; the μ* = 0 set is the four
    bands (no curve: a pair round a corner has a normal parallel to the thumb's)."""
    c = _rectangle()
    per = [three_seeds(c, d, n) for n in grids]
    corners = np.array([0.0, 0.08, 0.12, 0.2])
    for seeds in per:
        assert seeds == per[0]
        assert [sd.kind for sd in seeds] == ["band"] * 4 + ["span"] * 4
        for sd in seeds[4:]:
            assert sd.mu_star == pytest.approx(1.0, abs=1e-12) and len(sd.extent) == 5
            assert mu_star_at(c, [sd.s[0]], [sd.s[1]], d)[0] == pytest.approx(1.0, abs=1e-12)
            # thumb and pair centre within d of one corner, the thumb between the fingers
            gap = np.abs((np.array(sd.extent)[:, :, None] - corners + 0.12) % 0.24 - 0.12).min(axis=2)
            assert gap.max() <= d + 1e-12 and abs(sd.s[0] - sd.s[1]) < d / 2


def test_rectangle_long_plateau_is_a_terrace_by_hand() -> None:
    """Thumb at a = 49.5 mm on the bottom, pair on the right face straddling the thumb's 45°
    mirror point (height 30.5 mm): μ* = 1, the span bound. Slid up until finger B passes the
    corner onto the top face at x_B, the thumb and B alone close as two fingers:
    μ* = |a − x_B| / H = (79.99 − 49.5) / 40 = 0.76225 at x_B = 79.99 mm."""
    c, d = _rectangle(), 0.01
    s2 = np.array([0.1092, 0.1149])  # pair centred at heights 29.2 and 34.9 mm on the right face
    assert mu_star_at(c, [0.0495] * 2, s2, d) == pytest.approx([1.0, 1.0], abs=1e-12)
    s2_past = 0.12 + 0.00001 - d / 2  # B at 0.01 mm past the top right corner
    assert mu_star_at(c, [0.0495], [s2_past], d)[0] == pytest.approx((0.07999 - 0.0495) / 0.04, rel=1e-9)


def test_equilateral_triangle_minima_are_its_three_corner_plateaus() -> None:
    """The 1/√3 band of MATH.md (thumb on the base, pair on the next side about its mirror
    point) is a terrace: it runs into lower μ* as the pair crosses the apex. The minima are the
    three span plateaus μ* = 1/√3 with the thumb between the pair's fingers round a vertex
    (two normals 120° apart on a vertex's sides), one per vertex (s = 0, 1, 2)."""
    c = Path.polygon([[0, 0], [1, 0], [0.5, SQRT3 / 2]]).to_contour()
    d = 0.1
    found = polygon_minima(c, polygon_faces(c), d)  # type: ignore[arg-type]
    assert len(found) == 3 and all(m.plateau for m in found)
    assert [m.mu_star for m in found] == pytest.approx([1 / SQRT3] * 3, abs=1e-12)
    vertex = [round(m.s[0]) % 3 for m in found]
    assert sorted(vertex) == [0, 1, 2]
    for m, v in zip(found, vertex, strict=True):
        assert abs((m.s[0] - v + 1.5) % 3 - 1.5) < d and abs(m.s[0] - m.s[1]) < d / 2


def test_trapezoid_minima_are_local_minima() -> None:
    """A trapezoid has minima with μ* > 0 (at d = 0.04 L: three points with the thumb on a
    vertex, five plateaus): each one's μ* is not undercut by 3000 random grasps within 1e-3 L
    of it; three_seeds lists them, by increasing μ*, after the families."""
    c = Path.polygon([[0, 0], [0.08, 0], [0.06, 0.03], [0.01, 0.04]]).to_contour()
    L, d = c.perimeter, 0.04 * c.perimeter
    seeds = three_seeds(c, d, 16)
    found = c.memo[("three.polygon_minima", d)]  # polygon_minima's result, kept on the contour by three_seeds
    assert len(found) == 8 and sum(m.plateau for m in found) == 5
    assert _minima(seeds) == [(sd.kind, m.s, m.mu_star, m.vertices if m.plateau else ())
                              for sd, m in zip(seeds[-8:], found, strict=True)]  # fmt: skip
    assert [m.mu_star for m in found] == sorted(m.mu_star for m in found)
    rng = np.random.default_rng(5)
    for m in found:
        x = (np.array(m.s) + rng.uniform(-1e-3, 1e-3, (3000, 2)) * L) % L
        assert mu_star_at(c, x[:, 0], x[:, 1], d).min() >= m.mu_star * (1 - 1e-9)
    for m in (m for m in found if m.plateau):  # the value beside the representative (maybe on a vertex line)
        ang = np.arange(8) * np.pi / 4
        x = (np.array(m.s) + 1e-10 * L * np.c_[np.cos(ang), np.sin(ang)]) % L
        assert mu_star_at(c, x[:, 0], x[:, 1], d).min() == pytest.approx(m.mu_star, rel=1e-8)


def test_rectangle_bands_are_exact_and_the_trace_does_not_depend_on_the_grid() -> None:
    """The four bands |a − b| < d/2 in closed form, even 2.5 mm wide against grid 16's 15 mm
    cells (the grid found none there): each at its centre, shares 1/2, 1/4, 1/4, its extent
    the band's corners. The trace from d = 0: the four antipodal face pairs (both ways round)
    continue as the bands, the four corner diagonals end at 0, the four corner plateaus
    appear with the pair; the same at grids 16 and 24."""
    c = _rectangle()
    seeds = [sd for sd in three_seeds(c, 0.005, 16) if sd.mu_star == 0]
    assert [sd.kind for sd in seeds] == ["band"] * 4
    centres = {(0.04, 0.16), (0.16, 0.04), (0.1, 0.22), (0.22, 0.1)}
    assert {tuple(round(x, 12) for x in sd.s) for sd in seeds} == centres
    assert all(sd.margin == pytest.approx(0.25, abs=1e-12) and sd.mu_star == 0 for sd in seeds)
    bottom = next(sd for sd in seeds if round(sd.s[0], 12) == 0.04)
    # thumb on the bottom (s1 = x), pair on the top (s2 = 0.2 − x_pair): |s1 + s2 − 0.2| < d/2
    assert np.allclose(bottom.extent, [(0.0, 0.1975), (0.005, 0.1975), (0.075, 0.1225), (0.08, 0.1225)], atol=1e-15)
    done: list[float] = []
    traces = [trace_spacing(c, [0.0, 0.005, 0.02], 16, progress=done.append), trace_spacing(c, [0.0, 0.005, 0.02], 24)]
    assert done == [1 / 3, 2 / 3, 1.0]  # the fraction of the spacings done, after each
    with pytest.raises(ContourError, match="progress"):
        trace_spacing(c, [0.005], 16, progress=0.5)  # type: ignore[arg-type]
    for bad in (0, 3, 5000):  # the grid is refused on a polygon too (not used there but for the links)
        with pytest.raises(ContourError, match="grid"):
            trace_spacing(c, [0.005], bad)
        with pytest.raises(ContourError, match="grid"):
            three_seeds(c, 0.005, bad)
    for tr in traces:
        assert [len(step) for step in tr.seeds] == [8, 8, 8]
        assert sorted(len(br) for br in tr.branches) == [1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3]
    assert traces[0].branches == traces[1].branches


def _triangle():
    return Path.polygon([[0, 0], [1, 0], [0.5, SQRT3 / 2]]).to_contour()


def _trapezoid():
    return Path.polygon([[0, 0], [0.08, 0], [0.06, 0.03], [0.01, 0.04]]).to_contour()


def test_triangle_curves_in_closed_form() -> None:
    """Equilateral triangle, d = 0.1 (MATH.md, "Minima on a polygon", curves): thumb on the base
    at s1, pair centred at 2 + e across the apex; the pair's normal lines meet at x = 1/2 − 2e,
    so the curve is s1 = 1/2 − 2e for |e| < d/2, from (0.6, 1.95) to (0.4, 2.05), the shares
    equal (normals 120° apart), its middle the symmetric grasp; the same round each vertex
    (s + 1, s + 1); the same seeds at every grid."""
    c, d = _triangle(), 0.1
    per = [three_seeds(c, d, n) for n in (16, 32, 64, 128)]
    assert all(seeds == per[0] for seeds in per)
    curves = [sd for sd in per[0] if sd.kind == "curve"]
    assert len(curves) == 3 and len(per[0]) == 6
    for k, sd in enumerate(sorted(curves, key=lambda sd: sd.s[0])):
        want = np.array([[0.4 + k, 2.05 + k], [0.6 + k, 1.95 + k]]) % 3
        got = np.array(sorted(sd.extent))
        assert np.abs((got - want + 1.5) % 3 - 1.5).max() < 1e-14
        assert sd.s == pytest.approx(((0.5 + k) % 3, (2.0 + k) % 3), abs=1e-14)
        assert sd.margin == pytest.approx(1 / 3, abs=1e-14) and sd.mu_star == 0 and sd.size == 1
    # a collinear vertex at the base's middle cuts the curve at s1 = 0.5: two segments, one curve
    split = Path.polygon([[0, 0], [0.5, 0], [1, 0], [0.5, SQRT3 / 2]]).to_contour()
    base = polygon_curves(polygon_faces(split), d)[0]  # type: ignore[arg-type]
    assert len(base.segments) == 2 and base.s == pytest.approx((0.5, 2.0), abs=1e-14)
    assert np.allclose(base.vertices, [(0.4, 2.05), (0.5, 2.0), (0.6, 1.95)], atol=1e-14)


def _scan_curve_points(c, d: float, lines: np.ndarray, m: int) -> np.ndarray:
    """Points of μ* = 0 curves found independently of graspcore.three.polygon: on the lines of
    fixed s2 ``lines``, sign changes of F = det(N_0, N_A, N_B) in s1 from the
    contour's own frames, solved by Brent's method, kept where μ* ≤ 1e-8 with all weights
    positive (not a jump of the normal at a vertex)."""
    L = c.perimeter
    s1 = (np.arange(m) + 0.371) * L / m
    out = []
    for s2 in lines:
        f = concurrency(c, s1, np.full(m, s2), d)
        g = np.roll(f, -1)
        for i in np.flatnonzero(f * g < 0):

            def fn(x: float, s2: float = s2) -> float:
                return float(concurrency(c, np.array([x]), np.array([s2]), d)[0])

            x = float(brentq(fn, s1[i], s1[i] + L / m, xtol=1e-15 * L))  # type: ignore[arg-type]
            if abs(fn(x)) > 1e-9 * max(abs(f[i]), abs(g[i])):
                continue
            if mu_star_at(c, [x % L], [s2], d)[0] <= 1e-8 and equilibrium_margin(c, x % L, s2, d) > 1e-9:
                out.append((x % L, s2))
    return np.array(out).reshape(-1, 2)


@pytest.mark.parametrize("shape", ["trapezoid", "pentagon"])
def test_polygon_curves_against_a_dense_scan(shape: str) -> None:
    """Trapezoid (d = 0.04 L: three curves, four at 0.08 L) and regular pentagon (five): every
    zero of F in frictionless equilibrium found on lines of fixed s2 lies on an exact
    segment (to 1e-12 L) and every segment is met; along each segment μ* = 0 with the
    segment's share, beside it (1e-6 L across) μ* > 0; the seeds are the same at every grid."""
    if shape == "trapezoid":
        c, fracs, counts = _trapezoid(), (0.04, 0.08), (3, 4)
    else:
        poly = [[np.cos(a), np.sin(a)] for a in np.arange(5) * 2 * np.pi / 5]
        c, fracs, counts = Path.polygon(poly).to_contour(), (0.08,), (5,)
    L = c.perimeter
    for frac, count in zip(fracs, counts, strict=True):
        d = frac * L
        curves = polygon_curves(polygon_faces(c), d)  # type: ignore[arg-type]
        assert len(curves) == count
        segs = [(np.array(a), np.array(b), m) for cv in curves for a, b, m in cv.segments]
        # 61 lines offset from the vertices, and one across each segment's middle (some are short)
        lines = np.r_[(np.arange(61) + 0.5123) * L / 61, [0.5 * (a[1] + b[1]) % L for a, b, _ in segs]]
        pts = _scan_curve_points(c, d, lines, 601)
        gap = np.full((len(pts), len(segs)), np.inf)
        for k, (a, b, margin) in enumerate(segs):
            q = a + (pts - a + L / 2) % L - L / 2
            t = np.clip((q - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
            gap[:, k] = np.linalg.norm(q - a - t[:, None] * (b - a), axis=1)
            w = np.linspace(0.02, 0.98, 7)[:, None]
            on = (a * (1 - w) + b * w) % L
            assert mu_star_at(c, on[:, 0], on[:, 1], d).max() <= 1e-8
            assert [equilibrium_margin(c, x, y, d) for x, y in on] == pytest.approx([margin] * 7, abs=1e-12)
            across = np.array([-(b - a)[1], (b - a)[0]]) / np.linalg.norm(b - a) * 1e-6 * L
            off = (np.r_[on + across, on - across]) % L
            assert mu_star_at(c, off[:, 0], off[:, 1], d).min() > 0
        assert gap.min(axis=1).max() < 1e-12 * L and (gap.min(axis=0) < 1e-12 * L).all()
    if shape == "trapezoid":
        d = 0.04 * L
        per = [three_seeds(c, d, n) for n in (16, 32, 64, 128)]
        assert all(seeds == per[0] for seeds in per)
        assert [sd.kind for sd in per[0]].count("curve") == 3


def test_the_trace_links_by_the_branchs_d_derivative() -> None:
    """link_branches on seeds placed by hand (L = 1, link 0.1): a seed moving at a steady rate
    in d (0.05 from d = 0.01 to 0.02, then 0.15 to 0.05) is followed past the tolerance by its
    secant through the last two seeds; a d = 0 seed (two-finger, another kind) gives no rate;
    the closer of two branches gets a seed they both reach, whatever their order, and a seed
    with a rival within the tolerance is reported ambiguous."""
    from graspcore.three import ThreeSeed
    from graspcore.three.seeds import link_branches

    def sd(x: float, y: float, kind: str = "moment") -> ThreeSeed:
        return ThreeSeed(kind=kind, s=(x, y), mu_star=0.5, margin=0.0, size=1)

    ds = (0.01, 0.02, 0.05)
    steady = [[sd(0.30, 0.5)], [sd(0.35, 0.5)], [sd(0.50, 0.5)]]
    assert link_branches(steady, ds, 1.0, 0.1) == ((((0, 0), (1, 0), (2, 0)),), ())
    # across the seam s = 1 ≡ 0 the same
    seam = [[sd(0.90, 0.5)], [sd(0.95, 0.5)], [sd(0.10, 0.5)]]
    assert link_branches(seam, ds, 1.0, 0.1)[0] == (((0, 0), (1, 0), (2, 0)),)
    # from d = 0 the first step gives no rate: the seed 0.15 from its last position is too far
    two = [[sd(0.30, 0.5, "type2s")], [sd(0.35, 0.5)], [sd(0.50, 0.5)]]
    assert link_branches(two, (0.0, 0.02, 0.05), 1.0, 0.1)[0] == (((0, 0), (1, 0)), ((2, 0),))
    # two branches reach one seed: the closer takes it (in either order), its link ambiguous
    for first, second in ((0.30, 0.36), (0.36, 0.30)):
        per = [[sd(first, 0.5), sd(second, 0.5)], [sd(0.38, 0.5)]]
        branches, ambiguous = link_branches(per, ds[:2], 1.0, 0.1)
        near = 1 if second == 0.36 else 0
        assert ((0, near), (1, 0)) in branches and ((0, 1 - near),) in branches
        assert ambiguous == ((1, 0),)
