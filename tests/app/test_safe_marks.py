"""Fig. 13 step 1: the safe-range marks (rectangles beside the fingers, the box in C-space) are
drawn at a visible size on the smallest window, the box around the cross-hair and above it."""

from __future__ import annotations

from typing import Any
from unittest.mock import MagicMock

import numpy as np

from app import compute
from app.samples import load_samples
from app.tours import TOURS, selection_for
from app.views import layout
from app.views.cspace_view import CSpaceView
from app.views.workspace import WorkspaceView
from graspcore.grasp import evaluate_grasp
from graspcore.stability import safe_interval

# pixels per world unit on the smallest window (the top view fits CONTENT_BOX's width)
PX = layout.SMALLEST_CANVAS_PX / (layout.CONTENT_BOX[1][0] - layout.CONTENT_BOX[0][0])
MIN_PX = 8.0


def _calls(mock: Any, method: str, name: str) -> list[Any]:
    return [c for c in getattr(mock, method).call_args_list if c.args and c.args[0] == name]


def test_fig13_safe_marks_are_drawn_enlarged_to_visible_size() -> None:
    step = next(t for t in TOURS if t.key == "stability").steps[0]
    assert "drawn enlarged" in step.text
    sample = load_samples()[step.sample or ""]
    contour = sample.contour
    sel = selection_for(step.pick, compute.full(contour, 128).seeds)
    assert sel is not None
    grasp = evaluate_grasp(contour, *sel.u)
    interval = np.asarray(safe_interval(contour, sel.u[0], sel.u[1], compute.MU_STATIC), dtype=np.float64)
    frame = layout.TableFrame.fit(contour)
    true_px = [frame.length_to_world(float(hi - lo)) * PX for lo, hi in interval]
    assert min(true_px) < MIN_PX, true_px  # the case the step is about: too small to see at true scale

    scene = MagicMock()
    WorkspaceView(scene, MagicMock()).show_grasp(grasp, frame, step.mu or 0.05, interval, "fingers")
    for i in (1, 2):
        (call,) = _calls(scene, "add_mesh_simple", f"/grasp/sel/rect{i}")
        quad = np.asarray(call.kwargs["vertices"], dtype=np.float64)[:, :2]
        length = float(np.hypot(*(quad[1] - quad[0])))
        assert length * PX >= MIN_PX, (i, length * PX)

    cs = MagicMock()
    view = CSpaceView(cs)
    view.show_selection(np.asarray(grasp.s, dtype=np.float64), contour.perimeter, interval)
    (box,) = _calls(cs, "add_line_segments", "/cspace/sel/safe")
    (cross,) = _calls(cs, "add_line_segments", "/cspace/sel/cross")
    b = np.asarray(box.args[1], dtype=np.float64).reshape(-1, 3)
    c = np.asarray(cross.args[1], dtype=np.float64).reshape(-1, 3)
    side = b[:, :2].max(axis=0) - b[:, :2].min(axis=0)
    assert side.min() * PX >= 2 * MIN_PX, side * PX
    assert b[:, 2].min() > c[:, 2].max()  # drawn above the cross-hair
    centre = layout.s_to_cspace(np.asarray(grasp.s)[None], contour.perimeter)[0]
    assert np.all(b[:, :2].min(axis=0) < centre - 0.03) and np.all(b[:, :2].max(axis=0) > centre + 0.03)


def test_enlarged_span_keeps_wide_spans_and_centres_narrow_ones() -> None:
    assert layout.enlarged_span(-1.0, 2.0, 0.5) == (-1.0, 2.0, False)
    lo, hi, grown = layout.enlarged_span(0.1, 0.2, 1.0)
    assert grown and np.isclose(hi - lo, 1.0) and np.isclose(lo + hi, 0.3)
