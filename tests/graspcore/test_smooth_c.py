"""The compiled fixed-cost stages of the smooth analysis (``graspcore/_smooth_c.pyx``) against
the numpy code they replace: the same floats, bit for bit."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from graspcore import _smooth_c
from graspcore import analysis as an
from graspcore._hull import support
from graspcore.contour import Contour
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
