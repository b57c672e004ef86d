"""The latency benchmark runs (briefly) and reports sane numbers."""

from __future__ import annotations

import numpy as np

from app.bench_latency import run_once


def test_short_slider_and_drag_runs() -> None:
    for mode in ("slider", "drag"):
        run = run_once(mode, grid=64, coarse_grid=64, seconds=1.5, rate=20)
        assert run.inputs >= 25 and run.frames >= 5
        assert run.publish_ms.size == run.inputs
        assert np.all(run.publish_ms > 0) and np.median(run.publish_ms) < 500
        assert run.received_ms.size > 0
        assert "publish median" in run.line()
