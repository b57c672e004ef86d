"""The arm's lift simulated in MuJoCo (app.physics_lift): timing on the plan, the object's pose
in the cell from the simulated body, and the readout."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from app.arm.planner import CONTACT_HEIGHT, ObjectPose, plan_reach, to_cell
from app.physics_lift import simulate_plan
from app.views.arm_view import prism_mesh
from graspcore.contour import Contour
from graspcore.formats import load_contour
from graspcore.grasp import Grasp, evaluate_grasp
from graspcore.gripper import GripperModel

pytest.importorskip("mujoco")


@pytest.fixture(scope="module")
def ellipse() -> Contour:
    return load_contour("samples/ellipse.json")


def _u(c: Contour, e: tuple[float, float]) -> float:
    return float(c.support(np.array([e], dtype=np.float64))[1][0])


@pytest.fixture(scope="module")
def half_grasp(ellipse: Contour) -> Grasp:
    u1, u0 = _u(ellipse, (0.0, 1.0)), _u(ellipse, (0.0, -1.0))
    d = float(brentq(lambda x: evaluate_grasp(ellipse, u1, u0 + x).friction - 0.5, 0.0, 0.2, xtol=1e-14))  # type: ignore[arg-type]
    return evaluate_grasp(ellipse, u1, u0 + d)


def test_lift_follows_the_simulation(ellipse: Contour, half_grasp: Grasp) -> None:
    pose = ObjectPose(0.5, 0.1, 0.7)
    held = simulate_plan(plan_reach(ellipse, half_grasp, GripperModel(), pose=pose, mu=0.8))
    slipped = simulate_plan(plan_reach(ellipse, half_grasp, GripperModel(), pose=pose, mu=0.2))
    assert held is not None and slipped is not None
    assert held.trial.held and not slipped.trial.held
    plan = held.plan
    # the simulation starts as the fingers close and ends with the plan
    assert plan.trajectory is not None and held.start == pytest.approx(plan.trajectory.segment("close").t0)
    assert held.start + held.trial.t[-1] == pytest.approx(plan.duration, abs=2e-3)
    # at rest the node pose is the plan's placement: mesh points land on the outline in the cell
    verts, _ = prism_mesh(ellipse, plan.origin, 0.02)
    for lift, t in ((held, 0.0), (held, held.start)):
        pos, wxyz = lift.cell_pose(t)
        w, x, y, z = wxyz
        rot = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
            ]
        )
        world = verts[:50] @ rot.T + np.array(pos)
        want = to_cell(verts[:50, :2] + plan.origin, plan.pose, plan.origin)
        np.testing.assert_allclose(world[:, :2], want, atol=2e-5)
    # held: the object rises with the fingers; slipped: it ends below them
    tip_end = float(plan.fingertips_at([plan.duration])[0, 0, 2])
    z_held = held.cell_pose(plan.duration)[0][2]
    z_slip = slipped.cell_pose(plan.duration)[0][2]
    assert z_held + CONTACT_HEIGHT == pytest.approx(tip_end, abs=1e-3)
    assert z_slip + CONTACT_HEIGHT < tip_end - 0.01
    assert "agree" in held.text and "MuJoCo" in held.text
    assert "S = 0.500" in slipped.text and math.isfinite(slipped.trial.rise)


def test_unreachable_plan_has_no_simulation(ellipse: Contour) -> None:
    major = evaluate_grasp(ellipse, _u(ellipse, (1.0, 0.0)), _u(ellipse, (-1.0, 0.0)))  # 120 mm > the opening
    plan = plan_reach(ellipse, major, GripperModel(), mu=0.3)
    assert not plan.reachable and simulate_plan(plan) is None
