"""The Certify button (app.certification): its run off the callback, the status line, the seed
marks, the unknown boxes on the C-space, supersession and refusal."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
import viser

from app import compute
from app.certification import CERT_MARK, SYSTEM_CHOICES, UNKNOWN_MIN_BOX, CertifyLane, unknown_box_segments
from app.controller import seed_label
from app.exports import export_file
from app.views.layout import s_to_cspace
from graspcore.certify.verify import verify
from graspcore.contour import Contour, fit_points
from graspcore.errors import ContourError
from graspcore.formats import load_contour
from graspcore.morph import Blend

SAMPLES = Path(__file__).resolve().parents[2] / "samples"
# the 2a birth of the lobed blend (tests/graspcore/test_certify.py): a fold, det J = 0
FOLD_LAM = 0.8219272923428556


class _Ctx:
    """What the lane uses of a ClientApp: the client's gui and scene, the latest result, notices."""

    def __init__(self, server: viser.ViserServer) -> None:
        self.client = SimpleNamespace(gui=server.gui, scene=server.scene, client_id=0)
        self.result: Any = None
        self.notices: list[tuple[str, str]] = []
        self.analysis_requests = 0

    def notify(self, title: str, body: str, color: str = "red", key: str | None = None, every: float = 0.0) -> None:
        self.notices.append((title, body))

    def report(self, where: str, exc: BaseException) -> None:
        raise AssertionError(f"{where}: {exc!r}")

    def guard(self, fn: Any) -> Any:
        return fn

    def request_analysis(self) -> None:
        self.analysis_requests += 1


@pytest.fixture(scope="module", autouse=True)
def _analysis_in_process() -> Iterator[None]:
    """The analyses these tests certify run in this process (no analysis helper to start);
    the certificate's own process is what test_fold... exercises."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(compute, "USE_PROCESS", False)
        yield


@pytest.fixture(scope="module")
def server() -> Iterator[viser.ViserServer]:
    s = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield s
    s.stop()


def _lane(server: viser.ViserServer, use_process: bool) -> tuple[_Ctx, CertifyLane]:
    ctx = _Ctx(server)
    return ctx, CertifyLane(ctx, server.gui.add_folder("Seeds"), use_process=use_process)


def _click(ctx: _Ctx, lane: CertifyLane, res: Any, choice: str) -> None:
    ctx.result = res
    lane.systems.value = choice
    lane._on_click(None)  # the button's callback: it only starts the run
    assert lane._thread is not None  # it started a run (which may already have ended)
    assert lane.wait(60.0)


def test_ellipse_type1_complete_and_its_seeds_marked(server: viser.ViserServer) -> None:
    ctx, lane = _lane(server, use_process=False)
    res = compute.full(load_contour(SAMPLES / "ellipse.json"), 64)
    _click(ctx, lane, res, "type 1 only (fast)")
    cert = lane.cert
    assert cert is not None and cert.complete and cert.unknown == 0
    unique = [b for b in cert.boxes if b.status == "unique" and b.system == "1"]
    assert len(unique) == 4  # the two axes, each finger order: the ellipse's 4 type 1 roots
    type1 = {int(sd.rank) for sd in res.seeds if sd.type == "1"}
    assert len(type1) == 2 and lane.certified_ranks(res) == type1
    text = str(lane.status.content)
    assert "proven complete" in text and f"{cert.leaves} leaves" in text and "not proven" not in text
    labels = {int(sd.rank): lane.mark(seed_label(sd), sd, lane.certified_ranks(res)) for sd in res.seeds}
    for rank, label in labels.items():
        assert (f" {CERT_MARK}  type 1" in label) == (rank in type1)
        assert label.split()[0] == f"#{rank + 1}"  # the rank stays the row's first word
    assert unknown_box_segments(cert, res.contour.perimeter).shape == (1, 2, 3)  # no box: the empty node
    assert not lane.progress.visible and ctx.analysis_requests >= 2  # the seed table is redrawn with its marks
    # the analysis JSON export carries it, and the independent verifier accepts the file
    _, data = export_file("analysis", res.contour, "ellipse", 64, 0.2)
    exported = json.loads(lane.with_certificate(data, res))
    assert exported["certificate"] == json.loads(json.dumps(cert.to_dict())) and verify(exported).ok
    other = SimpleNamespace(contour=res.contour, seeds=res.seeds[1:])
    assert lane.with_certificate(data, other) == data  # other seeds: the indices would not be theirs


def test_fold_has_unknown_boxes_drawn_then_cleared_by_a_new_contour(server: viser.ViserServer) -> None:
    """At a fold of a morph (a 2a birth) the certificate must not claim completeness: the fold's
    boxes are unknown, outlined on the C-space; the run is in its own process (use_process)."""
    t = np.linspace(0, 2 * np.pi, 2000, endpoint=False)
    a = fit_points(np.c_[0.06 * np.cos(t), 0.04 * np.sin(t)], n_control=32).contour
    p = np.asarray(a.control_points)
    ang = np.arctan2(p[:, 1], p[:, 0])
    blend = Blend(a, Contour.from_control_points(p * (1 + 0.12 * np.cos(3 * ang + 0.7))[:, None]))
    res = compute.full(blend.contour(FOLD_LAM), 64)
    ctx, lane = _lane(server, use_process=True)
    try:
        _click(ctx, lane, res, "type 2a only")
        cert = lane.cert
        assert cert is not None and not cert.complete
        boxes = [b for b in cert.boxes if b.status == "unknown"]
        assert boxes and all("singular Jacobian" in b.reason for b in boxes)
        text = str(lane.status.content)
        assert f"not proven complete: {len(boxes)} unknown box" in text and "singular Jacobian" in text
        L = res.contour.perimeter
        segs = unknown_box_segments(cert, L)
        assert segs.shape == (4 * len(boxes), 2, 3)  # one outline per box (none crosses a seam here)
        for k, b in enumerate(boxes):  # each outline is around its box's centre
            c = s_to_cspace(b.s.mean(axis=1)[None], L)[0]
            xy = segs[4 * k : 4 * k + 4, :, :2].reshape(-1, 2)
            assert np.all(xy.min(axis=0) < c) and np.all(c < xy.max(axis=0))
        # the boxes are ~1e-5 L: drawn UNKNOWN_MIN_BOX wide, and smaller by a zoomed view's mark scale
        for scale in (1.0, 0.25):
            xy = unknown_box_segments(cert, L, scale)[:4, :, :2].reshape(-1, 2)
            assert np.allclose(np.ptp(xy, axis=0), UNKNOWN_MIN_BOX * scale)
        # the morph moves on: the certificate, its marks and its boxes go
        other = compute.full(blend.contour(FOLD_LAM + 2e-3), 64)
        lane.note_result(other)
        assert lane.cert is None and lane.certified_ranks(res) == frozenset()
        assert "cleared" in str(lane.status.content)
        # either side of the fold the 2a list is proven complete: past it, the born pair (a min
        # and a saddle) is certified, each in two unique boxes (both finger orders), all marked
        counts = {}
        for side, later in (("below", compute.full(blend.contour(FOLD_LAM - 2e-3), 64)), ("above", other)):
            _click(ctx, lane, later, "type 2a only")
            cert = lane.cert
            assert cert is not None and cert.complete and "proven complete" in str(lane.status.content)
            n2a = {int(sd.rank) for sd in later.seeds if sd.type == "2a"}
            assert lane.certified_ranks(later) == n2a
            counts[side] = (len(n2a), sum(b.status == "unique" and b.seed is not None for b in cert.boxes))
        assert counts["above"][0] == counts["below"][0] + 2 and counts["above"][1] == counts["below"][1] + 4
        # a run superseded at once: its process is stopped, nothing is published
        lane.start(other, SYSTEM_CHOICES["all seed systems (1, 2s, 2a)"])
        helper_started = lane.running
        assert "Certifying type 1, 2s, 2a" in str(lane.status.content) and lane.progress.visible
        lane.note_result(res)
        assert helper_started and not lane.running and lane.wait(10.0) and lane.cert is None
    finally:
        lane.close()


def test_a_refused_contour_gets_one_notice(server: viser.ViserServer, monkeypatch: pytest.MonkeyPatch) -> None:
    """Whatever the library refuses (today piecewise contours; the set may shrink), the app says
    why once, in a notice and on the status line, and keeps no certificate."""
    import graspcore.certify

    def refuse(*_: Any) -> Any:
        raise ContourError("certificates cover smooth B-spline contours; piecewise ones are not certified yet")

    monkeypatch.setattr(graspcore.certify, "certify", refuse)
    ctx, lane = _lane(server, use_process=False)
    res = SimpleNamespace(contour=load_contour(SAMPLES / "ellipse.json"), seeds=(), analysis=object())
    _click(ctx, lane, res, "all seed systems (1, 2s, 2a)")
    assert lane.cert is None and len(ctx.notices) == 1 and "not certified yet" in ctx.notices[0][1]
    assert "Not certified" in str(lane.status.content) and not lane.progress.visible
    lane.note_result(SimpleNamespace(contour=load_contour(SAMPLES / "kidney.json")))
    assert lane.status.content == ""  # the refusal was about the last contour
