"""The seed table's ε and p_hold (app.controller): labels, the sort, the readout line."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from app import compute
from app.controller import ClientApp, seed_label, seed_note
from app.views.panel import fmt
from tests.conftest import ellipse_contour


@pytest.fixture(scope="module")
def result() -> compute.Result:
    return compute.full(ellipse_contour(n_control=32), 64)


def test_seed_quality_labels_and_readout(result: compute.Result) -> None:
    host = SimpleNamespace(_quality_cache=None)
    quality = ClientApp._seed_quality(host, result, 0.1)  # type: ignore[arg-type]
    assert set(quality) == {int(sd.rank) for sd in result.seeds}
    assert ClientApp._seed_quality(host, result, None) == {}  # type: ignore[arg-type]  # coarse: none
    top = result.seeds[0]
    q = quality[int(top.rank)]
    assert q.icr_halfwidth is None and 0 < q.epsilon_l1 <= q.epsilon_linf and 0 < q.p_hold <= 1
    note = seed_note(q, "  ✗ opening too small")
    assert note == f"ε={q.epsilon_l1:.3f} p={q.p_hold:.2f}  ✗ opening too small"
    assert "ε=" not in seed_label(top) and seed_note(None, "") == ""  # the button stays short
    lines = ClientApp._quality_readout(host, result, top, 0.1)  # type: ignore[arg-type]
    assert len(lines) == 1 and "p_hold" in lines[0] and "Ferrari" in lines[0]
    assert ClientApp._quality_readout(host, result, top, 0.2) == []  # another μ: not these figures


def test_any_selected_grasp_reads_out_its_epsilon(result: compute.Result) -> None:
    from graspcore.grasp import evaluate_grasp
    from graspcore.quality import epsilon, torque_scale

    c = result.contour
    snap = SimpleNamespace(contour=c, mu=0.3, finger_radius=0.0)
    host = SimpleNamespace(_torque_cache=None, analysed=lambda s: s.contour)
    host._part_torque = lambda part: ClientApp._part_torque(host, part)  # type: ignore[arg-type]
    g = evaluate_grasp(c, 0.0, 0.5)  # across the ellipse
    ts = torque_scale(c)
    e1, einf = epsilon(g.points, -g.normals, 0.3, ts.centroid, ts.rho)
    (line,) = ClientApp._epsilon_readout(host, snap, g)  # type: ignore[arg-type]
    assert e1 > 0 and f"**{fmt(e1)}**" in line and fmt(einf) in line and "p_hold" in line
    assert host._torque_cache[0] is c and host._torque_cache[1].rho == ts.rho  # kept for the part
