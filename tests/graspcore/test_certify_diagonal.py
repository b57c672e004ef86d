"""The diagonal quotient of the 2s field (MATH.md, "Certified seeds", "Diagonal quotient (2s)"):
f1 = h⁴ Q exactly, its box enclosures hold every sampled value, it excludes between the
vertices and not across one, and the verifier proves the same lemma in its own code."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from flint import arb, ctx

from graspcore.analysis import analyze
from graspcore.certify.balls import SplineBalls
from graspcore.certify.diagonal import DiagonalQuotient
from graspcore.certify.systems import system
from graspcore.certify.verify import Verifier, _quotient_enclosure, verify
from graspcore.contour import Contour
from graspcore.formats import load_contour

SAMPLES = Path(__file__).resolve().parents[2] / "samples"


def _quartic() -> Contour:
    """A degree-4 spline (the hull form of the means)."""
    t = np.linspace(0.0, 2.0 * np.pi, 24, endpoint=False)
    pts = np.stack([0.05 * np.cos(t) + 0.01 * np.cos(2 * t), 0.03 * np.sin(t)], axis=1)
    return Contour.from_control_points(pts, 4)


def _f1_over_h4(balls: SplineBalls, p: float, q: float) -> float:
    f1 = system("2s", balls.jets(p, p, 3), balls.jets(q, q, 3))[0]
    return float(f1.mid()) / (q - p) ** 4


@pytest.mark.parametrize("which", ["kidney", "quartic"])
def test_quotient_encloses_f1_over_h4_on_boxes_across_knots(which: str) -> None:
    c = load_contour(SAMPLES / "kidney.json") if which == "kidney" else _quartic()
    balls = SplineBalls(c.control_points.tolist(), c.degree)
    dq = DiagonalQuotient(balls)
    n = balls.n
    rng = np.random.default_rng(7)
    for _ in range(12):
        j = int(rng.integers(0, n))
        p0 = j + float(rng.uniform(0.0, 0.6))
        p1 = min(j + 1.0, p0 + float(rng.uniform(0.01, 0.4)))
        q0 = p1 + float(rng.uniform(0.5, 4.0))
        q1 = q0 + float(rng.uniform(0.01, 1.5))  # often across one or two knots
        for enclose in (dq.enclose, dq.enclose_centred):
            box = enclose(j, p0, p1, q0, q1, lambda lo, hi: balls.jets(lo, hi, 3))
            for p in np.linspace(p0, p1, 5):
                for q in np.linspace(q0, q1, 7):
                    got = _f1_over_h4(balls, float(p), float(q))  # the float quotient, to ~1e-12
                    assert abs(got - float(box.mid())) <= float(box.rad()) + 1e-12 * abs(got)


def test_quotient_at_a_point_is_f1_over_h4_and_tends_to_minus_v5_kappa_prime_over_6() -> None:
    c = load_contour(SAMPLES / "kidney.json")
    balls = SplineBalls(c.control_points.tolist(), c.degree)
    dq = DiagonalQuotient(balls)

    def jets(lo: float, hi: float) -> list:
        return balls.jets(lo, hi, 3)

    p = 11.3
    for h in (3.7, 0.9, 0.01):
        q = p + h
        quot = dq.enclose(11, p, p, q, q, jets)
        f1 = system("2s", balls.jets(p, p, 3), balls.jets(q, q, 3))[0]
        assert (quot * arb(h) ** 4).overlaps(f1)
    # the limit h -> 0: -|a|^2 a x r'''/6 + (a.b)(a x b)/2 = -v^5 kappa'/6 (kappa' in g)
    r = balls.jets(p, p, 3)
    (ax, ay), (bx, by), (cx, cy) = (tuple(float(x.mid()) for x in r[o]) for o in (1, 2, 3))
    aa, axb, ab = ax * ax + ay * ay, ax * by - ay * bx, ax * bx + ay * by
    kappa_prime = (ax * cy - ay * cx) / aa**1.5 - 3.0 * axb * ab / aa**2.5
    limit = -(aa**2.5) * kappa_prime / 6.0
    assert float(dq.enclose(11, p, p, p + 1e-4, p + 1e-4, jets).mid()) == pytest.approx(limit, rel=1e-3)


def test_excluded_between_the_ellipse_vertices_and_not_across_one_solver_and_verifier_alike() -> None:
    """The ellipse sample's vertices lie at g = 0, n/4, n/2, 3n/4 (its axes): between two, a
    box of fingers 2.5-3.5 spans apart holds no 2s root and both tests exclude it whole; a box
    whose midpoints straddle the vertex g = 0 holds the field's sign change (sampled), and
    neither may exclude it."""
    a = analyze(load_contour(SAMPLES / "ellipse.json"))
    balls = SplineBalls(a.contour.control_points.tolist(), 3)
    dq = DiagonalQuotient(balls)
    data = a.to_dict()
    data["certificate"] = {"boxes": []}
    ver = Verifier(data)

    def jets(lo: float, hi: float) -> list:
        return balls.jets(lo, hi, 3)

    between = (20.1, 20.9, 23.1, 23.9)  # h in [2.2, 3.8], midpoints 21.6-22.4 (vertices at 16, 32)
    across = (61.5, 63.0, 65.5, 67.0)  # h in [2.5, 5.5], midpoints 63.5-65: across g = 64 = 0
    ps, qs = np.linspace(across[0], across[1], 9), np.linspace(across[2], across[3], 9)
    vals = [_f1_over_h4(balls, float(p), float(q) % 64) for p in ps for q in qs]
    assert min(vals) < 0.0 < max(vals)
    assert dq.excludes(between, jets) and not dq.excludes(across, jets)
    old = ctx.prec
    ctx.prec = 128  # the verifier's precision
    try:
        assert ver._quotient_settles(between) and not ver._quotient_settles(across)
        for p, q in ((20.3, 23.5), (5.7, 9.9), (61.2, 66.1)):  # its own Q at points is f1 / h^4
            got = _quotient_enclosure(ver, int(p), p, p, q, q)
            assert got is not None
            assert got.overlaps(system("2s", balls.jets(p, p, 3), balls.jets(q % 64, q % 64, 3))[0] / arb(q - p) ** 4)
        # the fingers exchanged (q behind p) and read on the next turn of the torus
        assert ver._quotient_settles((23.1, 23.9, 20.1, 20.9))
        assert ver._quotient_settles((20.1, 20.9, 23.1 - 64.0, 23.9 - 64.0))
    finally:
        ctx.prec = old
    assert dq.excludes((23.1, 23.9, 20.1, 20.9), jets) and dq.excludes((20.1, 20.9, 23.1 - 64.0, 23.9 - 64.0), jets)


def test_a_2s_certificate_with_the_quotient_is_complete_and_verified() -> None:
    """A 20-point blob without mirror symmetry: its one 2s seed in its two unique boxes (one per
    finger order), complete; the verifier's own cover (with its own quotient) accepts it."""
    t = np.linspace(0.0, 2.0 * np.pi, 20, endpoint=False)
    r = 0.04 * (1.0 + 0.15 * np.cos(2.0 * t + 0.3) + 0.08 * np.sin(3.0 * t))
    a = analyze(Contour.from_control_points(np.stack([1.3 * r * np.cos(t), r * np.sin(t)], axis=1), 3))
    cert = a.certify(("2s",))
    assert cert.complete and cert.unknown == 0
    assert [b.status for b in cert.boxes] == ["unique", "unique"]
    assert sum(sd.type == "2s" for sd in a.seeds) == 1
    data = a.to_dict()
    data["certificate"] = cert.to_dict()
    rep = verify(data)
    assert rep.ok, rep.problems
