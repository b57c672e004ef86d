"""The golden catalogue: every sample's minima and saddles, at a coarse and the default grid."""

from __future__ import annotations

import json
import math
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from graspcore.analysis import Analysis, analyze
from graspcore.formats import load_contour

SAMPLES = Path(__file__).resolve().parents[2] / "samples"
GOLDEN = sorted((SAMPLES / "golden").glob("*.seeds.json"))


def _load(path: Path) -> tuple[dict, Analysis, Analysis]:
    entry = json.loads(path.read_text())
    contour = load_contour(SAMPLES / entry["sample"])
    return entry, analyze(contour, grid=64), analyze(contour, grid=256)


@pytest.fixture(scope="module", params=GOLDEN, ids=[p.name.split(".")[0] for p in GOLDEN])
def golden(request: pytest.FixtureRequest) -> tuple[dict, Analysis, Analysis]:
    return _load(request.param)


def test_catalogue_is_complete() -> None:
    assert {p.name.split(".")[0] for p in GOLDEN} == {p.stem for p in SAMPLES.glob("*.json")}


def test_every_expected_seed_is_found_at_grid_64_and_256(golden: tuple[dict, Analysis, Analysis]) -> None:
    entry, coarse, fine = golden
    size = entry["size"]
    for an in (coarse, fine):
        found = [sd for sd in an.seeds if sd.kind != "regular" and sd.isolated]
        assert len(found) == len(entry["seeds"])
        for exp in entry["seeds"]:
            pts = np.array(exp["points"])
            best = min(
                (sd for sd in found if sd.type == exp["type"] and sd.kind == exp["kind"]),
                key=lambda sd: float(np.abs(sd.grasp.points - pts).max()),
            )
            assert float(np.abs(best.grasp.points - pts).max()) < 1e-8 * size
            assert best.grasp.friction == pytest.approx(exp["S"], abs=1e-8)
            assert best.stability == exp["stability"]
            assert best.on_hull == exp["on_hull"]
            assert best.grasp.det_j == pytest.approx(exp["det_j"], rel=1e-6, abs=1e-6)


def test_counts_of_isolated_points(golden: tuple[dict, Analysis, Analysis]) -> None:
    entry, _, fine = golden
    counts = Counter(f"{sd.type}/{sd.kind}/{'isolated' if sd.isolated else 'continuum'}" for sd in fine.seeds)
    for key, n in entry["counts"].items():
        if key.endswith("/isolated"):
            assert counts[key] == n, key


def test_paper_facts() -> None:
    """What the paper's figures say, as the samples were built to show it."""
    by_name = {p.name.split(".")[0]: json.loads(p.read_text()) for p in GOLDEN}
    # fig. 11: two type 1 seeds and two 2a saddles at (a² - b²)/(2ab)
    e = by_name["ellipse"]["seeds"]
    assert sorted(s["type"] for s in e) == ["1", "1", "2a", "2a"]
    assert all(
        math.isclose(s["S"], (0.06**2 - 0.04**2) / (2 * 0.06 * 0.04), rel_tol=1e-5) for s in e if s["type"] == "2a"
    )
    # figs. 6/7: a type 2a seed (a minimum with S > 0) on the vertical axis
    blob = [s for s in by_name["fig6_blob"]["seeds"] if s["kind"] == "min" and s["type"] == "2a"]
    assert len(blob) == 1 and 0.1 < blob[0]["S"] < 0.4
    # fig. 9: the perturbed wedge has one isolated 2s minimum just below tan 30°
    wedge = [s for s in by_name["wedge_perturbed"]["seeds"] if s["kind"] == "min" and s["type"] == "2s"]
    assert len(wedge) == 1 and 0.4 < wedge[0]["S"] < math.tan(math.radians(30))
    # fig. 4: four type 1 seeds on the screwdriver, the longitudinal one the least stable
    sd = [s for s in by_name["screwdriver"]["seeds"] if s["type"] == "1"]
    assert len(sd) == 4
    lengths = [abs(s["points"][0][0] - s["points"][1][0]) for s in sd]
    assert np.argmax(lengths) == len(sd) - 1  # catalogue order is rank order


def test_gear_from_dense_clockwise_points() -> None:
    """4000 clockwise samples of a 12-tooth gear: double normals to 1e-3 of the size, right classes.

    The reference is the analytic curve r(θ) = R + A tanh(σ cos 12θ) / tanh σ itself, not the fit.
    """
    rr, aa, teeth, sharp = 0.04, 0.004, 12, 1.5

    def curve(th: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c = np.cos(teeth * th)
        r = rr + aa * np.tanh(sharp * c) / np.tanh(sharp)
        dr = -aa * sharp * teeth * np.sin(teeth * th) / np.cosh(sharp * c) ** 2 / np.tanh(sharp)
        p = np.stack([r * np.cos(th), r * np.sin(th)], -1)
        dp = np.stack([dr * np.cos(th) - r * np.sin(th), dr * np.sin(th) + r * np.cos(th)], -1)
        return p, dp

    def grad_p(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        pa, da = curve(a)
        pb, db = curve(b)
        d = pb - pa
        return np.stack([-(d * da).sum(-1), (d * db).sum(-1)], -1)

    # reference double normals: sign-change cells of ∇P on a fine θ grid, then Newton
    m = 720
    th = np.arange(m) * 2 * np.pi / m
    g = grad_p(th[:, None], th[None, :])
    change = lambda z: (np.sign(z) != np.sign(np.roll(z, -1, 0))) | (np.sign(z) != np.sign(np.roll(z, -1, 1)))  # noqa: E731
    i, j = np.nonzero(change(g[..., 0]) & change(g[..., 1]))
    x = np.stack([th[i] + np.pi / m, th[j] + np.pi / m], -1)
    h = 1e-7
    for _ in range(30):
        f = grad_p(x[:, 0], x[:, 1])
        jac = np.stack(
            [
                (grad_p(x[:, 0] + h, x[:, 1]) - grad_p(x[:, 0] - h, x[:, 1])) / (2 * h),
                (grad_p(x[:, 0], x[:, 1] + h) - grad_p(x[:, 0], x[:, 1] - h)) / (2 * h),
            ],
            -1,
        )
        x = x - np.clip(np.linalg.solve(jac, f[..., None])[..., 0], -np.pi / m, np.pi / m)
    p1, d1 = curve(x[:, 0])
    p2, d2 = curve(x[:, 1])
    # θ runs counter-clockwise, so the outward normal is (t_y, -t_x) as in MATH.md
    n1 = np.stack([d1[:, 1], -d1[:, 0]], -1)
    n2 = np.stack([d2[:, 1], -d2[:, 0]], -1)
    d = p2 - p1
    ok = (np.abs(grad_p(x[:, 0], x[:, 1])).max(-1) < 1e-12) & ((n1 * d).sum(-1) < 0) & ((n2 * d).sum(-1) > 0)
    ok &= np.hypot(*d.T) > 1e-3
    ref = x[ok]
    # dedupe unordered pairs on the torus
    unique: list[np.ndarray] = []
    for r in ref:
        for q in unique:
            same = np.abs(np.angle(np.exp(1j * (r - q)))).max() < 1e-6
            swapped = np.abs(np.angle(np.exp(1j * (r[::-1] - q)))).max() < 1e-6
            if same or swapped:
                break
        else:
            unique.append(r)
    ref = np.array(unique)
    assert len(ref) % teeth == 0  # the gear's 12-fold symmetry
    # dynamic class from the Hessian of P in θ (same inertia as in arc length at a critical point)

    def pot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return 0.5 * ((curve(b)[0] - curve(a)[0]) ** 2).sum(-1)

    hh = 1e-4
    a, b = ref[:, 0], ref[:, 1]
    haa = (pot(a + hh, b) - 2 * pot(a, b) + pot(a - hh, b)) / hh**2
    hbb = (pot(a, b + hh) - 2 * pot(a, b) + pot(a, b - hh)) / hh**2
    hab = (pot(a + hh, b + hh) - pot(a + hh, b - hh) - pot(a - hh, b + hh) + pot(a - hh, b - hh)) / (4 * hh * hh)
    eig = np.linalg.eigvalsh(np.stack([np.stack([haa, hab], -1), np.stack([hab, hbb], -1)], -2))
    ref_class = np.where(eig[:, 0] > 0, "stable", np.where(eig[:, 1] < 0, "unstable", "conditional"))

    contour = load_contour(SAMPLES / "gear_points.csv")
    assert contour.input_was_clockwise
    found = [sd for sd in analyze(contour, grid=256).seeds if sd.type == "1"]
    size = contour.size
    assert len(found) == len(ref)
    ref_pts = [np.stack([curve(np.array([t]))[0][0] for t in r]) for r in ref]
    for pts, cls in zip(ref_pts, ref_class, strict=True):
        dist = [min(np.abs(sd.grasp.points - pts).max(), np.abs(sd.grasp.points[::-1] - pts).max()) for sd in found]
        k = int(np.argmin(dist))
        assert dist[k] < 1e-3 * size
        assert found[k].stability == cls
