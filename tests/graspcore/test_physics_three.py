"""The thumb-and-pair gripper in MuJoCo (graspcore.physics.three): held where μ* is clearly below
μ, not held where it is clearly above, on the rectangle of MATH.md whose μ* is known by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from graspcore.errors import ContourError
from graspcore.path import Path
from graspcore.physics.three import ThreeFingerModel, build_three_model, fit_problem, run_three_trial, three_grasp

pytest.importorskip("mujoco")
W, H, D = 0.06, 0.03, 0.02  # the rectangle (m) and the pair's spacing


@pytest.fixture(scope="module")
def rect() -> ThreeFingerModel:
    return build_three_model(Path.polygon([[0, 0], [W, 0], [W, H], [0, H]]).to_contour())


def _grasp(tm: ThreeFingerModel, a: float, b: float):
    """The thumb at x = a on the bottom face, the pair centred at x = b on the top face."""
    return three_grasp(tm.contour, a, W + H + (W - b), D)


@pytest.mark.parametrize(
    ("a", "b", "mu", "mu_star", "held"),
    [
        (0.030, 0.035, 0.1, 0.0, True),  # inside the band |a − b| < d/2: frictionless equilibrium
        (0.020, 0.040, 0.1, 1 / 3, False),  # μ* = (|a − b| − d/2)/H
        (0.020, 0.040, 0.5, 1 / 3, True),
        (0.015, 0.045, 0.8, 2 / 3, True),
    ],
)
def test_held_when_mu_star_is_clearly_below_mu(
    rect: ThreeFingerModel, a: float, b: float, mu: float, mu_star: float, held: bool
) -> None:
    g = _grasp(rect, a, b)
    assert g.mu_star == pytest.approx(mu_star, abs=1e-12)
    r = run_three_trial(rect, g, mu, force=40 * rect.mass.mass * 9.81)
    assert r.predicted_hold == held
    assert r.held == held, r.outcome
    if held:
        assert r.rise > 0.049 and math.degrees(r.rotation) < 1.0 and np.all(r.slip < 5e-4)
        assert all(r.touching) and r.penetration < 5e-4
    else:
        assert math.degrees(r.rotation) > 5.0  # the object turned in the fingers as the squeeze came on


def test_fingers_that_cannot_sit_are_refused(rect: ThreeFingerModel) -> None:
    # the thumb on the pair's face: it would not push into the object along the squeeze
    g = three_grasp(rect.contour, W + H + 0.01, W + H + 0.04, D)
    assert fit_problem(rect.contour, g, rect.gripper) is not None
    with pytest.raises(ContourError, match="cannot sit"):
        run_three_trial(rect, g, 0.5)
    # a spacing below the fingers' diameter: their sections overlap
    g = three_grasp(rect.contour, 0.03, W + H + 0.03, 0.005)
    assert "overlap" in str(fit_problem(rect.contour, g, rect.gripper))


def test_cli_simulates_one_grasp(tmp_path) -> None:
    import json

    from graspcore.cli import main

    f = tmp_path / "rect.json"
    f.write_text(json.dumps({"kind": "polygon", "vertices": [[0, 0], [W, 0], [W, H], [0, H]]}))
    out = tmp_path / "g.json"
    # the thumb at x = 0.03 below, the pair centred at x = 0.035 above: inside the band
    argv = ["three", str(f), "--spacing", str(D), "--grasp", "0.03", "0.115", "--simulate", "--mu", "0.2"]
    assert main([*argv, "--json", str(out)]) == 0
    sim = json.loads(out.read_text())["simulation"]
    assert sim["held"] is True and sim["predicted_hold"] is True and len(sim["slip_mm"]) == 3
    assert main(["three", str(f), "--spacing", str(D), "--simulate"]) == 2  # --simulate needs --grasp


def test_batch_simulates_the_best_thumb_pair_seed(tmp_path) -> None:
    import json

    from graspcore.batch.rows import load_simulator, part_rows
    from graspcore.batch.spec import spec_from_dict

    f = tmp_path / "rect.json"
    f.write_text(json.dumps({"kind": "polygon", "vertices": [[0, 0], [W, 0], [W, H], [0, H]]}))
    spec = spec_from_dict("tp", {"finger": "thumb_pair", "spacing": D, "mu": 0.3, "force": 15.0})
    (row,) = part_rows("rect", str(f), (spec,), "s", 16, simulate=load_simulator())
    # the best seed is a band's centre (μ* = 0, shares 1/2, 1/4, 1/4): held
    assert row["error"] is None and row["best_S"] == 0.0 and row["sim_held"] is True
    assert "simulated the best seed" in row["best_reachable_reason"]
