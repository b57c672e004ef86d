"""The arm's lift simulated in MuJoCo, in a real browser: the object node the browser draws
follows the simulation frame by frame; at μ < S it ends below the lifted fingers, at μ > S it
rises with them; the readout sets the prediction beside the outcome; the physics check of every
seed fills its column of the seed table in the background."""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from scipy.optimize import brentq

from app.arm.planner import CONTACT_HEIGHT
from app.session import Selection
from graspcore.grasp import evaluate_grasp
from tests.e2e.conftest import Tab, open_tab

# a loaded machine: the first analysis, two planned reaches each simulated and played, software
# WebGL frames; the checks themselves never loosen, only the waiting for them
pytestmark = [pytest.mark.browser, pytest.mark.timeout(900)]
OBJECT = "/arm/object"
ATTEMPTS = 3  # a click or a typed value can land while the panel re-renders: try again


@pytest.fixture(scope="module")
def tab(browser: Any, server: Any) -> Iterator[Tab]:
    """One tab for the module (the lift, then the seed table's check at the μ it left); the first
    analysis of a loaded machine can take a minute."""
    t = open_tab(browser, server, timeout=150)
    yield t
    t.app.arm.player.pause()
    t.page.close()


def _browser_pose(tab: Tab) -> np.ndarray:
    """The object node's pose as the browser holds it: x, y, z, w, x, y, z."""
    p = tab.page.evaluate(
        "(n) => { const p = window.__viserMutable.nodePoseData[n]; return p ? [...p.position, ...p.wxyz] : null; }",
        OBJECT,
    )
    assert p is not None, "the browser has no pose for the object"
    return np.array(p, dtype=np.float64)


def _half_grasp(contour: Any) -> tuple[float, float]:
    """Finger 1 at the top of the ellipse, finger 2 moved round from the bottom until S = 0.5."""
    _, u = contour.support(np.array([[0.0, 1.0], [0.0, -1.0]]))
    u1, u0 = float(u[0]), float(u[1])
    d = float(brentq(lambda x: evaluate_grasp(contour, u1, u0 + x).friction - 0.5, 0.0, 0.2, xtol=1e-14))  # type: ignore[arg-type]
    return u1, float(np.mod(u0 + d, 1.0))


def _set_mu(tab: Tab, mu: float) -> None:
    """Type μ in the panel until the session has it."""
    for _ in range(ATTEMPTS):
        tab.fill_slider(tab.app.panel.mu, mu)
        deadline = time.monotonic() + 20
        while abs(tab.app.session.snapshot().mu - mu) > 1e-9 and time.monotonic() < deadline:
            time.sleep(0.05)
        if abs(tab.app.session.snapshot().mu - mu) <= 1e-9:
            return
    raise AssertionError(f"the session never took μ = {mu}")


def _grasp_and_play(tab: Tab, timeout: float = 180.0) -> Any:
    """Click "Grasp selected" until a new plan plays; wait for its clip to end; its simulated lift."""
    arm = tab.app.arm
    old = arm.plan
    for _ in range(ATTEMPTS):
        tab.click_button(arm.grasp_button)
        deadline = time.monotonic() + timeout / ATTEMPTS
        while (arm.plan is None or arm.plan is old or not arm.player.playing) and time.monotonic() < deadline:
            time.sleep(0.02)
        if arm.plan is not None and arm.plan is not old:
            break
    assert arm.plan is not None and arm.plan is not old, "no new plan after clicking Grasp selected"
    deadline = time.monotonic() + timeout
    # the plan is published before its lift is simulated; then it plays to the end
    while (arm.physics.lift is None or arm.physics.lift.plan is not arm.plan or arm.player.playing) and (
        time.monotonic() < deadline
    ):
        time.sleep(0.05)
    assert arm.plan.reachable and arm.physics.lift is not None and arm.physics.lift.plan is arm.plan
    assert not arm.player.playing and arm.player.t == pytest.approx(arm.plan.duration)
    return arm.physics.lift


def _wait_pose(tab: Tab, want: np.ndarray, timeout: float = 90.0) -> np.ndarray:
    """The browser's pose of the object once it equals ``want`` (or the last one seen)."""
    deadline = time.monotonic() + timeout
    got = _browser_pose(tab)
    while time.monotonic() < deadline:
        got = _browser_pose(tab)
        if np.allclose(got[:3], want[:3], atol=2e-4) and abs(abs(float(got[3:] @ want[3:])) - 1) < 1e-5:
            break
        tab.page.wait_for_timeout(100)
    return got


def test_lift_follows_the_simulation(tab: Tab) -> None:
    app = tab.app
    arm = app.arm
    contour = app.session.snapshot().contour
    u1, u2 = _half_grasp(contour)
    _set_mu(tab, 0.2)
    app.session.select(Selection(u=(u1, u2), source="contour"))
    arm.kick()
    assert arm.wait_idle(60)
    arm.player.speed = 2.0
    tab.page.set_viewport_size({"width": 640, "height": 420})  # software WebGL: keep the browser light
    # μ = 0.2 < S = 0.5: the simulation lets it fall out, and the browser shows it below the fingers
    low = _grasp_and_play(tab)
    assert not low.trial.held and not low.trial.predicted_hold
    plan = low.plan
    want = np.r_[low.cell_pose(plan.duration)[0], low.cell_pose(plan.duration)[1]]
    got = _wait_pose(tab, want)
    np.testing.assert_allclose(got[:3], want[:3], atol=2e-4)  # the browser holds the simulated pose
    tip = float(plan.fingertips_at([plan.duration])[0, 0, 2])  # both fingertips end at the lift height
    assert got[2] + CONTACT_HEIGHT < tip - 0.01, (got, tip)
    tab.wait_text("MuJoCo", timeout=60)
    assert "Blake's test" in arm.readout.content and low.trial.outcome in arm.readout.content
    # mid-lift, frame by frame: seek into the lift and the browser shows the simulation's pose there
    lift = plan.trajectory.segment("lift")
    for f in (0.3, 0.6):
        t = lift.t0 + f * lift.duration
        arm.player.seek(t)
        want_t = np.r_[low.cell_pose(t)[0], low.cell_pose(t)[1]]
        np.testing.assert_allclose(_wait_pose(tab, want_t)[:3], want_t[:3], atol=2e-4)
    # μ = 0.8 > S: the same grasp is lifted with the fingers
    _set_mu(tab, 0.8)
    assert arm.wait_idle(60)
    high = _grasp_and_play(tab)
    assert high.trial.held
    want = np.r_[high.cell_pose(high.plan.duration)[0], high.cell_pose(high.plan.duration)[1]]
    got = _wait_pose(tab, want)
    np.testing.assert_allclose(got[:3], want[:3], atol=2e-4)
    assert got[2] + CONTACT_HEIGHT == pytest.approx(tip, abs=1e-3)
    arm.player.speed = 1.0


def test_physics_check_fills_the_seed_table(tab: Tab) -> None:
    arm = tab.app.arm
    for _ in range(ATTEMPTS):
        tab.click_button(arm.physics.check_box)
        deadline = time.monotonic() + 20
        while not arm.physics.enabled_check and time.monotonic() < deadline:
            time.sleep(0.05)
        if arm.physics.enabled_check:
            break
    assert arm.physics.enabled_check
    tab.wait_text("Physics check at μ", timeout=120)
    tab.wait_text("seeds held", timeout=240)
    tab.wait_text("| MuJoCo held", timeout=120)  # the seed table's column, from the background check
    verdicts = arm.physics.verdicts()
    res = tab.app.result
    assert res is not None and len(verdicts) == len(res.seeds)
    # the type 1 seeds (S = 0) hold when the finger fits
    for sd in res.seeds:
        v = verdicts[int(sd.rank)]
        if sd.type == "1" and v.outcome != "—":
            assert v.outcome == "held"
