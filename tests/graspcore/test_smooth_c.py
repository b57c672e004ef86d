"""The compiled fixed-cost stages of the smooth analysis (``graspcore/_smooth_c.pyx``) against
the numpy code they replace: the same floats, bit for bit."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from graspcore import _smooth_c, seeds
from graspcore import analysis as an
from graspcore._hull import support
from graspcore.contour import Contour
from graspcore.cspace import GridFields
from graspcore.formats import load_contour

SAMPLES = Path(__file__).resolve().parents[2] / "samples"


def _directions(seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    # random ones, the jaw profile's 1° steps and the support table's bin edges (ties and seams)
    th = np.concatenate(
        [rng.uniform(0.0, 2.0 * np.pi, 1000), np.arange(180) * (np.pi / 180), np.arange(1024) * (2 * np.pi / 1024)]
    )
    e = np.stack([np.cos(th), np.sin(th)], axis=1)
    return np.concatenate([e, -e, np.eye(2), -np.eye(2)])


@pytest.mark.parametrize("name", ["ellipse", "star", "kidney", "wedge"])
def test_compiled_support_is_the_numpy_support_bitwise(name: str) -> None:
    c = load_contour(SAMPLES / f"{name}.json")
    e = _directions()
    want = support(c._support_table, e)  # the numpy query
    got = c.support_points(e)  # the compiled one (a cubic B-spline, no arcs)
    for w, g in zip(want, got, strict=True):
        np.testing.assert_array_equal(g, w)
    # and it is the support: no dense sample lies beyond h(e)
    dense = np.asarray(c.dense_points)
    assert np.all(dense @ e.T <= got[0][None, :] + 1e-12 * c.size)


def test_compiled_support_of_a_quadratic_hodograph_and_a_flat_side() -> None:
    # a square-ish spline: straight spans (no interior extreme) beside bent ones
    pts = np.array([[0, 0], [1, 0], [2, 0], [3, 0], [3, 1], [3, 2], [2, 2.5], [0, 2], [-0.5, 1]]) * 0.01
    c = Contour.from_control_points(pts)
    e = _directions(1)
    want = support(c._support_table, e)
    got = c.support_points(e)
    for w, g in zip(want, got, strict=True):
        np.testing.assert_array_equal(g, w)


def _split_reference(c: Contour, pts: np.ndarray, k_ref: float) -> tuple[np.ndarray, ...]:
    """The numpy level loop ``analysis.seed_nodes`` ran before its bisection was compiled."""

    def tk(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        fr = c.frame(np.mod(u, 1.0), with_s=False, with_dkappa=False)
        return fr.t, np.log(np.abs(fr.kappa) + k_ref)

    def angle(p: np.ndarray, q: np.ndarray) -> np.ndarray:
        return np.abs(np.arctan2(p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0], np.einsum("ij,ij->i", p, q)))

    t_pts, k_pts = tk(pts)
    a, b = pts, np.append(pts[1:], 1.0 + pts[0])
    ta, ka, tb, kb = t_pts, k_pts, np.roll(t_pts, -1, axis=0), np.roll(k_pts, -1)
    done = []
    for _ in range(an._MAX_SPLIT_LEVELS):
        m = 0.5 * (a + b)
        tm, km = tk(m)
        turn = angle(ta, tm) + angle(tm, tb)
        vary = np.abs(km - ka) + np.abs(kb - km)
        split = ((turn > an._SPLIT * an._MAX_TURN) | (vary > an._SPLIT * an._MAX_LOG_KAPPA)) & (b - a > 1e-15)
        done.append((a[~split], turn[~split], vary[~split]))
        if not np.any(split):
            break
        a, m, b = a[split], m[split], b[split]
        ta, tm, tb, ka, km, kb = ta[split], tm[split], tb[split], ka[split], km[split], kb[split]
        a, b = np.concatenate([a, m]), np.concatenate([m, b])
        ta, tb = np.concatenate([ta, tm]), np.concatenate([tm, tb])
        ka, kb = np.concatenate([ka, km]), np.concatenate([km, kb])
    left, turn, vary = (np.concatenate(x) for x in zip(*done, strict=True))
    order = np.argsort(left, kind="stable")
    return left[order], turn[order], vary[order]


def _tight_kidney() -> Contour:
    # perturbation 0 of tests/graspcore/test_analysis_bends.py: a bend tighter than the 1024 grid
    kidney = np.array(json.loads((SAMPLES / "kidney.json").read_text())["control_points"])
    rng = np.random.default_rng(6)
    j = rng.choice(len(kidney), 5, replace=False)
    q = kidney.copy()
    q[j] += rng.uniform(-6e-3, 6e-3, (5, 2))
    return Contour.from_control_points(q)


@pytest.mark.parametrize("name", ["ellipse", "star", "kidney", "plug", "tight"])
def test_compiled_bisection_is_the_numpy_level_loop(name: str) -> None:
    c = _tight_kidney() if name == "tight" else load_contour(SAMPLES / f"{name}.json")
    n = an.seed_grid_size(c)
    base = c.u_of_s(np.arange(n, dtype=np.float64) * (c.perimeter / n))
    pts = np.unique(np.mod(np.concatenate([base, np.asarray(c.dense_u), an._speed_dip_minima(c)]), 1.0))
    k_ref = an._KAPPA_REF / c.size
    want = _split_reference(c, pts, k_ref)
    got = _smooth_c.split_intervals(
        c.pieces, pts, k_ref, an._SPLIT * an._MAX_TURN, an._SPLIT * an._MAX_LOG_KAPPA, an._MAX_SPLIT_LEVELS
    )
    np.testing.assert_array_equal(got[0], want[0])  # the same leaves
    # the same sums, to the last bits of libm's atan2 and log against numpy's
    np.testing.assert_allclose(got[1], want[1], rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(got[2], want[2], rtol=1e-14, atol=1e-15)
    if name == "tight":
        assert an.seed_nodes(c).size > n  # refined at the bend


def _merge_reference(turn, vary, lo, hi, max_turn, max_vary, keep):  # type: ignore[no-untyped-def]
    """The Python loop of ``analysis.seed_nodes``' greedy merge before it was compiled."""
    keep = keep.copy()
    for a, b in zip(lo.tolist(), hi.tolist(), strict=True):
        acc_turn = acc_vary = 0.0
        for i in range(a, b):
            t_i, v_i = float(turn[i]), float(vary[i])
            if i > a and (acc_turn + t_i > max_turn or acc_vary + v_i > max_vary):
                keep[i] = True
                acc_turn = acc_vary = 0.0
            acc_turn += t_i
            acc_vary += v_i
    return keep


def test_compiled_cell_merge_is_the_python_loop() -> None:
    # random leaves (limits crossed often, ties at the limits) and the tight kidney's own
    rng = np.random.default_rng(5)
    turn = rng.choice([0.0, 0.25, 0.5, 1.0 / 0.8, 0.7], 4000) * rng.uniform(0.5, 1.0, 4000) ** rng.integers(0, 2, 4000)
    vary = rng.uniform(0.0, 0.6, 4000)
    cut = np.sort(rng.choice(np.arange(1, 4000), 300, replace=False))
    lo, hi = np.append(0, cut), np.append(cut, 4000)
    keep = rng.uniform(size=4000) < 0.05
    got = keep.copy()
    _smooth_c.merge_cells(turn, vary, lo[::2].copy(), hi[::2].copy(), an._MAX_TURN, an._MAX_LOG_KAPPA, got)
    want = _merge_reference(turn, vary, lo[::2], hi[::2], an._MAX_TURN, an._MAX_LOG_KAPPA, keep)
    assert want.sum() > keep.sum() + 100  # the walk did split cells
    np.testing.assert_array_equal(got, want)
    assert an.seed_nodes(_tight_kidney()).size > an.seed_grid_size(_tight_kidney())  # and the real bend's cells


def _knot_side_reference(grid: GridFields, u1, u2, r1, r2, res, step):  # type: ignore[no-untyped-def]
    """The numpy ``seeds._knot_side_starts`` before it was compiled."""
    m = grid.contour.n_pieces
    nodes = np.asarray(grid.frame.u)
    ends = np.append(nodes, 1.0 + nodes[0])

    def torus(a, b):  # type: ignore[no-untyped-def]
        d = np.mod(a - b, 1.0)
        return np.minimum(d, 1.0 - d)

    escaped = (res >= seeds.RESIDUAL_TOL) | (torus(u1, r1) > step) | (torus(u2, r2) > step)
    u1, u2 = u1[escaped], u2[escaped]

    def across(u):  # type: ignore[no-untyped-def]
        uu = np.mod(u, 1.0)
        cell = (np.searchsorted(nodes, uu, side="right") - 1) % nodes.size
        lo, hi = ends[cell], ends[cell + 1]
        uu = np.where(uu < lo, uu + 1.0, uu)
        knot = np.round(uu * m) / m
        side = np.where(uu >= knot, -1.0, 1.0)
        return (knot > lo) & (knot < hi), np.mod(knot + side * seeds._KNOT_SIDE, 1.0)

    in1, t1 = across(u1)
    in2, t2 = across(u2)
    both = in1 & in2
    return np.concatenate([t1[in1], u1[in2], t1[both]]), np.concatenate([u2[in1], t2[in2], t2[both]])


@pytest.mark.parametrize("name", ["star", "kidney", "tight"])
def test_compiled_knot_side_starts_are_the_numpy_ones(name: str) -> None:
    c = _tight_kidney() if name == "tight" else load_contour(SAMPLES / f"{name}.json")
    grid = an.seed_fields(c)
    step = 2.0 / grid.n
    total = 0
    for typ, (u1, u2) in seeds._candidates(grid).items():
        r1, r2, res = seeds._newton_local(grid, typ, u1, u2, step)
        k = u1.size
        # the real runs, and the same starts with every run counted as escaped
        for rr in (res[:k], np.full(k, np.inf)):
            want = _knot_side_reference(grid, u1, u2, r1[:k], r2[:k], rr, step)
            got = seeds._knot_side_starts(grid, u1, u2, r1[:k], r2[:k], rr, step)
            for w, g in zip(want, got, strict=True):
                np.testing.assert_array_equal(g, w)
            total += got[0].size
    assert total > 0


def _supports_at_reference(c: Contour, points: np.ndarray, normals: np.ndarray, rtol: float = 1e-9) -> np.ndarray:
    """``Contour.supports_at`` with the sampled-hull prefilter a B-spline no longer runs."""
    own = np.einsum("ij,ij->i", normals, points)
    tol = rtol * c.size
    _, _, _, ph = c._hull_normals
    k, k1 = c._bracketing_hull_vertices(normals)
    lower = np.maximum(np.einsum("ij,ij->i", normals, ph[k]), np.einsum("ij,ij->i", normals, ph[k1]))
    out = np.zeros(own.shape, dtype=np.bool_)
    maybe = np.flatnonzero(own >= lower - tol)
    out[maybe] = own[maybe] >= support(c._support_table, normals[maybe])[0] - tol
    return out


@pytest.mark.parametrize("name", ["ellipse", "star", "kidney", "wedge", "plug"])
def test_supports_at_without_the_prefilter_gives_the_same_answers(name: str) -> None:
    c = load_contour(SAMPLES / f"{name}.json")
    u = np.concatenate([np.asarray(c.dense_u), np.random.default_rng(2).uniform(0.0, 1.0, 2000)])
    fr = c.frame(u, with_s=False, with_dkappa=False)
    got = c.supports_at(fr.r, fr.n)
    np.testing.assert_array_equal(got, _supports_at_reference(c, fr.r, fr.n))
    assert 0 < np.count_nonzero(got) <= got.size  # on a concave part some points are off the hull
