"""Degenerate control polygons, one by one: each is analysed correctly or refused with a reason.

Every case runs under pytest-timeout (a hang fails the test instead of stalling the suite);
the random and adversarial fuzzing of the same property is in ``tests/fuzzing.py``
(``scripts/fuzz`` for thousands of cases, ``tests/test_fuzz_targets.py`` for a short run).
"""

from __future__ import annotations

import numpy as np
import pytest

from graspcore.analysis import analyze
from graspcore.contour import Contour, fit_points
from graspcore.errors import ContourError
from tests.conftest import star_contour
from tests.fuzzing import check_polygon


def _ellipse(n: int, aspect: float = 1.0) -> np.ndarray:
    t = 2 * np.pi * np.arange(n) / n
    return np.c_[np.cos(t), aspect * np.sin(t)] * 0.05


def _case(name: str) -> np.ndarray:
    p = _ellipse(8)
    if name == "collinear":
        p[:, 1] = 0.0
    elif name == "nearly-collinear":
        p[:4, 1] = 1e-13
    elif name == "coincident":
        p[3] = p[2]
    elif name == "nearly-coincident":
        p[3] = p[2] + 1e-9
    elif name == "all-coincident":
        p[:] = p[0]
    elif name == "tiny":
        p *= 1e-10
    elif name == "small":
        p *= 1e-7
    elif name == "large":
        p *= 1e6
    elif name == "huge":
        p *= 1e10
    elif name == "spike":
        p[2] *= 30
    elif name == "bump":
        p[2] *= 3
    elif name == "crossing":
        p = _ellipse(16)
        p[:8, 0] *= -1.01
    elif name == "near-crossing":
        p = _ellipse(16)
        p[:8, 0] *= -0.99
    elif name == "pinched":
        t = 2 * np.pi * np.arange(32) / 32
        p = _ellipse(32)
        p[:, 1] *= 0.01 + 0.99 * np.abs(np.cos(t))
    elif name == "four":
        p = _ellipse(4, 0.6)
    elif name == "four-hundred":
        p = _ellipse(400, 0.6)
    elif name == "needle":
        p = _ellipse(16, 1e-6)
    elif name == "zigzag":
        p = _ellipse(40) * (1 + 0.5 * (-1.0) ** np.arange(40))[:, None]
    elif name == "far-from-origin":
        p = p + 1e4
    elif name == "circle":
        p = _ellipse(64)
    elif name == "clockwise":
        p = _ellipse(12, 0.7)[::-1].copy()
    return p


REFUSED = {
    "collinear": "no area",
    "coincident": "coincide",
    "all-coincident": "",
    "tiny": "outside the supported range",
    "huge": "outside the supported range",
    "crossing": "crosses itself",
    "near-crossing": "crosses itself",
    "far-from-origin": "too far for double precision",
    "needle": "bends too sharply for double precision",
}
ANALYSED = [
    "nearly-collinear", "nearly-coincident", "small", "large", "bump", "pinched", "four", "four-hundred",
    "circle", "clockwise", "spike", "zigzag",
]  # fmt: skip
# spike and zigzag were refused ("bends too sharply") until the seed grid refined itself at
# tight bends (analysis.seed_nodes); the needle (b/a = 1e-6) still is, for double precision:
# its tips turn a radian within 1.6e-7 of the spline parameter


@pytest.mark.timeout(60)
@pytest.mark.parametrize("name", sorted(REFUSED))
def test_refused_with_a_reason(name: str) -> None:
    with pytest.raises(ContourError) as info:
        analyze(Contour.from_control_points(_case(name)), grid=32)
    text = str(info.value)
    assert REFUSED[name] in text and "\n" not in text and text


@pytest.mark.timeout(60)
@pytest.mark.parametrize("name", ANALYSED)
def test_analysed_correctly(name: str) -> None:
    check_polygon((_case(name), 3))
    c = Contour.from_control_points(_case(name))
    assert c.signed_area > 0 and c.input_was_clockwise == (name == "clockwise")


# found by scripts/fuzz: the control polygon folds back at P1 -> P2 -> P3, and the curve has a
# near-cusp (kappa ~ 2.5e12 1/m) between two dense samples, where kappa looks like 4e3 1/m;
# it must be refused, not analysed with its hull type 1 seed at the tip lost: its tip turns a
# radian within 8.7e-7 of the spline parameter, beyond what the seed Newton resolves
NEAR_CUSP = [
    [0.01, 0.0], [0.005, 1.9905238219512585e-47], [0.0012493896981064206, 3.90561424816576e-05],
    [0.003290934607088898, 0.0017978457697657613], [0.002026133647005524, 0.0031555161930296115],
    [-0.002451163578238545, -0.0028380093574047307], [0.00375, -4.249154173235985e-18],
]  # fmt: skip


@pytest.mark.timeout(60)
def test_a_near_cusp_between_samples_is_refused() -> None:
    c = Contour.from_control_points(NEAR_CUSP)
    with pytest.raises(ContourError, match="bends too sharply for double precision"):
        analyze(c, grid=32)


@pytest.mark.timeout(120)
def test_scale_does_not_change_the_seeds() -> None:
    """The same shape at 1e-6 and 1e6 times its size: the same seeds, friction to 1e-6."""
    base = np.asarray(star_contour(3).control_points)
    sigs = []
    for k in (1e-6, 1.0, 1e6):
        an = analyze(Contour.from_control_points(base * k), grid=32)
        sigs.append(sorted((sd.type, sd.kind, round(float(sd.grasp.friction), 6)) for sd in an.seeds))
    assert sigs[0] == sigs[1] == sigs[2]


@pytest.mark.timeout(60)
def test_far_from_origin_is_refused_before_precision_is_lost() -> None:
    """A 14 cm shape 1e3 m away still analyses like at the origin; 1e5 times its size away, it
    is refused (areas and orientations there are dominated by rounding)."""
    base = np.asarray(star_contour(3).control_points)
    near = analyze(Contour.from_control_points(base), grid=32)
    moved = analyze(Contour.from_control_points(base + 1e2), grid=32)
    sig = [sorted((sd.type, round(float(sd.grasp.friction), 5)) for sd in a.seeds) for a in (near, moved)]
    assert sig[0] == sig[1]
    for make in (Contour.from_control_points, lambda p: fit_points(p).contour):
        with pytest.raises(ContourError, match="too far for double precision"):
            make(_ellipse(64) + 1e5)
