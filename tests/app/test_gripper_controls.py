"""Gripper controls: constraining the stroke by the opening keeps the user's value."""

from __future__ import annotations

import asyncio
import threading
from types import SimpleNamespace
from typing import Any

from app.session import Session
from app.views.arm_view import ArmView, constrained_stroke
from graspcore.contour import Contour
from graspcore.gripper import GripperModel


def test_constrained_stroke() -> None:
    assert constrained_stroke(45.0, 100.0) == 45.0
    assert constrained_stroke(45.0, 40.0) == 19.0  # 2 x 19 < 40 - 1
    assert constrained_stroke(45.0, 100.0) == 45.0  # nothing was lost: the user's value


class _Slider:
    """A slider's value (viser would call the update callback again, with client None: the
    callback then recomputes the same values)."""

    def __init__(self, value: float, owner: Any) -> None:
        self.value, self.owner = value, owner


def test_max_opening_100_40_100_restores_the_stroke() -> None:
    session = Session(Contour.from_control_points([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0], [0.5, -0.5]]))
    view: Any = SimpleNamespace(kick=lambda: None, _lock=threading.Lock(), ctx=SimpleNamespace(session=session))
    params = GripperModel()
    view.radius = SimpleNamespace(value=params.radius * 1e3)
    view.plate_width = SimpleNamespace(value=params.plate_width * 1e3)
    view.opening = _Slider(100.0, view)
    view.stroke = _Slider(45.0, view)
    view._stroke_wanted = 45.0
    user = SimpleNamespace(client=object())

    def user_sets(slider: _Slider, v: float) -> None:
        slider.value = v
        asyncio.run(ArmView._on_gripper_param(view, SimpleNamespace(target=slider, client=user.client)))  # type: ignore[arg-type]

    user_sets(view.stroke, 45.0)
    user_sets(view.opening, 40.0)
    assert view.stroke.value == 19 and abs(session.gripper_model().stroke - 0.019) < 1e-12
    user_sets(view.opening, 100.0)
    assert view.stroke.value == 45 and abs(session.gripper_model().stroke - 0.045) < 1e-12
