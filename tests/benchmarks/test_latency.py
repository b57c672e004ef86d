"""The latency benchmark runs (briefly) and reports sane numbers."""

from __future__ import annotations

import numpy as np

from benchmarks.latency import run_once


def test_short_slider_and_drag_runs() -> None:
    for mode in ("slider", "drag"):
        run = run_once(mode, grid=64, coarse_grid=64, seconds=1.5, rate=20, settles=1, burst=0.3)
        assert run.inputs >= 25 and run.frames >= 5
        assert run.publish_ms.size == run.inputs
        assert np.all(run.publish_ms > 0) and np.all(np.isfinite(run.publish_ms))  # speed: python -m benchmarks.latency
        assert run.received_ms.size > 0
        assert "publish median" in run.line()
        # every heat pass is logged with its compute time; the settled analyses only for drags
        assert run.heat_pass_ms is not None and run.heat_pass_ms.size >= 1
        assert np.all(run.heat_pass_ms > 0) and np.all(np.isfinite(run.heat_pass_ms))
        assert run.settled_ms is not None and run.settles_ms is not None
        if mode == "drag":
            assert run.settled_ms.size == 1 and np.all(run.settled_ms > 0), run.settled_ms
            assert run.settles_ms.size == 1 and np.all(run.settles_ms > 0)
        else:
            assert run.settled_ms.size == 0
        assert "heat pass (grid 64)" in run.passes_line()


def test_the_lanes_do_not_kick_each_other_in_a_loop_while_dragging() -> None:
    """A heat map at full grid during a drag (--coarse-grid = --grid) and the slow lane at its
    coarser drag grid: each input takes a few passes per lane, not a loop of them."""
    import time

    from app.server import App
    from benchmarks.latency import ProbeClient, _wait_client

    app = App(port=0, grid=128, coarse_grid=128)
    probe = ProbeClient(app.url)
    try:
        capp = _wait_client(app, probe)
        assert app.coarse_analysis_grid < app.grid  # the configuration the loop needed
        s = capp.session
        base = np.array(s.contour.control_points)
        heat0, analysis0 = capp.worker_heat.passes, capp.worker_analysis.passes
        s.begin_drag()
        inputs = 20
        for k in range(inputs):
            s.drag_to(0, base[0] * (1.0 + 0.01 * np.sin(k / 3.0)))
            s.note_input()
            capp.refresh()
            time.sleep(0.05)
        assert capp.wait_idle(30)
        heat, analysis = capp.worker_heat.passes - heat0, capp.worker_analysis.passes - analysis0
        s.end_drag()
        s.note_input()
        capp.refresh()  # as the drag's end callback does
        assert capp.wait_idle(30)
        assert capp.result is not None and capp.result.grid == app.grid  # refined after the drag
    finally:
        probe.close()
        app.stop()
    assert heat <= 3 * inputs + 5, heat
    assert analysis <= 2 * inputs + 5, analysis


def test_pass_costs_are_cpu_times_of_each_drag_shape() -> None:
    from benchmarks.latency import pass_costs

    costs = pass_costs(disc=False, heat_grid=64, settled_grid=64, shapes=2)
    assert costs.heat.size == costs.settled.size == costs.shape.size == 2
    assert np.all(costs.offset == 0.0) and np.all(costs.settled > 0) and np.all(costs.heat >= 0)
    assert "heat pass (grid 64" in costs.line()
