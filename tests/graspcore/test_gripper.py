"""Finger models and reachability (graspcore.gripper): thin fingers of radius ρ, parallel plates,
the opening and stroke, the C-space mask, on analytic shapes and on every sample's seeds."""

from __future__ import annotations

import math
from functools import cache
from pathlib import Path

import numpy as np
import pytest
import shapely

from graspcore import analyze
from graspcore.analysis import Analysis
from graspcore.contour import Contour, fit_points
from graspcore.formats import load_contour
from graspcore.grasp import evaluate_grasp
from graspcore.gripper import (
    CODE_INDEX,
    GripperModel,
    contact_fit,
    curve_distance,
    inside_body,
    placement,
    plates,
    reach_mask,
    reachability,
    reachable_many,
    thin,
)

SAMPLES = sorted((Path(__file__).resolve().parents[2] / "samples").glob("*.json"))


@cache
def ellipse() -> Contour:
    t = np.linspace(0.0, 2 * np.pi, 2000, endpoint=False)
    return fit_points(np.stack([0.06 * np.cos(t), 0.04 * np.sin(t)], axis=1), n_control=48).contour


@cache
def slotted() -> Contour:
    """A 60 × 40 mm block with a 5 mm wide, 25 mm deep slot from the top, corners rounded."""
    block = shapely.box(-0.03, -0.02, 0.03, 0.02)
    slot = shapely.box(-0.0025, -0.005, 0.0025, 0.03)
    shape = block.difference(slot).buffer(-0.0012, quad_segs=32).buffer(0.0012, quad_segs=32)
    ring = np.asarray(shape.exterior.coords)[:-1]
    dense = np.asarray(shapely.LineString(np.vstack([ring, ring[:1]])).segmentize(0.0002).coords)[:-1]
    return fit_points(dense, n_control=160).contour


@cache
def analysis(path: Path) -> Analysis:
    return analyze(load_contour(path), grid=128)


def _axis_grasps(c: Contour) -> tuple:
    """The minor (80 mm) and major (120 mm) axis type 1 seeds of the ellipse."""
    seeds = sorted((sd.grasp for sd in analyze(c, grid=128).seeds if sd.type == "1"), key=lambda g: g.length)
    return seeds[0], seeds[-1]


def test_model_validation_and_opening_range() -> None:
    g = GripperModel(max_opening=0.1, stroke=0.04)
    assert g.min_opening == pytest.approx(0.02)
    for bad in ({"radius": -1e-3}, {"max_opening": 0.0}, {"stroke": 0.06}, {"clearance": -0.001}, {"radius": math.nan}):
        with pytest.raises(ValueError):
            GripperModel(**bad)  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        GripperModel(finger="claws")  # type: ignore[arg-type]
    assert thin(0.003).radius == 0.003 and plates(0.02).plate_width == 0.02


def test_opening_decides_the_ellipse_axes() -> None:
    c = ellipse()
    minor, major = _axis_grasps(c)
    assert minor.length == pytest.approx(0.08, abs=2e-5) and major.length == pytest.approx(0.12, abs=2e-5)
    g = thin(0.004, max_opening=0.10, stroke=0.04)
    r_minor, r_major = reachability(c, [minor, major], g)
    assert r_minor.reachable and r_minor.reason == "" and r_minor.opening == pytest.approx(0.09, abs=2e-5)
    assert not r_major.reachable and r_major.code == "wide"
    assert "opening of 130.0 mm" in r_major.reason and "100.0 mm" in r_major.reason
    # the same with a wide gripper, and a too-narrow one for the minor axis
    assert reachability(c, major, thin(0.004, max_opening=0.14, stroke=0.06)).reachable
    narrow = reachability(c, minor, thin(0.004, max_opening=0.14, stroke=0.02))
    assert not narrow.reachable and narrow.code == "narrow" and "smallest opening 100.0 mm" in narrow.reason
    # type 1 grasp: fingers on the chord, jaw axis along it, contact faces at the grasp points
    pl = placement(c, minor, g)
    assert pl.tilt < 1e-9 and pl.width == pytest.approx(minor.length, abs=1e-12)
    assert np.allclose(pl.offsets, 0.0, atol=1e-12)
    assert np.allclose(pl.finger_centres, minor.points + 0.004 * minor.normals, atol=1e-15)


def test_thin_finger_concave_limit_is_one_over_rho() -> None:
    c = load_contour(Path(SAMPLES[0]).with_name("star.json"))
    fr = c.frame(c.dense_u, with_s=False)
    i = int(np.argmin(fr.kappa))
    u, k = float(c.dense_u[i]), float(fr.kappa[i])
    assert k < 0
    rho_max = 1.0 / abs(k)
    ok = contact_fit(c, [u], thin(0.97 * rho_max))
    assert ok.ok[0] and ok.code[0] == "ok"
    assert abs(ok.clearance[0]) < 1e-9  # the disc touches at the contact only
    bad = contact_fit(c, [u], thin(1.03 * rho_max))
    assert not bad.ok[0] and bad.code[0] == "concave"
    # convex points take any finger
    j = int(np.argmax(fr.kappa))
    assert contact_fit(c, [float(c.dense_u[j])], thin(0.05)).ok[0]


def test_thin_finger_in_a_narrow_slot_collides_with_the_far_wall() -> None:
    c = slotted()
    # a point deep in the slot, on its left wall (x = -2.5 mm, y = 10 mm): flat, but 5 mm from the other wall
    dense = np.asarray(c.dense_points)
    i = int(np.argmin(np.hypot(dense[:, 0] + 0.0025, dense[:, 1] - 0.01)))
    u_wall = float(c.dense_u[i])
    fr = c.frame([u_wall], with_s=False)
    assert abs(fr.kappa[0]) < 5.0  # nearly straight
    small = contact_fit(c, [u_wall], thin(0.002))
    assert small.ok[0]
    big = contact_fit(c, [u_wall], thin(0.004))
    assert not big.ok[0] and big.code[0] == "collision"
    assert big.clearance[0] == pytest.approx(0.005 - 0.008, abs=3e-4)  # overlaps the far wall by ~3 mm
    # a grasp across the slot walls is unreachable for 4 mm fingers, with the reason
    j = int(np.argmin(np.hypot(dense[:, 0] - 0.03, dense[:, 1] - 0.01)))
    r = reachability(c, evaluate_grasp(c, u_wall, float(c.dense_u[j])), thin(0.004, max_opening=0.1, stroke=0.045))
    assert not r.reachable and "overlap the object elsewhere" in r.reason


def test_curve_distance_is_exact_along_normals() -> None:
    c = ellipse()
    u = np.linspace(0.0, 1.0, 37, endpoint=False)
    fr = c.frame(u, with_s=False)
    for d in (1e-4, 2e-3, 8e-3):
        got = curve_distance(c, fr.r + d * fr.n, search=0.02)
        assert np.allclose(got, d, atol=1e-12, rtol=1e-9)
    assert not inside_body(c, fr.r + 1e-4 * fr.n).any() and inside_body(c, fr.r - 1e-4 * fr.n).all()
    assert np.isinf(curve_distance(c, np.array([[1.0, 1.0]]), search=0.01)).all()


def test_plates_need_the_hull_and_parallel_normals() -> None:
    c = ellipse()
    minor, major = _axis_grasps(c)
    g = plates(0.03, max_opening=0.14, stroke=0.06)
    assert all(r.reachable for r in reachability(c, [minor, major], g))
    # a grasp off the anti-symmetry set: normals not antiparallel
    off = evaluate_grasp(c, float(minor.u[0]) + 0.03, float(minor.u[1]))
    r = reachability(c, off, g)
    assert not r.reachable and r.code == "parallel" and "antiparallel" in r.reason
    kidney = analysis(Path(SAMPLES[0]).with_name("kidney.json"))
    inside = [sd for sd in kidney.seeds if sd.type == "1" and not sd.on_hull]
    assert inside
    for rr in reachability(kidney.contour, inside, plates(0.03, max_opening=0.14, stroke=0.065)):
        assert not rr.reachable and rr.code == "hull" and "convex hull" in rr.reason
    wedge = analysis(Path(SAMPLES[0]).with_name("wedge.json"))
    mirror = [sd for sd in wedge.seeds if sd.type == "2s"]
    assert mirror
    assert all(
        rr.code == "parallel" for rr in reachability(wedge.contour, mirror, plates(max_opening=0.14, stroke=0.06))
    )


def test_reach_mask_agrees_with_per_grasp_reachability() -> None:
    a = analysis(Path(SAMPLES[0]).with_name("plug.json"))
    c = a.contour
    g = thin(0.004, max_opening=0.055, stroke=0.02)
    m = reach_mask(c, g, a.cspace)
    n = a.cspace.n
    assert m.reachable.shape == (n, n) and 0.0 < m.fraction() < 1.0
    rng = np.random.default_rng(5)
    pairs = rng.integers(0, n, size=(300, 2))
    checked = 0
    for i, j in pairs:
        if i == j:
            continue
        r = reachability(c, evaluate_grasp(c, float(a.cspace.u[i]), float(a.cspace.u[j])), g)
        codes = set(r.codes) - {"sweep"}  # the closing sweep is a per-grasp test only
        assert bool(m.reachable[i, j]) == (not codes), (i, j, r.codes, m.code[i, j])
        if codes:
            assert m.code[i, j] != 0
        checked += 1
    assert checked > 250
    assert np.array_equal(m.code == CODE_INDEX["infeasible"], ~a.cspace.feasible | (m.code == CODE_INDEX["infeasible"]))


def test_reachable_many_is_reachability_of_each_grasp() -> None:
    # the array predicate must give every grasp's verdict of the per-grasp checks, sweep
    # included, on a part where all the checks fail somewhere (plug: concave bends, collisions)
    a = analysis(Path(SAMPLES[0]).with_name("plug.json"))
    c = a.contour
    n = a.cspace.n
    rng = np.random.default_rng(11)
    pairs = rng.integers(0, n, size=(150, 2))
    grasps = [evaluate_grasp(c, float(a.cspace.u[i]), float(a.cspace.u[j])) for i, j in pairs if i != j]
    grasps += [sd.grasp for sd in a.seeds]
    for g in (thin(0.004, max_opening=0.055, stroke=0.02), thin(0.001, max_opening=0.14, stroke=0.065),
              plates(0.03, max_opening=0.14, stroke=0.065)):  # fmt: skip
        want = np.array([r.reachable for r in reachability(c, grasps, g)])
        assert 0 < want.sum() < want.size
        assert np.array_equal(reachable_many(c, grasps, g), want)
    assert reachable_many(c, [], g).shape == (0,)


def test_plates_mask_is_the_jaw_curve() -> None:
    c = ellipse()
    g = plates(0.03, max_opening=0.14, stroke=0.06)
    m = reach_mask(c, g, 128)
    assert 0 < m.reachable.sum() < 0.05 * 128 * 128
    minor, _ = _axis_grasps(c)
    i, j = (round(float(s) / (c.perimeter / 128)) % 128 for s in minor.s)
    assert m.reachable[i, j] and m.reachable[j, i]
    assert np.isfinite(m.width[i, j]) and m.width[i, j] == pytest.approx(0.08, abs=2e-3)


@pytest.mark.parametrize("path", SAMPLES, ids=[p.stem for p in SAMPLES])
def test_every_sample_seed_gets_a_verdict(path: Path) -> None:
    a = analysis(path)
    for g in (thin(0.004, max_opening=0.14, stroke=0.065), plates(0.03, max_opening=0.14, stroke=0.065)):
        rs = reachability(a.contour, list(a.seeds), g)
        assert len(rs) == len(a.seeds)
        for sd, r in zip(a.seeds, rs, strict=True):
            assert r.reachable == (r.reason == "") == (r.code == "ok")
            if not r.reachable:
                assert r.reason.endswith(".") and r.code in r.codes
            if g.thin and sd.type == "1":
                # with this wide gripper only too-tight concave bends stop a thin finger on a type 1 seed
                assert r.reachable or set(r.codes) <= {"concave", "collision"}, r.reason
            if not g.thin and r.reachable:
                assert sd.on_hull and sd.type in ("1", "2a")


def test_sorted_unique_is_np_unique() -> None:
    from graspcore.gripper import _sorted_unique

    rng = np.random.default_rng(1)
    for n, bound in ((1, 3), (50, 40), (4000, 100_000)):
        key = rng.integers(0, bound, n).astype(np.intp)
        got = _sorted_unique(key, bound)
        assert got.dtype == np.intp and np.array_equal(got, np.unique(key))


def test_node_pairs_reachable_is_the_thin_mask_at_those_pairs() -> None:
    from graspcore.gripper import thin_node_pairs_reachable

    c = ellipse()
    g = thin(0.004, max_opening=0.055, stroke=0.02)
    m = reach_mask(c, g, 64)
    u = c.u_of_s(np.arange(64) * (c.perimeter / 64))
    i, j = np.nonzero(np.random.default_rng(2).random((64, 64)) < 0.3)
    got = thin_node_pairs_reachable(c, g, u, i, j)
    assert 0 < got.sum() < got.size
    assert np.array_equal(got, m.reachable[i, j])
