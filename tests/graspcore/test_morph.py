"""Seeds followed through a blend of two contours (graspcore.morph): fig. 9 and generic folds."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from graspcore.contour import Contour, fit_points
from graspcore.errors import ContourError
from graspcore.formats import parse_contour
from graspcore.grasp import fields_at
from graspcore.morph import (
    SYSTEMS,
    Blend,
    MorphResult,
    make_blend,
    resample,
    seeds_on_blend,
    trace_morph,
)

SAMPLES = Path(__file__).resolve().parents[2] / "samples"


def load_sample(name: str) -> Contour:
    obj = json.loads((SAMPLES / f"{name}.json").read_text())
    geometry = {k: v for k, v in obj.items() if k not in ("name", "description")}
    return parse_contour(json.dumps(geometry).encode(), f"{name}.json")


def canon(u: np.ndarray) -> tuple[float, float]:
    a, b = float(u[0]) % 1.0, float(u[1]) % 1.0
    return (a, b) if a <= b else (b, a)


def udist(p: tuple[float, float], q: tuple[float, float]) -> float:
    d = [abs(p[0] - q[0]) % 1.0, abs(p[1] - q[1]) % 1.0]
    return max(min(d[0], 1 - d[0]), min(d[1], 1 - d[1]))


@pytest.fixture(scope="module")
def wedges() -> tuple[Contour, Contour]:
    return load_sample("wedge"), load_sample("wedge_perturbed")


@pytest.fixture(scope="module")
def fig9(wedges: tuple[Contour, Contour]) -> MorphResult:
    return trace_morph(*wedges)


def ellipse(n: int = 32) -> Contour:
    t = np.linspace(0, 2 * np.pi, 2000, endpoint=False)
    return fit_points(np.c_[0.06 * np.cos(t), 0.04 * np.sin(t)], n_control=n).contour


@pytest.fixture(scope="module")
def lobed() -> MorphResult:
    """An ellipse blended into a three-lobed, asymmetric shape: generic folds (no symmetry)."""
    a = ellipse()
    p = np.asarray(a.control_points)
    ang = np.arctan2(p[:, 1], p[:, 0])
    b = Contour.from_control_points(p * (1 + 0.12 * np.cos(3 * ang + 0.7))[:, None])
    return trace_morph(a, b)


# ---------------------------------------------------------------------------- the blend
def test_blend_is_exactly_the_contour_of_the_blended_control_points(wedges: tuple[Contour, Contour]) -> None:
    blend = Blend(*wedges)
    u = np.linspace(0.0, 1.0, 37, endpoint=False)
    for lam in (0.0, 0.3, 1.0, -0.02):
        c = blend.contour(lam, validate=False)
        fr, ref = blend.frames(u, lam), c.frame(u, with_s=False, with_dkappa=False)
        np.testing.assert_allclose(fr.r, ref.r, atol=1e-15)
        np.testing.assert_allclose(fr.t, ref.t, atol=1e-13)
        np.testing.assert_allclose(fr.kappa, ref.kappa, rtol=1e-9, atol=1e-6)
        pf, pr = blend.pair_fields(u, u[::-1], lam), fields_at(c, u, u[::-1])
        np.testing.assert_allclose(pf.critical, pr.critical, atol=1e-9)
        np.testing.assert_allclose(pf.symmetry, pr.symmetry, atol=1e-12)
    np.testing.assert_array_equal(
        blend.control_points(0.25), 0.75 * wedges[0].control_points + 0.25 * wedges[1].control_points
    )


def test_blend_refuses_different_counts_and_make_blend_resamples() -> None:
    a, b = ellipse(32), ellipse(20)
    with pytest.raises(ContourError):
        Blend(a, b)
    blend = make_blend(a, b)
    assert blend.resampled and blend.b.n_control == 32
    # aligned: the refitted ellipse's control polygon matches the other one's (same curve)
    assert float(np.max(np.abs(np.asarray(blend.b.control_points) - np.asarray(a.control_points)))) < 2e-3
    r = resample(b, 32)
    assert r.n_control == 32 and abs(r.perimeter - b.perimeter) < 1e-5


# ---------------------------------------------------------------------------- fig. 9
def test_fig9_type_2s_birth_found_at_the_same_blend_value_from_both_sides(fig9: MorphResult) -> None:
    res = fig9
    births = [ev for ev in res.events if ev.seed_type == "2s" and ev.type == "birth"]
    # the dent makes an isolated minimum and a saddle; both are born from the continuum of
    # mirror grasps of the straight-sided wedge (λ = 0): one branch is the minimum for λ > 0,
    # the other the saddle (beyond λ = 0, an outward bump, they swap kinds)
    assert len(births) == 2, births
    by_side = {ev.above[0]: ev for ev in births}
    assert set(by_side) == {"min", "saddle"}
    assert by_side["min"].below == ("saddle",) and by_side["saddle"].below == ("min",)
    for ev in births:  # the labels agree with the branch: one kind all along λ > 0
        br = res.branches[ev.branch]
        assert {br.kind[i] for i in np.flatnonzero(br.lam > 1e-3)} == set(ev.above)
    lam_min, lam_saddle = by_side["min"].lam, by_side["saddle"].lam
    assert abs(lam_min - lam_saddle) < 1e-6
    for ev in births:
        below, above = sorted(ev.lam_sides)
        assert abs(ev.lam_sides[0] - ev.lam_sides[1]) < 1e-6  # approached from λ < 0 and λ > 0
        assert below <= 1e-7 and above >= -1e-7
        assert abs(ev.lam) < 1e-6
        assert ev.friction == pytest.approx(np.tan(np.radians(30.0)), abs=1e-6)
        assert ev.mechanism == "degenerate"


def test_fig9_min_branch_ends_at_the_known_seed(fig9: MorphResult, wedges: tuple[Contour, Contour]) -> None:
    res = fig9
    pts = [p for p in res.seeds_at(1.0) if p[0].type == "2s" and p[3] == "min"]
    assert len(pts) == 1
    _, u, s, _ = pts[0]
    # samples/README.md: isolated type 2s minimum S = 0.521764 at u = (0.137543, 0.862457)
    assert udist(canon(u), (0.137543, 0.862457)) < 1e-5
    assert s == pytest.approx(0.521764, abs=2e-5)
    # and the branch is exactly the seed search's answer on the perturbed wedge
    sd = next(x for x in seeds_on_blend(res.blend, 1.0)[0] if x.type == "2s" and x.kind == "min")
    br = pts[0][0]
    i = int(np.argmin(np.abs(br.lam - 1.0)))
    assert abs(br.lam[i] - 1.0) < 0.05
    assert udist(canon(br.u[i]), canon(sd.grasp.u)) < 1e-3


def test_fig9_identity_is_kept_along_each_branch(fig9: MorphResult) -> None:
    res = fig9
    for br in res.branches:
        du = np.abs(np.remainder(np.diff(br.u, axis=0) + 0.5, 1.0) - 0.5)
        steps = np.hypot(np.hypot(du[:, 0], du[:, 1]), np.diff(br.lam))
        assert float(steps.max()) < 0.06  # continuation steps, no jumps between seeds
        sys = SYSTEMS[br.type]
        for lam, u in zip(br.lam[::5], br.u[::5], strict=True):
            f1, f2 = sys(res.blend.pair_fields([u[0]], [u[1]], lam))
            assert max(abs(float(f1[0])), abs(float(f2[0]))) < 1e-9


def test_fig9_continuum_is_noted_not_followed(fig9: MorphResult) -> None:
    res = fig9
    assert any("continua" in n for n in res.notes)
    assert len({(br.type, round(br.friction[np.argmin(np.abs(br.lam - 0.5))], 6)) for br in res.branches}) >= 8


# ---------------------------------------------------------------------------- generic folds
def test_generic_folds_located_from_both_sides(lobed: MorphResult) -> None:
    folds = [ev for ev in lobed.events if ev.mechanism == "fold" and "regular" not in ev.kinds]
    assert len(folds) >= 4
    kinds = {(ev.seed_type, ev.type) for ev in folds}
    assert ("2a", "birth") in kinds and ("2a", "death") in kinds and ("2s", "birth") in kinds
    for ev in folds:
        assert set(ev.kinds) == {"min", "saddle"}  # a fold pairs a minimum with a saddle
        born, gone = (ev.above, ev.below) if ev.type == "birth" else (ev.below, ev.above)
        assert set(born) == {"min", "saddle"} and gone == ()
        assert ev.spread < 1e-9
        assert 0.0 < ev.lam < 1.0


def test_folds_agree_with_the_seed_search_on_either_side(lobed: MorphResult) -> None:
    for ev in lobed.events:
        if ev.mechanism != "fold" or "regular" in ev.kinds:
            continue
        key = canon(ev.u)

        def near(lam: float, ev: object = ev, key: tuple[float, float] = key) -> int:
            seeds, _ = seeds_on_blend(lobed.blend, lam)
            return sum(1 for sd in seeds if sd.type == ev.seed_type and udist(canon(sd.grasp.u), key) < 0.01)  # type: ignore[attr-defined]

        before, after = near(ev.lam - 1e-3), near(ev.lam + 1e-3)
        if ev.type == "birth":
            assert after >= before + 2, (ev, before, after)
        else:
            assert before >= after + 2, (ev, before, after)


def test_smooth_fold_solves_the_extended_system(lobed: MorphResult) -> None:
    deaths = [ev for ev in lobed.events if ev.type == "death" and ev.seed_type == "2a" and "regular" not in ev.kinds]
    assert deaths
    ev = deaths[0]
    pf = lobed.blend.pair_fields([ev.u[0]], [ev.u[1]], ev.lam)
    f1, f2 = SYSTEMS["2a"](pf)
    assert max(abs(float(f1[0])), abs(float(f2[0]))) < 1e-10
    assert ev.residual < 1e-6


def test_trace_rejects_bad_input() -> None:
    a = ellipse()
    with pytest.raises(ValueError):
        trace_morph(a)
    with pytest.raises(ValueError):
        trace_morph(a, a, lam_range=(1.0, 0.0))


def test_identical_shapes_have_flat_branches_and_no_events() -> None:
    a = ellipse()
    res = trace_morph(a, a, samples=3)
    assert not res.events
    for br in res.branches:
        assert float(np.ptp(br.friction)) < 1e-9
        assert br.ends == ("range", "range")
