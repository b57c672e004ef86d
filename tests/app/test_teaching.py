"""Numbers the teaching panel prints (app.teaching)."""

from __future__ import annotations

from app.samples import load_samples
from app.teaching import MORPH_DEFAULT, lambda_text
from graspcore.morph import make_blend, trace_morph


def test_lambda_reads_as_a_reader_expects() -> None:
    assert [lambda_text(x) for x in (-1e-8, -0.0, 0.0, 0.5, 0.52345678, 1.0000001)] == [
        "0",
        "0",
        "0",
        "0.5",
        "0.523457",
        "1",
    ]


def test_the_fig9_birth_prints_at_lambda_0() -> None:
    samples = load_samples()
    trace = trace_morph(make_blend(samples[MORPH_DEFAULT[0]].contour, samples[MORPH_DEFAULT[1]].contour))
    births = [ev for ev in trace.events if ev.type == "birth" and any(k != "regular" for k in ev.kinds)]
    assert births and abs(births[0].lam) < 1e-6
    assert lambda_text(births[0].lam) == "0"


def test_leaving_a_tour_restores_the_views_it_changed() -> None:
    from app.server import App
    from tests.app.test_reliability import open_tab, wait_for

    app = App(host="127.0.0.1", port=0, grid=64, coarse_grid=32)
    try:
        tab = open_tab(app)
        capp = tab.capp
        capp.session.set_options(control_polygon=True, hull=True, curves=True)
        before = capp.session.options
        capp.teaching.go_to("C-space regions (fig. 6)", 0)
        assert capp.teaching.wait_idle(30)
        wait_for(lambda: capp.session.options != before)  # a step hides the control polygon
        assert not capp.session.options.control_polygon
        capp.teaching._open_tour(None, 0)  # "Choose a tour…": the tour is left
        assert capp.teaching.wait_idle(30)
        assert capp.session.options == before and capp.session.tour is None
        tab.probe.close()
    finally:
        app.stop()
