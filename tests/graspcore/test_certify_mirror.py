"""The mirror lemma (graspcore.certify.mirror; MATH.md, "Mirror lemma (2s)"): 2s roots on a
mirror-pair line where a second branch of the symmetric set crosses it."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from graspcore.analysis import Analysis, analyze
from graspcore.certify import Certificate
from graspcore.certify.balls import SplineBalls, dual_jets
from graspcore.certify.mirror import MirrorLemma, exact_mirror_lines
from graspcore.certify.systems import system
from graspcore.certify.verify import Verifier, _mirror_unique, verify
from graspcore.formats import load_contour

SAMPLES = Path(__file__).resolve().parents[2] / "samples"
ROOT_P = 20.08298702800356  # wedge_perturbed's on-line root (p, 62 - p), by the secant on G along the line


@pytest.fixture(scope="module")
def perturbed() -> tuple[Analysis, Certificate]:
    a = analyze(load_contour(SAMPLES / "wedge_perturbed.json"))
    return a, a.certify(("2s",))


def _balls() -> SplineBalls:
    c = load_contour(SAMPLES / "wedge_perturbed.json")
    return SplineBalls(np.asarray(c.control_points).tolist(), c.degree)


def _f_and_g_on_line(balls: SplineBalls, p: float) -> tuple[float, float]:
    """F = ∂f1/∂ν = ∂f1/∂p + ∂f1/∂q and G at the line point (p, 62 - p)."""
    f1, g = system("2s", dual_jets(balls.jets(p, p, 3), True), dual_jets(balls.jets(62 - p, 62 - p, 3), False))
    return float((f1.da() + f1.db()).mid()), float(g.v.mid())


def test_exact_mirror_lines_of_the_samples() -> None:
    assert exact_mirror_lines(load_contour(SAMPLES / "wedge_perturbed.json")) == [0.0]
    assert exact_mirror_lines(load_contour(SAMPLES / "ellipse.json")) == [0.0, 32.0]
    assert exact_mirror_lines(load_contour(SAMPLES / "kidney.json")) == []


def test_on_the_line_g_is_a_multiple_of_f_through_the_branch_point() -> None:
    """G = K F along the line (the angle argument): G / F stays ~1.0548e-6 through F's zero,
    where both vanish, while at the other on-line root (8.528, 53.472) F = 1.59e-8 stays away from 0."""
    balls = _balls()
    pairs = [_f_and_g_on_line(balls, ROOT_P + d) for d in (-1e-4, -1e-6, 1e-6, 1e-4)]
    ratios = [g / f for f, g in pairs]
    assert np.allclose(ratios, 1.0548e-6, rtol=2e-3)
    f, g = _f_and_g_on_line(balls, ROOT_P)
    assert abs(f) < 1e-20 and abs(g) < 1e-26
    f, _ = _f_and_g_on_line(balls, 8.52764668480631)
    assert f == pytest.approx(1.5925e-8, rel=1e-3)


def test_the_lemma_isolates_the_branch_point_and_refuses_a_region_across_a_knot() -> None:
    lemma = MirrorLemma(_balls(), [0.0])
    tau = ROOT_P - 31.0
    for h in (1e-3, 1e-5):
        reg = lemma.prove(62.0, tau - h, tau + h, h)
        assert reg is not None and reg.p_lo is not None and reg.p_hi is not None
        assert reg.p_lo <= ROOT_P + 1e-13 and reg.p_hi >= ROOT_P - 1e-13 and reg.p_hi - reg.p_lo <= 1e-13
        r = reg.root_box()
        assert r[2] <= 62.0 - ROOT_P + 1e-13 and r[3] >= 62.0 - ROOT_P - 1e-13
        sq = reg.square()  # an axis box about the root inside the region
        assert sq[0] < r[0] and r[1] < sq[1] and sq[1] - sq[0] == pytest.approx(2 * h, rel=1e-2)
    # a region off the root along the line: F keeps its sign there
    assert lemma.prove(62.0, tau + 2e-3, tau + 4e-3, 1e-3) is None
    # a region about the branch point across the knot g = 20: r‴ jumps there, the branch
    # lemma is not tried, and the regular one fails (F holds 0)
    assert lemma.prove(62.0, tau - 0.1, tau + 0.1, 0.1) is None
    # about the knot point (20, 42) itself F = 3.9e-8 ≠ 0: the regular lemma, no root there
    reg = lemma.prove(62.0, 20.0 - 31.0 - 1e-3, 20.0 - 31.0 + 1e-3, 1e-3)
    assert reg is not None and reg.p_lo is None


def test_the_regular_lemma_at_the_wedge_knot_points() -> None:
    """The wedge's sides are straight (κ = 0) from knots on: on the line G crosses 0 exactly
    at the knot point (6, 56) (c1 = c2 = 0 there), just past (20, 42), and stays >= 5.9e-24 at
    (3, 59); F = ∂f1/∂ν ≠ 0 at all three, so the roots near them are G's zeros on the line."""
    c = load_contour(SAMPLES / "wedge.json")
    lemma = MirrorLemma(SplineBalls(np.asarray(c.control_points).tolist(), c.degree), [0.0])
    got = {}
    for knot in (3.0, 6.0, 20.0):
        tau = knot - 31.0 + 1.234e-6
        reg = lemma.prove(62.0, tau - 1e-4, tau + 1e-4, 1e-4)
        assert reg is not None
        got[knot] = (reg.p_lo, reg.p_hi)
    assert got[3.0] == (None, None)
    lo, hi = got[6.0]
    assert lo is not None and hi is not None and lo <= 6.0 <= hi and hi - lo <= 2e-13
    lo, hi = got[20.0]
    assert lo is not None and hi is not None and hi - lo <= 2e-13 and lo - 20.0 == pytest.approx(1.67e-10, rel=1e-2)


def _mirror_boxes(a: Analysis, cert: Certificate) -> list[Any]:
    seed = next(i for i, sd in enumerate(a.seeds) if sd.type == "2s" and abs(sd.grasp.u[0] * 62 - 20.083) < 1e-3)
    return [b for b in cert.boxes if b.seed == seed]


def test_wedge_perturbed_2s_has_no_unknown_box_and_its_on_line_seed_is_in_a_unique_box(
    perturbed: tuple[Analysis, Certificate],
) -> None:
    a, cert = perturbed
    assert cert.unknown == 0 and not any(b.status == "unknown" for b in cert.boxes)
    # 20 unique boxes: 10 roots in both finger orders, three of them on the line by the lemma, and
    # the seed at (0.750, 61.250) in the type 2 band, on the line (examined since issue 27's band work)
    assert sum(b.status == "unique" for b in cert.boxes) == 20
    boxes = _mirror_boxes(a, cert)
    assert len(boxes) == 2 and all(b.status == "unique" for b in boxes)
    for b in boxes:
        g = b.g if b.g[0, 0] < 30 else b.g[::-1]
        assert g[0, 0] <= ROOT_P <= g[0, 1] and g[1, 0] <= 62 - ROOT_P <= g[1, 1]
        assert float(np.max(b.g[:, 1] - b.g[:, 0])) <= 1e-9
    # complete: every 2s seed sits in a unique box, the one in the type 2 band too
    assert cert.complete
    assert all(i in cert.certified_seeds for i, sd in enumerate(a.seeds) if sd.type == "2s")
    band = [
        b
        for b in cert.boxes
        if b.seed is not None and abs(((b.g[1, 0] - b.g[0, 0]) + 31.0) % 62.0 - 31.0) < 2.0  # q - p within 2 spans
    ]
    assert len(band) == 2 and all(b.status == "unique" for b in band)
    index = band[0].seed
    assert index is not None
    g = np.sort(np.asarray(a.seeds[index].grasp.u) * 62)
    assert g[0] == pytest.approx(0.75, abs=1e-3) and abs(g[0] + g[1] - 62.0) < 1e-12
    assert all(float(np.max(b.g[:, 1] - b.g[:, 0])) <= 1e-9 for b in band)


def test_the_verifier_reproves_the_lemma_and_rejects_a_box_moved_along_the_line(
    perturbed: tuple[Analysis, Certificate],
) -> None:
    a, cert = perturbed
    data = a.to_dict()
    data["certificate"] = cert.to_dict()
    # the band's cover is test_certify_band's; here, for time, the verifier leaves the 2 spans
    # about the diagonal out as it did before the band was examined (a band it accepts)
    data["certificate"]["band_spans"] = 2.0
    old = __import__("flint").ctx.prec
    __import__("flint").ctx.prec = 128
    try:
        ver = Verifier(data)
        narrow = (ROOT_P - 1e-12, ROOT_P + 1e-12, 62 - ROOT_P - 1e-12, 62 - ROOT_P + 1e-12)
        zone = _mirror_unique(ver, narrow, narrow)
        assert zone is not None and zone[0] < ROOT_P < zone[1] and zone[1] - zone[0] == pytest.approx(2e-3)
        # moved 1e-9 spans along the line: F keeps its sign inside it
        moved = (narrow[0] + 1e-9, narrow[1] + 1e-9, narrow[2] - 1e-9, narrow[3] - 1e-9)
        assert _mirror_unique(ver, moved, moved) is None
    finally:
        __import__("flint").ctx.prec = old
    seed = _mirror_boxes(a, cert)[0].seed
    i = next(k for k, b in enumerate(cert.boxes) if b.seed == seed)
    tampered: Any = copy.deepcopy(data)
    s = tampered["certificate"]["boxes"][i]["s"]
    big_l = a.contour.perimeter
    s[0] = [x + 3e-8 * big_l for x in s[0]]
    s[1] = [x - 3e-8 * big_l for x in s[1]]
    rep = verify(tampered)
    assert any(p.startswith(f"type 2s box s = {s}") and "Krawczyk" in p for p in rep.problems)
    # the untampered certificate: every unique box re-proved, the torus covered, and every box
    # narrow (the analysis' seeds at the branch points, polished, sit on their roots)
    rep = verify(data)
    assert rep.unique_checked == 20  # the band seed's two boxes too
    assert rep.problems == [] and rep.ok


def test_an_unknown_box_at_a_knot_point_of_the_line_says_why_the_lemma_does_not_apply() -> None:
    from graspcore.certify import _mirror_reasons
    from graspcore.certify.solver import Leaf

    wedge = load_contour(SAMPLES / "wedge.json")
    at_knot = (2.9999924728537124, 3.0000072548056167, 58.99999080392366, 59.00000558587556)
    in_span = (20.082932574477248, 20.08318386765962, 41.916814191069655, 41.91706548425203)
    got = _mirror_reasons(wedge, [Leaf("2s", "unknown", b, b, "singular") for b in (at_knot, in_span)])
    assert got[0].reason.startswith("on the mirror pairs g1 + g2 = 0") and "(g1, g2) = (3, 59)" in got[0].reason
    assert got[1].reason.startswith("on the mirror pairs") and "knot point" not in got[1].reason


def test_the_verifier_reproves_the_regular_lemma_at_the_wedge_knot_point() -> None:
    """The root on the knot point (6, 56): Krawczyk cannot prove it (the Jacobian jumps
    there), the verifier's own regular lemma does; a box moved 1e-9 spans along the line is
    rejected."""
    a = analyze(load_contour(SAMPLES / "wedge.json"))
    data = a.to_dict()
    data["certificate"] = {"boxes": [], "systems": ["2s"]}
    old = __import__("flint").ctx.prec
    __import__("flint").ctx.prec = 128
    try:
        ver = Verifier(data)
        box = (6.0 - 5e-14, 6.0 + 5e-14, 56.0 - 5e-14, 56.0 + 5e-14)
        assert not ver.krawczyk("2s", box)[0]
        zone = _mirror_unique(ver, box, box)
        assert zone is not None and zone[0] < 6.0 < zone[1] and zone[1] - zone[0] == pytest.approx(2e-3)
        moved = (box[0] + 1e-9, box[1] + 1e-9, box[2] - 1e-9, box[3] - 1e-9)
        assert _mirror_unique(ver, moved, moved) is None
    finally:
        __import__("flint").ctx.prec = old


def test_wedge_2s_has_no_unknown_box_and_its_knot_root_holds_the_seed_there() -> None:
    a = analyze(load_contour(SAMPLES / "wedge.json"))
    cert = a.certify(("2s",))
    assert cert.unknown == 0 and not any(b.status == "unknown" for b in cert.boxes)
    at_knot = [b for b in cert.boxes if b.g[0, 0] <= 6.0 <= b.g[0, 1] and b.g[1, 0] <= 56.0 <= b.g[1, 1]]
    assert len(at_knot) == 1 and at_knot[0].status == "unique"
    index = at_knot[0].seed
    assert index is not None
    seed = a.seeds[index]  # polished onto the knot point (it stalled 4.3e-7 spans from it)
    assert np.allclose(np.asarray(seed.grasp.u) * 62, [6.0, 56.0], atol=1e-12)
    assert float(np.max(at_knot[0].g[:, 1] - at_knot[0].g[:, 0])) <= 1e-9
    # and none at (3, 59): G >= 5.9e-24 along the line there
    assert not any(b.g[0, 0] <= 3.0 <= b.g[0, 1] and b.g[1, 0] <= 59.0 <= b.g[1, 1] for b in cert.boxes)


def _point_box(g: np.ndarray) -> tuple[float, float, float, float]:
    return (float(g[0]), float(g[0]), float(g[1]), float(g[1]))


def test_the_region_about_the_screwdriver_branch_point_shows_two_seeds_are_no_roots() -> None:
    """The screwdriver's branch point on g1 + g2 = 48 is the one root of the region
    |τ - τ0| <= 1e-3, |ν| <= 1e-3. The analysis used to report two more 2s seeds there, ν = ∓1.1e-4
    off the line, where f1 and G are small but proven non-zero (not roots: Newton stalled at a
    singular root); polished, they fall on the branch point and are merged: the analysis now
    reports one seed in the region, on the root to 1e-12 spans."""
    c = load_contour(SAMPLES / "screwdriver.json")
    a = analyze(c)
    balls = SplineBalls(np.asarray(c.control_points).tolist(), c.degree)
    root_p = 22.997183398089
    tau = (root_p - (48.0 - root_p)) / 2
    reg = MirrorLemma(balls, [0.0]).prove(48.0, tau - 1e-3, tau + 1e-3, 1e-3)
    assert reg is not None and reg.p_lo is not None and reg.p_hi is not None
    assert reg.p_lo == pytest.approx(root_p, abs=1e-11) and reg.p_hi - reg.p_lo <= 1e-13
    # the two former seeds (u of the analysis before the polish, times 48)
    former = [(0.4791057209839566 * 48, 0.5208897460429988 * 48), (0.4791103232745297 * 48, 0.5208943483341079 * 48)]
    for p, q in former:
        assert abs((p + q - 48) / 2) == pytest.approx(1.1e-4, rel=0.05)
        assert reg.covers((p, p, q, q))
        f1, crit = system("2s", balls.jets(p, p, 3), balls.jets(q, q, 3))
        assert not f1.contains(0) and not crit.contains(0)
        assert abs(float(f1.mid())) < 1e-21 and abs(float(crit.mid())) < 1e-24
    inside = [sd for sd in a.seeds if sd.type == "2s" and reg.covers(_point_box(np.asarray(sd.grasp.u) * 48))]
    assert len(inside) == 1
    p, q = np.asarray(inside[0].grasp.u) * 48
    assert reg.p_lo - 1e-12 <= p <= reg.p_hi + 1e-12 and abs(p + q - 48.0) <= 1e-12
