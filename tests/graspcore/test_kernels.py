"""The compiled kernels agree with the numpy reference implementation in graspcore.grasp."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from graspcore import _kernels
from graspcore.contour import Contour
from graspcore.cspace import grid_fields
from graspcore.grasp import fields_at, pair_fields
from tests.conftest import star_contour

NAMES = ("friction", "symmetry", "anti_symmetry", "critical", "cos_b1", "sin_b1", "cos_b2", "sin_b2")


@pytest.mark.parametrize("seed", [0, 11])
def test_grid_kernel_matches_pair_fields(seed: int) -> None:
    c = star_contour(seed, amplitude=0.3)
    g = grid_fields(c, 96)
    idx = np.arange(96)
    ref = pair_fields(g.frame, g.frame, idx[:, None], idx[None, :])
    for name in NAMES:
        a, b = getattr(ref, name), getattr(g.pairs, name)
        assert np.array_equal(np.isfinite(a), np.isfinite(b)), name
        fin = np.isfinite(a)
        np.testing.assert_allclose(b[fin], a[fin], rtol=1e-12, atol=1e-12, err_msg=name)


def test_field_at_and_arc_length_match() -> None:
    c = star_contour(4)
    rng = np.random.default_rng(1)
    u1, u2 = rng.random(50), rng.random(50)
    pf = pair_fields(c.frame(u1), c.frame(u2))  # the numpy reference
    ref = {0: pf.symmetry, 1: pf.anti_symmetry, 2: pf.critical, 3: pf.sin_b1, 4: pf.sin_b2}
    moving = np.ones(50, dtype=bool)
    f2 = c.frame(u2)
    fixed = np.stack([f2.r[:, 0], f2.r[:, 1], f2.t[:, 0], f2.t[:, 1], f2.kappa], axis=1)
    for fid, values in ref.items():
        # a degenerate bracket [u1, u1] returns its end: the field value at (u1, u2)
        _, res, feas = _kernels.refine_edges(c.pieces, fid, moving, fixed, u1, u1, values, values)
        np.testing.assert_allclose(res, np.abs(values), rtol=1e-12, atol=1e-14)
        assert np.array_equal(feas, pf.feasible)
    # compiled arc length against the adaptive table: s(1) = L, s(0) = 0, monotone
    s = c.s_of_u(np.linspace(0, 1, 201, endpoint=False))
    assert s[0] == 0 and np.all(np.diff(s) > 0)
    assert c.s_of_u(np.array([1.0 - 1e-15]))[0] == pytest.approx(c.perimeter, rel=1e-12)


def test_compiled_fields_at_matches_numpy_pair_fields() -> None:
    c = star_contour(7, amplitude=0.3)
    rng = np.random.default_rng(3)
    u1, u2 = rng.random(400), rng.random(400)
    got, ref = fields_at(c, u1, u2), pair_fields(c.frame(u1), c.frame(u2))
    for name in ("cos_b1", "sin_b1", "cos_b2", "sin_b2", "length", "a1", "a2", "cross_n", "dot_n"):
        np.testing.assert_allclose(getattr(got, name), getattr(ref, name), rtol=0, atol=1e-14, err_msg=name)
    for name in ("kappa1", "kappa2"):
        np.testing.assert_allclose(getattr(got, name), getattr(ref, name), rtol=1e-12, err_msg=name)


def test_u_of_s_inverts_s_of_u() -> None:
    c = star_contour(2, amplitude=0.35)
    s = np.linspace(0.0, c.perimeter, 997, endpoint=False)
    u = c.u_of_s(s)
    assert np.all((u >= 0) & (u < 1)) and np.all(np.diff(u) > 0)
    np.testing.assert_allclose(c.s_of_u(u), s, rtol=0, atol=1e-15 * c.perimeter * 8)


@pytest.mark.parametrize("name", ["symmetry", "anti_symmetry", "critical"])
def test_marching_squares_crosses_the_edges_contourpy_does(name: str) -> None:
    """The compiled tracer finds a vertex on exactly the grid edges where contourpy does."""
    import contourpy

    from graspcore.curves import CURVE_FIELD_IDS, CURVE_FIELDS

    c = star_contour(5, amplitude=0.3)
    n = 64
    g = grid_fields(c, n)
    z = np.ascontiguousarray(CURVE_FIELDS[name](g.pairs))
    fr = g.frame
    frame = np.stack([fr.r[:, 0], fr.r[:, 1], fr.t[:, 0], fr.t[:, 1], fr.kappa], axis=1)
    traced = _kernels.zero_set_lines(
        c.pieces, CURVE_FIELD_IDS[name], z, np.ones((n, n), dtype=bool), np.ascontiguousarray(fr.u), frame, 0.0
    )
    offsets, first, fixed, lo = traced.offsets, traced.moving_first, traced.fixed_idx, traced.lo_idx

    def off_diagonal(a: int, b: int) -> bool:  # on s1 = s2 every field is exactly 0 at the nodes
        gap = abs(a - b) % n
        return min(gap, n - gap) > 2

    ours = {(bool(f), int(a), int(b)) for f, a, b in zip(first, fixed, lo, strict=True) if off_diagonal(a, b)}
    grid = np.arange(n + 1, dtype=np.float64)
    gen = contourpy.contour_generator(grid, grid, np.pad(z, ((0, 1), (0, 1)), mode="wrap"), corner_mask=False)
    lines = gen.lines(0.0)
    assert isinstance(lines, list)  # the default LineType.Separate: one (m, 2) array per line
    pts = np.vstack(lines)  # (x = column = finger 2, y = row = finger 1)
    col, row = pts[:, 0], pts[:, 1]
    on_col = np.abs(col - np.round(col)) <= np.abs(row - np.round(row))
    keys = [
        (bool(oc), round(float(cc if oc else rr)), int(min(np.floor(rr if oc else cc), n - 1)))
        for oc, cc, rr in zip(on_col, col, row, strict=True)
    ]
    theirs = {key for key in keys if off_diagonal(key[1], key[2])}
    assert ours == theirs
    # every polyline is a chain of neighbouring edges; closed ones repeat their first vertex
    assert offsets[0] == 0 and offsets[-1] == first.size and np.all(np.diff(offsets) >= 1)


def test_curve_sets_are_mirror_symmetric() -> None:
    """Vertices below the diagonal copy their mirror's root: the sets must equal their mirror
    images exactly, as the fields are (anti)symmetric under the finger swap."""
    from graspcore.curves import curve_sets

    c = star_contour(9, amplitude=0.3)
    sets = curve_sets(grid_fields(c, 96))
    for name in ("symmetry", "anti_symmetry", "critical"):
        pts = np.vstack(sets.by_name(name))
        direct = {(float(a), float(b)) for a, b in np.mod(pts, c.perimeter)}
        mirrored = {(b, a) for a, b in direct}
        assert len(direct) > 50 and direct == mirrored, name


def test_closed_form_svd_matches_lapack() -> None:
    rng = np.random.default_rng(4)
    jac = rng.normal(size=(2000, 2, 2))
    jac[:50, 1] = 3.0 * jac[:50, 0]  # singular
    sig, v, w = _kernels.svd_2x2(jac)
    u_ref, s_ref, vt_ref = np.linalg.svd(jac)
    np.testing.assert_allclose(sig, s_ref, rtol=0, atol=1e-14 * s_ref.max())
    # the smaller singular pair, up to sign, and consistent: J v = σ_min w
    np.testing.assert_allclose(np.abs(np.einsum("mi,mi->m", v, vt_ref[:, 1, :])), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.abs(np.einsum("mi,mi->m", w, u_ref[:, :, 1])), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.einsum("mij,mj->mi", jac, v), sig[:, 1:] * w, atol=1e-14)


def test_grasp_readouts_match_numpy_pair_fields() -> None:
    """evaluate_grasps' compiled readout against the numpy reference (numpy's chord length is
    np.hypot, the kernels' sqrt(dx² + dy²): agreement to rounding, not bitwise)."""
    from graspcore.grasp import evaluate_grasps

    c = star_contour(6, amplitude=0.3)
    rng = np.random.default_rng(5)
    u1, u2 = rng.random(300), rng.random(300)
    f1, f2 = c.frame(u1), c.frame(u2)
    pf = pair_fields(f1, f2)
    grasps = evaluate_grasps(c, u1, u2)
    feas = pf.feasible
    assert [g.feasible for g in grasps] == feas.tolist() and 0 < feas.sum() < 300
    np.testing.assert_allclose([g.length for g in grasps], pf.length, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(
        np.array([g.alpha for g in grasps]), np.stack([pf.alpha1, pf.alpha2], 1), rtol=1e-12, atol=1e-12
    )
    np.testing.assert_allclose(np.array([g.jacobian for g in grasps]), pf.jacobian(), rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(np.array([g.points for g in grasps]), np.stack([f1.r, f2.r], 1), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(np.array([g.normals for g in grasps]), np.stack([f1.n, f2.n], 1), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(np.array([g.kappa for g in grasps]), np.stack([f1.kappa, f2.kappa], 1), rtol=1e-12)
    np.testing.assert_allclose(np.array([g.s for g in grasps]), np.stack([f1.s, f2.s], 1), rtol=0, atol=1e-15)
    fr = np.array([g.friction for g in grasps])
    assert np.array_equal(np.isinf(fr), ~feas)
    np.testing.assert_allclose(fr[feas], pf.friction[feas], rtol=1e-10)
    ctr = np.array([g.centres for g in grasps])
    np.testing.assert_allclose(ctr[:, 0], f1.r - f1.n / f1.kappa[:, None], rtol=1e-10, atol=1e-12)


def test_fold_partner_starts_surround_each_root() -> None:
    """The compiled restarts around a root: at least the two hedges one step either way along
    the Jacobian's null direction, each tagged with its root; Newton from them either converges
    or is abandoned on falling back onto that root (residual inf)."""
    from graspcore.analysis import analyze
    from graspcore.seeds import _fold_partner_starts, _newton

    c = star_contour(5, amplitude=0.3)
    seeds = [sd for sd in analyze(c, grid=128).seeds if sd.type == "2s"]
    assert seeds
    sd = seeds[0]
    u1, u2 = np.array([sd.grasp.u[0]]), np.array([sd.grasp.u[1]])
    step = 2.0 / 256
    p1, p2, parent = _fold_partner_starts(c, "2s", u1, u2, step)
    assert p1.size >= 2 and np.all(parent == 0)
    # the ±1 step hedge along the null direction is always there
    assert np.count_nonzero(np.isclose(np.hypot(p1 - u1[0], p2 - u2[0]), step, rtol=1e-9)) >= 2
    _, _, res = _newton(c, "2s", p1, p2, max_step=step, iterations=10, parents=(u1, u2, parent))
    assert np.all((res < 1e-10) | np.isinf(res))


def test_friction_map_equals_the_full_grid() -> None:
    """friction_map computes S alone (the angles on first use): bitwise the values of the
    full grid fields, and analyze at a display grid finer than the seed grid shows it."""
    from graspcore.analysis import analyze, seed_grid_size
    from graspcore.cspace import friction_map

    c = star_contour(3, amplitude=0.3)
    full = grid_fields(c, 80).cspace
    lite = friction_map(c, 80)
    assert np.array_equal(lite.friction, full.friction) and np.array_equal(lite.feasible, full.feasible)
    assert np.array_equal(lite.alpha1, full.alpha1) and np.array_equal(lite.alpha2, full.alpha2)
    n_seed = seed_grid_size(c)
    fine = analyze(c, grid=2 * n_seed)
    assert fine.cspace.n == 2 * n_seed
    assert np.array_equal(fine.cspace.friction, grid_fields(c, 2 * n_seed).cspace.friction)
    same = analyze(c, grid=n_seed)
    assert [sd.grasp.u.tolist() for sd in fine.seeds] == [sd.grasp.u.tolist() for sd in same.seeds]


def test_a_pickled_map_leaves_its_angle_grids_behind() -> None:
    """What the app's helper process sends back: S and feasibility as they are, the angle grids
    recomputed on first use (bitwise), a pickle an eighth of the size or less."""
    import pickle

    c = star_contour(4, amplitude=0.3)
    full = grid_fields(c, 96).cspace
    _ = full.alpha1  # cached on the original: not sent either
    blob = pickle.dumps(full, protocol=pickle.HIGHEST_PROTOCOL)
    back = pickle.loads(blob)
    assert len(blob) < 1.5 * (full.friction.nbytes + full.feasible.nbytes + 16 * full.n * 8)
    assert back._pairs is None
    assert np.array_equal(back.friction, full.friction) and np.array_equal(back.feasible, full.feasible)
    assert np.array_equal(back.alpha1, full.alpha1) and np.array_equal(back.alpha2, full.alpha2)
    assert back.n == full.n and back.perimeter == full.perimeter


# ---------------------------------------------------------------------------- piece tables
def _table(*rows: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(np.array(rows, dtype=np.float64))


def test_line_piece_frame_is_exact() -> None:
    from graspcore.pieces import line_piece

    a, b = np.array([0.01, -0.02]), np.array([0.05, 0.01])
    tab = _table(line_piece(a, b), line_piece(b, a))  # a degenerate two-piece table: frames only
    u = np.linspace(0.0, 0.5, 9, endpoint=False)
    rows = _kernels.curve_frames(tab, u)
    d = b - a
    length = float(np.hypot(*d))
    np.testing.assert_allclose(rows[:, 0:2], a + (2 * u)[:, None] * d, rtol=0, atol=1e-17)
    np.testing.assert_allclose(rows[:, 2:4], np.broadcast_to(d / length, (u.size, 2)), rtol=0, atol=1e-16)
    assert np.all(rows[:, 4] == 0.0)  # κ = 0 exactly on a line
    np.testing.assert_allclose(rows[:, 5], 2 * length, rtol=1e-15)  # |dr/du| = m |b - a|


@pytest.mark.parametrize("dtheta", [1.3, -0.7])
def test_arc_piece_frame_is_exact(dtheta: float) -> None:
    from graspcore.pieces import arc_piece

    c, r, th0 = np.array([0.02, 0.03]), 0.015, 0.4
    tab = _table(arc_piece(c, r, th0, dtheta))
    t = np.linspace(0.0, 1.0, 11, endpoint=False)
    rows = _kernels.curve_frames(tab, t)
    th = th0 + t * dtheta
    np.testing.assert_allclose(rows[:, 0], c[0] + r * np.cos(th), rtol=0, atol=1e-17)
    np.testing.assert_allclose(rows[:, 1], c[1] + r * np.sin(th), rtol=0, atol=1e-17)
    sg = np.sign(dtheta)
    np.testing.assert_allclose(rows[:, 2:4], sg * np.c_[-np.sin(th), np.cos(th)], rtol=0, atol=1e-16)
    assert np.all(rows[:, 4] == sg / r)  # κ = ±1/r exactly (negative on a concave arc)
    np.testing.assert_allclose(rows[:, 5], r * abs(dtheta), rtol=1e-15)


def test_poly_piece_frame_matches_closed_form() -> None:
    """A parabola x = a t, y = b t² (+ a cubic term): the tangent and κ of the closed form."""
    from graspcore.pieces import WIDTH

    row = np.zeros(WIDTH)
    row[1:3] = [0.0, 0.04]  # x = 0.04 t
    row[7:11] = [0.0, 0.0, 0.03, -0.01]  # y = 0.03 t² - 0.01 t³
    tab = _table(row)
    t = np.linspace(0.0, 1.0, 13, endpoint=False)
    rows = _kernels.curve_frames(tab, t)
    dx, dy = np.full_like(t, 0.04), 0.06 * t - 0.03 * t**2
    ddx, ddy = np.zeros_like(t), 0.06 - 0.06 * t
    sp = np.hypot(dx, dy)
    np.testing.assert_allclose(rows[:, 1], 0.03 * t**2 - 0.01 * t**3, rtol=0, atol=1e-17)
    np.testing.assert_allclose(rows[:, 2:4], np.c_[dx, dy] / sp[:, None], rtol=0, atol=1e-15)
    np.testing.assert_allclose(rows[:, 4], (dx * ddy - dy * ddx) / sp**3, rtol=1e-13)
    np.testing.assert_allclose(rows[:, 5], sp, rtol=1e-15)


@pytest.mark.parametrize("degree", [3, 5, 7])
def test_bspline_through_the_table_matches_scipy(degree: int) -> None:
    """The converted B-spline, evaluated by the kernels and by numpy, against scipy's de Boor."""
    from scipy.interpolate import BSpline

    c = Contour.from_control_points(star_contour(8, n=17, amplitude=0.3).control_points, degree)
    n, k = c.n_control, c.degree
    ref = BSpline(np.arange(-k, n + k + 1) / n, np.asarray(c.control_points)[np.arange(n + k) % n], k)
    u = np.random.default_rng(2).random(500)
    want = [ref(u), ref.derivative(1)(u), ref.derivative(2)(u), ref.derivative(3)(u)]
    got = c.derivatives(u, order=3)
    for d in range(4):
        scale = np.max(np.abs(want[d]))
        np.testing.assert_allclose(got[d], want[d], rtol=0, atol=1e-12 * scale, err_msg=f"derivative {d}")
    rows = _kernels.curve_frames(c.pieces, u)
    sp = np.hypot(*want[1].T)
    kappa = (want[1][:, 0] * want[2][:, 1] - want[1][:, 1] * want[2][:, 0]) / sp**3
    np.testing.assert_allclose(rows[:, 0:2], want[0], rtol=0, atol=1e-12 * np.max(np.abs(want[0])))
    np.testing.assert_allclose(rows[:, 2:4], want[1] / sp[:, None], rtol=0, atol=1e-12)
    np.testing.assert_allclose(rows[:, 4], kappa, rtol=1e-11, atol=1e-12 * np.max(np.abs(kappa)))
    np.testing.assert_allclose(rows[:, 5], sp, rtol=1e-12)


def test_compiled_frames_match_numpy_on_a_mixed_table() -> None:
    """Lines, arcs and a cubic Bézier in one table: compiled frames and support against the numpy
    evaluation of :func:`graspcore.pieces.evaluate`."""
    from graspcore.pieces import evaluate

    c = _rounded_slot_with_bezier()
    u = np.random.default_rng(3).random(400)
    rows = _kernels.curve_frames(c.pieces, u)
    r, r1, r2 = evaluate(c.pieces, u, order=2)
    sp = np.hypot(*r1.T)
    np.testing.assert_allclose(rows[:, 0:2], r, rtol=0, atol=1e-16)
    np.testing.assert_allclose(rows[:, 2:4], r1 / sp[:, None], rtol=0, atol=1e-15)
    np.testing.assert_allclose(rows[:, 4], (r1[:, 0] * r2[:, 1] - r1[:, 1] * r2[:, 0]) / sp**3, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(rows[:, 5], sp, rtol=1e-14)
    # support: the maximiser's e · r against a dense sampling (convex shape: every direction)
    ang = np.linspace(0, 2 * np.pi, 37)
    e = np.c_[np.cos(ang), np.sin(ang)]
    h, _ = c.support(e)
    dense = evaluate(c.pieces, np.arange(20000) / 20000, order=0)[0]
    sampled = np.max(e @ dense.T, axis=1)  # below h by at most r (1 - cos(dθ/2)) ≈ 1e-9 m
    assert np.all(h >= sampled - 1e-16) and np.all(h - sampled <= 2e-9)


def _rounded_slot_with_bezier() -> Contour:
    """A slot whose left end is a cubic Bézier instead of a half circle (tangent-continuous)."""
    import math

    from graspcore.pieces import WIDTH, arc_piece, line_piece

    length, r = 0.06, 0.015
    p0, p1, p2, p3 = np.array([0.0, r]), np.array([-0.02, r]), np.array([-0.02, -r]), np.array([0.0, -r])
    bez = np.zeros(WIDTH)
    # power basis of the Bézier: B(t) = p0 + 3(p1 - p0) t + 3(p0 - 2p1 + p2) t² + (p3 - 3p2 + 3p1 - p0) t³
    coef = np.stack([p0, 3 * (p1 - p0), 3 * (p0 - 2 * p1 + p2), p3 - 3 * p2 + 3 * p1 - p0])
    bez[1:5], bez[7:11] = coef[:, 0], coef[:, 1]
    rows = [line_piece((0, -r), (length, -r)), arc_piece((length, 0), r, -math.pi / 2, math.pi)]
    rows += [line_piece((length, r), (0, r)), bez]
    return Contour.from_pieces(np.array(rows))


def test_label_components_matches_ndimage() -> None:
    from scipy import ndimage

    rng = np.random.default_rng(8)
    for p in (0.2, 0.5, 0.6, 0.9):
        for shape in ((1, 1), (40, 40), (7, 93), (128, 128)):
            mask = rng.random(shape) < p
            labels, k = _kernels.label_components(mask)
            want, kk = ndimage.label(mask)
            assert k == kk and np.array_equal(labels, want), (p, shape)


# ---------------------------------------------------------------------------- numpy references
def test_system_jacobians_and_newton_match_the_numpy_reference() -> None:
    from graspcore import _reference as ref
    from graspcore.analysis import analyze

    c = star_contour(5, amplitude=0.3)
    seeds = analyze(c, grid=128).seeds
    rng = np.random.default_rng(9)
    for sid, typ in (
        (_kernels.SystemId.TYPE1, "1"),
        (_kernels.SystemId.TYPE2S, "2s"),
        (_kernels.SystemId.TYPE2A, "2a"),
    ):
        roots = np.array([sd.grasp.u for sd in seeds if sd.type == typ])
        if roots.size == 0:
            continue
        u1, u2 = roots[:, 0] + rng.normal(0, 2e-3, len(roots)), roots[:, 1] + rng.normal(0, 2e-3, len(roots))
        jac = _kernels.system_jacobians(c.pieces, sid, u1, u2)
        np.testing.assert_allclose(
            jac, ref.system_jacobians(c.pieces, sid, u1, u2), rtol=1e-6, atol=1e-6 * np.abs(jac).max()
        )
        got = _kernels.newton(c.pieces, sid, u1, u2, 0.01, 40, np.zeros(0), np.zeros(0))
        w1, w2, wres = ref.newton(c.pieces, sid, u1, u2, 0.01, 40)
        ok = wres < 1e-12
        assert ok.any() and np.all(got.residual[ok] < 1e-12)
        np.testing.assert_allclose(got.u1[ok], w1[ok], atol=1e-10)
        np.testing.assert_allclose(got.u2[ok], w2[ok], atol=1e-10)


def test_arc_length_matches_the_numpy_reference() -> None:
    from graspcore import _reference as ref

    for c in (star_contour(3, amplitude=0.35), _rounded_slot_with_bezier()):
        u = np.random.default_rng(4).random(300)
        np.testing.assert_allclose(c.s_of_u(u), ref.arc_length(c.pieces, u), rtol=0, atol=1e-14 * c.perimeter)


def test_seed_cell_predictions_match_the_numpy_reference() -> None:
    from graspcore import _reference as ref

    c = star_contour(6, amplitude=0.3)
    pf = grid_fields(c, 64).pairs
    cc = np.ascontiguousarray
    args = (cc(pf.sin_b1), pf.sin_b2, cc(pf.symmetry), cc(pf.anti_symmetry), cc(pf.critical), cc(pf.friction))
    got = _kernels.seed_cell_predictions(*args, 2, 21.0)
    cells = {(int(s), int(i), int(j)) for s, i, j in zip(got.system, got.rows, got.cols, strict=True)}
    assert len(cells) == got.system.size > 10
    assert cells == ref.seed_cell_predictions(*args, 2, 21.0)


def test_distinct_pairs_and_refine_edges_match_the_numpy_reference() -> None:
    from graspcore import _reference as ref

    rng = np.random.default_rng(10)
    lo = np.round(rng.random(300), 2)  # many near-duplicates
    hi = np.round(rng.random(300), 2)
    types = rng.integers(0, 2, 300).astype(np.intp)
    order = rng.permutation(300).astype(np.intp)
    assert np.array_equal(
        _kernels.distinct_pairs(types, lo, hi, order, 0.006), ref.distinct_pairs(types, lo, hi, order, 0.006)
    )
    # one edge root per field, the other finger at a fixed frame, against bisection
    c = star_contour(2, amplitude=0.3)
    f2 = ref.frames(c.pieces, np.array([0.55]))[0, :5]
    tested = 0
    for fid in _kernels.FieldId:
        grid = np.linspace(0.6, 1.5, 900)  # finger 1 once around, away from finger 2
        vals = ref.field(fid, ref.pair(ref.frames(c.pieces, grid), np.repeat(f2[None, :], grid.size, axis=0)))
        crossings = np.flatnonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))
        if crossings.size == 0:
            continue
        tested += 1
        k = int(crossings[0])
        u, res, _ = _kernels.refine_edges(c.pieces, fid, np.array([True]), f2[None, :].copy(), grid[k : k + 1],
                                          grid[k + 1 : k + 2], vals[k : k + 1], vals[k + 1 : k + 2])  # fmt: skip
        assert res[0] < 1e-12
        assert u[0] == pytest.approx(ref.refine_edge(c.pieces, fid, True, f2, grid[k], grid[k + 1]), abs=1e-13)
    assert tested >= 4


def test_convex_hull_matches_scipy() -> None:
    from scipy.spatial import ConvexHull

    from graspcore._hull import convex_hull

    pts = np.random.default_rng(11).normal(size=(500, 2))
    ours = convex_hull(pts)
    theirs = ConvexHull(pts).vertices
    assert set(ours.tolist()) == set(theirs.tolist())
    # counter-clockwise
    p = pts[ours]
    assert 0.5 * np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]) > 0


def test_morph_kernels_match_numpy_blend() -> None:
    from graspcore import _morph_kernels as mk
    from graspcore import _reference as ref

    a, b = star_contour(1, amplitude=0.3), star_contour(2, amplitude=0.3)
    rng = np.random.default_rng(12)
    pts = np.ascontiguousarray(np.c_[rng.random(200), rng.random(200), rng.random(200)])
    got = mk.friction_values(a.pieces, b.pieces, pts)
    for lam in (0.0, 0.3, 1.0):
        blend = (1 - lam) * np.asarray(a.pieces) + lam * np.asarray(b.pieces)
        p = np.ascontiguousarray(np.c_[pts[:, :2], np.full(200, lam)])
        want = ref.friction(ref.pair(ref.frames(blend, p[:, 0]), ref.frames(blend, p[:, 1])))
        have = mk.friction_values(a.pieces, b.pieces, p)
        assert np.array_equal(np.isinf(have), np.isinf(want))
        fin = np.isfinite(want)
        np.testing.assert_allclose(have[fin], want[fin], rtol=1e-10, atol=1e-12)
        vals = mk.system_values(a.pieces, b.pieces, _kernels.FieldId.SYMMETRY, _kernels.FieldId.CRITICAL, p)
        pw = ref.pair(ref.frames(blend, p[:, 0]), ref.frames(blend, p[:, 1]))
        np.testing.assert_allclose(vals[:, 0], ref.field(0, pw), rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(vals[:, 1], ref.field(2, pw), rtol=1e-9, atol=1e-12)
    assert got.shape == (200,)


def test_holes_end_lines_as_the_seams_do() -> None:
    """Cells marked as holes are not traced: the crossed edges are those of the grid without
    holes, less the edges with a hole on both sides; lines end on the sides of the holes."""
    n = 40
    x = np.arange(n) * (2 * np.pi / n)
    z = np.ascontiguousarray(np.sin(3 * x)[:, None] + np.cos(2 * x)[None, :] + 0.3)
    hole = np.zeros((n, n), dtype=bool)
    hole[10:18, 5:30] = True
    hole[25, :] = True  # a wall across the grid
    _, first, fixed, lo, _ = _kernels.trace_lines(z)
    everything = set(zip(first.tolist(), fixed.tolist(), lo.tolist(), strict=True))
    offsets, first_h, fixed_h, lo_h, _ = _kernels.trace_lines(z, hole)
    ours = list(zip(first_h.tolist(), fixed_h.tolist(), lo_h.tolist(), strict=True))

    def cells(edge: tuple[bool, int, int]) -> list[tuple[int, int]]:
        vertical, f, low = edge  # vertical: column f fixed, row low..low+1 (cells left and right)
        return [(low, f - 1), (low, f)] if vertical else [(f - 1, low), (f, low)]

    def open_cell(c: tuple[int, int]) -> bool:
        return 0 <= c[0] < n and 0 <= c[1] < n and not hole[c]

    expected = {e for e in everything if any(open_cell(c) for c in cells(e))}
    assert set(ours) == expected
    for a, b in itertools.pairwise(offsets.tolist()):
        for end in (ours[a], ours[b - 1]):
            if ours[a] != ours[b - 1]:  # an open line ends where a side has no open cell
                assert not all(open_cell(c) for c in cells(end))


def test_cell_keys_are_the_marching_squares_cases() -> None:
    """``cell_keys`` against numpy: every cell's case from its four corners (z > 0, NaN not
    above), holes 0, the crossed cells in row-major order, saddles split by the cell mean."""
    from graspcore import _kernels_c

    rng = np.random.default_rng(11)
    for n, with_hole in ((37, False), (64, True)):
        z = rng.normal(size=(n, n))
        z[rng.uniform(size=z.shape) < 0.1] = 0.0  # exact zeros are not above
        z[3, 4] = np.nan
        hole = rng.uniform(size=(n, n)) < 0.2 if with_hole else np.zeros((0, 0), dtype=np.bool_)
        keys, rows, cols = _kernels_c.cell_keys(z, hole)
        right, down = np.roll(z, -1, axis=1), np.roll(z, -1, axis=0)
        diag = np.roll(down, -1, axis=1)
        case = ((z > 0) * 1 | (right > 0) * 2 | (diag > 0) * 4 | (down > 0) * 8).astype(np.uint8)
        if with_hole:
            case[hole] = 0
        crossed = (case != 0) & (case != 15)
        want_rows, want_cols = np.nonzero(crossed)
        centre_above = z + right + diag + down > 0  # the kernel's order of the sum
        saddle = ((case == 5) | (case == 10)) & (centre_above == (case == 5))
        want = np.where(saddle, case | 16, case)
        np.testing.assert_array_equal(keys, want)
        np.testing.assert_array_equal(rows, want_rows.astype(np.int32))
        np.testing.assert_array_equal(cols, want_cols.astype(np.int32))
        assert np.any(saddle) and np.any(crossed)
