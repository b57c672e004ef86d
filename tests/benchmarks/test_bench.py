"""The benchmark and its baseline keep working (no timing assertions: timings are what the bench reports)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from benchmarks import baseline, bench
from graspcore.analysis import analyze
from graspcore.contour import Contour
from graspcore.grasp import fields_at
from tests.conftest import ellipse_contour, star_contour


@pytest.fixture(scope="module")
def star() -> Contour:
    return star_contour(3)


def _contours() -> list[Contour]:
    rng = np.random.default_rng(7)
    ang = 2 * np.pi * np.arange(11) / 11
    radius = 0.05 * (1 + 0.15 * rng.normal(size=11))
    quintic = Contour.from_control_points(np.c_[radius * np.cos(ang), radius * np.sin(ang)], degree=5)
    return [ellipse_contour(n_control=64), star_contour(3), bench.builtin_bean(), quintic]


@pytest.mark.parametrize("index", range(4))
def test_scipy_bspline_matches_contour_point(index: int) -> None:
    contour = _contours()[index]
    curve = baseline.Curve.from_control_points(contour.control_points, contour.degree)
    u = np.concatenate([np.random.default_rng(index).random(2000), np.arange(contour.n_control) / contour.n_control])
    np.testing.assert_allclose(curve.spline(u), contour.point(u), rtol=0, atol=1e-12)
    ders = contour.derivatives(u, order=2)
    scale = np.max(np.abs(ders[1]))
    np.testing.assert_allclose(curve.d1(u), ders[1], rtol=0, atol=1e-10 * scale)
    _, normal, kappa, _ = curve.geometry(u)
    fr = contour.frame(u, with_s=False)
    np.testing.assert_allclose(normal, fr.n, rtol=0, atol=1e-10)
    np.testing.assert_allclose(kappa, fr.kappa, rtol=1e-8, atol=1e-8 * np.max(np.abs(fr.kappa)))


def test_baseline_friction_grid_matches_graspcore(star: Contour) -> None:
    n = 48
    curve = baseline.Curve.from_control_points(star.control_points, star.degree)
    grid = baseline.friction_grid(curve, n)
    u1, u2 = np.meshgrid(grid.u, grid.u, indexing="ij")
    pf = fields_at(star, u1.ravel(), u2.ravel())
    feasible = pf.feasible.reshape(n, n)
    off_diagonal = ~np.eye(n, dtype=bool)
    np.testing.assert_array_equal(grid.feasible[off_diagonal], feasible[off_diagonal])
    ok = feasible & off_diagonal
    np.testing.assert_allclose(grid.friction[ok], pf.friction.reshape(n, n)[ok], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(grid.alpha1[ok], pf.alpha1.reshape(n, n)[ok], atol=1e-12)
    np.testing.assert_allclose(grid.alpha2[ok], pf.alpha2.reshape(n, n)[ok], atol=1e-12)


def test_baseline_finds_our_minima(star: Contour) -> None:
    ours = analyze(star, grid=64).minima()
    res = baseline.run_baseline(star.control_points, star.degree, grid=64, xatol=1e-9)
    assert set(res.timings) == {"grid", "grid_minima", "refine", "curves", "total"}
    assert set(res.curves) == {"symmetry", "anti_symmetry", "critical"}
    assert all(len(v) > 0 for v in res.curves.values())
    ours_pts = np.asarray([sd.grasp.points for sd in ours], dtype=np.float64)
    match = bench.match_minima(ours_pts, res.points, bench.MATCH_RADIUS * star.size)
    assert match["missed"] == 0
    assert max(match["errors"]) < 1e-6 * star.size
    for sd in ours:
        u = np.asarray(sd.grasp.u, dtype=np.float64)
        assert bench.seed_position_error(star, sd.type, u) < 1e-9 * star.size


def test_match_minima_is_unordered() -> None:
    a = np.array([[[0.0, 0.0], [1.0, 0.0]], [[0.0, 1.0], [0.0, 2.0]]])
    b = np.array([[[1.0, 1e-3], [0.0, 0.0]], [[5.0, 5.0], [6.0, 6.0]]])
    m = bench.match_minima(a, b, radius=0.1)
    assert m["found"] == 1 and m["missed"] == 1 and m["extra"] == 1
    assert m["errors"][0] == pytest.approx(1e-3)
    empty = bench.match_minima(a, np.zeros((0, 2, 2)), radius=0.1)
    assert empty["missed"] == 2 and empty["errors"] == [np.inf, np.inf]


def test_loglog_exponent() -> None:
    x = [16, 32, 64, 128]
    assert bench.loglog_exponent(x, [3.0 * v**2 for v in x]) == pytest.approx(2.0)
    assert np.isnan(bench.loglog_exponent([1], [1]))


def test_update_step_encodes_the_apps_heat_map() -> None:
    rec = bench.update_record(star_contour(3), 32)
    assert rec["jpeg_kb"] > 0 and rec["wall"] >= rec["analysis_wall"] > 0


def test_samples_fall_back_and_read_extra_keys(tmp_path: Path) -> None:
    built = bench.load_samples(samples_dir=tmp_path)
    assert [s.source for s in built] == ["built-in"] * 3
    assert all("absent" in s.note for s in built)
    pts = np.asarray(star_contour(1).control_points).tolist()
    doc = {"kind": "bspline", "degree": 3, "control_points": pts, "name": "star", "description": "x"}
    (tmp_path / "star.json").write_text(json.dumps(doc), encoding="utf-8")
    loaded = {s.name: s for s in bench.load_samples(samples_dir=tmp_path)}
    assert loaded["star"].source.endswith("star.json")
    np.testing.assert_allclose(loaded["star"].contour.control_points, pts)


def test_tiny_run_and_report(star: Contour) -> None:
    config = bench.BenchConfig(
        quick=True,
        repeats=1,
        analysis_grids=(32,),
        update_grids=(32,),
        scaling_grids=(32, 48),
        scaling_controls=(16, 24),
        scaling_all_samples=False,
        memory_all_samples=False,
        baseline_xatol=(1e-6,),
        memory_grid=48,
        baseline_grid=48,
        profile_grid=32,
        memory_isolated=False,
    )
    samples = [bench.BenchSample("star", star, "test")]
    result = bench.run(config, samples=samples)
    for key in ("analysis_ms", "update_ms", "baseline_ratio", "peak_mb_1024"):
        assert key in result
    assert set(result["analysis_ms"]) == {"32"}
    assert result["capture"]["status"] in {"ok", "n/a"}
    assert result["tracking"]["status"] in {"ok", "n/a"}
    assert result["baseline"]["status"] == "ok"
    assert result["memory"]["per_sample"]["star"]["peak_mb"] > 0
    assert len(result["profile"]["top"]) == bench.PROFILE_TOP
    text = bench.render_report(result)
    assert "1. analyze" in text and "6. baseline" in text and "summary" in text
    back = json.loads(json.dumps(bench._jsonable(result)))
    assert back["analysis"]["per_sample"]["star"]["32"]["wall"] > 0


def test_memory_in_a_fresh_interpreter(star: Contour) -> None:
    rec = bench.measure_memory(star, grid=64, isolate=True)
    assert rec["isolated"], rec.get("note")
    assert rec["peak_mb"] > 0 and np.isfinite(rec["rss_delta_mb"])


def test_cli_rejects_bad_repeats() -> None:
    with pytest.raises(SystemExit):
        bench.main(["--repeats", "0"])
